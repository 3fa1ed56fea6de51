"""The flexible track's lateral and torsional rail motion (modelgen/flextrack.py, ``lateral = true``;
modelgen/tracks/ballasted_zhai_lateral16.toml): the lateral receptance against an independent
solution of a discretely supported beam, the torsion waves against their analytic frequencies,
the coupled model's equations, static deflection, creepages, energy and mirror symmetry, and the
vertical tracks untouched."""
import casadi as ca
import numpy as np
import pytest

from conftest import REPO
from modelgen import spec as specmod
from modelgen.flextrack import FlexibleTrack
from modelgen.model import load_model
from test_flextrack import _peaks, cumulative_work, undamped_release, vehicle_and_track_energies

TRACK = specmod.load_track("ballasted_zhai_lateral16")
VALUES = {n: p.value for n, p in TRACK.params.items()}
WHEELSET_SPEC = str(REPO / "tests" / "data" / "flextrack_wheelset.toml")


def _block(track: FlexibleTrack, predicate):
    return [i for i, n in enumerate(track.dof_names) if predicate(n)]


def _lateral_dofs(track):
    return _block(track, lambda n: n.startswith(("track.rail_left_y.", "track.rail_right_y.")) or n.endswith(".y"))


def _roll_dofs(track):
    return _block(track, lambda n: n.startswith(("track.rail_left_roll.", "track.rail_right_roll.")))


def lateral_beam_receptance(freqs, x0, values, supports=61):
    """Lateral point receptance (m/N) at x0 of an infinite Euler-Bernoulli beam in lateral bending
    (EI_z, m) on discrete supports at x_j = j l (j = -30 ... 30 about the load; the beam beyond is
    free), each a lateral fastener (k_ph, c_ph) on half a sleeper (M_s/2: both rails loaded alike)
    on half the sleeper's lateral ballast spring (k_bh/2, c_bh/2) to the ground.  Independent of
    the modal model: the beam's exact harmonic Green's function G(x) = -(i e^{-i kappa |x|} +
    e^{-kappa |x|}) / (4 EI kappa^3), kappa^4 = m omega^2 / EI (Graff, Wave Motion in Elastic
    Solids, 1975, sec. 3.4), and the support reactions solved from the supports' own equations."""
    v = values
    m, EI, ls = v["track.rail.mass"], v["track.rail.lateral_bending_stiffness"], v["track.sleeper.spacing"]
    n = supports
    xs = (np.arange(n) - n // 2) * ls
    out = []
    for f in freqs:
        w = 2 * np.pi * f
        kap = (m * w**2 / EI) ** 0.25

        def G(x):
            ax = np.abs(x)
            return -(1j * np.exp(-1j * kap * ax) + np.exp(-kap * ax)) / (4 * EI * kap**3)

        kp = v["track.fastener.lateral_stiffness"] + 1j * w * v["track.fastener.lateral_damping"]
        kb = (v["track.ballast.lateral_stiffness"] + 1j * w * v["track.ballast.lateral_damping"]) / 2
        Ms = v["track.sleeper.mass"] / 2
        # unknowns [v_s (rail at the supports), y_s (half sleepers)]; R = -kp (v_s - y_s)
        Gss, Gs0, I = G(xs[:, None] - xs[None, :]), G(xs - x0), np.eye(n)
        A = np.zeros((2 * n, 2 * n), complex)
        b = np.zeros(2 * n, complex)
        A[:n, :n], A[:n, n:], b[:n] = I + kp * Gss, -kp * Gss, Gs0  # v_s = Gs0 F + Gss R (F = 1 N)
        A[n:, :n], A[n:, n:] = -kp * I, (-w**2 * Ms + kp + kb) * I  # -w^2 Ms y_s = kp (v_s - y_s) - kb y_s
        sol = np.linalg.solve(A, b)
        R = -kp * (sol[:n] - sol[n:])
        out.append(G(0.0) + G(x0 - xs) @ R)
    return np.array(out)


def torsion_string_receptance(freqs, x0, values, supports=61):
    """Torsional point receptance (rad/(N m)) at x0 of an infinite rail in St Venant torsion (GJ,
    rho I_0) on discrete roll fasteners (k_pt, c_pt) to fixed sleepers at x_j = j l: the string's
    harmonic Green's function G(x) = -i e^{-i kappa |x|} / (2 GJ kappa), kappa = omega
    sqrt(rho I_0 / GJ) (the wave equation's; e.g. Graff 1975, sec. 1.1), and the fasteners'
    moments R_j = -k_pt theta(x_j) solved from theta(x_j) = G(x_j - x0) + sum G(x_j - x_k) R_k."""
    v = values
    GJ, rI, ls = v["track.rail.torsional_stiffness"], v["track.rail.roll_inertia"], v["track.sleeper.spacing"]
    n = supports
    xs = (np.arange(n) - n // 2) * ls
    out = []
    for f in freqs:
        w = 2 * np.pi * f
        kap = w * np.sqrt(rI / GJ)

        def G(x):
            return -1j * np.exp(-1j * kap * np.abs(x)) / (2 * GJ * kap)

        kt = v["track.fastener.roll_stiffness"] + 1j * w * v["track.fastener.roll_damping"]
        th = np.linalg.solve(np.eye(n) + kt * G(xs[:, None] - xs[None, :]), G(xs - x0))
        out.append(G(0.0) - kt * (G(x0 - xs) @ th))
    return np.array(out)


_MATRICES = {}


def _matrices(track):
    key = (track.bays, track.waves, track.lateral)
    if key not in _MATRICES:
        _MATRICES[key] = track.matrices(VALUES)
    return _MATRICES[key]


def _ring_receptance(track, freqs, x0, kind, keep):
    """Receptance of the left rail's ``kind`` motion at x0 of the ring, both rails loaded alike
    at x0, over the DOFs ``keep`` only (the others held: a sub-block of M, C, K)."""
    M, C, K = _matrices(track)
    ix = np.ix_(keep, keep)
    M, C, K = M[ix], C[ix], K[ix]
    row = track.point_shape(x0, VALUES["track.sleeper.spacing"], kind)
    both = row.copy()
    nr = track.n_rail
    left = np.nonzero(row)[0]
    both[left + (nr if kind == "z" else 2 * nr)] = row[left]  # the right rail's block of the same kind
    row, both = row[keep], both[keep]

    def receptance(fs):
        return np.array([row @ np.linalg.solve(K + 2j * np.pi * f * C - (2 * np.pi * f) ** 2 * M, both) for f in fs])
    return receptance(freqs), receptance


@pytest.fixture(scope="module")
def full_lateral():
    """The built-in lateral track's values on 40 waves of each kind (down to one bay, as
    ballasted_zhai): the lateral rail between sleepers resolved."""
    return FlexibleTrack(TRACK.bays, TRACK.bays, [], lateral=True)


def test_lateral_motion_is_its_own_block(full_lateral):
    """The rails' lateral bending and the sleepers' lateral motion meet no other track DOF (the
    fastener acts at the shear centre): M, C and K have no entries between them and the rest,
    which is what lets the lateral beam on its lateral supports alone be the reference."""
    track = full_lateral
    M, C, K = track.matrices(VALUES)
    lat = _lateral_dofs(track)
    rest = [i for i in range(track.n_dof) if i not in set(lat)]
    assert len(lat) == 2 * track.n_rail + track.bays
    for A in (M, C, K):
        assert np.abs(A[np.ix_(lat, rest)]).max() == 0.0


def test_lateral_receptance_against_a_discretely_supported_beam(full_lateral):
    """The lateral point receptance of the ring (40 waves) at mid-span and above a sleeper (both
    rails loaded alike at their shear centres), 20 Hz - 2 kHz, has its resonances where the
    independent discretely supported beam (lateral bending EI_z, fastener -> half sleeper ->
    lateral ballast) has them, within 5 % (issue 15's criterion): the track on its lateral
    ballast (measured 58.7 Hz in both, with the same peak receptance, within 5 %: 0.1 %) and at
    mid-span the lateral pinned-pinned resonance (pi/l)^2 sqrt(EI_z/m)/(2 pi) = 582 Hz (Knothe
    and Grassie 1993; measured 582.1 and 582.3 Hz).  Its peak height is not compared: the ring's
    pinned-pinned wave has its nodes on the sleepers, so no fastener damps it, while the infinite
    beam's radiates away.  The 2 Hz receptance is the beam's within 1 % and below it (a Ritz
    approximation's static compliance is a lower bound; measured 0.1 % and 0.4 % below)."""
    track = full_lateral
    lat = _lateral_dofs(track)
    freqs = np.geomspace(20, 2000, 50)
    ls = VALUES["track.sleeper.spacing"]
    EI, m = VALUES["track.rail.lateral_bending_stiffness"], VALUES["track.rail.mass"]
    f_pp = (np.pi / ls) ** 2 * np.sqrt(EI / m) / (2 * np.pi)
    assert f_pp == pytest.approx(582, rel=2e-3)
    for x0 in (ls / 2, 0.0):
        _, ring = _ring_receptance(track, freqs, x0, "y", lat)
        ring_peaks = _peaks(ring, freqs)
        beam_peaks = _peaks(lambda f: lateral_beam_receptance(f, x0, VALUES), freqs)
        assert len(ring_peaks) == len(beam_peaks) == (2 if x0 > 0 else 1), (x0, ring_peaks, beam_peaks)
        for (f_r, a_r), (f_b, a_b) in zip(ring_peaks, beam_peaks):
            assert f_r == pytest.approx(f_b, rel=0.05), x0
            if f_b < 0.5 * f_pp:  # the support resonance: the peak height too
                assert a_r == pytest.approx(a_b, rel=0.05), x0
        if x0 > 0:
            assert ring_peaks[1][0] == pytest.approx(f_pp, rel=0.05)
        static = ring(np.array([2.0])).real[0]
        beam = lateral_beam_receptance(np.array([2.0]), x0, VALUES).real[0]
        assert static == pytest.approx(beam, rel=0.01)
        assert static < beam


def test_torsion_waves_on_held_sleepers_have_the_analytic_frequencies():
    """With the sleepers held, torsion wave k of the ring (kappa = 2 pi k / L) on the roll
    fasteners rings at omega^2 = (GJ kappa^2 + k_pt / l) / (rho I_0): the fasteners smeared over
    the bay length l are exact for the ring's waves k < bays/2, which the sleepers do not alias
    (sum_j cos^2(2 pi k j / n) = n/2).  The built-in track's 16 waves (33 modes a rail) to 1e-9;
    the lowest, the rail rolling on its fasteners, sqrt(k_pt/(l rho I_0))/(2 pi) = 145 Hz."""
    track = FlexibleTrack(TRACK.bays, TRACK.waves, [], lateral=True)
    M, _, K = track.matrices(VALUES)
    left = _block(track, lambda n: n.startswith("track.rail_left_roll."))
    ix = np.ix_(left, left)
    from scipy.linalg import eigh

    w2 = np.sort(eigh(K[ix], M[ix], eigvals_only=True))
    GJ, rI, kt, ls = (VALUES[k] for k in ("track.rail.torsional_stiffness", "track.rail.roll_inertia",
                                          "track.fastener.roll_stiffness", "track.sleeper.spacing"))
    L = track.bays * ls
    kap = 2 * np.pi * np.array([0] + [k for k in range(1, track.waves + 1) for _ in (0, 1)]) / L
    expected = np.sort((GJ * kap**2 + kt / ls) / rI)
    assert w2 == pytest.approx(expected, rel=1e-9)
    assert np.sqrt(expected[0]) / (2 * np.pi) == pytest.approx(145, rel=0.01)


def test_torsional_receptance_against_a_discretely_supported_rail(full_lateral):
    """With the sleepers held, the ring's torsional point receptance (40 waves) above a sleeper
    and at mid-span against the independent rail in torsion on discrete roll fasteners (the
    string's Green's function), 20 Hz - 2 kHz: the first resonance, the rail rolling on its
    fasteners, within 5 % (measured 133.3 against 131.5 Hz above a sleeper, 133.1 against 131.8
    at mid-span); at mid-span the torsional wave with its nodes on the sleepers at pi/l
    sqrt(GJ/(rho I_0))/(2 pi) = 681 Hz in both, within 1 % (measured 680.5 and 680.4 Hz).  The
    2 Hz receptance is below the rail's (a Ritz lower bound) and within 10 % of it (measured 4 %
    above a sleeper, 8 % at mid-span): a twisted string on point springs has kinks at the load
    and the fasteners, so its modal series converges only as 1/k^2 (the waves beyond K = 40 hold
    about L/(2 pi^2 GJ K) = 1.6e-7 rad/(N m), 7 % of it).  Not asserted, for the same reason: the
    upper stop-band edge above a sleeper, 795 Hz in the reference, which the 40-wave ring puts at
    854 Hz (7 % high)."""
    track = full_lateral
    roll = _roll_dofs(track)
    freqs = np.geomspace(20, 2000, 50)
    GJ, rI, ls = (VALUES[k] for k in ("track.rail.torsional_stiffness", "track.rail.roll_inertia", "track.sleeper.spacing"))
    f_pp = np.sqrt(GJ / rI) / (2 * ls)
    assert f_pp == pytest.approx(681, rel=1e-3)
    for x0 in (0.0, ls / 2):
        _, ring = _ring_receptance(track, freqs, x0, "roll", roll)
        ring_peaks = _peaks(ring, freqs)
        beam_peaks = _peaks(lambda f: torsion_string_receptance(f, x0, VALUES), freqs)
        assert ring_peaks[0][0] == pytest.approx(beam_peaks[0][0], rel=0.05), x0
        if x0 > 0:
            for peaks in (ring_peaks, beam_peaks):
                assert any(abs(f - f_pp) < 0.01 * f_pp for f, _ in peaks), peaks
        static = ring(np.array([2.0])).real[0]
        beam = torsion_string_receptance(np.array([2.0]), x0, VALUES).real[0]
        assert 0.9 * beam < static < beam


def test_the_lateral_option_leaves_the_vertical_track_as_it_was():
    """A vertical track has no lateral DOF and the structure of its variants no ``lateral`` key
    (the committed artifacts' hashes are checked by test_artifacts); a lateral track's vertical
    block is the vertical track's exactly once the roll fasteners (its only link to the vertical
    DOFs, through the sleepers' roll) are taken out."""
    vertical = FlexibleTrack(TRACK.bays, TRACK.waves, [])
    lateral = FlexibleTrack(TRACK.bays, TRACK.waves, [], lateral=True)
    assert not any(n.endswith(".y") or "_y." in n or "_roll." in n for n in vertical.dof_names)
    assert lateral.dof_names[:vertical.n_dof] == vertical.dof_names
    assert lateral.n_dof == vertical.n_dof + 4 * (2 * TRACK.waves + 1) + TRACK.bays
    loco = specmod.load("loco6")
    assert "lateral" not in loco.resolved("curving_flextrack16").structure("curving_flextrack16")["flexible_track"]
    assert loco.resolved("curving_flextrack_lateral16").structure("curving_flextrack_lateral16")["flexible_track"] \
        == {"bays": 40, "waves": 16, "lateral": True}
    values = VALUES | {"track.fastener.roll_stiffness": 0.0, "track.fastener.roll_damping": 0.0}
    n = vertical.n_dof
    for a, b in zip(vertical.matrices(values), lateral.matrices(values)):
        assert np.array_equal(a, b[:n, :n])
        assert np.abs(b[:n, n:]).max() == 0.0


def test_a_lateral_value_without_the_option_is_refused(tmp_path):
    """A lateral track's value in a vertical track spec is a one-line error naming the key, and so
    is a missing one in a lateral spec."""
    from modelgen.spec import SpecError

    text = (REPO / "tests" / "data" / "ring20_lateral.toml").read_text()
    f = tmp_path / "t.toml"
    f.write_text(text.replace("lateral = true\n", ""))
    with pytest.raises(SpecError, match="parameters.rail_lateral_bending_stiffness.*lateral = true"):
        specmod.load_track(str(f))
    f.write_text("\n".join(line for line in text.splitlines() if not line.startswith("rail_head_height")))
    with pytest.raises(SpecError, match="parameters.rail_head_height.*missing"):
        specmod.load_track(str(f))
    f.write_text(text.replace("lateral = true", 'lateral = "yes"'))
    with pytest.raises(SpecError, match="track.lateral"):
        specmod.load_track(str(f))


# -- the coupled model (tests/data/flextrack_wheelset.toml on tests/data/ring20_lateral.toml) -----

@pytest.fixture(scope="module")
def coupled():
    return load_model(WHEELSET_SPEC, variant="on_lateral_track")


def _ring(model):
    t = model.spec.track_spec(model.variant)
    return FlexibleTrack(t.bays, t.waves, [], t.lateral), {n: model.param(n) for n in t.params}


def test_the_generated_lateral_track_equations_are_the_tracks(coupled):
    """With the wheel lifted off its rails, the generated model's mass matrix, stiffness and
    damping over the track DOFs are the lateral track's own M, K, C: 7 vehicle DOFs + the
    vertical track (2 x 17 waves + 20 x (z, roll) + 40 ballast) + 4 x 17 lateral and torsion
    waves + 20 sleeper y.  The test vehicle's linear creep with given f11, f22 acts on a lifted
    wheel too (by design, modelgen/contact/wheelrail.py), and since the creepage is the slip
    against the rail's material, it damps each rail head under the wheel by exactly f22/V
    (the rank-one f22/V psi psi^T, psi = phi(x_w) (c - h e) the head's lateral row), to 1e-9;
    with f11 = f22 = 0 the track's own C is left, to 1e-12."""
    m = coupled
    track, values = _ring(m)
    assert m.nq == 7 + track.n_dof == 7 + 34 + 40 + 40 + 68 + 20
    M, C, K = track.matrices(values)
    x = np.zeros(2 * m.nq)
    x[m.dof_names.index("wheelset1.z")] = 0.01  # 10 mm above the rails: no contact force
    r = m.r()
    qs, us = ca.SX.sym("q", m.nq), ca.SX.sym("u", m.nq)
    t = slice(7, m.nq)
    ls, h, nr = values["track.sleeper.spacing"], values["track.rail.head_height"], track.n_rail
    head = track.point_shape(0.0, ls, "y") - h * track.point_shape(0.0, ls, "roll")
    creep = m.param("wheelset1.f22") / m.param("speed") * (np.outer(head, head) + np.outer(np.roll(head, 2 * nr),
                                                                                            np.roll(head, 2 * nr)))
    for p, extra in ((m.p(), creep), (m.p(wheelset1__f11=0.0, wheelset1__f22=0.0), 0.0)):
        f = m.functions["forcing"](qs, us, p, r)
        J = ca.Function("J", [qs, us], [ca.jacobian(f, qs), ca.jacobian(f, us)])
        Kq, Cu = (np.array(v) for v in J(x[:m.nq], x[m.nq:]))
        assert np.allclose(-Kq[t, t], K, rtol=1e-12, atol=1e-9 * np.abs(K).max())
        assert np.allclose(-Cu[t, t], C + extra, rtol=1e-9, atol=1e-12 * np.abs(C).max())
    assert np.abs(creep).max() > 0.1 * np.abs(C).max()
    Mm = np.array(m.functions["mass"](x[:m.nq], p, r))
    assert np.allclose(Mm[t, t], M, rtol=1e-12)
    assert np.abs(Mm[:7, t]).max() == 0


@pytest.fixture(scope="module")
def equilibrium(coupled):
    from solvers.equilibrium import newton_equilibrium

    return newton_equilibrium(coupled, coupled.p())


def test_lateral_wheel_forces_deflect_the_rail_heads(coupled, equilibrium):
    """In static equilibrium on the cone (conicity 0.075) each wheel's normal force leans
    outwards: Y = -/+ N sin(atan 0.075) on the left / right wheel (4.71 kN at 62.8 kN, to 1e-6),
    and the track's state is K^-1 of the wheel forces put on the rails the way the module says
    (the vertical Q on the vertical waves, -Y on the lateral waves and h Y on the torsion waves at
    the wheel), to 1e-6; the rail heads move outwards by u = v - h theta (0.29 mm measured)."""
    m, eq = coupled, equilibrium
    y = m.outputs(eq.state, m.p())
    track, values = _ring(m)
    Q = 9.81 * 12800 / 2
    assert y["wheelset1.left.Q"] == pytest.approx(Q, rel=1e-6)
    assert y["wheelset1.left.Y"] == pytest.approx(-y["wheelset1.left.N"] * np.sin(np.arctan(0.075)), rel=1e-6)
    assert y["wheelset1.right.Y"] == pytest.approx(-y["wheelset1.left.Y"], rel=1e-9)
    _, _, K = track.matrices(values)
    ls, h, nr = values["track.sleeper.spacing"], values["track.rail.head_height"], track.n_rail
    F = np.zeros(track.n_dof)
    heads = {}
    for side, shift_z, shift_y in (("left", 0, 0), ("right", nr, 2 * nr)):
        rz = np.roll(track.point_shape(0.0, ls, "z"), shift_z)
        ry, rt = (np.roll(track.point_shape(0.0, ls, k), shift_y) for k in ("y", "roll"))
        F += -y[f"wheelset1.{side}.Q"] * rz - y[f"wheelset1.{side}.Y"] * (ry - h * rt)
        heads[side] = ry - h * rt
    qt = eq.state[7:m.nq]
    expected = np.linalg.solve(K, F)
    assert qt == pytest.approx(expected, rel=1e-6, abs=1e-6 * np.abs(expected).max())
    for side, sign in (("left", 1), ("right", -1)):
        assert y[f"wheelset1.{side}.rail_y"] == pytest.approx(heads[side] @ qt, rel=1e-9)
        assert sign * y[f"wheelset1.{side}.rail_y"] == pytest.approx(0.29e-3, rel=0.05)


def test_creepages_are_measured_against_the_vibrating_rail(coupled, equilibrium):
    """The lateral creepage is the slip between wheel and rail material over V: with the rails'
    lateral and torsion waves moving (c', e' set, the wheelset at rest on them) the left wheel's
    xi_y is -phi(x_w) (c' - h e') / V (cone contact: creep in the axle plane, yaw 0), to 1e-9,
    where a rail at rest would give 0."""
    m, eq = coupled, equilibrium
    track, values = _ring(m)
    x = eq.state.copy()
    nq, nv = m.nq, track.n_vertical
    rng = np.random.default_rng(15)
    rates = rng.normal(0, 0.01, 4 * track.n_rail)  # m/s and rad/s
    x[nq + 7 + nv:nq + 7 + nv + 4 * track.n_rail] = rates
    y0, y1 = m.outputs(eq.state, m.p()), m.outputs(x, m.p())
    ls, h = values["track.sleeper.spacing"], values["track.rail.head_height"]
    head = track.point_shape(0.0, ls, "y") - h * track.point_shape(0.0, ls, "roll")
    u = np.zeros(track.n_dof)
    u[nv:nv + 4 * track.n_rail] = rates
    V = m.param("speed")
    assert y1["wheelset1.left.xi_y"] - y0["wheelset1.left.xi_y"] == pytest.approx(-(head @ u) / V, rel=1e-9)
    assert abs(head @ u) > 1e-3


def test_mirror_symmetry_on_the_lateral_track(coupled):
    """On a left and a right R 300 m curve with 120 mm cant at 20 m/s, the quasi-static states
    are mirror images: the left and right rails' vertical waves swap, their lateral and torsion
    waves swap and change sign, the sleepers' y and roll change sign, vertical DOFs stay, and the
    wheel forces swap (Y changing sign), to 1e-9."""
    from solvers.quasistatic import steady_curving

    m = coupled
    left = steady_curving(m, 300.0, 120.0, "left")
    right = steady_curving(m, 300.0, 120.0, "right")
    dl, dr = left.displacements, right.displacements
    checked = 0
    for name, v in dl.items():
        tol = dict(abs=1e-12 + 1e-9 * abs(v))
        if name.startswith(("track.rail_left_y.", "track.rail_left_roll.")):
            assert v == pytest.approx(-dr[name.replace("rail_left", "rail_right")], **tol), name
            checked += 1
        elif name.startswith("track.rail_left."):
            assert v == pytest.approx(dr[name.replace("rail_left", "rail_right")], **tol), name
        elif name.startswith("track.ballast") and name.endswith("_left.z"):
            assert v == pytest.approx(dr[name.replace("_left", "_right")], **tol), name
        elif name.startswith("track.rail_right"):
            continue
        elif name.rsplit(".", 1)[1] in ("y", "roll", "yaw"):
            assert v == pytest.approx(-dr[name], **tol), name
        elif name.rsplit(".", 1)[1] == "z" and "ballast" not in name:
            assert v == pytest.approx(dr[name], **tol), name
    assert checked == 2 * 17
    yl, yr = m.outputs(left.state, m.p()), m.outputs(right.state, m.p())
    for q in ("Q", "N", "rail_z"):
        assert yl[f"wheelset1.left.{q}"] == pytest.approx(yr[f"wheelset1.right.{q}"], rel=1e-9)
    for q in ("Y", "rail_y"):
        assert yl[f"wheelset1.left.{q}"] == pytest.approx(-yr[f"wheelset1.right.{q}"], rel=1e-9)
    assert yl["wheelset1.left.Y"] != pytest.approx(-yl["wheelset1.right.Y"], rel=1e-3)  # the curve does load one side
    assert max(abs(dl[n]) for n in dl if n.startswith("track.rail_left_y.")) > 1e-6  # the rails do move laterally


def test_undamped_coupled_lateral_model_keeps_its_energy_balance(coupled, equilibrium):
    """Vehicle and track undamped (primary, contact and track dampers 0; creep coefficients 0),
    on cones (conicity 0.075: the normal forces lean, Y = -/+ N sin(delta) pushes the rails apart
    and twists them), released 5 mm above equilibrium at 20 m/s over the sleepers: the energy
    H = T + V (kinetic 1/2 u^T M u; gravity; primary springs; Hertz 2/5 N delta with the
    penetration delta = -gap cos(delta_c), gap = z - rail_z - s lambda (y - rail_y); track 1/2 q^T
    K q) changes only by the work of the moving contact on the deflected rails, dH/dt = sum V (Q
    dw/dx + Y du/dx) at the wheels (u the rail head's lateral place).  Over 0.2 s the balance
    closes to 1e-3 of the energy exchanged between T and V (measured: 42 J exchanged, balance
    0.014 J, 3.3e-4), while the lateral and torsional track's own energy swings by 1.27 J, over
    50 times the balance: what the leaning normal forces put into the rails' lateral bending and
    twist comes back, the head's displacement u = v - h theta and the force -Y with its torque
    h Y at the head being work-conjugate.  (The lateral moving-contact work, 0.017 J here, is of
    the order of the balance: not resolved by this test.)"""
    m, eq = coupled, equilibrium
    p, res = undamped_release(m, eq)
    track, values = _ring(m)
    values = {k: (0.0 if "damping" in k else v) for k, v in values.items()}
    _, _, Kt = track.matrices(values)
    T, V_vt = vehicle_and_track_energies(m, p, res, Kt)
    q, y, V = res.states[:, :m.nq], res.outputs, p[m.param_names.index("speed")]
    iz, iy = m.dof_names.index("wheelset1.z"), m.dof_names.index("wheelset1.y")
    L = track.bays * values["track.sleeper.spacing"]
    nr, nv, h = track.n_rail, track.n_vertical, values["track.rail.head_height"]
    lam = 0.075
    dphi = np.array([np.array(ca.DM(track.shape(ca.DM(s_i), L)[1])).ravel() for s_i in res.states[:, -1]])
    Vh, power_z, power_y = 0.0, 0.0, 0.0
    for k, (side, s) in enumerate((("left", 1), ("right", -1))):
        a = q[:, 7 + k * nr:7 + (k + 1) * nr]
        c = q[:, 7 + nv + 2 * k * nr:7 + nv + (2 * k + 1) * nr]
        e = q[:, 7 + nv + (2 * k + 1) * nr:7 + nv + (2 * k + 2) * nr]
        N = y[f"wheelset1.{side}.N"]
        gap = q[:, iz] - y[f"wheelset1.{side}.rail_z"] - s * lam * (q[:, iy] - y[f"wheelset1.{side}.rail_y"])
        Vh = Vh + 0.4 * N * np.maximum(-gap * np.cos(np.arctan(lam)), 0.0)
        power_z = power_z + y[f"wheelset1.{side}.Q"] * V * np.einsum("ij,ij->i", dphi, a)
        power_y = power_y + y[f"wheelset1.{side}.Y"] * V * np.einsum("ij,ij->i", dphi, c - h * e)
    qt = q[:, 7:]
    lat = np.array(_lateral_dofs(track) + _roll_dofs(track))
    Vt_lat = 0.5 * np.einsum("ij,jk,ik->i", qt[:, lat], Kt[np.ix_(lat, lat)], qt[:, lat])
    H = T + V_vt + Vh

    def work(power):
        return cumulative_work(power, res.time)

    exchanged = np.ptp(T)
    assert exchanged > 10.0  # J
    balance = np.abs(H - H[0] - work(power_z + power_y)).max()
    print(f"exchanged {exchanged:.3g} J, H varies {np.ptp(H):.3g} J, balance {balance:.3g} J, "
          f"lateral moving-contact work {np.abs(work(power_y)).max():.3g} J, lateral track energy {np.ptp(Vt_lat):.3g} J")
    assert balance < 1e-3 * exchanged
    assert np.ptp(Vt_lat) > 50 * balance  # the lateral track takes part, and its energy is accounted for


def test_translated_carries_the_track_deformation_along_the_ring():
    """FlexibleTrack.translated(q, ds): the rails' displacement at x + ds afterwards is the one at
    x before, exactly for every wave (vertical, lateral, torsion; the cos/sin pairs turn by
    k 2 pi ds / L); the sleepers and ballast masses move by whole bays exactly (ds = 3 bays) and
    in between are interpolated linearly (ds = 3.4 bays: 0.6 of sleeper j - 3 and 0.4 of
    j - 4); a whole turn of the ring (L = bays x spacing) gives q back."""
    track = FlexibleTrack(TRACK.bays, TRACK.waves, [], True)
    ls = VALUES["track.sleeper.spacing"]
    q = np.random.default_rng(3).standard_normal(track.n_dof)
    names, n = track.dof_names, track.bays
    for ds in (2.3, 3 * ls):
        moved = track.translated(q, ds, ls)
        for kind in ("z", "y", "roll"):
            for x in (0.0, 0.37, 5.1, 17.9):
                row_at, row_from = track.point_shape(x + ds, ls, kind), track.point_shape(x, ls, kind)
                assert row_at @ moved == pytest.approx(row_from @ q, rel=1e-12, abs=1e-12)
    whole = track.translated(q, 3 * ls, ls)
    part = track.translated(q, 3.4 * ls, ls)
    for j in range(n):
        for dof in ("track.sleeper{}.z", "track.sleeper{}.roll", "track.sleeper{}.y", "track.ballast{}_left.z"):
            assert whole[names.index(dof.format(j))] == pytest.approx(q[names.index(dof.format((j - 3) % n))], rel=1e-12)
            assert part[names.index(dof.format(j))] == pytest.approx(
                0.6 * q[names.index(dof.format((j - 3) % n))] + 0.4 * q[names.index(dof.format((j - 4) % n))], rel=1e-9)
    assert track.translated(q, n * ls, ls) == pytest.approx(q, rel=1e-12, abs=1e-12)


def test_quasi_static_curving_on_the_lateral_track():
    """The lateral variant's equilibria along seed 003's R 300 m curve (70 m transitions, 120 mm
    cant), by continuation in 10 m steps with the rails' deformation carried along
    (solvers.quasistatic.along_route): every point converges, through the transition and in the
    circle.  In the circle the laterally flexible rails let wheelset 1 sit 3.2 mm further out than
    on the laterally rigid track (9.1 against 5.9 mm, measured), the outer rail head pushed out by
    its flange force (lateral track stiffness ~15 kN/mm), and the load transfer to the outer wheel
    is 3.2 kN smaller (outer/inner 143.5/105.3 against 146.7/102.1 kN, measured): the rail's lateral
    flexibility changes the quasi-static wheel loads by 2.6 % of the static 124 kN.  Both keep the
    sum of the wheel loads (the same static axle load to 0.5 %)."""
    from solvers.quasistatic import along_route
    from solvers.studies import seed003_track as st

    route = st.seed_route()
    s = np.array([40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0, 110.0, 120.0, 130.0, 140.0])
    out = {}
    for variant in ("curving_flextrack_lateral16", "curving_flextrack16"):
        m = load_model("loco6", variant)
        eqs = along_route(m, route, s, st.study_p(m))
        assert all(e.method == "newton" for e in eqs.equilibria)
        outer, inner = st._sides(route)
        last = eqs.equilibria[-1]
        out[variant] = (last.outputs[f"wheelset1.{outer}.Q"], last.outputs[f"wheelset1.{inner}.Q"],
                        last.displacements["wheelset1.y"], last.outputs.get(f"wheelset1.{outer}.rail_y"))
    (qo_l, qi_l, y_l, head), (qo_v, qi_v, y_v, _) = out["curving_flextrack_lateral16"], out["curving_flextrack16"]
    assert (qo_l, qi_l) == (pytest.approx(143.5e3, abs=0.2e3), pytest.approx(105.3e3, abs=0.2e3))
    assert (qo_v, qi_v) == (pytest.approx(146.7e3, abs=0.2e3), pytest.approx(102.1e3, abs=0.2e3))
    assert abs(y_l) - abs(y_v) == pytest.approx(3.2e-3, abs=0.2e-3)
    assert (qo_l + qi_l) == pytest.approx(qo_v + qi_v, rel=5e-3)
    assert abs(head) > 1e-3  # the outer rail head moved by more than a millimetre
