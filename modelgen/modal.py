"""Reduced (modal) models of flexible bodies: the file format, its reader and its writer.

A flexible body moves as a rigid body (its floating frame: the body frame of the spec, origin at
the undeformed centre of mass) plus a small elastic deformation u(x0, t) = Phi(x0) eta(t) that
is a sum of a few shape functions (modes) times modal coordinates eta.  What the derivation
needs of the finite-element model is written once into one NumPy ``.npz`` file:

==================  ===============  ===========================================================
array               unit             what
==================  ===============  ===========================================================
``format``          --               the string ``"rail-modelgen modal body 1"``
``kind``            --               ``"normal"`` (mass-normalised free-free normal modes),
                                     ``"craig_bampton"`` (a Craig-Bampton basis: static
                                     constraint modes of the interface nodes and fixed-interface
                                     normal modes, Craig and Bampton 1968) or ``"attached"``
                                     (normal modes of parts clamped to the body, see below)
``units``           --               JSON text: the unit of every array below (all required)
``mass``            kg               mass of the finite-element model
``centre``          m                its centre of mass in the model's coordinates (3,)
``inertia``         kg m^2           its inertia matrix about the centre of mass (3, 3)
``nodes``           m                interface nodes (k, 3), relative to the centre of mass, in
                                     body axes (x forward, y left, z up)
``node_names``      --               their names (k,)
``shapes``          m                translations of the nodes per unit modal coordinate (k, 3, n)
``modal_mass``      kg m^2           M_ee = int rho Phi^T Phi dV (n, n), symmetric positive definite
``modal_stiffness`` N m              K_ee (n, n), symmetric positive definite
``modal_damping``   N m s            C_ee (n, n), symmetric positive semi-definite (optional)
``S_t``             kg m             int rho Phi dV (3, n): the modes' momentum per unit rate
``S_r``             kg m^2           int rho x0 x Phi dV (3, n): their angular momentum about the
                                     centre of mass per unit rate
``source``          --               text: how the file was made (mesh, material, reduction)
``axis``            --               optional: ``"y"`` if every mode is axisymmetric about the
                                     body's y axis (zero nodal diameters), ``""`` otherwise
==================  ===============  ===========================================================

``"attached"`` mode sets describe flexible parts bolted to an otherwise rigid body (a bogie
frame's brake hangers, a wheelset's brake discs): the normal modes of the parts with their
fastenings clamped, which the body's rigid motion carries.  Their nodes, ``centre`` and S_r are
given about the body's centre of mass (the spec's position), ``mass``, ``inertia`` are the parts'
(their rigid share stays in the spec's mass and inertia), and a point of the body that is not
an interface node is a point of its rigid part.  A spinning wheelset can carry only
axisymmetric parts' modes (``axis = "y"``): a mode with nodal diameters travels round a
spinning disc and is not a fixed shape in the wheelset's non-spinning axle frame.

Modal coordinates are dimensionless (amplitudes of shapes given in metres).  The floating frame
carries the rigid-body motion, so the mode set must not contain it: a mode with a natural
frequency below :data:`RIGID_MODE_HZ` (K_ee eta = lambda M_ee eta) is a rigid-body mode left in,
and the file is refused.  For normal modes S_t and S_r vanish (mass-orthogonality to the rigid
motions); a Craig-Bampton basis keeps them, and the derivation couples the rigid and elastic
motion through them (:mod:`modelgen.derive`).

Errors are :class:`ModalFileError`, one line naming the file, the array and what is wrong.
"""
from __future__ import annotations

import hashlib
import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

FORMAT = "rail-modelgen modal body 1"
KINDS = ("normal", "craig_bampton", "attached")
AXES = ("", "y")
#: the unit each array must be given in (SI, as the derivation uses them)
UNITS = {"mass": "kg", "centre": "m", "inertia": "kg m^2", "nodes": "m", "shapes": "m",
         "modal_mass": "kg m^2", "modal_stiffness": "N m", "modal_damping": "N m s",
         "S_t": "kg m", "S_r": "kg m^2"}
REQUIRED = ("format", "kind", "units", "mass", "centre", "inertia", "nodes", "node_names", "shapes", "modal_mass",
            "modal_stiffness", "S_t", "S_r")
#: natural frequency (Hz) below which a mode counts as a rigid-body mode
RIGID_MODE_HZ = 0.01
#: relative asymmetry tolerated in the matrices (round-off of the reduction)
SYMMETRY_TOL = 1e-8
#: relative rigid-elastic coupling (:func:`coupling`) below which a mode set counts as
#: uncoupled (round-off of the orthogonalisation); normal modes must stay below it
COUPLING_TOL = 1e-6


def coupling(body: "ModalBody") -> float:
    """The largest relative rigid-elastic inertia coupling of a mode set: |S_t,ak| / sqrt(m M_kk)
    and |S_r,ak| / sqrt(J_aa M_kk), 1 for a mode that is a rigid motion, 0 for a mode
    mass-orthogonal to all of them (free-free normal modes)."""
    if body.n_modes == 0:
        return 0.0
    mk = np.sqrt(np.diag(body.modal_mass))
    t = np.abs(body.S_t) / (np.sqrt(body.mass) * mk[None, :])
    r = np.abs(body.S_r) / (np.sqrt(np.maximum(np.diag(body.inertia), 1e-300))[:, None] * mk[None, :])
    return float(max(t.max(), r.max()))


class ModalFileError(ValueError):
    """A modal file that cannot be used; ``str()`` is the one-line message."""

    def __init__(self, file, key: str, reason: str):
        self.file, self.key, self.reason = str(file), key, reason
        super().__init__(f"{self.file}: {key}: {reason}")


@dataclass
class ModalBody:
    """The reduced model of one flexible body (SI units, see the module)."""

    kind: str
    mass: float
    centre: np.ndarray
    inertia: np.ndarray
    nodes: np.ndarray
    node_names: list[str]
    shapes: np.ndarray
    modal_mass: np.ndarray
    modal_stiffness: np.ndarray
    modal_damping: np.ndarray
    S_t: np.ndarray
    S_r: np.ndarray
    source: str = ""
    file: str = ""
    sha256: str = ""
    axis: str = ""  # "y": every mode axisymmetric about the body's y axis

    @property
    def n_modes(self) -> int:
        return self.modal_mass.shape[0]

    def frequencies(self) -> np.ndarray:
        """Undamped natural frequencies (Hz) of the modes on their own (the body held still)."""
        from scipy.linalg import eigh

        lam = eigh(self.modal_stiffness, self.modal_mass, eigvals_only=True)
        return np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)

    def truncated(self, n: int) -> "ModalBody":
        """The first ``n`` modal coordinates only."""
        s = slice(0, n)
        return ModalBody(self.kind, self.mass, self.centre, self.inertia, self.nodes, self.node_names,
                         self.shapes[:, :, s], self.modal_mass[s, s], self.modal_stiffness[s, s],
                         self.modal_damping[s, s], self.S_t[:, s], self.S_r[:, s], self.source, self.file, self.sha256,
                         self.axis)

    def node_at(self, offset, tol: float = 1e-3) -> int:
        """Index of the interface node at ``offset`` (m, from the centre of mass, body axes), or -1."""
        d = np.linalg.norm(self.nodes - np.asarray(offset, float)[None, :], axis=1)
        i = int(np.argmin(d)) if d.size else -1
        return i if i >= 0 and d[i] <= tol else -1


def _text(value) -> str:
    return str(np.asarray(value).item() if np.asarray(value).shape == () else np.asarray(value).tolist())


def read(path) -> ModalBody:
    """Read and check a modal file (see the module); raises :class:`ModalFileError`."""
    path = Path(path)
    if not path.is_file():
        raise ModalFileError(path, "file", "no such modal file")
    raw = path.read_bytes()
    try:
        with np.load(io.BytesIO(raw), allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except Exception as exc:  # not a zip, not an npz
        raise ModalFileError(path, "file", f"not a NumPy .npz file ({type(exc).__name__})") from None

    def fail(key, reason):
        raise ModalFileError(path, key, reason)

    for key in REQUIRED:
        if key not in data:
            fail(key, "missing array" + (" (the unit of every array, as JSON text)" if key == "units" else ""))
    if _text(data["format"]) != FORMAT:
        fail("format", f"expected {FORMAT!r}, got {_text(data['format'])!r}")
    kind = _text(data["kind"])
    if kind not in KINDS:
        fail("kind", f"unknown kind {kind!r} (have: {', '.join(KINDS)})")
    try:
        units = json.loads(_text(data["units"]))
    except ValueError:
        fail("units", "not JSON text")
    if not isinstance(units, dict):
        fail("units", "expected a JSON object of array name -> unit")
    for key, unit in UNITS.items():
        if key not in data and key == "modal_damping":
            continue
        if key not in units:
            fail(f"units.{key}", f"missing unit (expected {unit!r})")
        if units[key] != unit:
            fail(f"units.{key}", f"expected {unit!r}, got {units[key]!r}")

    def array(key, shape=None):
        a = np.asarray(data[key], dtype=float) if key in data else None
        if a is None:
            return None
        if not np.all(np.isfinite(a)):
            fail(key, "has values that are not finite")
        if shape is not None and a.shape != shape:
            fail(key, f"expected shape {shape}, got {a.shape}")
        return a

    mass = float(array("mass", ()))
    if mass <= 0:
        fail("mass", f"must be positive, got {mass:g}")
    centre, inertia = array("centre", (3,)), array("inertia", (3, 3))
    nodes = array("nodes")
    if nodes.ndim != 2 or nodes.shape[1] != 3:
        fail("nodes", f"expected shape (k, 3), got {nodes.shape}")
    names = [str(n) for n in np.asarray(data["node_names"]).ravel()]
    k = nodes.shape[0]
    if len(names) != k:
        fail("node_names", f"{len(names)} names for {k} nodes")
    if len(set(names)) != k:
        fail("node_names", "a node name is used twice")
    M = array("modal_mass")
    if M.ndim != 2 or M.shape[0] != M.shape[1]:
        fail("modal_mass", f"expected a square matrix, got shape {M.shape}")
    n = M.shape[0]
    shapes = array("shapes")
    if shapes.ndim != 3 or shapes.shape[1] != 3:
        fail("shapes", f"expected shape (nodes, 3, modes), got {shapes.shape}")
    if shapes.shape[0] != k:
        fail("shapes", f"rows for {shapes.shape[0]} nodes, but {k} nodes are given")
    if shapes.shape[2] != n:
        fail("shapes", f"{shapes.shape[2]} modes, but modal_mass has {n}")
    K = array("modal_stiffness", (n, n))
    C = array("modal_damping", (n, n)) if "modal_damping" in data else np.zeros((n, n))
    S_t, S_r = array("S_t", (3, n)), array("S_r", (3, n))
    for key, A, definite in (("inertia", inertia, True), ("modal_mass", M, True), ("modal_stiffness", K, True),
                             ("modal_damping", C, False)):
        scale = max(np.abs(A).max(initial=0.0), 1e-300)
        if np.abs(A - A.T).max(initial=0.0) > SYMMETRY_TOL * scale:
            fail(key, f"not symmetric (largest |A - A^T| = {np.abs(A - A.T).max():.3g})")
        eig = np.linalg.eigvalsh((A + A.T) / 2) if A.size else np.zeros(0)
        if eig.size and eig.min() < -SYMMETRY_TOL * scale:
            fail(key, f"indefinite (smallest eigenvalue {eig.min():.3g})")
        if definite and key != "modal_stiffness" and eig.size and eig.min() <= 0:
            fail(key, "not positive definite")
    axis = _text(data["axis"]) if "axis" in data else ""
    if axis not in AXES:
        fail("axis", f"expected 'y' (modes axisymmetric about y) or '', got {axis!r}")
    body = ModalBody(kind, mass, centre, inertia, nodes, names, shapes, M, K, C, S_t, S_r,
                     _text(data["source"]) if "source" in data else "", str(path), hashlib.sha256(raw).hexdigest(),
                     axis)
    if n:
        f = body.frequencies()
        if f.min() < RIGID_MODE_HZ:
            fail("modal_stiffness", f"a mode at {f.min():.3g} Hz: a rigid-body mode is not removed (the floating "
                                    "frame carries the rigid motion; keep only elastic modes)")
        if kind == "normal" and (c := coupling(body)) > COUPLING_TOL:
            fail("S_t", f"normal modes must be mass-orthogonal to the rigid-body motions, but S_t/S_r couple them "
                        f"({c:.3g} of a rigid mode): rigid-body motion is not removed from the modes")
    return body


def write(path, body: ModalBody) -> Path:
    """Write ``body`` in the format above (atomically)."""
    from .atomic import atomic_path

    arrays = dict(format=np.array(FORMAT), kind=np.array(body.kind),
                  units=np.array(json.dumps(UNITS)), mass=np.array(float(body.mass)),
                  centre=np.asarray(body.centre, float), inertia=np.asarray(body.inertia, float),
                  nodes=np.asarray(body.nodes, float), node_names=np.array(list(body.node_names)),
                  shapes=np.asarray(body.shapes, float), modal_mass=np.asarray(body.modal_mass, float),
                  modal_stiffness=np.asarray(body.modal_stiffness, float),
                  modal_damping=np.asarray(body.modal_damping, float),
                  S_t=np.asarray(body.S_t, float), S_r=np.asarray(body.S_r, float), source=np.array(body.source),
                  **({"axis": np.array(body.axis)} if body.axis else {}))
    path = Path(path)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
    return path
