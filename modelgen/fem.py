"""Reduced models of flexible parts built with scikit-fem: mesh, assemble, reduce, write.

Each builder meshes a simple parametric shape, assembles the finite-element mass and stiffness
matrices with scikit-fem (Gustafsson and McBain 2020, "scikit-fem: a Python package for finite
element assembly", JOSS 5(52) 2369), reduces them and returns a :class:`modelgen.modal.ModalBody`
(write it with :func:`modelgen.modal.write`):

* :func:`free_beam`: an Euler-Bernoulli beam in vertical bending (cubic Hermite elements, exact
  for the beam theory up to the mesh's h^4 error), free-free: its normal modes with the two
  rigid-body modes (bounce, pitch) removed.  The analytic check is the free-free beam's
  beta_n L = 4.7300, 7.8532, 10.9956 (Blevins, Formulas for Natural Frequency and Mode Shape,
  1979, table 8-1).
* :func:`disc_on_axle`, :func:`hanger_on_frame`: the disc and the hanger as parts clamped to a
  rigid body (:func:`clamped_modes`: the disc at its bore, its axisymmetric modes only; the hanger
  at its top), in triquadratic hexahedra; :func:`placed` puts several on one body (modal kind
  ``"attached"``).
* :func:`brake_disc`, :func:`brake_caliper`, :func:`brake_hanger`: seed 001's flexible brake
  parts (section 2.1, Fig. 2b, Table 3 materials) as 3-D linear-elastic solids (trilinear
  hexahedra), reduced by Craig-Bampton (Craig and Bampton 1968, "Coupling of substructures for
  dynamic analyses", AIAA J. 6(7)) with their attachment points as interface nodes; the
  Craig-Bampton basis is then orthogonalised (the reduced eigenproblem) and its six rigid-body
  modes dropped, since the floating frame carries the rigid motion.

The seed's own meshes (Table 2: 164k-385k elements) are not published; the geometry assumed
here is stated in each builder and chosen to match seed 001 Table 1's masses and inertias.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import eigh
from scipy.sparse.linalg import eigsh, splu

from .modal import ModalBody

#: seed 001 Table 3: Young's modulus (Pa), Poisson's ratio, density (kg/m^3)
CAST_IRON = (169e9, 0.28, 7800.0)
STEEL_65MN = (206e9, 0.3, 7850.0)


# -- the Euler-Bernoulli beam ---------------------------------------------------------------------

def free_beam(length: float, width: float, height: float, material=STEEL_65MN, elements: int = 40,
              modes: int = 3, interface=()) -> ModalBody:
    """A free-free beam along x (m), rectangular section ``width`` (y) x ``height`` (z), bending
    in the x-z plane; interface nodes at the x positions ``interface`` (m from the left end,
    snapped to the mesh's nodes).  Returns ``modes`` normal modes, mass-normalised."""
    from skfem import Basis, BilinearForm, ElementLineHermite, MeshLine
    from skfem.helpers import dd, ddot

    E, _, rho = material
    A, I = width * height, width * height**3 / 12
    mesh = MeshLine(np.linspace(0.0, length, elements + 1))
    basis = Basis(mesh, ElementLineHermite())

    @BilinearForm
    def bending(u, v, w):
        return E * I * ddot(dd(u), dd(v))

    @BilinearForm
    def inertia(u, v, w):
        return rho * A * u * v

    K = bending.assemble(basis).toarray()
    M = inertia.assemble(basis).toarray()
    # rigid motions in the Hermite DOFs (w, w' per node): translation w = 1, rotation w = x - L/2
    x = mesh.p[0]
    w_dofs, slope_dofs = basis.nodal_dofs[0], basis.nodal_dofs[1]
    R = np.zeros((basis.N, 2))
    R[w_dofs, 0] = 1.0
    R[w_dofs, 1], R[slope_dofs, 1] = x - length / 2, 1.0
    lam, X = eigh(K, M)
    keep = np.argsort(lam)[2:2 + modes]  # the two lowest are the rigid modes (lam ~ 0)
    X = X[:, keep]
    X /= np.sqrt(np.einsum("ik,ij,jk->k", X, M, X))
    mass = rho * A * length
    nodes, names, shapes = [], [], []
    for xi in interface:
        j = int(np.argmin(np.abs(x - xi)))
        nodes.append([x[j] - length / 2, 0.0, 0.0])
        names.append(f"x{x[j]:.4g}")
        shapes.append(np.vstack([np.zeros(modes), np.zeros(modes), X[w_dofs[j]]]))
    MX = M @ X
    S_t = np.vstack([np.zeros(modes), np.zeros(modes), R[:, 0] @ MX])
    # (x0 x Phi) for Phi along z at x0 along x: -x Phi along y
    S_r = np.vstack([np.zeros(modes), -(R[:, 1] @ MX), np.zeros(modes)])
    inertia_matrix = np.diag([mass * (width**2 + height**2) / 12, mass * (length**2 + height**2) / 12,
                              mass * (length**2 + width**2) / 12])
    return ModalBody(
        kind="normal", mass=mass, centre=np.array([length / 2, 0.0, 0.0]), inertia=inertia_matrix,
        nodes=np.array(nodes).reshape(-1, 3), node_names=names,
        shapes=np.array(shapes).reshape(len(names), 3, modes), modal_mass=np.eye(modes),
        modal_stiffness=np.diag(lam[keep]), modal_damping=np.zeros((modes, modes)), S_t=S_t, S_r=S_r,
        source=(f"free-free Euler-Bernoulli beam {length:g} m x {width:g} m x {height:g} m, E = {E:g} Pa, "
                f"rho = {rho:g} kg/m^3, {elements} cubic Hermite elements (scikit-fem ElementLineHermite), "
                f"first {modes} bending modes in x-z"))


def free_beam_frequencies(length: float, width: float, height: float, material=STEEL_65MN, n: int = 3) -> np.ndarray:
    """The analytic natural frequencies (Hz) of the free-free beam: omega = (beta L)^2
    sqrt(E I/(rho A L^4)) with cos(beta L) cosh(beta L) = 1 (Blevins 1979, table 8-1)."""
    from scipy.optimize import brentq

    E, _, rho = material
    A, I = width * height, width * height**3 / 12
    roots = [brentq(lambda b: np.cos(b) * np.cosh(b) - 1, (k + 0.5) * np.pi - 0.5, (k + 0.5) * np.pi + 0.5)
             for k in range(1, n + 1)]
    return np.array(roots) ** 2 * np.sqrt(E * I / (rho * A * length**4)) / (2 * np.pi)


# -- 3-D solids, Craig-Bampton ------------------------------------------------------------------

def _elasticity(mesh, material, quadratic: bool = False):
    from skfem import Basis, BilinearForm, ElementHex1, ElementHex2, ElementVector, MeshHex2
    from skfem.helpers import dot
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    E, nu, rho = material
    if quadratic:  # triquadratic hexahedra: no shear locking in bending with one element across
        mesh = MeshHex2.from_mesh(mesh)
    basis = Basis(mesh, ElementVector(ElementHex2() if quadratic else ElementHex1()))
    K = linear_elasticity(*lame_parameters(E, nu)).assemble(basis)

    @BilinearForm
    def mass(u, v, w):
        return rho * dot(u, v)

    return basis, K.tocsc(), mass.assemble(basis).tocsc()


def _rigid_motions(basis, M, about_centre: bool):
    """(mass, centre, translations, rotations) of a solid: its mass and centre of mass from M,
    and the rigid translations along x, y, z and rotations about them as (N, 3) DOF vectors, the
    rotations about the centre of mass (``about_centre``) or the mesh origin.  Every DOF of the
    Lagrange elements used here is the point value of one displacement component, so these
    linear fields are exact on them."""
    comp = np.zeros(basis.N, dtype=int)
    for group in (basis.nodal_dofs, basis.edge_dofs, basis.facet_dofs, basis.interior_dofs):
        assert group.shape[0] in (0, 3), "one DOF per component and entity (Hex1, Hex2)"
        for c in range(group.shape[0]):
            comp[group[c]] = c
    rows = np.arange(basis.N)
    trans = (comp[:, None] == np.arange(3)[None, :]).astype(float)
    pos = basis.doflocs[comp, rows][:, None] * trans  # the field u = x
    mass = float(trans[:, 0] @ (M @ trans[:, 0]))
    centre = np.array([trans[:, a] @ (M @ pos[:, a]) for a in range(3)]) / mass  # int rho x dV / m
    xyz = basis.doflocs.T - (centre if about_centre else 0.0)
    rot = np.column_stack([np.cross(np.eye(3)[a], xyz)[rows, comp] for a in range(3)])  # a x x0
    return mass, centre, trans, rot


def craig_bampton(mesh, material, interface: dict[str, np.ndarray], modes: int, fixed_modes: int = 30,
                  source: str = "") -> ModalBody:
    """Craig-Bampton reduction of a solid with the mesh nodes nearest to ``interface`` (name ->
    point, m, mesh coordinates) as interface nodes (three translations each), ``fixed_modes``
    fixed-interface modes; then the reduced eigenproblem, its six rigid-body modes dropped, and
    the first ``modes`` elastic modes kept (mass-normalised).  Node coordinates, shapes and
    invariants are given about the solid's centre of mass."""
    basis, K, M = _elasticity(mesh, material)
    n = basis.N
    dofs = basis.nodal_dofs  # (3, nodes): x, y, z DOF of each node
    pts = mesh.p.T
    node_ids = [int(np.argmin(np.linalg.norm(pts - np.asarray(p)[None, :], axis=1))) for p in interface.values()]
    if len(set(node_ids)) != len(node_ids):
        raise ValueError("two interface points fall on the same mesh node")
    b = np.concatenate([dofs[:, j] for j in node_ids])
    i = np.setdiff1d(np.arange(n), b)
    Kii, Kib = K[i][:, i], K[i][:, b]
    Mii = M[i][:, i]
    lu = splu(Kii.tocsc())
    Psi = -lu.solve(Kib.toarray())  # static constraint modes
    lam_i, Phi_i = eigsh(Kii, k=fixed_modes, M=Mii, sigma=0.0, which="LM")
    T = np.zeros((n, len(b) + fixed_modes))
    T[b, :len(b)] = np.eye(len(b))
    T[i, :len(b)] = Psi
    T[i, len(b):] = Phi_i
    Mr, Kr = T.T @ (M @ T), T.T @ (K @ T)
    Mr, Kr = (Mr + Mr.T) / 2, (Kr + Kr.T) / 2
    lam, V = eigh(Kr, Mr)
    order = np.argsort(lam)
    elastic = order[6:6 + modes]  # the six lowest: rigid-body modes
    X = T @ V[:, elastic]
    X /= np.sqrt(np.einsum("ik,ik->k", X, M @ X))
    mass, centre, ones, rot = _rigid_motions(basis, M, about_centre=True)
    rel = pts - centre
    J = rot.T @ (M @ rot)
    MX = M @ X
    shapes = np.stack([np.vstack([X[dofs[c, j]] for c in range(3)]) for j in node_ids])
    return ModalBody(
        kind="craig_bampton", mass=mass, centre=centre, inertia=(J + J.T) / 2,
        nodes=rel[node_ids], node_names=list(interface), shapes=shapes,
        modal_mass=np.eye(modes), modal_stiffness=np.diag(lam[elastic]), modal_damping=np.zeros((modes, modes)),
        S_t=ones.T @ MX, S_r=rot.T @ MX,
        source=(f"{source}; scikit-fem trilinear hexahedra, {mesh.t.shape[1]} elements, {mesh.p.shape[1]} nodes; "
                f"Craig-Bampton with {len(node_ids)} interface nodes and {fixed_modes} fixed-interface modes, "
                f"orthogonalised, 6 rigid-body modes dropped, {modes} elastic modes kept"))


def _box(lengths, divisions, origin=(0.0, 0.0, 0.0)):
    from skfem import MeshHex

    axes = [np.linspace(o, o + L, k + 1) for o, L, k in zip(origin, lengths, divisions)]
    return MeshHex.init_tensor(*axes)


def _annulus(tensor):
    """The (r, theta, y) tensor mesh ``tensor`` mapped onto the annulus about y, its seam closed:
    the nodes at theta = 2 pi are those at 0 (so that the two merge exactly)."""
    from skfem import MeshHex

    R, T, Y = tensor.p
    T = np.where(np.isclose(T, 2 * np.pi), 0.0, T)
    return MeshHex(np.vstack([R * np.cos(T), Y, R * np.sin(T)]), tensor.t).remove_duplicate_nodes()


def brake_disc(material=STEEL_65MN, modes: int = 6, outer: float = 0.3, inner: float = 0.132,
               thickness: float = 0.0666, rings: int = 3, sectors: int = 36, layers: int = 2) -> ModalBody:
    """Seed 001's axle-mounted brake disc (65Mn, Table 3) as a solid annulus about the y axis
    (the axle): outer radius 0.30 m, bore 0.132 m, 66.6 mm thick (assumed: the solid annulus
    with Table 1's disc mass 119.1 kg and polar inertia 6.4 kg m^2, diametral inertia 3.24 kg m^2
    against Table 1's 3.3; the 36-sector mesh gives 118.6 kg, 6.34 and 3.21 kg m^2).  Interface
    nodes: the hub at the bore's top, bottom, front and back (mid-plane), and the pad centres on
    both faces ahead of the axle at the mesh radius nearest the mean friction radius 0.25 m
    (0.244 m; ``pad_ahead_left``/``right``; the disc's y is its axis)."""
    from skfem import MeshHex

    r = np.linspace(inner, outer, rings + 1)
    th = np.linspace(0.0, 2 * np.pi, sectors + 1)
    yy = np.linspace(-thickness / 2, thickness / 2, layers + 1)
    m = MeshHex.init_tensor(r, th, yy)
    mesh = _annulus(m)
    rf = min(max(0.25, inner), outer)
    rf = r[int(np.argmin(np.abs(r - rf)))]
    interface = {"hub_top": [0, 0, inner], "hub_bottom": [0, 0, -inner], "hub_front": [inner, 0, 0],
                 "hub_back": [-inner, 0, 0], "pad_ahead_left": [rf, thickness / 2, 0],
                 "pad_ahead_right": [rf, -thickness / 2, 0]}
    return craig_bampton(mesh, material, {k: np.array(v, float) for k, v in interface.items()}, modes,
                         source=(f"seed 001 brake disc (assumed geometry): solid annulus r {inner:g}-{outer:g} m, "
                                 f"{thickness:g} m thick, 65Mn E {material[0]:g} Pa, nu {material[1]:g}, "
                                 f"rho {material[2]:g} kg/m^3 (seed 001 Table 3)"))


def brake_caliper(material=CAST_IRON, modes: int = 6, mounts: bool = False) -> ModalBody:
    """Seed 001's brake caliper (cast iron, Table 3) as a U-shaped solid straddling the disc:
    two pad arms 0.20 m long (x), 0.030 m thick (y), 0.12 m high (z), 0.10 m apart (inside, the
    disc and pads between them), joined at their back by a bridge 0.16 m wide, 0.04 m long,
    0.12 m high (assumed; the mesh gives 13.5 kg against Table 1's 14.7 kg).
    Interface nodes: the pad centres on the arms' inner faces (``pad_left``, ``pad_right``) and
    the hanger joint at the middle of the bridge's back (``hanger``).  Mesh coordinates: x
    forward from the bridge's back, y across the disc, z up from the arms' mid-height.

    With ``mounts`` the hanger joint is three nodes on the bridge's back instead (assumed: a
    three-point mounting that holds the caliper's rotations as well as its translations):
    ``mount_top`` at the middle of its top edge, ``mount_left`` and ``mount_right`` at its
    lower corners (x = 0, y = +-0.08 m, z = -0.06 m)."""
    arm, gap, height, bridge = 0.030, 0.10, 0.12, 0.04
    width = 2 * arm + gap
    nx, ny, nz = 12, 8, 4
    mesh = _box((bridge + 0.20, width, height), (nx, ny, nz), (0.0, -width / 2, -height / 2))
    mid = mesh.p[:, mesh.t].mean(axis=1)
    inside = (mid[0] > bridge) & (np.abs(mid[1]) < gap / 2)
    mesh = mesh.remove_elements(np.nonzero(inside)[0])
    interface = {"pad_left": [bridge + 0.10, gap / 2, 0.0], "pad_right": [bridge + 0.10, -gap / 2, 0.0]}
    if mounts:
        interface |= {"mount_top": [0.0, 0.0, height / 2], "mount_left": [0.0, width / 2, -height / 2],
                      "mount_right": [0.0, -width / 2, -height / 2]}
    else:
        interface["hanger"] = [0.0, 0.0, 0.0]
    return craig_bampton(mesh, material, {k: np.array(v, float) for k, v in interface.items()}, modes,
                         source=("seed 001 brake caliper (assumed geometry): U-shaped cast-iron solid, arms "
                                 "0.20 x 0.030 x 0.12 m 0.10 m apart, bridge 0.16 x 0.04 x 0.12 m; E 169 GPa, "
                                 "nu 0.28, rho 7800 kg/m^3 (seed 001 Table 3)"
                                 + ("; three-point mounting on the bridge's back" if mounts else "")))


# -- parts clamped to a rigid body ("attached" modes) ----------------------------------------------

def clamped_modes(mesh, material, clamped, interface: dict[str, np.ndarray], modes: int, axisymmetric: bool = False,
                  candidates: int = 40, quadratic: bool = True, source: str = "") -> ModalBody:
    """The normal modes of a part held fixed where ``clamped(x)`` (points (3, n) -> bool) is
    true: the elastic modes of a part bolted to a rigid body, which carries the part's rigid
    motion (:mod:`modelgen.modal`, kind ``"attached"``).  Triquadratic hexahedra (``quadratic``)
    unless told otherwise.  ``interface``: name -> point (mesh coordinates) of the mesh vertices
    where elements attach.  With ``axisymmetric`` the part is a solid of revolution about the
    mesh's y axis, and only modes with zero nodal diameters are kept (the first ``modes`` of
    ``candidates`` computed): their displacement, in cylindrical components, is the same at
    every angle (checked on the mesh vertices to 1e-6 of the mode's largest), so they look the
    same from a frame that spins with the part and from one that does not.  Nodes, ``centre``
    and the invariants (S_r about the mesh origin) are in mesh coordinates: :func:`placed` moves
    them onto their body."""
    basis, K, M = _elasticity(mesh, material, quadratic)
    fixed = basis.get_dofs(lambda x: clamped(x)).all()
    free = np.setdiff1d(np.arange(basis.N), fixed)
    want = candidates if axisymmetric else modes
    lam, V = eigsh(K[free][:, free].tocsc(), k=want, M=M[free][:, free].tocsc(), sigma=0.0, which="LM",
                   v0=np.ones(len(free)))
    order = np.argsort(lam)
    X = np.zeros((basis.N, want))
    X[free] = V[:, order]
    lam = lam[order]
    X /= np.sqrt(np.einsum("ik,ik->k", X, M @ X))
    # a mode's sign is arbitrary: fix it (a fixed pseudo-random weighting positive), so that the
    # same mesh writes the same file
    X *= np.sign(np.random.default_rng(0).standard_normal(basis.N) @ X)[None, :]
    dofs = basis.nodal_dofs  # (3, vertices)
    verts = basis.doflocs[:, dofs[0]]  # the vertices
    if axisymmetric:
        r = np.hypot(verts[0], verts[2])
        th = np.arctan2(verts[2], verts[0])
        ring = np.round(np.vstack([r, verts[1]]) / 1e-6).astype(np.int64)
        _, group = np.unique(ring, axis=1, return_inverse=True)
        group = group.ravel()
        keep = []
        for k in range(want):
            ux, uy, uz = (X[dofs[c], k] for c in range(3))
            cyl = np.vstack([ux * np.cos(th) + uz * np.sin(th), -ux * np.sin(th) + uz * np.cos(th), uy])
            scale = np.abs(cyl).max()
            spread = max((np.ptp(cyl[:, group == g], axis=1).max() for g in np.unique(group[r > 1e-9])), default=0.0)
            if spread <= 1e-6 * scale:
                keep.append(k)
        if len(keep) < modes:
            raise ValueError(f"only {len(keep)} axisymmetric modes among the first {want}; compute more candidates")
        keep = keep[:modes]
    else:
        keep = list(range(modes))
    X, lam = X[:, keep], lam[keep]
    mass, centre, trans, rot = _rigid_motions(basis, M, about_centre=False)  # rotations about the origin
    J_origin = rot.T @ (M @ rot)
    J = (J_origin + J_origin.T) / 2 - mass * (np.dot(centre, centre) * np.eye(3) - np.outer(centre, centre))
    node_ids = [int(np.argmin(np.linalg.norm(verts.T - np.asarray(p)[None, :], axis=1))) for p in interface.values()]
    for (name, p), j in zip(interface.items(), node_ids):
        if np.linalg.norm(verts[:, j] - p) > 1e-9:
            raise ValueError(f"interface point '{name}' {tuple(p)} is not a mesh vertex")
    MX = M @ X
    shapes = np.stack([np.vstack([X[dofs[c, j]] for c in range(3)]) for j in node_ids])
    n = len(keep)
    return ModalBody(
        kind="attached", mass=mass, centre=centre, inertia=J,
        nodes=verts[:, node_ids].T.copy(), node_names=list(interface), shapes=shapes,
        modal_mass=np.eye(n), modal_stiffness=np.diag(lam), modal_damping=np.zeros((n, n)),
        S_t=trans.T @ MX, S_r=rot.T @ MX, axis="y" if axisymmetric else "",
        source=(f"{source}; scikit-fem {'triquadratic' if quadratic else 'trilinear'} hexahedra, {mesh.t.shape[1]} "
                f"elements, {basis.N} DOF; clamped normal modes"
                + (f", the first {n} with zero nodal diameters" if axisymmetric else f", the first {n}")))


def placed(parts, name: str = "") -> ModalBody:
    """One ``"attached"`` modal body from parts on the same rigid body: ``parts`` is a list of
    (part, offset, prefix), the part's mesh origin at ``offset`` (m) from the body's centre of
    mass, axes parallel.  The modes are the parts' side by side (block-diagonal matrices), the
    node names prefixed, the nodes and S_r (S_r about the body's centre: S_r + d x S_t) moved."""
    from scipy.linalg import block_diag

    nodes, names, shapes, St, Sr, Ms, Ks, Cs = [], [], [], [], [], [], [], []
    total = sum(p.n_modes for p, _, _ in parts)
    start = 0
    mass, first = 0.0, np.zeros(3)
    for part, offset, prefix in parts:
        if part.kind != "attached":
            raise ValueError("placed() combines attached (clamped) mode sets only")
        d = np.asarray(offset, float)
        n = part.n_modes
        rows = np.zeros((len(part.node_names), 3, total))
        rows[:, :, start:start + n] = part.shapes
        nodes.append(part.nodes + d)
        names += [f"{prefix}{nm}" for nm in part.node_names]
        shapes.append(rows)
        St.append(part.S_t)
        Sr.append(part.S_r + np.cross(d, part.S_t, axisa=0, axisb=0, axisc=0))
        Ms.append(part.modal_mass), Ks.append(part.modal_stiffness), Cs.append(part.modal_damping)
        mass += part.mass
        first += part.mass * (part.centre + d)
        start += n
    centre = first / mass
    J = np.zeros((3, 3))
    for part, offset, _ in parts:
        c = part.centre + np.asarray(offset, float) - centre
        J += part.inertia + part.mass * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
    axes = {p.axis for p, _, _ in parts}
    return ModalBody(
        kind="attached", mass=mass, centre=centre, inertia=J, nodes=np.vstack(nodes), node_names=names,
        shapes=np.concatenate(shapes, axis=0), modal_mass=block_diag(*Ms), modal_stiffness=block_diag(*Ks),
        modal_damping=block_diag(*Cs), S_t=np.hstack(St), S_r=np.hstack(Sr), axis=axes.pop() if len(axes) == 1 else "",
        source=f"{name}: " + "; ".join(f"{prefix.rstrip('_')} at {tuple(round(float(v), 6) for v in off)} m: {p.source}"
                                      for p, off, prefix in parts))


def disc_on_axle(material=STEEL_65MN, modes: int = 2, outer: float = 0.3, inner: float = 0.132,
                 thickness: float = 0.0666, friction_radius: float = 0.25, sectors: int = 24) -> ModalBody:
    """Seed 001's brake disc (the annulus of :func:`brake_disc`: 65Mn, Table 3; 0.30 m / 0.132 m
    bore / 66.6 mm) shrunk onto its axle: clamped at the bore, and only its modes with zero
    nodal diameters (umbrella, in-plane torsion, ...), the ones that a frame spinning with the
    disc and a frame that does not see alike (:func:`clamped_modes`).  The pads' points are
    mesh vertices at the friction radius behind the axle (x < 0) on both faces:
    ``pad_behind_left`` (y = +thickness/2), ``pad_behind_right``.  Mesh: triquadratic, one
    element across the thickness, rings 0.132-0.25 m in three and 0.25-0.30 m in one, 24
    sectors."""
    from skfem import MeshHex

    r = np.concatenate([np.linspace(inner, friction_radius, 4), [outer]])
    th = np.linspace(0.0, 2 * np.pi, sectors + 1)
    yy = np.array([-thickness / 2, thickness / 2])
    m = MeshHex.init_tensor(r, th, yy)
    mesh = _annulus(m)
    interface = {"pad_behind_left": np.array([-friction_radius, thickness / 2, 0.0]),
                 "pad_behind_right": np.array([-friction_radius, -thickness / 2, 0.0])}
    return clamped_modes(mesh, material, lambda x: np.hypot(x[0], x[2]) < inner + 1e-9, interface, modes,
                         axisymmetric=True,
                         source=(f"seed 001 brake disc on its axle (assumed geometry): solid annulus r {inner:g}-"
                                 f"{outer:g} m, {thickness:g} m thick, clamped at the bore; 65Mn E {material[0]:g} Pa, "
                                 f"nu {material[1]:g}, rho {material[2]:g} kg/m^3 (seed 001 Table 3)"))


def hanger_on_frame(material=CAST_IRON, modes: int = 3, thickness: float = 0.0525, length: float = 0.16,
                    elements: int = 4) -> ModalBody:
    """Seed 001's caliper hanger (cast iron, Table 3) as a bracket plate bolted to the bogie frame
    at its top and carrying the caliper at its foot (assumed: 0.16 m wide (y), ``thickness``
    0.0525 m (x), ``length`` 0.16 m (z): 10.48 kg against Table 1's 10.5 kg; stocky, because it
    takes the caliper's brake torque, 7 kN of pad friction 0.39 m ahead of it, as a bending
    moment: 2.7 kN m tilts its foot by 0.6 mrad).  Mesh coordinates are the caliper's of
    :func:`brake_caliper` with ``mounts``: the plate lies behind the caliper's bridge (x from
    -thickness to 0), its foot level with the bridge's bottom (z = -0.06), its clamped top at
    z = length - 0.06.  Interface nodes on its front face at the caliper's three mounting
    points: ``top`` (0, 0, 0.06), ``left`` (0, 0.08, -0.06), ``right`` (0, -0.08, -0.06).
    Mesh: triquadratic, 1 x 4 x ``elements`` (the length a multiple of 0.04 m, so that the
    mounting points are vertices)."""
    wide, foot = 0.16, -0.06
    mesh = _box((thickness, wide, length), (1, 4, elements), (-thickness, -wide / 2, foot))
    interface = {"top": np.array([0.0, 0.0, 0.06]), "left": np.array([0.0, wide / 2, foot]),
                 "right": np.array([0.0, -wide / 2, foot])}
    return clamped_modes(mesh, material, lambda x: np.isclose(x[2], foot + length), interface, modes,
                         source=(f"seed 001 caliper hanger (assumed geometry): cast-iron plate {wide:g} x {thickness:g} x "
                                 f"{length:g} m clamped at its top; E {material[0]:g} Pa, nu {material[1]:g}, "
                                 f"rho {material[2]:g} kg/m^3 (seed 001 Table 3)"))


def with_modal_damping(body: ModalBody, ratio: float) -> ModalBody:
    """``body`` with modal damping C_ee = 2 zeta omega_k M_ee (N m s) of the same ``ratio`` zeta
    for every mode (its modes must be M-orthogonal and K-diagonal, as :func:`craig_bampton` and
    :func:`free_beam` give them)."""
    from dataclasses import replace

    M, K = body.modal_mass, body.modal_stiffness
    if np.abs(M - np.diag(np.diag(M))).max(initial=0.0) > 1e-9 * np.abs(M).max(initial=1.0) or \
            np.abs(K - np.diag(np.diag(K))).max(initial=0.0) > 1e-9 * np.abs(K).max(initial=1.0):
        raise ValueError("modal damping by ratio needs diagonal modal mass and stiffness")
    omega = np.sqrt(np.diag(K) / np.diag(M))
    C = np.diag(2.0 * ratio * omega * np.diag(M))
    return replace(body, modal_damping=C, source=f"{body.source}; modal damping {ratio:g} of critical in every mode")


def brake_hanger(material=CAST_IRON, modes: int = 4) -> ModalBody:
    """Seed 001's caliper hanger (cast iron, Table 3) as a straight bar 0.30 m long (z, hanging
    from the frame to the caliper), 0.11 m wide (x), 0.04 m thick (y) (assumed: 10.3 kg against
    Table 1's 10.5 kg).  Interface nodes: its top (``frame``) and bottom (``caliper``) ends."""
    length, wide, thick = 0.30, 0.11, 0.04
    mesh = _box((wide, thick, length), (4, 2, 12), (-wide / 2, -thick / 2, -length / 2))
    interface = {"frame": [0.0, 0.0, length / 2], "caliper": [0.0, 0.0, -length / 2]}
    return craig_bampton(mesh, material, {k: np.array(v, float) for k, v in interface.items()}, modes,
                         source=("seed 001 caliper hanger (assumed geometry): cast-iron bar 0.30 x 0.11 x 0.04 m; "
                                 "E 169 GPa, nu 0.28, rho 7800 kg/m^3 (seed 001 Table 3)"))


def main(argv=None) -> int:
    """``python -m modelgen.fem FOLDER``: write seed 001's brake disc, caliper and hanger as free
    bodies (``brake_disc.npz``, ``brake_caliper.npz``, ``brake_hanger.npz``) and as parts clamped
    to their axle and frame (``disc_on_axle.npz``, ``hanger_on_frame.npz``, modes about the
    mesh origin) into FOLDER and print each part's mass and natural frequencies."""
    import sys
    from pathlib import Path

    from .modal import write

    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m modelgen.fem FOLDER", file=sys.stderr)
        return 2
    folder = Path(args[0])
    folder.mkdir(parents=True, exist_ok=True)
    for build in (brake_disc, brake_caliper, brake_hanger, disc_on_axle, hanger_on_frame):
        body = build()
        path = write(folder / f"{build.__name__}.npz", body)
        freqs = ", ".join(f"{f:.0f}" for f in body.frequencies())
        print(f"{path}: {body.mass:.1f} kg, nodes {', '.join(body.node_names)}; modes at {freqs} Hz")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
