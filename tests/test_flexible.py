"""Flexible bodies by modal superposition (modelgen.modal, modelgen.fem, the floating frame in
modelgen.derive): a free Euler-Bernoulli beam inside a vehicle model, a rigid body with zero modes,
energy, mirror symmetry, the scikit-fem brake parts and bad modal files."""
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO
from modelgen import fem, modal
from modelgen import spec as specmod
from modelgen import store
from modelgen.model import load_model

BEAM = dict(length=20.0, width=0.3, height=0.5)


@pytest.fixture(scope="module")
def beam_spec(tmp_path_factory):
    """tests/data/flexbeam.toml with its modal file: the beam from modelgen.fem (40 elements)."""
    folder = tmp_path_factory.mktemp("flexbeam")
    shutil.copy(REPO / "tests" / "data" / "flexbeam.toml", folder / "flexbeam.toml")
    modal.write(folder / "flexbeam.npz", fem.free_beam(**BEAM, elements=40, modes=3, interface=(0.0, 20.0)))
    return folder / "flexbeam.toml"


def _frequencies(model, p):
    A = model.state_matrix(np.zeros(2 * model.nq), p)
    f = np.sort(np.abs(np.linalg.eigvals(A).imag)) / (2 * np.pi)
    return f[::2]  # each frequency once (conjugate pairs)


def test_free_beam_in_the_vehicle_model_has_the_analytic_frequencies(beam_spec):
    """The car body of tests/data/flexbeam.toml is a free-free steel beam 20 m x 0.3 m x 0.5 m;
    with its supports' stiffness set to zero, the vehicle model's eigenvalues are its rigid
    bounce and pitch (0 Hz) and the beam's first three bending modes, which match the analytic
    (beta L)^2 sqrt(EI/(rho A L^4)) / 2 pi with beta L = 4.7300, 7.8532, 10.9956 (Blevins 1979,
    table 8-1) to 1e-3 (the 40 cubic Hermite elements give 1e-5)."""
    m = load_model(str(beam_spec))
    assert m.dof_names == ["carbody.z", "carbody.pitch", "carbody.mode1", "carbody.mode2", "carbody.mode3"]
    p = m.p(support_front__stiffness__z=0, support_rear__stiffness__z=0)
    f = _frequencies(m, p)
    analytic = fem.free_beam_frequencies(**BEAM)
    assert analytic == pytest.approx([6.5822, 18.1440, 35.5694], rel=1e-4)  # 20 m steel beam, by hand
    assert f[:2] == pytest.approx([0, 0], abs=1e-6)
    assert f[2:] == pytest.approx(analytic, rel=1e-3)


def _beam_on_end_springs_fe(k, elements=40):
    """Natural frequencies (Hz) of the whole finite-element beam (no modal truncation) with a
    vertical spring k at each end: assembled here directly (scikit-fem, cubic Hermite)."""
    from scipy.linalg import eigh
    from skfem import Basis, BilinearForm, ElementLineHermite, MeshLine
    from skfem.helpers import dd, ddot

    E, _, rho = fem.STEEL_65MN
    A, I = BEAM["width"] * BEAM["height"], BEAM["width"] * BEAM["height"] ** 3 / 12
    basis = Basis(MeshLine(np.linspace(0, BEAM["length"], elements + 1)), ElementLineHermite())
    K = BilinearForm(lambda u, v, w: E * I * ddot(dd(u), dd(v))).assemble(basis).toarray()
    M = BilinearForm(lambda u, v, w: rho * A * u * v).assemble(basis).toarray()
    ends = basis.nodal_dofs[0][[0, -1]]
    K[ends, ends] += k
    return np.sqrt(eigh(K, M, eigvals_only=True)) / (2 * np.pi)


def test_supported_beam_couples_rigid_and_elastic_motion_through_the_nodes(beam_spec):
    """On its two end springs (2 MN/m each) the rigid beam ('rigid' variant) bounces at
    sqrt(2k/m)/2pi = 2.074 Hz and pitches at sqrt(2k (L/2)^2/J)/2pi = 3.592 Hz; with its three
    modes the springs also bend it (they act at the end nodes), and the vehicle model's five
    frequencies are those of the whole finite-element beam on the same springs (assembled in
    this test, no modal truncation: 1.726, 3.488, 7.841, 18.63, 35.81 Hz) to 0.5 %, the
    truncation of the mode set (Rayleigh-Ritz: from above)."""
    rigid = load_model(str(beam_spec), "rigid")
    flex = load_model(str(beam_spec))
    k, mass, J = 2e6, 23550.0, 785490.625
    f_rigid = _frequencies(rigid, rigid.p())
    assert f_rigid == pytest.approx(np.sort([np.sqrt(2 * k / mass), np.sqrt(2 * k * 100 / J)]) / (2 * np.pi), rel=1e-9)
    f_flex = _frequencies(flex, flex.p())
    reference = _beam_on_end_springs_fe(k)[:5]
    assert f_flex == pytest.approx(reference, rel=5e-3)
    assert np.all(f_flex >= reference * (1 - 1e-9))
    assert f_flex[0] < 0.85 * f_rigid[0]  # the beam's flexibility lowers the bounce by 17 %


def test_rigid_body_with_zero_modes_gives_todays_functions(beam_spec, tmp_path):
    """A body declared flexible with modes = 0, or with its modes not among the variant's
    coordinates, derives byte for byte the functions of the same body without 'flexible'."""
    text = beam_spec.read_text()
    plain = tmp_path / "plain.toml"
    plain.write_text(text.replace('flexible = { file = "flexbeam.npz" }\n', "").replace('"pitch", "modes"]', '"pitch"]'))
    zero = tmp_path / "zero.toml"
    shutil.copy(beam_spec.with_suffix(".npz"), tmp_path / "flexbeam.npz")
    zero.write_text(text.replace('flexible = { file = "flexbeam.npz" }', 'flexible = { file = "flexbeam.npz", modes = 0 }')
                    .replace('coordinates = { carbody = ["z", "pitch", "modes"] }\n\n[variants.rigid]',
                             'coordinates = { carbody = ["z", "pitch", "modes"] }\n\n[variants.rigid_again]'))
    digests = {}
    for name, path, variant in (("plain", plain, "rigid"), ("zero modes", zero, "bending"),
                                ("modes not active", beam_spec, "rigid")):
        vspec = specmod.load(str(path))
        _, meta, _ = store.derive_and_compile(vspec, variant, tmp_path / name.replace(" ", "_"))
        digests[name] = meta["functions_digest"]
    assert digests["zero modes"] == digests["plain"] == digests["modes not active"]
    # the structure without 'flexible' is the one every committed spec has (their hashes are unchanged)
    assert "flexible" not in json.dumps(specmod.load(str(plain)).structure("rigid"))


def test_structural_hash_knows_a_modal_file_by_its_content_not_its_place(beam_spec, tmp_path):
    """The same spec and modal file in another folder (a clone elsewhere, a wheel install) have the
    same structural hash, so a committed artifact is found there; other modes, another hash."""
    moved = tmp_path / "elsewhere"
    moved.mkdir()
    shutil.copy(beam_spec, moved / beam_spec.name)
    shutil.copy(beam_spec.with_suffix(".npz"), moved / "flexbeam.npz")
    here, there = specmod.load(str(beam_spec)), specmod.load(str(moved / beam_spec.name))
    assert here.bodies["carbody"].flexible["file"] != there.bodies["carbody"].flexible["file"]
    assert here.structural_hash("bending") == there.structural_hash("bending")
    modal.write(moved / "flexbeam.npz", fem.free_beam(**BEAM, elements=20, modes=3, interface=(0.0, 20.0)))
    assert specmod.load(str(moved / beam_spec.name)).structural_hash("bending") != here.structural_hash("bending")


def test_undamped_flexible_body_conserves_energy(beam_spec):
    """Released from a deformed, displaced state, the undamped beam on its springs keeps
    T + V (kinetic 1/2 u^T M u; springs k d^2/2 - P d per direction; gravity m g z; modal
    1/2 eta^T K eta)
    to 1e-6 of the energy exchanged over 2 s of CVODES (rtol 1e-10)."""
    from solvers.simulate import Simulator

    m = load_model(str(beam_spec))
    p = m.p()
    sim = Simulator(m, rtol=1e-10, atol=1e-12, dt_out=0.005, chunk=400)
    x0 = np.zeros(2 * m.nq)
    x0[:5] = [0.01, 0.002, 0.05, 0.03, 0.02]
    res = sim.run(2.0, x0=x0, p=p, progress=False)
    assert res.status == "success"
    data = modal.read(beam_spec.with_suffix(".npz"))
    Mf = m.functions["mass"]
    k = 2e6
    energy = []
    for i in range(len(res.time)):
        x = res.states[i, :-1]
        q, u = x[:m.nq], x[m.nq:]
        T = 0.5 * u @ np.array(Mf(q, p, m.r())) @ u
        y = m.outputs(x, p)
        springs = 0.0
        for e in ("front", "rear"):  # Fz = -k d + P: U = k d^2/2 - P d; Fx = -kx dx: kx dx^2/2
            pre = p[m.param_names.index(f"support_{e}.preload")]
            d = (pre - y[f"support_{e}.Fz"]) / k
            springs += 0.5 * k * d**2 - pre * d + 0.5 * y[f"support_{e}.Fx"] ** 2 / 1e6
        V = springs + 23550.0 * 9.81 * q[0] + 0.5 * q[2:] @ data.modal_stiffness @ q[2:]
        energy.append(T + V)
    energy = np.array(energy)
    exchanged = np.ptp([0.5 * res.states[i, m.nq:2 * m.nq] @ np.array(Mf(res.states[i, :m.nq], p, m.r()))
                        @ res.states[i, m.nq:2 * m.nq] for i in range(len(res.time))])
    assert exchanged > 1e2  # J: the run does exchange energy between T and V
    assert np.ptp(energy) < 1e-6 * exchanged


# -- the scikit-fem brake parts -------------------------------------------------------------------

@pytest.mark.parametrize("builder, mass, parts", [
    (fem.brake_disc, 119.1, {"hub_top", "pad_ahead_left", "pad_ahead_right"}),
    (fem.brake_caliper, 14.7, {"pad_left", "pad_right", "hanger"}),
    (fem.brake_hanger, 10.5, {"frame", "caliper"}),
])
def test_brake_parts_are_reduced_with_their_attachment_nodes(builder, mass, parts, tmp_path):
    """Seed 001's disc, caliper and hanger (Table 3 materials, assumed shapes): the reduced
    model's mass is within 10 % of seed 001 Table 1's (the shapes were chosen to match it), the
    attachment points are interface nodes, rigid-body modes are gone (every mode above 100 Hz,
    S_t and S_r of round-off size), and the file round-trips through the reader."""
    body = builder()
    assert body.mass == pytest.approx(mass, rel=0.10)
    assert parts <= set(body.node_names)
    assert body.frequencies().min() > 100.0
    assert modal.coupling(body) < modal.COUPLING_TOL
    again = modal.read(modal.write(tmp_path / "part.npz", body))
    assert np.allclose(again.shapes, body.shapes) and again.kind == "craig_bampton"
    assert again.frequencies() == pytest.approx(body.frequencies(), rel=1e-12)


def test_brake_disc_polar_inertia_is_seed_001s():
    """The disc's polar inertia about its axis (y) is seed 001 Table 1's 6.4 kg m^2 within 2 %."""
    assert fem.brake_disc().inertia[1, 1] == pytest.approx(6.4, rel=0.02)


# -- bad modal files --------------------------------------------------------------------------------

def _bad_file(tmp_path, edit):
    body = fem.free_beam(**BEAM, elements=10, modes=3, interface=(0.0, 20.0))
    arrays = dict(np.load(modal.write(tmp_path / "good.npz", body)))
    edit(arrays)
    path = tmp_path / "bad.npz"
    np.savez(path, **arrays)
    return path


def _units_without(key):
    def edit(a):
        units = json.loads(str(a["units"]))
        del units[key]
        a["units"] = np.array(json.dumps(units))
    return edit


def _set(key, fn):
    def edit(a):
        a[key] = fn(a[key])
    return edit


def _with_rigid_mode(a):  # a rigid translation appended as a 4th "mode" (zero stiffness)
    n = a["modal_mass"].shape[0] + 1
    M, K = np.eye(n), np.zeros((n, n))
    K[:n - 1, :n - 1] = a["modal_stiffness"]
    a["modal_mass"], a["modal_stiffness"], a["modal_damping"] = M, K, np.zeros((n, n))
    shapes = np.zeros(a["shapes"].shape[:2] + (n,))
    shapes[:, :, :n - 1] = a["shapes"]
    shapes[:, 2, n - 1] = 1 / np.sqrt(float(a["mass"]))
    a["shapes"] = shapes
    a["S_t"] = np.hstack([a["S_t"], [[0], [0], [np.sqrt(float(a["mass"]))]]])
    a["S_r"] = np.hstack([a["S_r"], [[0], [0], [0]]])


def _with_rigid_content(a):  # mode 1 mixed with a rigid bounce: stiff, but not mass-orthogonal
    S = np.array(a["S_t"], float)
    S[2, 0] = 0.3 * np.sqrt(float(a["mass"]))
    a["S_t"] = S


@pytest.mark.parametrize("edit, key, reason", [
    (_set("modal_stiffness", lambda K: K + np.triu(np.ones_like(K), 1) * 1e3), "modal_stiffness", "not symmetric"),
    (_set("modal_stiffness", lambda K: K - 2 * K.max() * np.eye(len(K))), "modal_stiffness", "indefinite"),
    (_set("modal_mass", lambda M: -M), "modal_mass", "indefinite"),
    (_set("node_names", lambda n: n[:1]), "node_names", "1 names for 2 nodes"),
    (_set("shapes", lambda s: s[:1]), "shapes", "rows for 1 nodes, but 2 nodes are given"),
    (_set("shapes", lambda s: s[:, :, :2]), "shapes", "2 modes, but modal_mass has 3"),
    (_units_without("modal_stiffness"), "units.modal_stiffness", "missing unit (expected 'N m')"),
    (_set("units", lambda u: np.array(str(u).replace('"shapes": "m"', '"shapes": "mm"'))), "units.shapes",
     "expected 'm', got 'mm'"),
    (_with_rigid_mode, "modal_stiffness", "a rigid-body mode is not removed"),
    (_with_rigid_content, "S_t", "rigid-body motion is not removed from the modes"),
])
def test_bad_modal_file_is_a_one_line_error(tmp_path, edit, key, reason):
    path = _bad_file(tmp_path, edit)
    with pytest.raises(modal.ModalFileError) as err:
        modal.read(path)
    assert err.value.key == key and reason in err.value.reason
    assert str(err.value).count("\n") == 0 and str(err.value).startswith(str(path))


def test_missing_units_array_and_not_an_npz(tmp_path):
    path = _bad_file(tmp_path, lambda a: a.pop("units"))
    with pytest.raises(modal.ModalFileError, match="units: missing array"):
        modal.read(path)
    (tmp_path / "text.npz").write_text("not a zip")
    with pytest.raises(modal.ModalFileError, match="not a NumPy .npz file"):
        modal.read(tmp_path / "text.npz")


def test_bad_modal_file_in_a_spec_exits_2_with_one_line(beam_spec, tmp_path):
    """The CLI on a spec whose flexible body names a bad file: exit 2, one line naming the spec,
    the key and the modal file's own reason."""
    folder = tmp_path / "spec"
    folder.mkdir()
    shutil.copy(beam_spec, folder / "flexbeam.toml")
    bad = _bad_file(tmp_path, _set("modal_stiffness", lambda K: K + np.triu(np.ones_like(K), 1) * 1e3))
    shutil.copy(bad, folder / "flexbeam.npz")
    run = subprocess.run([sys.executable, "-m", "solvers.cli", "list", str(folder / "flexbeam.toml")], cwd=REPO,
                         capture_output=True, text=True)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "bodies.carbody.flexible.file" in lines[0] and "modal_stiffness: not symmetric" in lines[0]


def test_attachment_off_the_interface_nodes_is_an_error(beam_spec, tmp_path):
    folder = tmp_path / "spec"
    folder.mkdir()
    shutil.copy(beam_spec.with_suffix(".npz"), folder / "flexbeam.npz")
    path = folder / "flexbeam.toml"
    path.write_text(beam_spec.read_text().replace('at = ["10 m", "0 m", "1.5 m"]', 'at = ["9 m", "0 m", "1.5 m"]'))
    with pytest.raises(specmod.SpecError, match="no interface node of flexible body 'carbody' at"):
        store.derive_and_compile(specmod.load(str(path)), "bending", tmp_path / "out")


def _flexible_body(name: str, body, file: str, position) -> str:
    """A spec's ``[bodies.NAME]`` table for a reduced model: its mass, inertia and modal file."""
    inertia = ", ".join(f'"{body.inertia[i, i]} kg m^2"' for i in range(3))
    place = ", ".join(f'"{v} m"' for v in position)
    return (f'[bodies.{name}]\nmass = "{body.mass} kg"\ninertia = [{inertia}]\nposition = [{place}]\n'
            f'flexible = {{ file = "{file}" }}')


def _wheelset_table(r0: float, extra: str = "") -> str:
    """A spec's ``[wheelsets.wheelset1]`` table: a 1500 kg wheelset at rolling radius r0 (m) on
    given creep coefficients, with ``extra`` lines."""
    return (f'[wheelsets.wheelset1]\nmass = "1500 kg"\ninertia = ["800 kg m^2", "100 kg m^2", "800 kg m^2"]\n'
            f'position = ["0 m", "0 m", "{r0} m"]\nrolling_radius = "{r0} m"\ncontact_half_distance = "0.7465 m"\n'
            f'conicity = 0.05\naxle_load = "140 kN"\nf11 = "10 MN"\nf22 = "10 MN"\n' + (extra + "\n" if extra else ""))


def test_mirror_symmetry_with_a_flexible_disc(tmp_path):
    """The scikit-fem brake disc (symmetric about its mid-plane y = 0) as a flexible body held by
    3-D springs at its two pad nodes (a mirrored pair) and its hub: the equilibria under a lateral
    load +F and -F on its centre are mirror images (to 1e-9): the left pad's forces under +F are
    the right pad's under -F (the lateral one reversed), lateral displacement, roll and yaw change
    sign; with its six modes active, and the modes take part (the deflection differs from the
    rigid disc's).  The outputs are the nonlinear spring forces at the linear solutions (roll
    0.1 rad here), so left and right are compared across the two loads, not within one."""
    from solvers.equilibrium import linear_equilibrium

    disc = fem.brake_disc()
    modal.write(tmp_path / "disc.npz", disc)
    pad = disc.nodes[disc.node_names.index("pad_ahead_left")]
    hub = disc.nodes[disc.node_names.index("hub_top")]
    z0 = 0.5
    spec = f'''[vehicle]
name = "flexdisc"
ground = "track"

[parameters]
speed = "20 m/s"

{_flexible_body("disc", disc, "disc.npz", (0.0, 0.0, z0))}

[[force_elements]]
name = "pad"
type = "spring_damper"
bodies = ["disc", "track"]
at = ["{pad[0]} m", "{pad[1]} m", "{z0 + pad[2]} m"]
stiffness = ["2 MN/m", "3 MN/m", "5 MN/m"]
mirror = true

[[force_elements]]
name = "hub"
type = "spring_damper"
bodies = ["disc", "track"]
at = ["{hub[0]} m", "{hub[1]} m", "{z0 + hub[2]} m"]
stiffness = ["4 MN/m", "1 MN/m", "6 MN/m"]

[variants.flexible]
coordinates = {{ disc = ["y", "z", "roll", "yaw", "modes"] }}

[variants.rigid]
coordinates = {{ disc = ["y", "z", "roll", "yaw"] }}
'''
    (tmp_path / "flexdisc.toml").write_text(spec)
    out = {}
    for variant in ("flexible", "rigid"):
        m = load_model(str(tmp_path / "flexdisc.toml"), variant)
        p = m.p(gravity=0.0)
        for sign in (1, -1):
            eq = linear_equilibrium(m, p, m.r({"disc.Fy": sign * 10e3}))
            out[variant, sign] = (m.outputs(eq.state, p), eq.displacements)
    (yp, dp), (ym, dm) = out["flexible", 1], out["flexible", -1]
    for a_, b_ in (("padL", "padR"), ("padR", "padL"), ("hub", "hub")):
        assert yp[f"{a_}.Fy"] == pytest.approx(-ym[f"{b_}.Fy"], rel=1e-9, abs=1e-6)
        for c in ("Fx", "Fz"):
            assert yp[f"{a_}.{c}"] == pytest.approx(ym[f"{b_}.{c}"], rel=1e-9, abs=1e-6)
    for name, v in dp.items():  # y, roll, yaw change sign; the modes are even or odd in y
        if name.rsplit(".", 1)[1] in ("y", "roll", "yaw"):
            assert v == pytest.approx(-dm[name], rel=1e-9)
    disp = dp
    assert disp["disc.y"] != pytest.approx(out["rigid", 1][1]["disc.y"], rel=1e-6)
    assert any(abs(v) > 0 for k, v in disp.items() if ".mode" in k)


def test_brake_pad_on_a_flexible_caliper_loads_its_modes(tmp_path):
    """A disc brake whose caliper is the scikit-fem caliper (seed 001, cast iron) as a flexible
    body: the pad's friction force acts at the caliper's interface node 'pad_left' and enters its
    modal equations through Kane's method, so with the caliper's rigid motion held the static
    modal coordinates are K_ee^-1 Phi_pad^T F, F = -faces mu F_clamp along z (seed 001 Eq. 6: the
    reaction of the friction on the disc, pads ahead of the axle), to 1e-9."""
    from solvers.equilibrium import linear_equilibrium

    cal = fem.brake_caliper()
    modal.write(tmp_path / "caliper.npz", cal)
    pad = cal.nodes[cal.node_names.index("pad_left")]
    rf, r0 = 0.25, 0.46
    # the caliper's centre placed so that its pad_left node is the pad point: ahead of the axle by
    # the friction radius, in the disc's plane (y = 0), at axle height
    c = np.array([rf, 0.0, r0]) - pad
    spec = f'''[vehicle]
name = "flexcaliper"
ground = "track"

[parameters]
speed = "50 m/s"

{_flexible_body("caliper", cal, "caliper.npz", c)}

{_wheelset_table(r0)}

[[disc_brakes]]
wheelset = "wheelset1"
caliper_on = "caliper"
placement = "ahead"
lateral = ["0 m"]
friction_radius = "{rf} m"
caliper_force = "10 kN"
lever_ratio = 1
friction = 0.35
faces = 2

[variants.modes_only]
coordinates = {{ caliper = ["modes"] }}
'''
    (tmp_path / "flexcaliper.toml").write_text(spec)
    m = load_model(str(tmp_path / "flexcaliper.toml"))
    eq = linear_equilibrium(m, m.p(gravity=0.0))
    eta = np.array([eq.displacements[f"caliper.mode{k}"] for k in range(1, cal.n_modes + 1)])
    F = np.array([0.0, 0.0, -2 * 0.35 * 10e3])  # on the caliper: minus the disc's upward friction
    expected = np.linalg.solve(cal.modal_stiffness, cal.shapes[cal.node_names.index("pad_left")].T @ F)
    assert np.abs(expected).max() > 0
    assert eta == pytest.approx(expected, rel=1e-9, abs=1e-12 * np.abs(expected).max())
    y = m.outputs(eq.state, m.p(gravity=0.0))
    assert y["disc1_1.braking_torque"] == pytest.approx(2 * 0.35 * 10e3 * rf, rel=1e-12)


def test_fem_script_writes_the_brake_parts(tmp_path):
    """``python -m modelgen.fem FOLDER`` writes the five brake parts, readable by the reader."""
    run = subprocess.run([sys.executable, "-m", "modelgen.fem", str(tmp_path)], cwd=REPO, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    for name in ("brake_disc", "brake_caliper", "brake_hanger", "disc_on_axle", "hanger_on_frame"):
        assert modal.read(tmp_path / f"{name}.npz").n_modes > 0
    assert run.stdout.count("\n") == 5


# -- parts clamped to a rigid body ("attached" modes): brake hangers on a frame, discs on an axle ---

def test_hanger_on_frame_bends_like_a_cantilever():
    """The hanger builder's plate clamped at its top (scikit-fem, triquadratic), made slender
    (0.03 m thick, 0.28 m long, 7 elements) so that beam theory holds: its first mode bends it
    through its thickness, between the Euler-Bernoulli cantilever's 1.8751^2 / (2 pi L^2)
    sqrt(E I / rho A) (Blevins 1979, table 8-1) = 287.7 Hz and the same with the plate modulus
    E / (1 - nu^2) (a plate wide against its thickness, fully stiffened) = 299.7 Hz.  The
    stocky hanger of trailer_flexbrake (0.0525 x 0.16 m) weighs 0.16 x 0.0525 x 0.16 m x
    7800 kg/m^3 = 10.483 kg (seed 001 Table 1: 10.5 kg); its clamped modes couple with the rigid
    motion (S_t of order sqrt(m M_kk))."""
    E, nu, rho = fem.CAST_IRON
    L, t = 0.28, 0.03
    slender = fem.hanger_on_frame(thickness=t, length=L, elements=7)
    beam = 1.875104**2 / (2 * np.pi * L**2) * np.sqrt(E * t**2 / 12 / rho)
    assert beam == pytest.approx(287.7, abs=0.1)
    assert beam < slender.frequencies()[0] < beam / np.sqrt(1 - nu**2)
    h = fem.hanger_on_frame()
    assert h.mass == pytest.approx(0.16 * 0.0525 * 0.16 * 7800, rel=1e-9)
    assert h.kind == "attached" and modal.coupling(h) > 0.5
    assert h.node_names == ["top", "left", "right"]


def _torsion_frequency(inner, outer, material):
    """The first in-plane torsional frequency (Hz) of an annulus clamped at its bore and free at
    its rim: u_theta = A J1(kr) + B Y1(kr), u(inner) = 0 and tau_r theta ~ -k (A J2 + B Y2) = 0
    at the rim, k = omega / c_s, c_s = sqrt(G / rho) (an exact solution of 3-D elasticity: the
    faces carry no traction)."""
    from scipy.optimize import brentq
    from scipy.special import jv, yv

    E, nu, rho = material
    cs = np.sqrt(E / (2 * (1 + nu)) / rho)
    det = lambda k: jv(1, k * inner) * yv(2, k * outer) - yv(1, k * inner) * jv(2, k * outer)  # noqa: E731
    ks = np.linspace(1.0, 60.0, 2000)
    v = det(ks)
    i = int(np.nonzero(np.sign(v[:-1]) != np.sign(v[1:]))[0][0])
    return brentq(det, ks[i], ks[i + 1]) * cs / (2 * np.pi)


@pytest.fixture(scope="module")
def axle_disc():
    """fem.disc_on_axle(), built once for the tests below (10 s)."""
    return fem.disc_on_axle()


def test_disc_on_axle_keeps_its_axisymmetric_modes(axle_disc):
    """The brake disc clamped at its bore, zero-nodal-diameter modes only: the umbrella mode moves
    along the axle (S_t along y only) and the torsion mode turns about it (S_r along y only), to
    1e-9 of their size; the torsion mode is the annulus's analytic one (2701.5 Hz for seed 001's
    65Mn, r 0.132-0.30 m) to 1 %, from above (Rayleigh-Ritz; 24 straight-sided sectors)."""
    d = axle_disc
    assert d.axis == "y" and d.n_modes == 2
    for S in (d.S_t, d.S_r):
        assert np.abs(S[[0, 2]]).max() < 1e-9 * np.abs(S).max()
    umbrella, torsion = np.argmax(np.abs(d.S_t[1])), np.argmax(np.abs(d.S_r[1]))
    assert (umbrella, torsion) == (0, 1)
    analytic = _torsion_frequency(0.132, 0.3, fem.STEEL_65MN)
    assert analytic == pytest.approx(2701.5, abs=0.1)
    f = d.frequencies()
    assert f[1] == pytest.approx(analytic, rel=0.01) and f[1] > analytic


WSDISC = '''[vehicle]
name = "wsdisc"
ground = "track"

[parameters]
speed = "50 m/s"

''' + _wheelset_table(0.46, 'flexible = { file = "disc.npz" }') + '''

[[disc_brakes]]
wheelset = "wheelset1"
caliper_on = "track"
placement = "behind"
lateral = ["0.0333 m", "-0.0333 m"]
friction_radius = "0.25 m"
caliper_force = "10 kN"
lever_ratio = 1
friction = 0.35
faces = 1

[variants.modes_only]
coordinates = { wheelset1 = ["modes"] }

[variants.spinning]
coordinates = { wheelset1 = ["spin", "modes"] }
'''


@pytest.fixture(scope="module")
def wsdisc(tmp_path_factory, axle_disc):
    """A wheelset carrying one brake disc (fem.disc_on_axle, undamped) with a disc brake rubbing
    it behind the axle on both faces."""
    folder = tmp_path_factory.mktemp("wsdisc")
    modal.write(folder / "disc.npz", fem.placed([(axle_disc, (0.0, 0.0, 0.0), "")], "one disc"))
    (folder / "wsdisc.toml").write_text(WSDISC)
    return folder


def test_pad_friction_on_a_disc_twists_it(wsdisc):
    """The pads' friction, mu F = 3.5 kN per face, acts on the disc's interface nodes (the face
    vertices at the friction radius behind the axle) and enters its modal equations through
    Kane's method: with the wheelset's rigid motion held, eta = K_ee^-1 sum Phi_pad^T F, to 1e-9;
    only the torsion mode takes it (the umbrella mode has no tangential motion at the faces)."""
    from solvers.equilibrium import linear_equilibrium

    m = load_model(str(wsdisc / "wsdisc.toml"))
    d = modal.read(wsdisc / "disc.npz")
    eta = np.array([linear_equilibrium(m, m.p(gravity=0.0)).displacements[f"wheelset1.mode{k}"] for k in (1, 2)])
    F = np.array([0.0, 0.0, -0.35 * 10e3])  # behind the axle the disc's surface moves up: friction down
    expected = np.linalg.solve(d.modal_stiffness, sum(d.shapes[i].T @ F for i in range(2)))
    assert abs(expected[1]) > 0 and abs(expected[0]) < 1e-12 * abs(expected[1])
    assert eta == pytest.approx(expected, rel=1e-9, abs=1e-12 * abs(expected[1]))


def test_spinning_disc_keeps_energy_and_angular_momentum(wsdisc):
    """The wheelset spinning free (no creep force, f11 = 0; no brake force) at 100 rad/s with its
    disc twisted:
    the torsion mode swaps energy with the spin through S_r, so the spin rate oscillates, while
    T + V (1/2 u^T M u + 1/2 eta^T K_ee eta) and the angular momentum about the axle,
    I_yy Omega + S_r,y . eta', stay constant (to 1e-4 and 1e-6 of the energy and momentum
    exchanged, 0.02 s of CVODES at rtol 1e-10): the spin enters the modes' equations with the sign
    that conserves
    both."""
    from solvers.simulate import Simulator

    m = load_model(str(wsdisc / "wsdisc.toml"), "spinning")
    d = modal.read(wsdisc / "disc.npz")
    p = m.p(wheelset1__f11=0.0, disc1__caliper_force=0.0, gravity=0.0)
    assert m.dof_names == ["wheelset1.mode1", "wheelset1.mode2"] and m.speed_names == ["wheelset1.spin"]
    n = m.nq + m.nu  # states: eta, eta', spin rate (then the route position)
    x0 = np.zeros(n)
    x0[1] = 2e-5  # torsion
    x0[m.nq + 2] = 100.0  # the spin rate
    res = Simulator(m, rtol=1e-10, atol=1e-14, dt_out=1e-5, chunk=2000).run(0.02, x0=x0, p=p, progress=False)
    assert res.status == "success"
    Mf = m.functions["mass"]
    energy, momentum, spin = [], [], []
    for x in res.states[:, :n]:
        q, u = x[:m.nq], x[m.nq:]
        M = np.array(Mf(q, p, m.r()))
        energy.append(0.5 * u @ M @ u + 0.5 * q @ d.modal_stiffness @ q)
        momentum.append(float(M[2] @ u))  # the spin's generalised momentum: I_yy Omega + S_r,y . eta'
        spin.append(u[2])
    energy, momentum, spin = map(np.array, (energy, momentum, spin))
    assert np.ptp(spin) > 1e-4  # rad/s: the twist does move the spin
    kinetic_swing = np.ptp([0.5 * d.modal_stiffness[1, 1] * q**2 for q in res.states[:, 1]])
    # a coupling of the wrong sign or size would move T + V by the order of the energy swapped;
    # CVODES's rtol on the 100 rad/s spin alone allows I_yy Omega dOmega = 1e-4 J, 2e-3 of it
    assert np.ptp(energy) < 1e-4 * kinetic_swing
    assert np.ptp(momentum) < 1e-6 * d.S_r[1, 1] * np.abs(res.states[:, 3]).max()
    assert np.array(Mf(np.zeros(2), p, m.r()))[2, 1] == pytest.approx(d.S_r[1, 1], rel=1e-12)  # the coupling


def test_a_wheelset_refuses_modes_that_are_not_axisymmetric(wsdisc, tmp_path):
    """A wheelset spins, so a mode with nodal diameters is no fixed shape in its axle frame: a
    wheelset whose modal file is not kind 'attached' with axis 'y' (here the hanger's clamped
    modes, and the free-free Craig-Bampton disc) is refused with one line naming the key."""
    for name, body in (("hanger", fem.hanger_on_frame()), ("free_disc", fem.brake_disc())):
        modal.write(tmp_path / "disc.npz", body)
        (tmp_path / "wsdisc.toml").write_text((wsdisc / "wsdisc.toml").read_text())
        with pytest.raises(specmod.SpecError) as err:
            store.derive_and_compile(specmod.load(str(tmp_path / "wsdisc.toml")), "modes_only", tmp_path / name)
        assert "wheelsets.wheelset1.flexible.file" in str(err.value) and "a wheelset spins" in str(err.value)
        assert "\n" not in str(err.value)
