"""Seed 001's curve braking with flexible versus rigid brake parts (solvers/studies/seed001_flexbrakes.py):
the spec's derived values, the rigid limit, and what the flexibility changes, with the numbers
measured.  [Seed001] section 2.1 builds the flexible brake parts but prints no flexible-rigid
comparison: the bounds asserted follow from the frequencies (module docstring)."""
import numpy as np
import pytest

from modelgen import modal
from modelgen import spec as specmod
from solvers.studies import seed001_flexbrakes as fb


@pytest.fixture(scope="module")
def vspec():
    return specmod.load(fb.VEHICLE)


def _values(vspec, names):
    return np.array([vspec.params[n].value for n in names])


def test_the_caliper_file_is_the_fem_caliper():
    """The committed modal file is :func:`build_caliper` (scikit-fem, seed 001 Table 3 cast iron):
    the same mass, nodes and frequencies, and 2 % of critical damping in every mode
    (C_kk = 2 zeta omega_k for mass-normalised modes)."""
    built, stored = fb.build_caliper(), modal.read(fb.CALIPER_FILE)
    assert stored.mass == pytest.approx(built.mass, rel=1e-12)
    assert stored.node_names == ["pad_left", "pad_right", "mount_top", "mount_left", "mount_right"]
    assert np.allclose(stored.nodes, built.nodes, atol=1e-12)
    assert stored.frequencies() == pytest.approx(built.frequencies(), rel=1e-9)
    omega = 2 * np.pi * stored.frequencies()
    assert np.diag(stored.modal_damping) / (2 * omega) == pytest.approx(np.full(6, fb.CALIPER_DAMPING), rel=1e-9)
    # the first elastic mode measured: 387.0 Hz free-free
    assert stored.frequencies()[0] == pytest.approx(387.0, abs=0.5)


def test_spec_values_are_the_derived_ones(vspec):
    """bogie1's mass, centre, inertia and products and the calipers' places in
    trailer_flexbrake.toml are :func:`frame_without_calipers` to the digits printed; the caliper
    bodies carry the FE model's mass and inertia."""
    d = fb.frame_without_calipers()
    b1 = vspec.bodies["bogie1"]
    assert vspec.params[b1.mass].value == pytest.approx(d["mass"], rel=1e-8)
    # x and y the remaining centre of mass; z kept at trailer's 0.6 m (the frame's reference
    # point, where its longitudinal constraint acts: the spec says why), 2.3 mm below it
    assert _values(vspec, b1.position)[:2] == pytest.approx(d["position"][:2], abs=1e-6)
    assert vspec.params[b1.position[2]].value == 0.6
    assert d["position"][2] - 0.6 == pytest.approx(2.25e-3, abs=0.05e-3)
    assert _values(vspec, b1.inertia) == pytest.approx(d["inertia"], abs=1e-4)
    assert _values(vspec, b1.products) == pytest.approx(d["products"], abs=1e-4)
    cal = modal.read(fb.CALIPER_FILE)
    for name, centre in zip(fb.CALIPERS, d["caliper_centres"]):
        b = vspec.bodies[name]
        assert _values(vspec, b.position) == pytest.approx(centre, abs=1e-6)
        assert vspec.params[b.mass].value == pytest.approx(cal.mass, rel=1e-6)
        assert _values(vspec, b.inertia) == pytest.approx(np.diag(cal.inertia), rel=1e-5)


def test_frame_and_calipers_are_the_lumped_frame(vspec):
    """Composed forwards from the spec's values (an independent check of the subtraction), frame
    + three calipers have the built-in trailer's lumped bogie1 mass (2551.2 kg), centre of mass
    and inertia (1259.0/1389.8/2506.2 kg m^2, no products): mass and first moment exact (but the
    frame's height, kept at 0.6 m), the inertia but for that height's parallel-axis terms."""
    ref = specmod.load(fb.REFERENCE[0])
    o = _values(ref, ref.bodies["bogie1"].position)
    total_m, first, I = 0.0, np.zeros(3), np.zeros((3, 3))
    for name in ("bogie1", *fb.CALIPERS):
        b = vspec.bodies[name]
        m, c = vspec.params[b.mass].value, _values(vspec, b.position)
        Ib = np.diag(_values(vspec, b.inertia))
        if b.products:
            xy, yz, zx = _values(vspec, b.products)
            Ib += np.array([[0, xy, zx], [xy, 0, yz], [zx, yz, 0]])
        r = c - o
        total_m += m
        first += m * r
        I += Ib + m * (r @ r * np.eye(3) - np.outer(r, r))
    assert total_m == pytest.approx(ref.params[ref.bodies["bogie1"].mass].value, rel=1e-12)
    # kg m: the positions printed to 1e-6 m; in z the frame's 2.25 mm kept at 0.6 m, -5.66 kg m
    assert first[:2] == pytest.approx(np.zeros(2), abs=2e-3)
    assert first[2] == pytest.approx(-2510.7648 * 2.2547e-3, abs=2e-3)
    # the 2.25 mm the frame's height is off its centre adds m dz^2 = 0.013 kg m^2 to Ixx, Iyy
    # and m dx dz = 0.086 kg m^2 to Ixz when composed about trailer's centre
    assert I == pytest.approx(np.diag(_values(ref, ref.bodies["bogie1"].inertia)), abs=0.1)


def test_a_caliper_list_must_match_the_discs(tmp_path):
    """caliper_on as a list needs one body per value of lateral: else one line naming the key."""
    text = (specmod.VEHICLE_DIR / "trailer_flexbrake.toml").read_text()
    old = 'caliper_on = ["caliper1_1", "caliper1_1", "caliper1_2", "caliper1_2", "caliper1_3", "caliper1_3"]'
    assert old in text
    for part in (fb.CALIPER_FILE, fb.HANGER_FILE, fb.DISC_FILE):
        (tmp_path / part.name).write_bytes(part.read_bytes())
    for new, reason in ((old.replace(', "caliper1_3"]', "]"), "5 caliper bodies for 6 discs"),
                        (old.replace('"caliper1_1", "caliper1_1"', '"caliper1_1", "bogie9"'), "'bogie9' is not another body")):
        path = tmp_path / "bad.toml"
        path.write_text(text.replace(old, new))
        with pytest.raises(specmod.SpecError) as err:
            specmod.load(str(path))
        assert "disc_brakes[0].caliper_on" in str(err.value) and reason in str(err.value)
        assert "\n" not in str(err.value)


@pytest.fixture(scope="module")
def comparison():
    return fb.compare(duration=fb.DURATION)


def test_rigid_limit_and_statics(comparison):
    """Rigid calipers on their joints give the built-in trailer's braked steady wheel loads: on
    straight track to 0.33 N (measured) of 64 kN; on the R 7000 m / 40 mm circle to 2.55 N
    (measured), the frame's 5.66 kg m of first moment the spec neglects in height times the
    1.09 m/s^2 in the track plane (BOUNDS in the module); the flexible parts' static deflection
    changes no wheel load (0.080 N measured).  The mounts carry the pads' friction, mu x clamp
    on two faces, 0.35 x 2 x 10 kN = 7 kN (seed 001 Table 1, Eq. 6) up on each caliper, less
    its weight 13.4784 kg x 9.81 m/s^2 (statics), to 1e-4: the joint forces are components in the
    frame's axes, pitched by the braking some 7 mrad (1 - cos = 3e-5; measured 0.19 N of 6868 N);
    on the circle to 1e-3 (the frame's lean besides)."""
    found = fb.evaluate(comparison)
    for name in ("rigid_limit", "static_deflection_changes_no_steady_load"):
        assert found[name].holds, found[name]
    assert found["rigid_limit"].ours["straight"] < 0.5
    assert found["rigid_limit"].ours["curve"] == pytest.approx(2.55, abs=0.3)
    for cal in fb.CALIPERS:
        assert abs(comparison.steady[fb.RIGID + "_straight"]["mount_Fz"][cal]) == pytest.approx(
            7000.0 - 13.4784 * 9.81, rel=1e-4)
        assert abs(comparison.steady[fb.FLEXIBLE]["mount_Fz"][cal]) == pytest.approx(7000.0 - 13.4784 * 9.81, rel=1e-3)


def test_the_excitation_and_the_modes(comparison):
    """Seed 001 Fig. 9b's 33.6 Hz wheel rotation is V/(2 pi r0) of the model (350 km/h, r0 0.46 m:
    33.63 Hz); the brake parts' elastic modes start more than ten times higher: caliper 387 Hz
    free-free, hanger 1486 Hz clamped, disc 1730 Hz clamped at its bore (the modal files, built by
    modelgen.fem).  On its mounting a caliper's lowest modes are its rigid motions on the joints:
    148.0 and 159.1 Hz on the rigid frame, 144.7 and 144.9 Hz with its caliper's and hanger's
    modes (measured: the hanger's compliance in series with the joints)."""
    found = fb.evaluate(comparison)
    assert found["wheel_rotation_frequency"].ours == pytest.approx(33.6, abs=0.05)
    f = found["caliper_modes_far_above_excitation"]
    assert f.holds, f
    assert f.ours["lowest_elastic_hz"] == pytest.approx(387.0, abs=0.5)
    assert f.ours["parts_hz"]["hanger"] == pytest.approx(1486.1, abs=0.5)
    assert f.ours["parts_hz"]["disc"] == pytest.approx(1729.7, abs=0.5)
    assert min(f.ours["mounted_rigid_hz"]) == pytest.approx(148.0, abs=0.5)
    assert min(f.ours["mounted_hz"]) == pytest.approx(144.7, abs=0.5)


def test_flexibility_changes_little(comparison):
    """With flexible brake parts the pad forces are the same (floating caliper: Eqs. 6-7 at rest),
    the mean force the calipers pass to the frame, the frame's lateral acceleration RMS and the
    largest wheel-load reduction change by less than the bounds of the module (0.1 %, 1 %, 0.001)."""
    found = fb.evaluate(comparison)
    for name in ("pad_forces_unchanged", "mount_forces_change_little", "frame_lateral_vibration_changes_little",
                 "wheel_load_reduction_changes_little"):
        assert found[name].holds, found[name]
    # measured: the mean mount force changes by 2e-5, the frame's lateral RMS by 0.055 %, the
    # reduction by 1e-6
    assert found["frame_lateral_vibration_changes_little"].ours["change"] == pytest.approx(5.5e-4, abs=1e-4)
    # the brake application does load the mounts: their mean over the run is the braked steady
    # value to 0.3 % (the frame's pitching after the application accelerates the calipers), and
    # the step rings the calipers' mounting modes: the fluctuation's spectrum peaks at 145 Hz
    # (144.7 Hz, the caliper on its joints and hanger), the max overshoots the mean by 75 %
    for cal in fb.CALIPERS:
        run = comparison.measured[fb.FLEXIBLE][f"mount.{cal}.Fz"]
        assert run["mean"] == pytest.approx(comparison.steady[fb.FLEXIBLE]["mount_Fz"][cal], rel=3e-3)
        assert run["peak_hz"] == pytest.approx(145.0, abs=2.6)  # the spectrum's 5 Hz bins
        assert run["max"] / abs(run["mean"]) == pytest.approx(1.747, abs=0.01)


def test_the_hangers_soften_the_caliper_mounting(comparison):
    """Where the flexibility shows: the hangers' compliance, in series with the caliper's joints,
    lowers its mounting mode from 148.0 to 144.7 Hz (eigenvalues, the frame held), the ringing's
    spectrum peak moves from the 150 Hz bin to the 145 Hz one, its peak grows by 1.05 % and the RMS
    of its fluctuation by 5.3 % (measured); at one instant the two runs differ by 1.87 kN (27 % of
    the mean force), as their ringing at the two frequencies drifts out of phase."""
    f = fb.evaluate(comparison)["hangers_soften_the_mounting"]
    assert f.holds, f
    assert f.ours["peak_hz"] == {fb.FLEXIBLE: pytest.approx(145.0, abs=1e-6), fb.RIGID: pytest.approx(150.0, abs=1e-6)}
    for cal in fb.CALIPERS:
        assert f.ours["max_change"][cal] == pytest.approx(0.0105, abs=0.001)
        assert f.ours["rms_change"][cal] == pytest.approx(0.053, abs=0.005)
    assert comparison.mount_difference() == pytest.approx(1866.0, rel=0.05)


def check_seed001_flexbrakes(data: dict) -> None:
    """The stored results of notebooks/seed001_flexible_brakes.ipynb (run by tests/test_notebooks.py):
    every statement holds, with the numbers of the tests above."""
    f = data["findings"]
    assert all(v["holds"] for v in f.values()), {k: v for k, v in f.items() if not v["holds"]}
    # seed 001 Fig. 9b: 33.6 Hz wheel rotation; the caliper's first elastic mode 387 Hz (fem)
    assert abs(data["rotation_hz"] - 33.6) < 0.05 and abs(data["caliper_hz"][0] - 387.0) < 0.5
    # the hanger clamped 1486 Hz, the disc at its bore 1730 Hz (fem); caliper1_2 mounted 148.0 -> 144.7 Hz
    assert abs(data["parts_hz"]["hanger"] - 1486.1) < 0.5 and abs(data["parts_hz"]["disc"] - 1729.7) < 0.5
    assert abs(min(data["mounted_rigid_hz"]) - 148.0) < 0.5 and abs(min(data["mounted_hz"]) - 144.7) < 0.5
    flex, rigid = data["measured"][fb.FLEXIBLE], data["measured"][fb.RIGID]
    # the pads: clamp 10 kN (seed 001 section 2.3, the top of 0-10 kN), friction 0.35 x 10 kN (Table 1, Eq. 6)
    assert flex["pad.normal"]["max"] == rigid["pad.normal"]["max"] == 10e3
    assert flex["pad.friction"]["max"] == pytest.approx(3500.0, rel=1e-12)
    for cal in fb.CALIPERS:
        a, b = flex[f"mount.{cal}.Fz"], rigid[f"mount.{cal}.Fz"]
        assert abs(a["mean"] / b["mean"] - 1) < fb.BOUNDS["mount_change"]
        assert abs(a["max"] / b["max"] - 1.0105) < 0.001  # the hangers' softer mounting (test above)
    assert abs(flex["frame.ay"]["rms"] / rigid["frame.ay"]["rms"] - 1) < fb.BOUNDS["frame_change"]
    assert abs(flex["reduction.max_20Hz"] - rigid["reduction.max_20Hz"]) < fb.BOUNDS["reduction_change"]


def test_the_hanger_and_disc_files_are_the_fem_parts():
    """The committed modal files of bogie1's hangers and wheelset1's discs are what
    :func:`write_flexible_parts` builds (scikit-fem, seed 001 Table 3 materials): the same nodes
    (the hangers' feet at the caliper file's mounting nodes, the discs' pad nodes at the spec's
    disc brakes: friction radius 0.25 m behind the axle, 0.06 m from each disc's mid-plane),
    frequencies and invariants; 2 % of critical damping in every mode; the discs' modes
    axisymmetric (axis 'y')."""
    for built, path in ((fb.build_hangers(), fb.HANGER_FILE), (fb.build_discs(), fb.DISC_FILE)):
        stored = modal.read(path)
        assert stored.kind == "attached" and stored.node_names == built.node_names
        assert np.allclose(stored.nodes, built.nodes, atol=1e-12)
        assert stored.frequencies() == pytest.approx(built.frequencies(), rel=1e-9)
        assert np.allclose(stored.S_t, built.S_t, atol=1e-9) and np.allclose(stored.S_r, built.S_r, atol=1e-9)
        omega = np.sqrt(np.diag(stored.modal_stiffness))  # mass-normalised modes
        assert np.diag(stored.modal_damping) / (2 * omega) == pytest.approx(np.full(stored.n_modes, fb.CALIPER_DAMPING))
    cal, hangers = modal.read(fb.CALIPER_FILE), modal.read(fb.HANGER_FILE)
    frame = fb.frame_without_calipers(cal)
    origin = np.array([frame["position"][0], 0.0, 0.6])  # bogie1's reference point in the spec
    for name, centre in zip(fb.CALIPERS, frame["caliper_centres"]):
        for node in ("top", "left", "right"):
            foot = hangers.nodes[hangers.node_names.index(f"{name.replace('caliper', 'hanger')}_{node}")]
            assert foot + origin == pytest.approx(centre + cal.nodes[cal.node_names.index(f"mount_{node}")], abs=1e-9)
    discs = modal.read(fb.DISC_FILE)
    assert discs.axis == "y"
    assert discs.nodes[:, 1] == pytest.approx([0.48, 0.36, 0.06, -0.06, -0.36, -0.48], abs=1e-12)
    assert discs.nodes[:, 0] == pytest.approx(np.full(6, -0.25)) and np.abs(discs.nodes[:, 2]).max() < 1e-12


def _parity(data, pairs, modes):
    """+1 for a mode symmetric about the part's mid-plane y = 0 (u_x, u_z even, u_y odd across
    the mirrored node pairs), -1 for an antisymmetric one, from the mode shapes."""
    idx = {n: i for i, n in enumerate(data.node_names)}
    out = []
    for k in modes:
        s = sum(data.shapes[idx[a], 0, k] * data.shapes[idx[b], 0, k] - data.shapes[idx[a], 1, k] * data.shapes[idx[b], 1, k]
                + data.shapes[idx[a], 2, k] * data.shapes[idx[b], 2, k] for a, b in pairs)
        out.append(1.0 if s > 0 else -1.0)
    return out


def test_mirror_symmetry_with_the_flexible_brake_parts():
    """The car with its flexible calipers, hangers and discs is symmetric about its centre plane:
    braked on straight track under a lateral load +10 kN and -10 kN on the car body, the wheel
    loads, the mount forces and every modal coordinate are mirror images (to 1e-9): left wheel
    under +F = right wheel under -F; caliper1_1 under +F = caliper1_3 under -F (its y, roll, yaw
    and antisymmetric modes reversed, the parity of each mode read from its shapes), likewise the
    hangers and discs; and the antisymmetric modes do take part."""
    from solvers.equilibrium import newton_equilibrium
    from solvers.studies import seed001 as s1
    from modelgen.model import load_model

    m = load_model(fb.VEHICLE, fb.FLEXIBLE)
    p = s1.braking_p(m, True)
    eq = {sign: newton_equilibrium(m, p, m.r({"carbody.Fy": sign * 10e3})) for sign in (1, -1)}
    dp, dm = eq[1].displacements, eq[-1].displacements
    yp, ym = eq[1].outputs, eq[-1].outputs
    for ws in ("wheelset1", "wheelset2", "wheelset3", "wheelset4"):
        assert yp[f"{ws}.left.Q"] == pytest.approx(ym[f"{ws}.right.Q"], rel=1e-9)
    assert yp["wheelset1.left.Q"] - yp["wheelset1.right.Q"] > 1e3  # the load does shift the wheel loads
    mirror = {"caliper1_1": "caliper1_3", "caliper1_2": "caliper1_2", "caliper1_3": "caliper1_1"}
    for a, b in mirror.items():
        for side, other in (("left", "right"), ("right", "left"), ("top", "top")):
            assert yp[f"{a}_mount_{side}.Fy"] == pytest.approx(-ym[f"{b}_mount_{other}.Fy"], rel=1e-9, abs=1e-6)
            for c in ("Fx", "Fz"):
                assert yp[f"{a}_mount_{side}.{c}"] == pytest.approx(ym[f"{b}_mount_{other}.{c}"], rel=1e-9, abs=1e-6)
        for c, flip in (("x", 1), ("y", -1), ("z", 1), ("roll", -1), ("pitch", 1), ("yaw", -1)):
            assert dp[f"{a}.{c}"] == pytest.approx(flip * dm[f"{b}.{c}"], rel=1e-9, abs=1e-15)
    cal = modal.read(fb.CALIPER_FILE)
    par = _parity(cal, [("pad_left", "pad_right"), ("mount_left", "mount_right"), ("mount_top", "mount_top")], range(6))
    assert -1.0 in par and 1.0 in par
    for a, b in mirror.items():
        for k in range(6):
            assert dp[f"{a}.mode{k + 1}"] == pytest.approx(par[k] * dm[f"{b}.mode{k + 1}"], rel=1e-9, abs=1e-18)
    hangers = modal.read(fb.HANGER_FILE)
    hpar = _parity(hangers, [("hanger1_1_left", "hanger1_1_right"), ("hanger1_1_top", "hanger1_1_top")], range(3))
    discs = modal.read(fb.DISC_FILE)
    dpar = _parity(discs, [("disc1_1", "disc1_2")], range(2))
    for start, other in ((0, 6), (3, 3), (6, 0)):  # hanger1_1 <-> hanger1_3, hanger1_2 itself
        for k in range(3):
            assert dp[f"bogie1.mode{start + k + 1}"] == pytest.approx(hpar[k] * dm[f"bogie1.mode{other + k + 1}"],
                                                                     rel=1e-9, abs=1e-18)
    for start, other in ((0, 4), (2, 2), (4, 0)):  # disc 1 <-> disc 3, the middle disc itself
        for k in range(2):
            assert dp[f"wheelset1.mode{start + k + 1}"] == pytest.approx(dpar[k] * dm[f"wheelset1.mode{other + k + 1}"],
                                                                        rel=1e-9, abs=1e-18)
    odd = [dp[f"caliper1_1.mode{k + 1}"] for k in range(6) if par[k] < 0] + \
        [dp[f"bogie1.mode{k + 1}"] for k in range(3) if hpar[k] < 0]
    assert max(abs(v) for v in odd) > 1e-9
