"""The runtime model: a vehicle variant's CasADi functions with the names and values around them.

``load_model`` finds the artifact whenever the structural hash matches (a value edit never
derives again) or has :mod:`modelgen.store` derive it; where artifacts live and how they are
checked is the store's job, the preloads by static balance :mod:`modelgen.preload`'s.
"""
from __future__ import annotations

import functools

from pathlib import Path

import numpy as np

from . import preload
from . import spec as specmod
from . import store
from .store import coordinate_unit


class Model:
    """CasADi functions of one vehicle variant plus the names and default values around them.

    ``folder`` is the artifact folder the functions came from (None: built in memory)."""

    def __init__(self, vspec: specmod.VehicleSpec, variant: str, functions: dict, meta: dict, folder: Path | None):
        self.spec, self.variant, self.functions, self.meta, self.folder = vspec, variant, functions, meta, folder
        self.dof_names: list[str] = meta["dof_names"]
        self.param_names: list[str] = [p["name"] for p in meta["params"]]
        self.load_names: list[str] = meta["load_names"]
        self.output_names: list[str] = meta["output_names"]
        self.nq = len(self.dof_names)
        #: speed-only DOFs after the coordinates' speeds: wheelset spins, then the vehicle speed
        self.speed_names: list[str] = meta.get("speed_names", [])
        self.nu = self.nq + len(self.speed_names)
        #: unknowns of a steady state (statics): the coordinates and the spin rates
        self.static_names: list[str] = self.dof_names + [n for n in self.speed_names if n != "vehicle.speed"]
        self.nz = len(self.static_names)
        self._balance_cache: dict = {}

    def __repr__(self):
        return f"<Model {self.spec.name}/{self.variant}: {self.nq} DOF, {len(self.param_names)} parameters>"

    @functools.cached_property
    def flexible_track(self):
        """The track block (:class:`modelgen.flextrack.FlexibleTrack`) of a variant on a flexible
        track, None on rigid rails: read from the track spec once per model."""
        from .flextrack import of_model

        return of_model(self)

    @property
    def structural_hash(self) -> str:
        """The hash the artifact is keyed by (spec structure + derivation salt)."""
        return self.meta["structural_hash"]

    # -- parameters --------------------------------------------------------------------------
    def with_values(self, overrides: dict[str, float]) -> "Model":
        """The same functions with other parameter values (no derivation)."""
        return Model(self.spec.with_values(overrides), self.variant, self.functions, self.meta, self.folder)

    def param(self, name: str) -> float:
        return self.spec.params[name].value

    def p(self, **overrides) -> np.ndarray:
        """Parameter vector; keyword overrides use '__' for '.' (``speed=30``).

        Preloads marked ``balance`` in the spec (and not overridden) are set by
        :meth:`balance_preloads`, so the nominal geometry is the static equilibrium."""
        vals = {n: self.spec.params[n].value for n in self.param_names}
        for k, v in overrides.items():
            name = k.replace("__", ".")
            if name not in vals:
                raise KeyError(f"unknown parameter '{name}'")
            if reason := self.spec.structural_value(name, v):  # its table was built at the spec's value
                raise specmod.SpecError(self.spec.file, name, reason)
            vals[name] = float(v)
        vec = np.array([vals[n] for n in self.param_names])
        free = [e for e in self.spec.elements if e.balanced and e.preload not in {k.replace("__", ".") for k in overrides}
                and self.spec.params[e.preload].source == specmod.BALANCE_SOURCE]
        return self.balance_preloads(vec, free) if free else vec

    def balance_preloads(self, p: np.ndarray, elements) -> np.ndarray:
        """``p`` with the preloads of ``elements`` set by static balance (:func:`modelgen.preload.balance`),
        memoised per parameter vector."""
        key = (tuple(p), tuple(e.name for e in elements))
        if key not in self._balance_cache:
            self._balance_cache[key] = preload.balance(self, p, elements)
        return self._balance_cache[key].copy()

    def r(self, loads: dict[str, float] | None = None) -> np.ndarray:
        vec = np.zeros(len(self.load_names))
        for k, v in (loads or {}).items():
            vec[self.load_names.index(k)] = v
        return vec

    def dof_unit(self, dof: str) -> str:
        return coordinate_unit(dof)

    def nominal(self, p) -> np.ndarray:
        """The steady-state unknowns z = [q; spins] of the nominal rolling state: every body at
        its nominal place, every spinning wheelset at V/r0."""
        z = np.zeros(self.nz)
        V = p[self.param_names.index(self.spec.speed)]
        for i, name in enumerate(self.static_names[self.nq:], self.nq):
            ws = self.spec.bodies[name.rsplit(".", 1)[0]]
            z[i] = V / p[self.param_names.index(ws.rolling_radius)]
        return z

    def state(self, z, p) -> np.ndarray:
        """The state x = [q; u] of a steady state z = [q; spins]: coordinate speeds zero, the
        vehicle speed (if a state) at the parameter."""
        z = np.asarray(z, float)
        x = np.concatenate([z[: self.nq], np.zeros(self.nq), z[self.nq:]])
        if "vehicle.speed" in self.speed_names:
            x = np.append(x, p[self.param_names.index(self.spec.speed)])
        return x

    # -- evaluation --------------------------------------------------------------------------
    def statics(self, q, p, r=None):
        f, K = self.functions["statics"](q, p, self.r() if r is None else r)
        return np.array(f).ravel(), _dense(K)

    def state_matrix(self, x, p, r=None) -> np.ndarray:
        return np.array(self.functions["ode_jac"](x, p, self.r() if r is None else r))

    def outputs(self, x, p, r=None) -> dict[str, float]:
        y = np.array(self.functions["outputs"](x, p, self.r() if r is None else r)).ravel()
        return dict(zip(self.output_names, y))


def load_model(vehicle: str | specmod.VehicleSpec, variant: str | None = None,
               overrides: dict[str, float] | None = None, folder: Path | None = None,
               params: str | None = None) -> Model:
    """Load (or generate) a vehicle's model.  ``vehicle`` is a built-in name, a spec path or a
    spec; ``folder`` pins the artifact folder (default: the store decides, :func:`modelgen.store.locate`);
    ``params`` names a parameter set (:mod:`modelgen.paramsets`, built-in name or file) whose values
    replace the spec's before ``overrides``."""
    vspec = vehicle if isinstance(vehicle, specmod.VehicleSpec) else specmod.load(vehicle)
    variant = vspec.variant(variant).name
    vspec = vspec.resolved(variant)  # the variant's contact choices, if it has its own
    if params:
        from . import paramsets

        vspec = paramsets.apply(vspec, params)
    if overrides:
        vspec = vspec.with_values(overrides)
    funcs, meta, where = store.obtain(vspec, variant, folder)
    return Model(vspec, variant, funcs, meta, where)


def _dense(M) -> np.ndarray:
    """A sparse CasADi DM as a dense array, from its compressed columns (the same values as
    ``np.array(M)``, about half its time for the coupled track models' 271 x 271 stiffness)."""
    sp = M.sparsity()
    out = np.zeros(M.shape)
    cols = np.repeat(np.arange(M.shape[1]), np.diff(np.asarray(sp.colind())))
    out[np.asarray(sp.row(), dtype=int), cols] = M.nonzeros()
    return out
