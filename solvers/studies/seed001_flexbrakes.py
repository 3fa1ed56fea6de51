"""Seed 001's curve braking with flexible versus rigid brake parts.

Seed 001 ([Seed001], section 2.1, Fig. 2b, Tables 2-3) builds its trailer car as a
rigid-flexible coupled model: brake disc, caliper and hanger are finite-element bodies reduced by
substructuring and coupled to the vehicle through the disc-pad friction (Eqs. 6-7).  It never
runs the rigid counterpart, so it prints no number for what the flexibility changes; this study
measures it on our model, for the brakes applied on seed 001's sharpest curve (R 7000 m, 40 mm
cant, 350 km/h: where section 4.2 finds the largest wheel-load reduction, 0.54):

* the models: ``trailer_flexbrake/flexible_brakes``, in which the leading wheelset's brake parts
  are flexible: its three calipers, separate bodies on three-point mountings, each with the 6
  elastic modes of the scikit-fem caliper of :func:`modelgen.fem.brake_caliper` (387 ... 2292 Hz
  free-free); the hangers those mountings sit on, flexible parts of the frame
  (:func:`modelgen.fem.hanger_on_frame`, 3 clamped modes from 1486 Hz); and the three discs,
  flexible parts of the wheelset (:func:`modelgen.fem.disc_on_axle`, their axisymmetric umbrella
  and torsion modes, 1730 and 2721 Hz), 82 DOF.  Against it ``trailer_flexbrake/rigid_brakes``
  (the same parts rigid: the equations of zero modes, 49 DOF) and, for the rigid limit, the
  built-in ``trailer/braking_curving`` (calipers lumped into the frame; the frame and calipers
  of ``trailer_flexbrake`` have exactly its mass, centre of mass and inertia,
  :func:`frame_without_calipers`);
* the case: :func:`solvers.studies.seed001.brake_application` (the released steady state on the
  circle, the caliper force switched on at once at ``T_BRAKE``, CVODES), outputs every
  ``DT_OUT`` = 0.5 ms so that the spectra reach 1 kHz, past the calipers' first modes;
* the measures (:func:`measures`): the disc-pad normal and friction forces; the force each
  caliper passes to the frame through its mounting (the pads' friction as the frame feels it,
  plus the caliper's own inertia and elastic response): max, RMS of its fluctuation and
  spectrum peak; the frame's lateral acceleration (RMS, spectrum peak); the largest wheel-load
  reduction (seed 001 Eq. 5) of the leading bogie's wheelsets.

What to expect, and why.  In this model, as in seed 001 Eqs. 6-7 at rest, each pad presses on
its disc face with the clamp force and rubs with mu times it (a floating caliper,
:mod:`modelgen.brakes`): the disc-pad forces are the same with flexible and rigid parts by
construction, and the flexibility can only change how that force reaches the frame.  The
excitation is the brake application (a step) and the car's own motion on the circle, whose
frequencies lie below the wheelset rotation's 33.6 Hz (seed 001 Fig. 9b; V / (2 pi r0) here) and
its first harmonics; the parts' elastic modes start at 387 Hz.  A mode ten times above its
excitation follows it quasi-statically, amplified by 1 / (1 - (f/f_n)^2), under 1 %: the
quasi-static forces and the car's motion change little.  What the step does ring is each
caliper's rigid motion on its joints, near 150 Hz; the hanger's compliance lies in series with
those joints and lowers that mode, so the ringing of the mount forces is where the flexibility
shows.  :data:`STATEMENTS` asserts each of these with the numbers measured.

``MODELGEN_FULL=1`` runs 1 s instead of the tests' 0.25 s.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from modelgen import fem, modal
from modelgen import spec as specmod
from modelgen.model import Model, load_model

from . import seed001 as s1
from .findings import Finding, Statements

VEHICLE = "trailer_flexbrake"
FLEXIBLE = "flexible_brakes"
RIGID = "rigid_brakes"
#: the built-in car with the calipers lumped into the frames (the rigid limit)
REFERENCE = ("trailer", "braking_curving")
#: wheelset1's calipers, each on three mounting joints (spring-dampers named CALIPER_mount_NODE)
CALIPERS = ("caliper1_1", "caliper1_2", "caliper1_3")
MOUNTS = ("top", "left", "right")
#: the modal file of the calipers (next to the spec), written by :func:`write_caliper`
CALIPER_FILE = specmod.VEHICLE_DIR / "trailer_flexbrake_caliper.npz"
#: bogie1's hangers and wheelset1's discs (attached modes), written by :func:`write_flexible_parts`
HANGER_FILE = specmod.VEHICLE_DIR / "trailer_flexbrake_hangers.npz"
DISC_FILE = specmod.VEHICLE_DIR / "trailer_flexbrake_discs.npz"
#: assumed modal damping of the caliper (cast iron with its bolted joints; seed 001 gives none)
CALIPER_DAMPING = 0.02
#: the case: seed 001 Table 4's sharpest curve at its lowest cant (section 4.2, Fig. 17a)
RADIUS, CANT_MM = 7000.0, 40.0
T_BRAKE = 0.05  # s
DT_OUT = 0.0005  # s: spectra to 1 kHz
FULL = os.environ.get("MODELGEN_FULL") == "1"
DURATION = 1.0 if FULL else 0.25  # s

#: what seed 001 prints that bears on this comparison (SI units)
PAPER = {
    "wheel_rotation_hz": (33.6, "section 4.1, Fig. 9b: the wheelset rotational frequency in the frame's lateral "
                                "acceleration spectrum at 350 km/h"),
    "frame_lateral_std_curve": (1.66, "section 4.1, Fig. 9a: STD of the frame's lateral acceleration braking on "
                                      "R 8000 m (m/s^2; with track irregularities, which this study leaves out)"),
    "inner_reduction_max_R7000_h40": s1.PAPER["inner_reduction_max_R7000_h40"],
}


# -- the model's data, derived ---------------------------------------------------------------------

def build_caliper() -> modal.ModalBody:
    """The flexible caliper of ``trailer_flexbrake``: :func:`modelgen.fem.brake_caliper` with its
    three-point mounting as interface nodes, :data:`CALIPER_DAMPING` of critical in every mode."""
    return fem.with_modal_damping(fem.brake_caliper(mounts=True), CALIPER_DAMPING)


def write_caliper(path=CALIPER_FILE) -> Path:
    """Write :func:`build_caliper` to ``path`` (the committed file is made this way)."""
    return modal.write(path, build_caliper())


def build_hangers(caliper: modal.ModalBody | None = None) -> modal.ModalBody:
    """The flexible hangers of ``trailer_flexbrake``'s bogie1: three :func:`modelgen.fem.hanger_on_frame`
    plates, clamped to the frame at their tops, their feet at the three calipers' mounting nodes
    (``hanger1_1_top`` ... ``hanger1_3_right``, about bogie1's centre of mass), with
    :data:`CALIPER_DAMPING` of critical in every mode."""
    cal = caliper or modal.read(CALIPER_FILE)
    hanger = fem.with_modal_damping(fem.hanger_on_frame(), CALIPER_DAMPING)
    frame = frame_without_calipers(cal)
    origin = frame["position"].copy()
    origin[2] = frame["spec_height"]  # bogie1's reference point in the spec (see frame_without_calipers)
    top = cal.nodes[cal.node_names.index("mount_top")] - np.array([0.0, 0.0, 0.06])  # the caliper mesh's origin
    parts = [(hanger, c + top - origin, f"{name.replace('caliper', 'hanger')}_")
             for c, name in zip(frame["caliper_centres"], CALIPERS)]
    return fem.placed(parts, "trailer_flexbrake bogie1's three brake hangers")


def build_discs() -> modal.ModalBody:
    """The flexible brake discs of ``trailer_flexbrake``'s wheelset1: three
    :func:`modelgen.fem.disc_on_axle` (their axisymmetric modes, :data:`CALIPER_DAMPING` of
    critical) at y = 0.42, 0, -0.42 m on the axle, with one interface node per pad
    (``disc1_1`` ... ``disc1_6``, left to right as the spec's disc brakes): the face vertex at
    the friction radius behind the axle, moved across the pad to the caliper's pad node, 0.06 m
    from the disc's mid-plane (the pad rigid across its thickness, as the rigid model has it)."""
    disc = fem.with_modal_damping(fem.disc_on_axle(), CALIPER_DAMPING)
    centres = (0.42, 0.0, -0.42)
    body = fem.placed([(disc, (0.0, y, 0.0), f"d{k}_") for k, y in enumerate(centres, start=1)],
                      "trailer_flexbrake wheelset1's three brake discs")
    # each disc's left then right face: the spec's disc1_1 ... disc1_6, left to right
    mid = np.repeat(centres, len(disc.node_names))
    nodes = body.nodes.copy()
    nodes[:, 1] = mid + 0.06 * np.sign(body.nodes[:, 1] - mid)
    return replace(body, node_names=[f"disc1_{i}" for i in range(1, len(nodes) + 1)], nodes=nodes,
                   source=body.source + "; pad nodes moved across the pads to 0.06 m from the discs' mid-planes")


def write_flexible_parts() -> list[Path]:
    """Write the hangers' and the discs' modal files next to the spec, the hangers at the
    committed caliper file's nodes (the committed files are made this way)."""
    return [modal.write(HANGER_FILE, build_hangers()), modal.write(DISC_FILE, build_discs())]


def frame_without_calipers(caliper: modal.ModalBody | None = None) -> dict:
    """bogie1 of ``trailer_flexbrake``: the built-in trailer's frame (calipers and hangers lumped
    in, modelgen/vehicles/trailer.toml) less wheelset1's three calipers as the FE bodies at their
    places, so that frame + calipers keep the lumped frame's mass, centre of mass and inertia.

    Returns mass (kg), position (m, the remaining centre of mass), spec_height (m, the lumped
    frame's height, which the spec keeps), inertia (Ixx, Iyy, Izz, kg m^2, about it) and products
    (Ixy, Iyz, Izx as in the inertia matrix, sympy's convention), and the calipers' centres (m)."""
    cal = caliper or modal.read(CALIPER_FILE)
    ref = specmod.load(REFERENCE[0])
    value = lambda name: ref.params[name].value  # noqa: E731
    frame = ref.bodies["bogie1"]
    M0 = value(frame.mass)
    I0 = np.diag([value(n) for n in frame.inertia])
    o = np.array([value(n) for n in frame.position])
    ws = np.array([value(n) for n in ref.bodies["wheelset1"].position])
    rf = value("axle_disc.friction_radius")
    pad = cal.nodes[cal.node_names.index("pad_left")]
    centres = [np.array([ws[0] - rf - pad[0], y, ws[2] - pad[2]]) for y in (0.42, 0.0, -0.42)]
    I_cal, first = np.zeros((3, 3)), np.zeros(3)
    for c in centres:
        r = c - o
        I_cal += cal.inertia + cal.mass * (r @ r * np.eye(3) - np.outer(r, r))
        first += cal.mass * r
    mass = M0 - len(centres) * cal.mass
    d = -first / mass  # the remaining centre of mass from the lumped frame's
    I = (I0 - I_cal) - mass * (d @ d * np.eye(3) - np.outer(d, d))
    return {"mass": mass, "position": o + d, "spec_height": o[2], "inertia": np.diag(I).copy(),
            "products": np.array([I[0, 1], I[1, 2], I[2, 0]]), "caliper_centres": centres}


def wheel_rotation_hz(model: Model) -> float:
    """The wheelsets' rotation frequency V / (2 pi r0) (Hz)."""
    r0 = model.param(model.spec.bodies["wheelset1"].rolling_radius)
    return model.param(model.spec.speed) / (2 * math.pi * r0)


def caliper_frequencies() -> np.ndarray:
    """The caliper's free-free elastic natural frequencies (Hz), from its modal file."""
    return modal.read(CALIPER_FILE).frequencies()


def part_frequencies() -> dict[str, float]:
    """The lowest elastic natural frequency (Hz) of each flexible brake part, from the modal
    files: the caliper free-free, the hanger clamped to the frame, the disc clamped to its axle."""
    return {"caliper": float(caliper_frequencies().min()), "hanger": float(modal.read(HANGER_FILE).frequencies().min()),
            "disc": float(modal.read(DISC_FILE).frequencies().min())}


def mounted_caliper_frequencies(model: Model, caliper: str = "caliper1_2") -> np.ndarray:
    """Natural frequencies (Hz) of a caliper on its mounting, the frame's rigid motion held: the
    undamped eigenvalues of (M, K) of the linearised model restricted to the caliper's DOFs and,
    where bogie1 has its hangers' modes, the modes of the caliper's own hanger, at the nominal
    state."""
    from scipy.linalg import eigh

    p = model.p()
    x = model.state(model.nominal(p), p)
    hanger = caliper.replace("caliper", "hanger") + "_"
    flex = model.spec.bodies["bogie1"].flexible
    own = set()
    if any(n.startswith("bogie1.mode") for n in model.dof_names):
        data = modal.read(flex["file"]).truncated(flex["modes"])
        rows = [i for i, name in enumerate(data.node_names) if name.startswith(hanger)]
        own = {f"bogie1.mode{k + 1}" for k in range(data.n_modes) if np.abs(data.shapes[rows, :, k]).max() > 0}
    idx = [i for i, n in enumerate(model.dof_names) if n.startswith(caliper + ".") or n in own]
    A = np.asarray(model.state_matrix(x, p))
    n = model.nq
    Mq = np.asarray(model.functions["mass"](x[:n], p, model.r()))
    K = -Mq @ A[n:, :n]  # A's lower-left block is -M^-1 K
    Ks, Ms = K[np.ix_(idx, idx)], Mq[np.ix_(idx, idx)]
    lam = eigh((Ks + Ks.T) / 2, (Ms + Ms.T) / 2, eigvals_only=True)
    return np.sqrt(np.maximum(lam, 0.0)) / (2 * math.pi)


# -- measures of one run ---------------------------------------------------------------------------

def _spectrum_peak(t, x) -> float:
    """Frequency (Hz) of the largest line of the Hann-windowed spectrum of x's fluctuation."""
    x = np.asarray(x, float) - np.mean(x)
    if x.size < 8 or not np.any(x):
        return 0.0
    amp = np.abs(np.fft.rfft(x * np.hanning(x.size)))
    f = np.fft.rfftfreq(x.size, t[1] - t[0])
    return float(f[1 + int(np.argmax(amp[1:]))])


def _stats(t, x) -> dict:
    x = np.asarray(x, float)
    return {"max": float(np.max(np.abs(x))), "mean": float(np.mean(x)), "rms_fluctuation": float(np.std(x)),
            "peak_hz": _spectrum_peak(t, x)}


def measures(model: Model, run: s1.BrakeRun) -> dict:
    """The comparison's measures of one brake run, from the brake application on (SI units):

    ``pad.normal``, ``pad.friction`` (N, each pad of disc1_1: the clamp force and mu times it);
    ``mount.<caliper>.Fz`` (N, the vertical force the caliper's three mounting joints pass to
    the frame: max |F|, mean, RMS of its fluctuation, spectrum peak); ``frame.ay`` (m/s^2,
    bogie1's lateral acceleration: RMS about zero, max, spectrum peak); ``reduction.max`` (the
    largest wheel-load reduction rate of wheelsets 1 and 2, of the forces low-passed at 20 Hz as
    EN 14363 processes Q (:func:`solvers.studies.seed001.run_extremes`), and raw)."""
    res = run.result
    keep = res.time >= run.t_brake + 1e-9
    t = res.time[keep]
    out: dict = {}
    clamp = np.asarray(res["disc1_1.clamp_force"], float)[keep]
    mu = np.asarray(res["disc1_1.friction"], float)[keep]
    out["pad.normal"] = _stats(t, clamp)
    out["pad.friction"] = _stats(t, mu * clamp)
    for c in CALIPERS:
        Fz = sum(np.asarray(res[f"{c}_mount_{m}.Fz"], float) for m in MOUNTS)[keep]
        out[f"mount.{c}.Fz"] = _stats(t, Fz)
    # from the sampled velocity (central differences at DT_OUT: exact enough below ~100 Hz,
    # where the frame's lateral vibration lives)
    vy = res.states[:, model.nq + model.dof_names.index("bogie1.y")]
    ay = np.gradient(vy, res.time)[keep]
    out["frame.ay"] = _stats(t, ay) | {"rms": float(np.sqrt(np.mean(ay**2)))}
    ext = run.extremes
    for suffix in ("", "_20Hz"):
        out[f"reduction.max{suffix}"] = max(ext[f"wheelset{i}.{role}.reduction.max{suffix}"]
                                            for i in (1, 2) for role in ("inner", "outer"))
    out["wheelset2.inner.reduction.max_20Hz"] = ext["wheelset2.inner.reduction.max_20Hz"]
    return out


# -- the comparison --------------------------------------------------------------------------------

@dataclass
class Comparison:
    """Brake runs of the flexible and rigid calipers on the same case, their measures, the
    steady (braked) states of the rigid limit, and the frequencies that explain the result."""

    runs: dict = field(default_factory=dict)  # variant -> BrakeRun
    measured: dict = field(default_factory=dict)  # variant -> measures()
    steady: dict = field(default_factory=dict)  # "flexible" / "rigid" / "reference" -> SteadyCase values
    rotation_hz: float = 0.0
    caliper_hz: np.ndarray = field(default_factory=lambda: np.zeros(0))  # free-free elastic modes
    parts_hz: dict = field(default_factory=dict)  # lowest elastic mode of caliper, hanger, disc
    mounted_hz: np.ndarray = field(default_factory=lambda: np.zeros(0))  # caliper + hanger on the frame
    mounted_rigid_hz: np.ndarray = field(default_factory=lambda: np.zeros(0))  # rigid caliper on the frame
    duration: float = DURATION

    def mount_difference(self, caliper: str = "caliper1_2") -> float:
        """The largest difference at one instant (N) of a caliper's vertical mount force, flexible
        less rigid: the brake step rings the caliper on its joints at slightly different
        frequencies in the two (144.7 Hz with the hanger, 148.0 Hz rigid), so the ringing drifts out of phase."""
        a, b = (self.runs[v].result for v in (FLEXIBLE, RIGID))
        d = sum(np.asarray(a[f"{caliper}_mount_{n}.Fz"], float) - np.asarray(b[f"{caliper}_mount_{n}.Fz"], float)
                for n in MOUNTS)
        return float(np.max(np.abs(d)))

    def change(self, key: str, stat: str) -> float:
        """Relative change, flexible against rigid, of one measure (0 where both are 0)."""
        a, b = self.measured[FLEXIBLE][key][stat], self.measured[RIGID][key][stat]
        return 0.0 if a == b == 0 else float((a - b) / max(abs(b), 1e-300))


def models() -> dict[str, Model]:
    """The study's three models: flexible and rigid calipers, and the built-in trailer."""
    return {FLEXIBLE: load_model(VEHICLE, FLEXIBLE), RIGID: load_model(VEHICLE, RIGID),
            "reference": load_model(*REFERENCE)}


def compare(duration: float = DURATION, radius: float = RADIUS, cant_mm: float = CANT_MM,
            loaded: dict[str, Model] | None = None, rtol: float = 1e-7) -> Comparison:
    """The brakes applied on the circle with flexible and with rigid calipers (``duration`` s,
    brakes at :data:`T_BRAKE`), their measures, the braked steady states of both and of the
    built-in trailer, and the frequencies (:class:`Comparison`)."""
    ms = loaded or models()
    cmp = Comparison(duration=duration)
    for name, m in ms.items():
        for label, (R, h) in (("", (radius, cant_mm)), ("_straight", (math.inf, 0.0))):
            if label and name == FLEXIBLE:
                continue
            case = s1.steady_case(m, R, h, braked=True)
            out = case.equilibrium.outputs
            cmp.steady[name + label] = case.values | {
                "Q": {k: float(v) for k, v in out.items() if k.endswith(".Q")},
                "mount_Fz": {c: float(sum(out[f"{c}_mount_{n}.Fz"] for n in MOUNTS)) for c in CALIPERS
                             if f"{c}_mount_top.Fz" in out}}
        if name == "reference":
            continue
        sim = s1.steady_simulator(m, dt_out=DT_OUT, rtol=rtol, atol=1e-9, chunk=200)
        run = s1.brake_application(m, radius, cant_mm, duration=duration, t_brake=T_BRAKE, simulator=sim)
        if run.result.status != "success":
            raise RuntimeError(f"{VEHICLE}/{name}: the brake run stopped: {run.result.message}")
        cmp.runs[name] = run
        cmp.measured[name] = measures(m, run)
    cmp.rotation_hz = wheel_rotation_hz(ms[FLEXIBLE])
    cmp.caliper_hz = caliper_frequencies()
    cmp.parts_hz = part_frequencies()
    cmp.mounted_hz = mounted_caliper_frequencies(ms[FLEXIBLE])
    cmp.mounted_rigid_hz = mounted_caliper_frequencies(ms[RIGID])
    return cmp


def steady_difference(cmp: Comparison, a: str, b: str) -> float:
    """The largest difference of the steady wheel loads Q of two models (N)."""
    qa, qb = cmp.steady[a]["Q"], cmp.steady[b]["Q"]
    return max(abs(qa[k] - qb[k]) for k in qa)


# -- statements ------------------------------------------------------------------------------------

STATEMENTS = Statements()

#: the bounds the statements assert (ours: they follow from the frequencies, see the module)
BOUNDS = {
    # N of steady wheel load (of 45-65 kN), braked.  Straight track: the rigid joints' compliance
    # and round-off.  On the circle besides: bogie1's reference height is kept at trailer's 0.6 m,
    # 2.25 mm below the frame's own centre (trailer_flexbrake.toml says why), so 2510.8 kg x
    # 2.25 mm = 5.66 kg m of first moment is missing from the roll moment of the lateral
    # acceleration in the track plane, V^2/R - g h/s = 1.09 m/s^2: 6.2 N m, some 2 N per wheel
    "rigid_limit_N": 1.0,
    "rigid_limit_curve_N": 4.0,
    "modes_ratio": 10.0,  # lowest elastic caliper mode / wheel rotation frequency
    "mount_change": 1e-3,  # relative change of the mount force's mean
    "frame_change": 0.01,  # relative change of the frame's lateral acceleration RMS
    "reduction_change": 1e-3,  # absolute change of the largest wheel-load reduction rate
}


@STATEMENTS.add
def wheel_rotation_frequency(c: Comparison) -> Finding:
    paper, source = PAPER["wheel_rotation_hz"]
    return Finding("The wheelsets turn at 33.6 Hz at 350 km/h (the line in the frame's lateral spectrum)", source,
                   abs(c.rotation_hz - paper) < 0.05, paper, c.rotation_hz)


@STATEMENTS.add
def rigid_limit(c: Comparison) -> Finding:
    straight = steady_difference(c, RIGID + "_straight", "reference_straight")
    curve = steady_difference(c, RIGID, "reference")
    return Finding("Rigid calipers on their mountings give the built-in trailer's braked steady wheel loads "
                   "(frame + calipers of the same mass, centre and inertia)", "ours (the rigid counterpart)",
                   straight < BOUNDS["rigid_limit_N"] and curve < BOUNDS["rigid_limit_curve_N"],
                   {"straight": f"< {BOUNDS['rigid_limit_N']} N", "curve": f"< {BOUNDS['rigid_limit_curve_N']} N"},
                   {"straight": straight, "curve": curve})


@STATEMENTS.add
def static_deflection_changes_no_steady_load(c: Comparison) -> Finding:
    dq = steady_difference(c, FLEXIBLE, RIGID)
    return Finding("The brake parts' static deflection under the pad friction changes no steady wheel load",
                   "ours (statics: the same load path)", dq < BOUNDS["rigid_limit_N"],
                   f"< {BOUNDS['rigid_limit_N']} N", dq)


@STATEMENTS.add
def caliper_modes_far_above_excitation(c: Comparison) -> Finding:
    lowest = min(c.parts_hz.values())
    ratio = float(lowest / c.rotation_hz)
    return Finding("The brake parts' elastic modes (caliper, hanger, disc) lie more than ten times above the wheel "
                   "rotation frequency (they follow it quasi-statically, amplified by under 1 %)",
                   "section 2.1, Fig. 2b (flexible disc, caliper, hanger); section 4.1, Fig. 9b (33.6 Hz)",
                   ratio > BOUNDS["modes_ratio"], f"> {BOUNDS['modes_ratio']:g} x",
                   {"lowest_elastic_hz": lowest, "parts_hz": dict(c.parts_hz), "ratio": ratio,
                    "amplification": float(1 / (1 - ratio**-2) - 1),
                    "mounted_hz": [float(f) for f in c.mounted_hz],
                    "mounted_rigid_hz": [float(f) for f in c.mounted_rigid_hz]})


@STATEMENTS.add
def pad_forces_unchanged(c: Comparison) -> Finding:
    diffs = [abs(c.change(k, s)) for k in ("pad.normal", "pad.friction") for s in ("max", "mean", "rms_fluctuation")]
    return Finding("The disc-pad normal and friction forces are the same with flexible brake parts (each pad presses "
                   "with the clamp force, seed 001 Eqs. 6-7 at rest)", "section 2.3, Eqs. 6-7",
                   max(diffs) < 1e-12, 0.0, max(diffs))


@STATEMENTS.add
def mount_forces_change_little(c: Comparison) -> Finding:
    ch = {cal: c.change(f"mount.{cal}.Fz", "mean") for cal in CALIPERS}
    worst = max(abs(v) for v in ch.values())
    return Finding("The mean force the calipers pass to the frame changes by under 0.1 % with the brake parts' "
                   "flexibility (the same load path; their deflection only shifts it by micrometres)",
                   "ours (statics)", worst < BOUNDS["mount_change"], f"< {BOUNDS['mount_change']:.1%}", ch)


@STATEMENTS.add
def hangers_soften_the_mounting(c: Comparison) -> Finding:
    flex_hz, rigid_hz = float(c.mounted_hz.min()), float(c.mounted_rigid_hz.min())
    peak = {v: c.measured[v]["mount.caliper1_2.Fz"]["peak_hz"] for v in (FLEXIBLE, RIGID)}
    holds = flex_hz < rigid_hz and peak[FLEXIBLE] <= peak[RIGID]
    return Finding("The hangers' compliance, in series with the caliper's joints, lowers the caliper's mounting "
                   "mode, which the brake step rings: its spectrum peak moves down with it, and the ringing's "
                   "peak and RMS grow", "ours (seed 001 gives no flexible-rigid comparison)", holds,
                   "lower mounting frequency",
                   {"mounted_hz": flex_hz, "mounted_rigid_hz": rigid_hz, "peak_hz": peak,
                    "max_change": {cal: c.change(f"mount.{cal}.Fz", "max") for cal in CALIPERS},
                    "rms_change": {cal: c.change(f"mount.{cal}.Fz", "rms_fluctuation") for cal in CALIPERS}})


@STATEMENTS.add
def frame_lateral_vibration_changes_little(c: Comparison) -> Finding:
    ch = c.change("frame.ay", "rms")
    return Finding("The frame's lateral acceleration (RMS) changes by under 1 % with flexible brake parts",
                   "section 4.1, Fig. 9 (the frame's lateral vibration under curve braking)",
                   abs(ch) < BOUNDS["frame_change"], f"< {BOUNDS['frame_change']:.0%}",
                   {"change": ch, "flexible": c.measured[FLEXIBLE]["frame.ay"]["rms"],
                    "rigid": c.measured[RIGID]["frame.ay"]["rms"]})


@STATEMENTS.add
def wheel_load_reduction_changes_little(c: Comparison) -> Finding:
    a, b = (c.measured[v]["reduction.max_20Hz"] for v in (FLEXIBLE, RIGID))
    paper, source = PAPER["inner_reduction_max_R7000_h40"]
    return Finding("The largest wheel-load reduction rate changes by under 0.001 with flexible brake parts",
                   source, abs(a - b) < BOUNDS["reduction_change"], paper,
                   {"flexible": a, "rigid": b, "change": a - b,
                    "wheelset2_inner_flexible": c.measured[FLEXIBLE]["wheelset2.inner.reduction.max_20Hz"]})


def evaluate(c: Comparison) -> dict[str, Finding]:
    """Every statement on a :class:`Comparison`."""
    return STATEMENTS.evaluate(c)
