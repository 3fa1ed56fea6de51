"""Quasi-static curving: the whole vehicle's nonlinear equilibrium on a curve, and along a route.

A curved-track model (``track = "curved"``) in a steady state on its track frames: every
coordinate speed zero, the track frames moving at V along the route and turning with it (the
centripetal and gravity loads in each frame come from the derivation), solved by Newton with the
exact Jacobian.  Along a transition the same is done at a sequence of positions, each started
from the previous solution (continuation): the quasi-static analysis of seed 003 section 2,
which leaves out only the inertia of the motion relative to the track frames.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from modelgen.flextrack import POSITION_INPUT
from modelgen.model import Model

from . import route as rt
from .equilibrium import Equilibrium, EquilibriumError, newton_equilibrium


@dataclass
class RouteEquilibria:
    """Equilibria at the arc lengths ``s`` (m) of the vehicle reference point."""

    s: np.ndarray
    equilibria: list[Equilibrium]

    def displacement(self, dof: str) -> np.ndarray:
        return np.array([e.displacements[dof] for e in self.equilibria])

    def output(self, name: str) -> np.ndarray:
        return np.array([e.outputs[name] for e in self.equilibria])


def curve_equilibrium(model: Model, route: rt.Route, s: float, p=None, r=None, z0=None,
                      steps: int = 4) -> Equilibrium:
    """The equilibrium with the vehicle reference point at arc length s of the route.

    Without a start z0 the track inputs are switched on in ``steps`` stages (a homotopy from
    straight track), each stage's Newton started from the last: robust for sharp curves, where
    the straight-track state is far from the curving one.  A stage Newton cannot take is halved,
    down to 1/16 of the ``steps`` stages.  On a laterally flexible track the vehicle stays at its
    place on the ring while the curve comes on (moving it along with the curve, as on the other
    tracks, fails there even in 64 stages: the rails' lateral deflection stays behind)."""
    p = model.p() if p is None else np.asarray(p, float)
    base = model.r() if r is None else np.asarray(r, float)
    target = route.inputs(model, s, base)
    if z0 is not None:
        return newton_equilibrium(model, p, target, q0=z0)
    block = model.flexible_track
    if block is not None and block.lateral:
        i = model.load_names.index(POSITION_INPUT)
        base = base.copy()
        base[i] = target[i]
    eq, done, step = None, 0.0, 1.0 / steps
    while done < 1.0:
        to = min(1.0, done + step)
        try:
            eq = newton_equilibrium(model, p, base + (target - base) * to, q0=None if eq is None else eq.q)
        except EquilibriumError:
            if step < 1.0 / (16 * steps):
                raise
            step /= 2
            continue
        done = to
    return eq


def carried(model: Model, z, ds: float, p=None) -> np.ndarray:
    """A continuation start: the unknowns ``z`` of an equilibrium with, on a flexible track, the
    rails' deformation carried ds (m) along with the vehicle (:meth:`modelgen.flextrack.FlexibleTrack.translated`);
    on rigid rails z itself.  Without it the wheels of a vehicle moved on by ds would start off
    the deflection bowls they left behind, millimetres from the rail heads' places."""
    z = np.array(z, float)
    block = model.flexible_track
    if block is None or ds == 0:
        return z
    idx = [model.static_names.index(n) for n in block.dof_names]
    p = model.p() if p is None else np.asarray(p, float)
    spacing = float(p[model.param_names.index("track.sleeper.spacing")])
    z[idx] = block.translated(z[idx], ds, spacing)
    return z


def continued(model: Model, route: rt.Route, s_from: float, z_from, s_to: float, p=None, r=None,
              halvings: int | None = None) -> Equilibrium:
    """The equilibrium at ``s_to`` by Newton from the one at ``s_from`` (unknowns ``z_from``).

    On a laterally flexible track Newton starts from the carried equilibrium (:func:`carried`:
    the rails' deformation moved along with the vehicle), and a step it cannot take is halved,
    up to ``halvings`` (default 3) times: from the equilibrium itself it fails within 2 m, the
    rail heads' lateral deflection (2-3 mm under the flange forces) left behind the wheels.
    Elsewhere it starts from the equilibrium itself with no halving (default 0): on the vertical
    track that needs fewer iterations than the carried start (measured on seed 003's curve: 8-15
    against 12-30), and a failure is for :func:`along_route` to start afresh."""
    block = model.flexible_track
    lateral = block is not None and block.lateral
    halvings = (3 if lateral else 0) if halvings is None else halvings
    start = carried(model, z_from, s_to - s_from, p) if lateral else np.array(z_from, float)
    try:
        return curve_equilibrium(model, route, s_to, p, r, z0=start)
    except EquilibriumError:
        if halvings == 0:
            raise
    mid = 0.5 * (s_from + s_to)
    half = continued(model, route, s_from, z_from, mid, p, r, halvings - 1)
    return continued(model, route, mid, half.q, s_to, p, r, halvings - 1)


def along_route(model: Model, route: rt.Route, s_values, p=None, r=None, z0=None) -> RouteEquilibria:
    """Equilibria at each arc length, by continuation from one to the next (:func:`continued`:
    on a laterally flexible track with the rails' deformation carried along, halving a step
    Newton cannot take).  The first from ``z0`` (an equilibrium's unknowns at that arc length) if
    given, else by the homotopy from straight track, and so is any point the continuation cannot
    reach."""
    s_values = np.asarray(s_values, float)
    out, z = [], None
    for i, s in enumerate(s_values):
        eq = None
        try:
            if i == 0 and z0 is not None:
                eq = curve_equilibrium(model, route, s, p, r, z0=z0)
            elif z is not None:
                eq = continued(model, route, float(s_values[i - 1]), z, float(s), p, r)
        except EquilibriumError:
            eq = None
        if eq is None:
            eq = curve_equilibrium(model, route, s, p, r)  # afresh by the homotopy
        out.append(eq)
        z = eq.q
    return RouteEquilibria(s_values, out)


def steady_curving(model: Model, radius: float, cant_mm: float = 0.0, hand: str = "left", p=None,
                   r=None) -> Equilibrium:
    """Equilibrium on a circular curve of the given radius and cant (mm), all bodies on the arc."""
    route = rt.steady_curve(radius, cant_mm, hand)
    return curve_equilibrium(model, route, 5000.0, p, r)
