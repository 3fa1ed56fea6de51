"""A flexible ballasted track under the vehicle: modal rails on discrete sleepers and ballast.

The model is Zhai's vertical ballasted-track model (Zhai, Wang and Cai 2009, "Fundamentals of
vehicle-track coupled dynamics", Vehicle System Dynamics 47(11); the track of seed 003 section 3,
Fig. 7, with its Table 3 values, ``modelgen/tracks/ballasted_zhai.toml``):

* each rail an Euler-Bernoulli beam in vertical bending (mass per length m, bending stiffness
  EI), its deflection a sum of waves (modal superposition);
* a rigid sleeper per bay with vertical and roll motion, the rails on it through rail pads
  (fastener stiffness and damping per rail seat) at +-d from the track centre;
* one ballast mass under each rail seat on the ballast spring, the subgrade spring beneath it,
  and shear springs and dampers between neighbouring ballast masses along the track.

**Why a ring.**  Zhai takes a finite rail length, simply supported at its ends, long enough for
the vehicle's run.  Here the rail is a ring of ``bays`` sleeper bays (length L = bays x spacing)
that the vehicle runs round: the same beam on the same discrete supports, with periodic instead
of pinned ends, so its modes are the ring's waves 1, cos(k 2 pi x/L), sin(k 2 pi x/L) for
k = 1 ... ``waves``, and any route length runs on a fixed number of track DOFs.  It stands for an
endless track as long as what the last axle leaves behind has died out before the first axle
reaches it: the deflection under a wheel decays as exp(-beta x) with beta = (k/(4 EI))^(1/4)
= 1.4 /m for Table 3's supports (k ~ 1e8 N/m^2 per rail), so 7.7 m of free rail behind
loco6's 16.3 m wheelbase (the 24 m ring of the built-in track) leaves exp(-11) of it.  Waves up
to one bay long (``waves`` = ``bays``) resolve the rail between sleepers: the pinned-pinned wave
(two bays) is the ring's mode k = bays/2.  The ring is not a moving frame: the sleepers stay in
place and the wheels roll over them, so the sleeper-passing excitation is in the model.

**Coupling.**  The vertical displacement of each rail under each wheel, w(x_w) = phi(x_w) a with
x_w the wheel's place on the ring (``track.s`` + the wheelset's x), is added to the wheel's rail
input ``track.<wheelset>.rail_<side>_z`` (irregularities stay inputs, as on rigid rails), so it
enters the Hertz gap; its rate is phi a' + V phi' a (the wheel moves along the deflected rail).
The rail takes the wheel load Q (the vertical contact force on the wheel, reversed) at x_w.  The
track's self-weight is not in the equations: the nominal geometry is the track under its own weight.

**Lateral and torsional rail motion** (``lateral = true`` in the track spec's ``[track]``; without
it the rails are laterally rigid and lateral irregularities act as on rigid rails).  Zhai's rail
also bends laterally and twists, and his sleeper moves laterally (Zhai, Wang and Cai 2009,
section 2.2; seed 003 section 3).  With the option, per rail:

* lateral bending waves v(x) = phi(x) c (bending stiffness EI_z about the vertical axis, the same
  mass per length m) and torsion waves theta(x) = phi(x) e (torsional stiffness GJ, the rail's
  polar mass moment of inertia per length rho I_0; St Venant torsion, warping left out), on the
  same ring waves as the vertical ones; theta is the rail's roll about the track's x axis
  (right-handed, as the sleeper's roll), v and theta of its shear centre;
* per rail seat a lateral fastener (k_ph, c_ph) between the rail's shear centre and the sleeper,
  and a roll fastener (k_pt, c_pt, N m/rad) between the rail's roll and the sleeper's roll;
* per sleeper a lateral DOF y_s on the ballast's lateral spring and damper (k_bh, c_bh, for the
  whole sleeper).

The rail head's lateral displacement at the wheel, u = v(x_w) - h theta(x_w) (h the contact
point's height above the shear centre: a roll theta > 0 moves the head to the right), is added to
the wheel's rail input ``track.<wheelset>.rail_<side>_y`` (its rate phi (c' - h e') + V phi'
(c - h e) to ``rail_<side>_y_rate``), and the rail takes the wheel's lateral contact force Y (the
output ``<wheelset>.<side>.Y``, reversed) at the head: -Y on v and the torque h Y on theta.  The
creepages are measured against the rail material's velocity at the contact point (the inputs
``rail_<side>_y_velocity`` and ``rail_<side>_z_velocity``, which only lateral tracks have; the
compiler adds phi (c' - h e') and phi a' to them, irregularities leave them 0): a rail that
vibrates under the wheel is not a rail at rest, and without it the creep forces would push the
rail by the wheel's own slip, not by the slip between them (no longer a dissipation).

Left out, and why: the rail's roll does not tilt the contact (its effect on the contact angle and
the rolling radius): the contact geometry stays that of the rail profile at its nominal
inclination, shifted by u; with it the profile tables would need the rail roll as a second
argument.  The vertical load's torque on the rail about its shear centre (Q times the contact
point's lateral offset from the rail's centre line) and, its work-conjugate, the head's vertical
motion by the roll are left out together, so the coupling stays conservative.  The lateral
fastener acts at the shear centre (the rail foot is some 50 mm below it: its roll-lateral
coupling through the foot is left out, so lateral bending and torsion meet only at the wheel and,
through the sleeper's roll, the vertical track).  The sleeper's lateral motion does not roll it
(the rail seats taken at its centre's height).

Units: rail wave amplitudes in m (a0 is the rail's mean lift), sleeper z in m and roll in rad,
ballast z in m; lateral rail waves and sleeper y in m, torsion waves in rad.  The equations are
built directly in CasADi SX (they are linear with constant coefficients; sympy's Kane is not
needed for them).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

SIDES = (("left", 1), ("right", -1))
#: the input carrying the vehicle reference's arc length along the ring (m)
POSITION_INPUT = "track.s"
_P = {k: f"track.{v}" for k, v in {
    "m": "rail.mass", "EI": "rail.bending_stiffness", "ls": "sleeper.spacing", "d": "sleeper.rail_seat",
    "Ms": "sleeper.mass", "Js": "sleeper.roll_inertia", "Mb": "ballast.mass",
    "kp": "fastener.stiffness", "cp": "fastener.damping", "kb": "ballast.stiffness", "cb": "ballast.damping",
    "kw": "ballast.shear_stiffness", "cw": "ballast.shear_damping", "kf": "subgrade.stiffness",
    "cf": "subgrade.damping"}.items()}
#: the parameters of the lateral and torsional motion (``lateral = true``)
_P_LATERAL = {k: f"track.{v}" for k, v in {
    "EIz": "rail.lateral_bending_stiffness", "GJ": "rail.torsional_stiffness", "rI0": "rail.roll_inertia",
    "h": "rail.head_height", "kph": "fastener.lateral_stiffness", "cph": "fastener.lateral_damping",
    "kpt": "fastener.roll_stiffness", "cpt": "fastener.roll_damping", "kbh": "ballast.lateral_stiffness",
    "cbh": "ballast.lateral_damping"}.items()}


@dataclass
class FlexibleTrack:
    """The track block of a derivation: its DOF names and its equations (see the module)."""

    bays: int
    waves: int
    #: (wheelset name, its x parameter name) of each wheelset on the track
    wheelsets: list[tuple[str, str]]
    #: the rails bend laterally and twist, the sleepers move laterally (see the module)
    lateral: bool = False

    @property
    def n_rail(self) -> int:
        return 2 * self.waves + 1

    @property
    def dof_names(self) -> list[str]:
        names = []
        for side, _ in SIDES:
            names += [f"track.rail_{side}.a0"] + [f"track.rail_{side}.a{k}" for k in range(1, self.waves + 1)] \
                + [f"track.rail_{side}.b{k}" for k in range(1, self.waves + 1)]
        for j in range(self.bays):
            names += [f"track.sleeper{j}.z", f"track.sleeper{j}.roll"]
        for j in range(self.bays):
            names += [f"track.ballast{j}_left.z", f"track.ballast{j}_right.z"]
        if self.lateral:  # after the vertical ones, so a vertical track's DOFs keep their places
            waves = ["a0"] + [f"a{k}" for k in range(1, self.waves + 1)] + [f"b{k}" for k in range(1, self.waves + 1)]
            for side, _ in SIDES:
                names += [f"track.rail_{side}_y.{w}" for w in waves] + [f"track.rail_{side}_roll.{w}" for w in waves]
            names += [f"track.sleeper{j}.y" for j in range(self.bays)]
        return names

    @property
    def n_vertical(self) -> int:
        """Number of DOFs of the vertical track (the first ones)."""
        return 2 * self.n_rail + 4 * self.bays

    @property
    def n_dof(self) -> int:
        return self.n_vertical + ((4 * self.n_rail + self.bays) if self.lateral else 0)

    def sleeper_shapes(self) -> np.ndarray:
        """phi at the sleepers (bays x rail waves): x_j = j spacing, so k 2 pi x_j / L = 2 pi k j / bays."""
        j = np.arange(self.bays)[:, None]
        k = np.arange(1, self.waves + 1)[None, :]
        th = 2 * np.pi * k * j / self.bays
        return np.hstack([np.ones((self.bays, 1)), np.cos(th), np.sin(th)])

    def shape(self, x, L):
        """(phi(x), phi'(x)) of the rail waves at x (m) on a ring of length L, as CasADi column
        vectors (cos and sin of k theta by the angle-addition recurrence: two trig calls)."""
        th = 2 * math.pi * x / L
        c1, s1 = ca.cos(th), ca.sin(th)
        cs, ss = [c1], [s1]
        for _ in range(1, self.waves):
            c, s = cs[-1], ss[-1]
            cs.append(c * c1 - s * s1)
            ss.append(s * c1 + c * s1)
        kap = [2 * math.pi * k / L for k in range(1, self.waves + 1)]
        phi = ca.vertcat(1, *cs, *ss)
        dphi = ca.vertcat(0, *[-kk * s for kk, s in zip(kap, ss)], *[kk * c for kk, c in zip(kap, cs)])
        return phi, dphi

    def split(self, v):
        """(rail_left, rail_right, sleeper z, sleeper roll, ballast left, ballast right) of a
        track vector (coordinates or speeds)."""
        nr, n = self.n_rail, self.bays
        sl = v[2 * nr:2 * nr + 2 * n]
        bl = v[2 * nr + 2 * n:2 * nr + 4 * n]
        return v[:nr], v[nr:2 * nr], sl[0::2], sl[1::2], bl[0::2], bl[1::2]

    def split_lateral(self, v):
        """(lateral left, roll left, lateral right, roll right, sleeper y) of a lateral track's
        vector (coordinates or speeds)."""
        nr, o = self.n_rail, self.n_vertical
        return v[o:o + nr], v[o + nr:o + 2 * nr], v[o + 2 * nr:o + 3 * nr], v[o + 3 * nr:o + 4 * nr], v[o + 4 * nr:]

    def equations(self, q, u, par, wheel_loads):
        """(diagonal of the mass matrix, generalised forces) of the track DOFs, SX.

        ``par(name)`` gives a parameter; ``wheel_loads`` lists (x on the ring, side +1/-1, Q[, Y])
        of every wheel: Q the rail's vertical force on the wheel (N, up +), so the rail takes -Q;
        on a lateral track Y the rail's lateral force on the wheel (N, to the left +), so the rail
        head takes -Y."""
        P = {k: par(v) for k, v in _P.items()}
        n, K = self.bays, self.waves
        L = n * P["ls"]
        kap4 = [(2 * math.pi * k / L) ** 4 for k in range(1, K + 1)]
        m_rail = ca.vertcat(P["m"] * L, *([P["m"] * L / 2] * (2 * K)))
        k_rail = ca.vertcat(0, *[P["EI"] * c * L / 2 for c in kap4 + kap4])
        phi = self.sleeper_shapes()
        Phi = ca.DM(phi)
        G = phi.T @ phi
        G[np.abs(G) < 1e-9 * self.bays] = 0.0
        G = ca.DM(ca.Sparsity.triplet(*G.shape, *[list(v) for v in np.nonzero(G)]), G[np.nonzero(G)])
        rl, rr, zs, th, zbl, zbr = self.split(q)
        vrl, vrr, vzs, vth, vbl, vbr = self.split(u)
        f_rails, f_z, f_th, f_b = [], 0, 0, []
        for (side, sign), a, va, zb, vb in zip(SIDES, (rl, rr), (vrl, vrr), (zbl, zbr), (vbl, vbr)):
            w, vw = ca.mtimes(Phi, a), ca.mtimes(Phi, va)
            seat, vseat = zs + sign * P["d"] * th, vzs + sign * P["d"] * vth
            pad = P["kp"] * (w - seat) + P["cp"] * (vw - vseat)  # pulls the rail down, the seat up
            bal = P["kb"] * (seat - zb) + P["cb"] * (vseat - vb)  # pulls the seat down, the ballast up
            # Phi^T pad with Phi^T Phi taken numerically: the waves meet on the sleepers only
            # where they alias (k' = k or bays - k), so the rail-rail coupling stays sparse
            f_rail = -k_rail * a - P["kp"] * (ca.mtimes(G, a) - ca.mtimes(Phi.T, seat)) \
                - P["cp"] * (ca.mtimes(G, va) - ca.mtimes(Phi.T, vseat))
            for x, s, Q, *_ in wheel_loads:
                if s == sign:
                    f_rail -= self.shape(x, L)[0] * Q
            f_rails.append(f_rail)
            f_z += pad - bal
            f_th += sign * P["d"] * (pad - bal)
            shear = P["kw"] * (2 * zb - _roll(zb, 1) - _roll(zb, -1)) + P["cw"] * (2 * vb - _roll(vb, 1) - _roll(vb, -1))
            f_b.append(bal - P["kf"] * zb - P["cf"] * vb - shear)
        if self.lateral:  # the roll fasteners' moments on the sleepers join the rail pads'
            m_lat, f_lat, f_roll = self._lateral_equations(q, u, par, wheel_loads, Phi, G, th, vth)
            f_th += f_roll
        mass = ca.vertcat(m_rail, m_rail, _interleave(ca.repmat(P["Ms"], n, 1), ca.repmat(P["Js"], n, 1)),
                          _interleave(ca.repmat(P["Mb"], n, 1), ca.repmat(P["Mb"], n, 1)))
        force = ca.vertcat(f_rails[0], f_rails[1], _interleave(f_z, f_th), _interleave(f_b[0], f_b[1]))
        if not self.lateral:
            return mass, force
        return ca.vertcat(mass, m_lat), ca.vertcat(force, f_lat)

    def _lateral_equations(self, q, u, par, wheel_loads, Phi, G, th, vth):
        """(mass diagonal, forces) of the lateral DOFs and the roll fasteners' moments on the
        sleepers (see the module): per rail M c'' = -K_z c - k_ph Phi^T (Phi c - y_s) - ... - phi Y,
        rho I_0 e'' = -K_t e - k_pt Phi^T (Phi e - roll_s) - ... + h phi Y."""
        P = {k: par(v) for k, v in (_P | _P_LATERAL).items()}
        n, K = self.bays, self.waves
        L = n * P["ls"]
        kap = [2 * math.pi * k / L for k in range(1, K + 1)]
        half = [L / 2] * (2 * K)
        m_v = ca.vertcat(P["m"] * L, *[P["m"] * c for c in half])
        m_t = ca.vertcat(P["rI0"] * L, *[P["rI0"] * c for c in half])
        k_v = ca.vertcat(0, *[P["EIz"] * c**4 * L / 2 for c in kap + kap])
        k_t = ca.vertcat(0, *[P["GJ"] * c**2 * L / 2 for c in kap + kap])
        cl, el, cr, er, ys = self.split_lateral(q)
        vcl, vel, vcr, ver, vys = self.split_lateral(u)
        f_out, f_ys, f_roll = [], -P["kbh"] * ys - P["cbh"] * vys, 0
        for (side, sign), c, e, vc, ve in zip(SIDES, (cl, cr), (el, er), (vcl, vcr), (vel, ver)):
            lat = P["kph"] * (ca.mtimes(Phi, c) - ys) + P["cph"] * (ca.mtimes(Phi, vc) - vys)  # on the sleeper
            tor = P["kpt"] * (ca.mtimes(Phi, e) - th) + P["cpt"] * (ca.mtimes(Phi, ve) - vth)  # on its roll
            f_c = -k_v * c - P["kph"] * (ca.mtimes(G, c) - ca.mtimes(Phi.T, ys)) \
                - P["cph"] * (ca.mtimes(G, vc) - ca.mtimes(Phi.T, vys))
            f_e = -k_t * e - P["kpt"] * (ca.mtimes(G, e) - ca.mtimes(Phi.T, th)) \
                - P["cpt"] * (ca.mtimes(G, ve) - ca.mtimes(Phi.T, vth))
            for x, s, _, *Y in wheel_loads:
                if s == sign and Y:
                    phi = self.shape(x, L)[0]
                    f_c -= phi * Y[0]
                    f_e += P["h"] * phi * Y[0]
            f_out += [f_c, f_e]
            f_ys += lat
            f_roll += tor
        mass = ca.vertcat(m_v, m_t, m_v, m_t, ca.repmat(P["Ms"], n, 1))
        return mass, ca.vertcat(*f_out, f_ys), f_roll

    def rail_at(self, x, side: int, q, u, par, V):
        """(w, dw/dt) of one rail (side +1 left) at the point x that moves along the ring at V:
        w = phi(x) a, dw/dt = phi(x) a' + V phi'(x) a."""
        L = self.bays * par(_P["ls"])
        phi, dphi = self.shape(x, L)
        rl, rr, *_ = self.split(q)
        vrl, vrr, *_ = self.split(u)
        a, va = (rl, vrl) if side == 1 else (rr, vrr)
        return ca.dot(phi, a), ca.dot(phi, va) + V * ca.dot(dphi, a)

    def rail_material_velocity_z(self, x, side: int, u, par):
        """The vertical velocity of the rail material at x (side +1 left): phi(x) a'."""
        phi, _ = self.shape(x, self.bays * par(_P["ls"]))
        vrl, vrr, *_ = self.split(u)
        return ca.dot(phi, vrl if side == 1 else vrr)

    def head_at(self, x, side: int, q, u, par, V):
        """(u, du/dt, material velocity) of one rail head's lateral displacement (side +1 left) at
        the point x that moves along the ring at V: u = phi(x) (c - h e), du/dt = phi(x) (c' - h e')
        + V phi'(x) (c - h e), the material's velocity phi(x) (c' - h e')."""
        L = self.bays * par(_P["ls"])
        h = par(_P_LATERAL["h"])
        phi, dphi = self.shape(x, L)
        cl, el, cr, er, _ = self.split_lateral(q)
        vcl, vel, vcr, ver, _ = self.split_lateral(u)
        c, e, vc, ve = (cl, el, vcl, vel) if side == 1 else (cr, er, vcr, ver)
        head, vhead = c - h * e, vc - h * ve
        material = ca.dot(phi, vhead)
        return ca.dot(phi, head), material + V * ca.dot(dphi, head), material

    def matrices(self, values: dict[str, float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, K) of the track alone (no wheels), numeric, from :meth:`equations` with the
        parameter values ``values`` (by name): M a'' + C a' + K a = 0."""
        n = self.n_dof
        q, u = ca.SX.sym("q", n), ca.SX.sym("u", n)
        mass, force = self.equations(q, u, lambda name: values[name], [])
        # the forces are linear in q and u: their columns are the forces at unit q and u (n
        # evaluations of the function, far quicker than the symbolic Jacobian of the large sums)
        F = ca.Function("f", [q, u], [mass, force])
        m, f0 = F(np.zeros(n), np.zeros(n))
        Fm = F.map(n)
        _, Kq = Fm(np.eye(n), np.zeros((n, n)))
        _, Cu = Fm(np.zeros((n, n)), np.eye(n))
        f0 = np.array(f0)
        return np.diag(np.array(m).ravel()), -(np.array(Cu) - f0), -(np.array(Kq) - f0)

    def translated(self, q, ds: float, spacing: float) -> np.ndarray:
        """The track's coordinates (or speeds) ``q`` (its DOFs in :attr:`dof_names` order) with
        the deformation carried ds (m) along the ring: w_new(x) = w(x - ds).  Exact for the rail
        waves (each cos/sin pair turns by k 2 pi ds / L); the sleepers' and ballast masses'
        values are interpolated linearly round the ring at x - ds (exact for whole bays).  A start
        for the equilibrium of a vehicle that has moved on by ds, whose rails' deflection would
        else stay behind it."""
        q = np.array(q, float)
        out = q.copy()
        L = self.bays * spacing
        th = 2 * np.pi * np.arange(1, self.waves + 1) * ds / L
        c, s = np.cos(th), np.sin(th)
        nr, w = self.n_rail, self.waves
        starts = [0, nr] + ([self.n_vertical + k * nr for k in range(4)] if self.lateral else [])
        for o in starts:  # a0, a1..aK (cos), b1..bK (sin)
            a, b = q[o + 1:o + 1 + w], q[o + 1 + w:o + 1 + 2 * w]
            out[o + 1:o + 1 + w] = a * c - b * s
            out[o + 1 + w:o + 1 + 2 * w] = a * s + b * c
        n = self.bays
        whole, frac = divmod(ds / spacing, 1.0)
        whole = int(whole)

        def carry(block):  # block (bays, k): values at x_j - ds, linear between the sleepers
            return (1.0 - frac) * np.roll(block, whole, axis=0) + frac * np.roll(block, whole + 1, axis=0)

        for o, per in ((2 * nr, 2), (2 * nr + 2 * n, 2)):  # (z, roll) per sleeper, (left, right) per ballast
            out[o:o + per * n] = carry(q[o:o + per * n].reshape(n, per)).ravel()
        if self.lateral:
            o = self.n_vertical + 4 * nr
            out[o:o + n] = carry(q[o:o + n].reshape(n, 1)).ravel()
        return out

    def point_shape(self, x: float, spacing: float, kind: str = "z") -> np.ndarray:
        """phi(x) of the left rail as a row over the track DOFs (the right rail's entries zero):
        the rail's displacement at x is this row times the track coordinates.  ``kind``: "z"
        vertical, "y" lateral (shear centre), "roll" torsion (a lateral track's)."""
        L = self.bays * spacing
        row = np.zeros(self.n_dof)
        phi, _ = self.shape(ca.DM(x), L)
        start = {"z": 0, "y": self.n_vertical, "roll": self.n_vertical + self.n_rail}[kind]
        if kind != "z" and not self.lateral:
            raise ValueError(f"a vertical track has no {kind} motion")
        row[start:start + self.n_rail] = np.array(ca.DM(phi)).ravel()
        return row


def of_model(model) -> FlexibleTrack | None:
    """The track block of a model whose variant runs on a flexible track (None on rigid rails),
    as the derivation built it (its DOFs are the model's ``track.*`` ones)."""
    track = model.spec.track_spec(model.variant)
    if track is None:
        return None
    on = [(w.name, w.position[0]) for w in model.spec.wheelsets
          if f"track.{w.name}.rail_left_z" in model.load_names]
    return FlexibleTrack(track.bays, track.waves, on, track.lateral)


def _roll(v, shift: int):
    """v shifted round the ring by ``shift`` places (v[j - shift])."""
    n = v.shape[0]
    idx = [(j - shift) % n for j in range(n)]
    return v[idx]


def _interleave(a, b):
    """[a0, b0, a1, b1, ...] of two column vectors."""
    return ca.reshape(ca.horzcat(a, b).T, -1, 1)
