"""Seed 003 section 3: wheel loads of the locomotive on the flexible track along the curve.

[Seed003] section 3 runs a locomotive-track coupled
model after Zhai (Fig. 7, Table 3) through the R 300 m / 120 mm / 70 m-transition curve at
70 km/h and shows

* Fig. 8: the wheel-rail vertical forces of wheelset 1 (outer F_zL1, inner F_zR1) along the
  curve without (a) and with (b) the superelevation angle differences (SADs): without them the
  entry and exit look alike, and the spiral-curve and curve-spiral points hardly differ from the
  circular curve; with them "the maximum and minimum values ... can be obtained nearby the
  points of spiral to circular curve and circular curve to spiral";
* Section 3.2 (Figs. 9-11, no irregularities): a bigger secondary vertical stiffness k_sz gives
  a larger fluctuation of the outer wheel load at the transitions (the circular-curve loads stay
  close); a longer transition decreases it; a lower outer-rail superelevation weakens it.

The paper prints no numbers for these figures: the statements are asserted as directions, with
our numbers beside them.  Here the model is ``loco6/curving_flextrack16`` (the locomotive on
S1002/UIC60 profiles on the flexible ballasted track with seed 003 Table 3's values, 16 rail
waves per rail; ``modelgen/flextrack.py``), and

* "without SAD" is the same run on :class:`WithoutSAD`, the route whose every track frame takes
  the cant of the vehicle reference (the car body centre): the track under the locomotive is not
  twisted, its curvature still follows each body;
* the *SAD part* of the outer wheel load is the difference between the two (:func:`sad_part`),
  and its largest magnitude along the route is the "fluctuation amplitude" of Section 3.2;
* :func:`dynamic_loads` integrates the coupled model along the route (CVODES); the shortened
  study (tests) evaluates the same statements on the quasi-static loads (:func:`quasi_static_loads`,
  the paper's Section 2 view, on the same flexible-track model) and runs a short dynamic window
  through the spiral-curve point to show that at 70 km/h the dynamic loads follow them.

``MODELGEN_FULL=1`` runs everything dynamically over the whole route.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from modelgen.model import Model, load_model

from .. import route as rt
from ..quasistatic import along_route, curve_equilibrium
from ..simulate import Simulator
from .seed003 import ROUTE, SPEED, curve_sign, study_p, transitions

VEHICLE = "loco6"
#: the locomotive on the flexible track (16 rail waves: the wheel loads below ~40 Hz)
VARIANT = "curving_flextrack16"
#: the same locomotive on rigid rails, for the contrast
RIGID_VARIANT = "curving_profiles"
FULL = os.environ.get("MODELGEN_FULL") == "1"
#: Section 3.2's factors, as varied here (the paper's own values are not printed): seed 003
#: Table 1's k_sz = 18 MN/m against half and twice; the 70 m transition against 140 m; the
#: 120 mm cant against 60 mm
SECONDARY_STIFFNESS = (9e6, 18e6, 36e6)
TRANSITION_LENGTHS = (70.0, 140.0)
CANTS_MM = (60.0, 120.0)


class WithoutSAD(rt.Route):
    """A route whose every track frame has the cant (and cant rates) of the vehicle reference
    point: the locomotive runs without superelevation angle differences (seed 003 Fig. 8a)."""

    def _frame(self, s_ref, x, B):
        vals = super()._frame(s_ref, x, B)
        vals["cant"] = self._eval("phi", s_ref, 0, B)
        vals["cant_rate"] = self._eval("phi", s_ref, 1, B)
        vals["cant_rate2"] = self._eval("phi", s_ref, 2, B)
        return vals


def without_sad(route: rt.Route) -> WithoutSAD:
    return WithoutSAD(route.sections, name=f"{route.name}_without_SAD", rail_distance=route.rail_distance,
                      smoothing=route.smoothing)


def seed_route(transition: float = 70.0, cant_mm: float = 120.0) -> rt.Route:
    """Seed 003's curve (``solvers/routes/seed003_R300.toml``) with another transition length or cant."""
    base = rt.load_route(ROUTE)
    secs = []
    for sec in base.sections:
        if sec.kind == "transition":
            secs.append(rt.Section(sec.kind, transition, sec.curvature, sec.cant))
        elif sec.kind == "curve":
            secs.append(rt.Section(sec.kind, sec.length, sec.curvature, cant_mm / 1e3))
        else:
            secs.append(sec)
    return rt.Route(secs, name=f"seed003_R300_L{transition:g}_h{cant_mm:g}", rail_distance=base.rail_distance,
                    smoothing=base.smoothing)


def key_points(route: rt.Route) -> dict[str, float]:
    """Arc lengths of the tangent-spiral (TS), spiral-curve (SC), curve-spiral (CS) and
    spiral-tangent (ST) points."""
    tr = transitions(route)
    return {"TS": tr["entry"][0], "SC": tr["entry"][1], "CS": tr["exit"][0], "ST": tr["exit"][1]}


@dataclass
class WheelLoads:
    """Vertical wheel-rail forces Q (N) of wheelset 1 against the arc length ``s`` of the
    vehicle reference (the car body centre; wheelset 1 is 8.16 m ahead of it)."""

    s: np.ndarray
    outer: np.ndarray
    inner: np.ndarray
    how: str  # "quasi-static" or "dynamic"
    status: str = "success"
    #: the last equilibrium's unknowns (quasi-static), a start for a neighbouring case
    last: object = None


def _sides(route: rt.Route) -> tuple[str, str]:
    return ("right", "left") if curve_sign(route) > 0 else ("left", "right")


def quasi_static_loads(model: Model, route: rt.Route, s_values, p=None, z0=None) -> WheelLoads:
    """Wheelset 1's wheel loads from the equilibria at ``s_values`` (continuation from one to the
    next; the first from ``z0`` if given, e.g. a neighbouring case's equilibrium there, else by
    the homotopy from straight track)."""
    p = study_p(model) if p is None else p
    eqs = along_route(model, route, s_values, p, z0=z0)
    out, inn = _sides(route)
    loads = WheelLoads(np.asarray(s_values, float), eqs.output(f"wheelset1.{out}.Q"), eqs.output(f"wheelset1.{inn}.Q"),
                       "quasi-static")
    loads.last = eqs.equilibria[-1].q
    return loads


def dynamic_loads(model: Model, route: rt.Route, start: float, end: float, p=None, dt_out: float = 0.02,
                  rtol: float = 1e-4, atol: float = 1e-6) -> WheelLoads:
    """Wheelset 1's wheel loads of a run of the coupled model from the equilibrium at ``start``
    to ``end`` (m of the reference point) at the study speed, no irregularities; EN 14363-style
    tolerances (README: rtol 1e-4 / atol 1e-6 m keep Q within about 0.4 %)."""
    p = study_p(model) if p is None else p
    sim = Simulator(model, route, rtol=rtol, atol=atol, dt_out=dt_out)
    x0 = curve_equilibrium(model, route, start, p).state  # by the homotopy from straight track
    res = sim.run((end - start) / SPEED, x0=x0, p=p, s0=start, progress=False)
    out, inn = _sides(route)
    return WheelLoads(res.states[:, -1], res.outputs[f"wheelset1.{out}.Q"], res.outputs[f"wheelset1.{inn}.Q"],
                      "dynamic", res.status)


def sad_part(with_sad: WheelLoads, without: WheelLoads) -> np.ndarray:
    """The outer wheel load's SAD part: with minus without SADs, at the same places (N)."""
    n = min(len(with_sad.s), len(without.s))
    if not np.allclose(with_sad.s[:n], without.s[:n], atol=1e-3):
        raise ValueError("the two load histories are not at the same places")
    return with_sad.outer[:n] - without.outer[:n]


def fluctuation(with_sad: WheelLoads, without: WheelLoads) -> float:
    """Section 3.2's fluctuation amplitude: the largest |SAD part| of the outer wheel load (N)."""
    return float(np.abs(sad_part(with_sad, without)).max())


# -- the statements -------------------------------------------------------------------------------

def extremes_near_spiral_curve_points(loads: WheelLoads, route: rt.Route, reach: float = 12.0) -> dict:
    """Fig. 8b: where the outer wheel load of wheelset 1 has its maximum and minimum, as the
    wheelset's distance (m) from the SC and CS points (wheelset 1 is 8.16 m ahead of the
    reference); ``max_near_sc`` / ``min_near_cs``: within ``reach`` (about the locomotive's
    half-length plus the section ends' rounding) of the SC / CS point (entry: load increase;
    exit: reduction); ``holds``: both."""
    pts = key_points(route)
    wheel_s = loads.s + 8.16
    i_max, i_min = int(np.argmax(loads.outer)), int(np.argmin(loads.outer))
    d_max = {k: float(wheel_s[i_max] - pts[k]) for k in ("SC", "CS")}
    d_min = {k: float(wheel_s[i_min] - pts[k]) for k in ("SC", "CS")}
    near_sc, near_cs = abs(d_max["SC"]) <= reach, abs(d_min["CS"]) <= reach
    return {"max_from": d_max, "min_from": d_min, "max": float(loads.outer[i_max]), "min": float(loads.outer[i_min]),
            "max_near_sc": near_sc, "min_near_cs": near_cs, "holds": near_sc and near_cs}


def mirror_difference(loads: WheelLoads, route: rt.Route) -> float:
    """Fig. 8a: the largest difference (N) between the outer wheel load at the entry and at the
    mirrored place of the exit (mirrored about the middle of the circular curve, for the wheel)."""
    pts = key_points(route)
    middle = (pts["SC"] + pts["CS"]) / 2
    wheel_s = loads.s + 8.16
    mirrored = np.interp(2 * middle - wheel_s, wheel_s, loads.outer, left=np.nan, right=np.nan)
    diff = np.abs(loads.outer - mirrored)
    return float(np.nanmax(diff))


# -- the study --------------------------------------------------------------------------------------

def study_points(route: rt.Route, full: bool = FULL, step: float = 2.0) -> np.ndarray:
    """Reference-point places: every ``step`` m from before the TS point to past the ST point
    (full), or the places where wheelset 1 is at the TS, SC, CS and ST points and mid-way (short)."""
    pts = key_points(route)
    if full:
        return np.arange(pts["TS"] - 20.0, pts["ST"] + 10.0, step)
    wheel = [pts["TS"] - 5, (pts["TS"] + pts["SC"]) / 2, pts["SC"] - 4, pts["SC"] + 4, (pts["SC"] + pts["CS"]) / 2,
             pts["CS"] - 4, pts["CS"] + 4, (pts["CS"] + pts["ST"]) / 2, pts["ST"] - 4, pts["ST"] + 5]
    return np.array(wheel) - 8.16


def influence_points(route: rt.Route) -> np.ndarray:
    """Reference-point place for Section 3.2's amplitudes (short form): wheelset 1 in the middle
    of the entry transition, where with the whole locomotive on the ramp the SADs and so the SAD
    part of the load are at their constant transition value (the exit's is its mirror image)."""
    pts = key_points(route)
    return np.array([(pts["TS"] + pts["SC"]) / 2]) - 8.16


def fig8(model: Model, route: rt.Route | None = None, full: bool = FULL, s=None, z0=None) -> dict[str, WheelLoads]:
    """Wheelset 1's loads with and without SADs along the curve: dynamic runs (full) or the
    quasi-static loads at ``s`` (default :func:`study_points`; short), Newton started from ``z0``
    if given (else the homotopy)."""
    route = rt.load_route(ROUTE) if route is None else route
    if full:
        pts = key_points(route)
        a, b = pts["TS"] - 20.0, pts["ST"] + 10.0
        return {"with": dynamic_loads(model, route, a, b), "without": dynamic_loads(model, without_sad(route), a, b)}
    s = study_points(route, full) if s is None else s
    with_sad = quasi_static_loads(model, route, s, z0=z0)
    return {"with": with_sad, "without": quasi_static_loads(model, without_sad(route), s, z0=z0)}


def parameter_influences(model: Model, full: bool = FULL) -> dict[str, dict[float, float]]:
    """Section 3.2: the fluctuation amplitude (N) of wheelset 1's outer wheel load for each value
    of the secondary vertical stiffness (N/m), the transition length (m) and the cant (mm)."""
    out: dict[str, dict[float, float]] = {"k_sz": {}, "transition": {}, "cant": {}}

    start = {}  # each case's Newton from the base case's equilibrium at the same place

    def amplitude(m, route):
        s = influence_points(route)
        if not full and s[0] not in start:
            start[s[0]] = fig8(model, route, False, s)["with"].last
        runs = fig8(m, route, full, None if full else s, None if full else start[s[0]])
        return fluctuation(runs["with"], runs["without"])

    for k in SECONDARY_STIFFNESS:
        out["k_sz"][k] = amplitude(model.with_values({"secondary.stiffness.z": k}), seed_route())
    for length in TRANSITION_LENGTHS:
        out["transition"][length] = amplitude(model, seed_route(transition=length))
    for cant in CANTS_MM:
        out["cant"][cant] = amplitude(model, seed_route(cant_mm=cant))
    return out


def dynamic_window(model: Model, route: rt.Route | None = None, length: float = 8.0) -> dict[str, WheelLoads]:
    """A short dynamic run with SADs, wheelset 1 passing the SC point (``length`` m of the
    reference point, ending with the wheelset 4 m past it), beside the quasi-static loads at its
    places: at 70 km/h on the coupled model the dynamic loads follow the quasi-static ones."""
    route = rt.load_route(ROUTE) if route is None else route
    sc = key_points(route)["SC"] - 8.16
    dyn = dynamic_loads(model, route, sc + 4.0 - length, sc + 4.0)
    qs = quasi_static_loads(model, route, dyn.s[::10], z0=None)
    return {"dynamic": dyn, "quasi_static": qs}


def load_study_model(variant: str = VARIANT) -> Model:
    return load_model(VEHICLE, variant)
