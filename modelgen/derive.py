"""Equations of motion of a vehicle spec + variant, by Kane's method (sympy.physics.mechanics).

Nothing here is typed as an equation: bodies get poses in their track frames, force elements
turn attachment-point positions and velocities into forces, the wheel-rail contact turns
contact-point slip into creep forces, and :class:`~sympy.physics.mechanics.KanesMethod`
assembles  M(q, p) u' = f(q, u, p, loads).

Kinematics are exact (full rotations, ZXY yaw-roll-pitch body angles); linearisation happens
later, numerically, on the CasADi Jacobian.  Every number of the spec is a sympy Symbol named
like the spec parameter, so values never enter the derivation.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import sympy as sp
from sympy.core.function import AppliedUndef
from sympy.physics.mechanics import KanesMethod, Point, RigidBody, dynamicsymbols, inertia

from . import brakes, clearance, modal
from . import spec as specmod
from .contact import wheelrail
from .track import TRACK_INPUTS, CurvedTrack, StraightTrack

LOAD_COMPONENTS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")


@dataclass
class Derivation:
    """What the derivation hands to the compiler: symbols in order, and sympy expressions."""

    q: list  # dynamicsymbols
    u: list  # the coordinates' speeds, then the speed-only DOFs (docs/toolchain.md pitfall 14)
    dof_names: list[str]
    params: list[sp.Symbol]
    param_names: list[str]
    loads: list[sp.Symbol]
    load_names: list[str]
    mass_matrix: sp.Matrix
    forcing: sp.Matrix
    outputs: dict[str, sp.Expr]
    timings: dict[str, float] = field(default_factory=dict)
    #: names of the undefined functions (tables) the expressions call, filled at compile time
    placeholders: set[str] = field(default_factory=set)
    #: intermediate symbols -> their definitions, in dependency order (see wheelrail.wheel_contact)
    aux: dict = field(default_factory=dict)
    #: names of the speed-only DOFs after the coordinates' speeds: "wheelset1.spin" (rad/s),
    #: "vehicle.speed" (m/s, last, when the variant makes the speed a state)
    speed_names: list[str] = field(default_factory=list)
    #: the parameter the vehicle-speed state starts from and statics hold it at
    speed_param: str = "speed"
    #: the flexible track under the vehicle (:mod:`modelgen.flextrack`), or None (rigid rails):
    #: its DOFs follow the vehicle's in ``dof_names``; the compiler builds its equations
    flexible_track: object = None


def _safe(name: str) -> str:
    return name.replace(".", "__")


class _Assembler:
    def __init__(self, vspec: specmod.VehicleSpec, variant: specmod.Variant):
        self.spec, self.variant = vspec, variant
        self.param_names = sorted(vspec.params)
        self.sym = {n: sp.Symbol(_safe(n), real=True) for n in self.param_names}
        #: the vehicle speed: a parameter, or a speed-only DOF driven by the longitudinal forces
        self.speed_state = variant.speed == "state"
        #: the variant's flexible track has lateral rail motion (:mod:`modelgen.flextrack`)
        self.lateral_track = bool(variant.flexible_track) and vspec.track_spec(variant.name).lateral
        self.V = dynamicsymbols("u_vehicle_speed") if self.speed_state else self.p(vspec.speed)
        if variant.speed == "prescribed":  # a known function of time: V(t) -> speed, V'(t) -> input
            self.V = dynamicsymbols("vehicle_speed_t")
            self.accel = sp.Symbol("vehicle_acceleration", real=True)
        self.track = CurvedTrack(self.V) if variant.track == "curved" else StraightTrack(self.V)
        self.N = self.track.N
        self.q, self.u, self.dof_names = [], [], []
        self.extra_u, self.speed_names = [], []  # speed-only DOFs (spin, vehicle speed)
        self.bodies: dict[str, dict] = {}
        self.rigid_bodies, self.loads = [], []
        self.load_syms, self.load_names = [], []
        self.outputs: dict[str, sp.Expr] = {}
        self.aux: dict[sp.Symbol, sp.Expr] = {}
        self.wheelset_moments: dict[str, dict[str, sp.Expr]] = {}
        self.flexible: list[str] = []  # bodies with modal coordinates

    def intermediate(self, expr, label: str) -> sp.Symbol:
        """A symbol standing for ``expr`` (converted once by the compiler)."""
        sym = sp.Symbol(f"aux{len(self.aux)}_{label}", real=True)
        self.aux[sym] = sp.sympify(expr)
        return sym

    def p(self, name: str) -> sp.Symbol:
        return self.sym[name]

    def vec(self, names) -> tuple:
        return tuple(self.p(n) for n in names)

    # -- bodies ------------------------------------------------------------------------------
    def add_ground(self):
        tf = self.track.frame_at(self.spec.ground, 0)
        self.bodies[self.spec.ground] = dict(frame=tf.frame, axle_frame=tf.frame, track=tf, cm=tf.origin,
                                             position=(0, 0, 0), coords={})

    def add_body(self, body: specmod.Body):
        x0, y0, z0 = self.vec(body.position)
        tf = self.track.frame_at(body.name, x0)
        active = self.variant.coordinates.get(body.name, ())
        coords = {}
        for c in specmod.COORDINATES:
            if c in active:
                qi = dynamicsymbols(f"{_safe(body.name)}_{c}")
                ui = dynamicsymbols(f"u_{_safe(body.name)}_{c}")
                self.q.append(qi)
                self.u.append(ui)
                self.dof_names.append(f"{body.name}.{c}")
                coords[c] = qi
            else:
                coords[c] = sp.S.Zero
        flex = self.modal_coordinates(body, active)
        T = tf.frame
        is_ws = isinstance(body, specmod.Wheelset)
        if body.hung_on:
            # on the axle through the suspension bearings: the wheelset's axle frame turned by
            # the body's own pitch; its centre rides on the axle at the nominal offset
            host = self.bodies[body.hung_on]
            B = host["axle_frame"].orientnew(f"{_safe(body.name)}_frame", "Axis", (coords["pitch"], host["axle_frame"].y))
            hx, hy, hz = host["position"]
            r = (x0 - hx) * B.x + (y0 - hy) * B.y + (z0 - hz) * B.z
            cm = host["cm"].locatenew(f"{_safe(body.name)}_cm", r)
            cm.set_vel(self.N, host["cm"].vel(self.N) + B.ang_vel_in(self.N).cross(r))
            tf, T = host["track"], host["track"].frame
        else:
            B = T.orientnew(f"{_safe(body.name)}_frame", "Body",
                            (coords["yaw"], coords["roll"], coords["pitch"]), "ZXY")
            # x: a displacement along the track frame relative to the body's nominal place (surge);
            # without it the body moves with the vehicle reference along the track
            cm = tf.origin.locatenew(f"{_safe(body.name)}_cm",
                                     coords["x"] * T.x + (y0 + coords["y"]) * T.y + (z0 + coords["z"]) * T.z)
            cm.set_vel(self.N, cm.pos_from(tf.origin).dt(self.N) + tf.origin.vel(self.N))
        spin_frame = B
        spinning = is_ws and body.name in self.variant.spin
        if is_ws:
            # The wheelset spins about its axle: at the nominal rate V/r0, or at its own spin
            # speed, a DOF without a coordinate.  It is axisymmetric, so its inertia is the same
            # in the non-spinning axle frame B, where the attachment points and contact points
            # are defined; only the angular velocity carries the spin.
            spin_frame = B.orientnew(f"{_safe(body.name)}_spin", "Axis", (0, B.y))
            rate = self.V / self.p(body.rolling_radius)
            if spinning:
                rate = dynamicsymbols(f"u_{_safe(body.name)}_spin")
                self.extra_u.append(rate)
                self.speed_names.append(f"{body.name}.spin")
            spin_frame.set_ang_vel(B, rate * B.y)
        self.bodies[body.name] = dict(frame=B, axle_frame=B, track=tf, cm=cm,
                                      position=(x0, y0, z0), coords=coords, spin=spin_frame)
        if flex is not None:
            self.bodies[body.name]["modal"] = flex
            self.flexible.append(body.name)
        host_moves = bool(body.hung_on and (self.variant.coordinates.get(body.hung_on) or body.hung_on in self.variant.spin))
        if not (active or host_moves or spinning or self.speed_state):
            return  # fixed to its track frame: an end point for force elements, no equations
        Ixx, Iyy, Izz = self.vec(body.inertia)
        Ixy, Iyz, Izx = self.vec(body.products) if body.products else (0, 0, 0)
        rb = RigidBody(_safe(body.name), cm, spin_frame, self.p(body.mass),
                       (inertia(B, Ixx, Iyy, Izz, Ixy, Iyz, Izx), cm))
        self.rigid_bodies.append(rb)
        self.loads.append((cm, -self.p(body.mass) * self.p(self.spec.gravity) * self.N.z))
        # external loads on each moving body: a force at the centre of mass and a moment,
        # components in the body's track frame (inputs 'loads' of the generated functions)
        comps = []
        for c in LOAD_COMPONENTS:
            s = sp.Symbol(f"load_{_safe(body.name)}_{c}", real=True)
            self.load_syms.append(s)
            self.load_names.append(f"{body.name}.{c}")
            comps.append(s)
        self.loads.append((cm, comps[0] * T.x + comps[1] * T.y + comps[2] * T.z))
        self.loads.append((spin_frame, comps[3] * T.x + comps[4] * T.y + comps[5] * T.z))

    def point_on(self, body_name: str, nominal: tuple, label: str, material: bool = False) -> Point:
        """A point fixed in a body's (axle) frame at a nominal vehicle-frame position; with
        ``material`` the point of a wheelset's spinning material there (a tread point).  On a
        flexible body with modal coordinates the point is the interface node there, displaced
        by the body's deformation (:meth:`modal_point`)."""
        b = self.bodies[body_name]
        B, cm = b["axle_frame"], b["cm"]
        x0, y0, z0 = b["position"]
        r = (nominal[0] - x0) * B.x + (nominal[1] - y0) * B.y + (nominal[2] - z0) * B.z
        if "modal" in b:
            point = self.modal_point(body_name, nominal, r, label, material)
            if point is not None:
                return point
        pt = cm.locatenew(label, r)
        omega = b.get("spin", b["frame"]) if material else b["frame"]
        pt.set_vel(self.N, cm.vel(self.N) + omega.ang_vel_in(self.N).cross(r))
        return pt

    # -- flexible bodies (floating frame of reference, modelgen.modal) -------------------------
    def modal_coordinates(self, body: specmod.Body, active) -> dict | None:
        """The modal coordinates of a flexible body whose variant activates its ``modes``:
        eta_k (dimensionless) and their rates, DOFs ``body.mode1`` ... after the rigid ones."""
        flex = getattr(body, "flexible", None)
        if not flex or "modes" not in active or flex["modes"] == 0:
            return None
        is_ws = isinstance(body, specmod.Wheelset)
        where = f"{'wheelsets' if is_ws else 'bodies'}.{body.name}.flexible"
        if body.hung_on:
            raise specmod.SpecError(self.spec.file, where, "an axle-hung body cannot be flexible")
        try:
            data = modal.read(flex["file"]).truncated(flex["modes"])
        except modal.ModalFileError as exc:
            raise specmod.SpecError(self.spec.file, f"{where}.file", str(exc)) from None
        if data.sha256 != flex["sha256"]:
            raise specmod.SpecError(self.spec.file, f"{where}.file", "the modal file changed since the spec was read")
        if is_ws and (data.kind != "attached" or data.axis != "y"):
            raise specmod.SpecError(self.spec.file, f"{where}.file", (
                "a wheelset spins: it can carry only parts' modes that are axisymmetric about its axle "
                f"(kind 'attached', axis 'y'; the file has kind {data.kind!r}, axis {data.axis!r})"))
        eta, rate = [], []
        for k in range(1, data.n_modes + 1):
            qk = dynamicsymbols(f"{_safe(body.name)}_mode{k}")
            uk = dynamicsymbols(f"u_{_safe(body.name)}_mode{k}")
            self.q.append(qk)
            self.u.append(uk)
            self.dof_names.append(f"{body.name}.mode{k}")
            eta.append(qk)
            rate.append(uk)
        return dict(data=data, eta=eta, rate=rate)

    def modal_point(self, body_name: str, nominal: tuple, r, label: str, material: bool = False) -> Point | None:
        """The interface node of a flexible body at ``nominal``: rigid offset r plus the
        deformation u = sum_k Phi_k eta_k (body axes), moving with the exact time derivative
        of its position.  The node is found at the spec's values of the positions (1 mm).  On a
        body with ``attached`` parts' modes a point that is no node is on the rigid body (None).
        A wheelset's ``material`` point there also turns with the spin: its velocity adds
        spin x (r + u), exact for the axisymmetric modes a wheelset carries (the deformation at a
        point fixed in the axle frame is the same whichever material point is there)."""
        b = self.bodies[body_name]
        B, cm, data = b["frame"], b["cm"], b["modal"]["data"]
        values = [float(sp.sympify(c).subs({self.sym[n]: self.spec.params[n].value for n in self.param_names}))
                  for c in (r.dot(B.x), r.dot(B.y), r.dot(B.z))]
        i = data.node_at(values)
        if i < 0 and data.kind == "attached":
            return None
        if i < 0:
            near = data.node_names[int(np.argmin(np.linalg.norm(data.nodes - np.array(values), axis=1)))]
            raise specmod.SpecError(self.spec.file, label, (
                f"no interface node of flexible body '{body_name}' at ({', '.join(f'{v:.4g}' for v in values)}) m "
                f"from its centre of mass (nearest: '{near}'); attach elements at interface nodes"))
        eta = b["modal"]["eta"]
        shape = data.shapes[i]
        u = sum((float(shape[a, k]) * eta[k] * ax for k in range(len(eta)) for a, ax in enumerate((B.x, B.y, B.z))
                 if shape[a, k] != 0.0), sp.S.Zero * B.x)
        rel = r + u
        pt = cm.locatenew(label, rel)
        vel = cm.vel(self.N) + rel.dt(self.N)
        if material and "spin" in b:
            vel += b["spin"].ang_vel_in(B).cross(rel)
        pt.set_vel(self.N, vel)
        return pt

    def modal_inertia(self, u_all, kdd) -> tuple[sp.Matrix, sp.Matrix]:
        """(mass-matrix terms, forcing terms) of every flexible body's elastic motion, added to
        Kane's rigid-body equations.

        The velocity of a material point at x0 (body axes, from the centre of mass) is taken as
        v = v_O + omega x x0 + B Phi(x0) eta' (the deformation's own share omega x Phi eta is
        second order and left out), so the kinetic energy is T = T_rigid + v_O . B S_t eta'
        + omega . B S_r eta' + eta'^T M_ee eta'/2 with the invariants S_t = int rho Phi dV and
        S_r = int rho x0 x Phi dV (:mod:`modelgen.modal`).  Kane's generalised inertia forces of
        that field, F*_r = -int rho a . dv/du_r dV, are, for a rigid speed r,
        -(v_O,r . d/dt(B S_t eta') + omega_r . B S_r eta''), and for a modal speed k
        -(B S_t,k . a_O + B S_r,k . alpha + (M_ee eta'')_k); the modal stiffness and damping
        -K_ee eta - C_ee eta' and the weight -g N.z . B S_t,k act on the modal rows.  On a
        wheelset omega is the spinning material's (its parts' modes are axisymmetric about the
        axle, so S_t and S_r lie along it and are the same in the spinning frame): the spin
        couples with a disc's torsion through S_r, and its rate of change drives it.  Left out
        besides: the centrifugal load of the modes and its counterpart in the moment rows, and
        the modes' gyroscopic coupling (both second order in the body's rotation rate); the two
        left-out pairs do no work together, so the equations keep the energy T + V ([Shabana2005],
        Dynamics of Multibody Systems, 3rd ed. 2005, ch. 5, with the invariants to first order)."""
        n = len(u_all)
        M_add, f_add = sp.zeros(n, n), sp.zeros(n, 1)
        t = dynamicsymbols._t
        acc_syms = [sp.Symbol(f"udot{i}", real=True) for i in range(n)]
        to_acc = {ui.diff(t): a for ui, a in zip(u_all, acc_syms)}
        g = self.p(self.spec.gravity)
        for name in self.flexible:
            b = self.bodies[name]
            B, cm, fl = b["frame"], b["cm"], b["modal"]
            data, eta, rate = fl["data"], fl["eta"], fl["rate"]
            vO = cm.vel(self.N).subs(kdd)
            # the material's angular velocity: a wheelset's includes its spin (its parts' modes
            # are axisymmetric about the axle, so S_t and S_r lie along it in either frame)
            w = b.get("spin", B).ang_vel_in(self.N).subs(kdd)
            aO = vO.dt(self.N).subs(kdd)
            al = w.dt(self.N).subs(kdd)
            St = [sum((float(data.S_t[a, k]) * ax for a, ax in enumerate((B.x, B.y, B.z))), sp.S.Zero * B.x)
                  for k in range(data.n_modes)]
            Sr = [sum((float(data.S_r[a, k]) * ax for a, ax in enumerate((B.x, B.y, B.z))), sp.S.Zero * B.x)
                  for k in range(data.n_modes)]
            etadd = [ui.diff(t) for ui in rate]
            St_rate = sum((St[k] * rate[k] for k in range(data.n_modes)), sp.S.Zero * B.x)
            St_acc = sum((St[k] * etadd[k] for k in range(data.n_modes)), sp.S.Zero * B.x)
            Sr_acc = sum((Sr[k] * etadd[k] for k in range(data.n_modes)), sp.S.Zero * B.x)
            coupled = modal.coupling(data) > modal.COUPLING_TOL  # normal modes: S_t = S_r = 0
            F = [sp.S.Zero] * n
            if coupled:
                trans = St_acc + w.cross(St_rate)
                for r_i, ur in enumerate(u_all):
                    vr, wr = vO.diff(ur, self.N), w.diff(ur, self.N)
                    F[r_i] -= vr.dot(trans) + wr.dot(Sr_acc)
            for k, uk in enumerate(rate):
                r_i = u_all.index(uk)
                val = -sum(float(data.modal_mass[k, j]) * etadd[j] for j in range(data.n_modes))
                val -= sum(float(data.modal_stiffness[k, j]) * eta[j] + float(data.modal_damping[k, j]) * rate[j]
                           for j in range(data.n_modes))
                if coupled:
                    val -= St[k].dot(aO) + Sr[k].dot(al) + g * St[k].dot(self.N.z)
                F[r_i] += val
            for r_i in range(n):
                e = sp.sympify(F[r_i]).xreplace(to_acc)
                if e == 0:
                    continue
                for j, a in enumerate(acc_syms):
                    c = e.diff(a)
                    if c != 0:
                        M_add[r_i, j] -= c
                f_add[r_i] += e.xreplace({a: 0 for a in acc_syms})
        return M_add, f_add

    def moment_about_cm(self, body_name: str, point: Point, force) -> sp.Expr:
        """Yaw (z) moment of a force at a point about a body's centre of mass, in its track frame."""
        b = self.bodies[body_name]
        return point.pos_from(b["cm"]).cross(force).dot(b["track"].frame.z)

    def add_wheelset_moment(self, body_name: str, kind: str, value):
        if body_name in self.wheelset_moments:
            self.wheelset_moments[body_name][kind] += value

    # -- force elements ----------------------------------------------------------------------
    def add_spring_damper(self, e: specmod.ForceElement):
        a, b = e.bodies
        ax, ay, az = self.vec(e.at)
        nominal = (ax, e.y_sign * ay, az)
        pa = self.point_on(a, nominal, f"{_safe(e.name)}_on_{_safe(a)}")
        pb = self.point_on(b, nominal, f"{_safe(e.name)}_on_{_safe(b)}")
        C = self.bodies[b]["frame"]  # directions of k and c: the frame of the second body
        d = pa.pos_from(pb)
        v = pa.vel(self.N) - pb.vel(self.N)
        k, c = self.vec(e.stiffness), self.vec(e.damping)
        axes = (C.x, C.y, C.z)
        if e.clearance:  # free travel: a smooth dead zone in each direction (clearance.py)
            gaps = self.vec(e.clearance)
            di = [d.dot(ax) for ax in axes]
            comps = [-(k[i] * clearance.dead_zone(di[i], gaps[i])
                       + c[i] * clearance.dead_zone_slope(di[i], gaps[i]) * v.dot(axes[i])) for i in range(3)]
        else:
            comps = [-(k[i] * d.dot(axes[i]) + c[i] * v.dot(axes[i])) for i in range(3)]
        if e.preload:  # the force the element holds at the nominal geometry, along C.z
            comps[2] += self.p(e.preload)
        force = comps[0] * C.x + comps[1] * C.y + comps[2] * C.z  # on body a
        self.loads += [(pa, force), (pb, -force)]
        for i, ax_name in enumerate(("Fx", "Fy", "Fz")):
            self.outputs[f"{e.name}.{ax_name}"] = comps[i]
        self.add_wheelset_moment(a, "susp", self.moment_about_cm(a, pa, force))
        self.add_wheelset_moment(b, "susp", self.moment_about_cm(b, pb, -force))

    def add_yaw_spring(self, e: specmod.ForceElement):
        """Rotational spring-damper about the second body's z (yaw_spring) or x (roll_spring:
        an anti-roll bar), on the relative angle of the first body's axes in the second's."""
        a, b = e.bodies
        A, C = self.bodies[a]["frame"], self.bodies[b]["frame"]
        if e.type == "roll_spring":
            angle = sp.atan2(A.y.dot(C.z), A.y.dot(C.y))  # roll of a relative to b
            axis, label = C.x, "Mx"
        else:
            angle = sp.atan2(A.x.dot(C.y), A.x.dot(C.x))  # yaw of a relative to b
            axis, label = C.z, "Mz"
        rate = A.ang_vel_in(C).dot(axis)
        torque = -(self.p(e.stiffness[0]) * angle + self.p(e.damping[0]) * rate)
        self.loads += [(self.bodies[a].get("spin", A), torque * axis), (self.bodies[b].get("spin", C), -torque * axis)]
        self.outputs[f"{e.name}.{label}"] = torque
        self.add_wheelset_moment(a, "susp", torque * axis.dot(self.bodies[a]["track"].frame.z))
        self.add_wheelset_moment(b, "susp", -torque * axis.dot(self.bodies[b]["track"].frame.z))

    def add_brake_shoe(self, s: specmod.BrakeShoe):
        """Shoe pressing on the tread at axle height, ahead of (or behind) the wheel.

        Normal force along -placement*x on the wheel, tread friction mu*K opposing the wheel's
        surface velocity there (vertical); the brake unit on ``unit_on`` takes the reaction."""
        ws = self.spec.bodies[s.wheelset]
        wb = self.bodies[s.wheelset]
        x0, y0, z0 = wb["position"]
        r0 = self.p(ws.rolling_radius)
        nominal = (x0 + s.placement * r0, y0 + s.side * self.p(s.lever), z0)
        # the tread material there: its friction brakes the spin (when spin is a DOF)
        on_wheel = self.point_on(s.wheelset, nominal, f"{s.name}_tread", material=True)
        on_unit = self.point_on(s.unit_on, nominal, f"{s.name}_unit")
        K = self.p(s.force) * (1 - self.p(s.failed))
        W = wb["axle_frame"]
        if s.friction_law:  # TB/T 1407 shoe friction from shoe force and speed (brakes.py)
            mu = brakes.shoe_friction(self.p(s.force), self.V, s.friction_law)
        else:
            mu = self.p(s.friction)
        force = -s.placement * K * W.x + s.placement * mu * K * W.z
        self.loads += [(on_wheel, force), (on_unit, -force)]
        self.outputs[f"{s.name}.K"] = K
        self.outputs[f"{s.name}.friction"] = mu
        # torque about the axle against the spin (the normal force passes through the axle)
        self.outputs[f"{s.name}.braking_torque"] = -on_wheel.pos_from(wb["cm"]).cross(force).dot(W.y)
        self.add_wheelset_moment(s.wheelset, "bsat", self.moment_about_cm(s.wheelset, on_wheel, force))

    def add_disc_brake(self, d: specmod.DiscBrake):
        """Axle-mounted disc clamped by a caliper on ``caliper_on`` (seed 001 sections 2.1, 2.3).

        The pads sit at the friction radius ahead of (or behind) the axle, at axle height, in the
        disc's plane; their friction faces x mu F_N (Eq. 6) act on the disc along the tangent
        there (vertical), opposing the disc's surface velocity; the caliper takes the reaction at
        the same point.  On a flexible caliper or disc the pad point is an interface node of
        its modes (:meth:`point_on`), so the friction loads them through Kane's method."""
        wb = self.bodies[d.wheelset]
        x0, y0, z0 = wb["position"]
        rf = self.p(d.friction_radius)
        nominal = (x0 + d.placement * rf, y0 + self.p(d.lateral), z0)
        on_disc = self.point_on(d.wheelset, nominal, f"{d.name}_disc", material=True)  # brakes the spin
        on_caliper = self.point_on(d.caliper_on, nominal, f"{d.name}_caliper")
        clamp = brakes.pad_clamp_force(self.p(d.caliper_force), self.p(d.lever_ratio))
        mu = self.p(d.friction)
        W = wb["axle_frame"]
        # the disc turns with +V/r0 about the axle's y: its surface moves down ahead of the axle
        # and up behind it, so the friction pushes up ahead (placement +1) and down behind
        force = d.placement * self.p(d.faces) * brakes.pad_friction_force(mu, clamp) * W.z
        self.loads += [(on_disc, force), (on_caliper, -force)]
        self.outputs[f"{d.name}.clamp_force"] = clamp
        self.outputs[f"{d.name}.friction"] = mu
        self.outputs[f"{d.name}.braking_torque"] = -on_disc.pos_from(wb["cm"]).cross(force).dot(W.y)

    def add_drive(self, d: specmod.Drive):
        """Traction (or electric brake) torque between a wheelset and the body carrying its motor.

        +T about the axle (the wheelset's y) on its spinning frame and -T about the same vector on
        the reaction body: an action-reaction pair with no net moment on the vehicle.  With the
        spin a DOF the torque is balanced by the longitudinal creep forces at the rolling radius;
        its reaction pitches the bogie frame, which shifts the primary vertical loads between the
        bogie's wheelsets (seed 002, Fig. 9 and 11).  A torque programme is the parameter
        ``d.torque`` changed between integration steps."""
        wb = self.bodies[d.wheelset]
        react = self.bodies[d.reaction_on]
        axle = wb["axle_frame"].y
        T = self.p(d.torque)
        self.loads += [(wb["spin"], T * axle), (react.get("spin", react["frame"]), -T * axle)]
        self.outputs[f"{d.name}.torque"] = T

    # -- wheel-rail contact ------------------------------------------------------------------
    def add_wheel_rail(self, ws: specmod.Wheelset):
        """Both wheels' contact forces, by the wheelset's contact choices (:mod:`.contact.wheelrail`)."""
        b = self.bodies[ws.name]
        W, cm, T = b["axle_frame"], b["cm"], b["track"].frame
        y, yaw = b["coords"]["y"], b["coords"]["yaw"]
        choice = ws.contact
        V = self.V
        Q = self.p(ws.axle_load) / 2
        omega = b["spin"].ang_vel_in(self.N)
        mu = self.p(ws.friction) if ws.friction else None
        elastic = choice["normal"] == "elastic"
        curved = isinstance(self.track, CurvedTrack)
        y_wheelset = y
        for side, label in ((1, "left"), (-1, "right")):
            # on curved track each rail may lie off its nominal place (irregularities: lateral
            # and vertical rail displacement in the track frame, inputs); the wheel's contact
            # geometry follows its position relative to its own rail
            # and the rail's velocity there, V d(rail)/ds (m/s, inputs rail_<side>_{y,z}_rate):
            # the rail surface under the moving wheel rises and shifts, which the contact
            # damping's approach speed is measured against
            rail_y = rail_z = sp.S.Zero
            rail_velocity = None
            if curved:
                rail_y, rail_z = (sp.Symbol(f"rail_{_safe(ws.name)}_{label}_{c}", real=True) for c in "yz")
                rate_y, rate_z = (sp.Symbol(f"rail_{_safe(ws.name)}_{label}_{c}_rate", real=True) for c in "yz")
                for c, sym in (("y", rail_y), ("z", rail_z), ("y_rate", rate_y), ("z_rate", rate_z)):
                    self.load_syms.append(sym)
                    self.load_names.append(f"track.{ws.name}.rail_{label}_{c}")
                rail_velocity = rate_y * T.y + rate_z * T.z
            rail_material = None
            if curved and self.lateral_track:
                # a laterally flexible rail vibrates under the wheel: its material's velocity there
                # (track frame components; the compiler fills them from the rail's waves)
                mat_y, mat_z = (sp.Symbol(f"rail_{_safe(ws.name)}_{label}_{c}_velocity", real=True) for c in "yz")
                for c, sym in (("y_velocity", mat_y), ("z_velocity", mat_z)):
                    self.load_syms.append(sym)
                    self.load_names.append(f"track.{ws.name}.rail_{label}_{c}")
                rail_material = mat_y * T.y + mat_z * T.z
            y = y_wheelset - rail_y
            if choice["geometry"] == "cone":
                rail = self.p(ws.rail_crown_radius) if ws.rail_crown_radius else None
                geom = wheelrail.cone_geometry(side, y, self.p(ws.rolling_radius),
                                               self.p(ws.contact_half_distance), self.p(ws.conicity), rail)
            else:
                geom = wheelrail.profile_geometry(side, y, ws.name, self.p(ws.rolling_radius))
            if elastic:  # the wheelset's own roll replaces the kinematic roll of rigid contact
                geom.roll = sp.S.Zero
            cc = self.creep_coefficients(ws, geom, Q, elastic)
            normal = None
            if elastic:
                height = b["position"][2] + b["coords"]["z"] - rail_z  # wheelset centre above this rail's top
                normal = (height, wheelrail.hertz_normal_law(geom, self.p(ws.youngs_modulus), self.p(ws.poisson_ratio)))
            wc = wheelrail.wheel_contact(side, W=W, T=T, cm_velocity=cm.vel(self.N), omega=omega, y=y, yaw=yaw,
                                         speed=V, geom=geom, Q=Q,
                                         normal_force=elastic or self.variant.gravitational_stiffness,
                                         law=choice["law"], creep_coefficients=cc, friction=mu, elastic=normal,
                                         damping=(self.p(ws.contact_damping), W.ang_vel_in(self.N), rail_velocity)
                                         if elastic and ws.contact_damping else None,
                                         rail_material_velocity=rail_material,
                                         aux=lambda e, label, pre=f"{_safe(ws.name)}_{label}": self.intermediate(e, f"{pre}_{label}"))
            contact = cm.locatenew(f"{_safe(ws.name)}_{label}_contact", wc.point_offset)
            contact.set_vel(self.N, cm.vel(self.N) + omega.cross(wc.point_offset))
            self.loads.append((contact, wc.force))
            if wc.torque != 0:
                self.loads.append((b["spin"], wc.torque))
            for k, v in wc.outputs.items():
                self.outputs[f"{ws.name}.{label}.{k}"] = v
            # the rail's force on the wheel in the track frame: lateral Y (to the left +) and
            # vertical Q, as the assessment (Y/Q, wheel loads) uses them
            self.outputs[f"{ws.name}.{label}.Y"] = wc.force.dot(T.y)
            self.outputs[f"{ws.name}.{label}.Q"] = wc.force.dot(T.z)

    def add_flexible_track(self):
        """The flexible track of the variant (:mod:`modelgen.flextrack`), or None: its DOF names
        after the vehicle's, the input ``track.s`` (the vehicle reference's place on the track
        ring), and per wheel the output ``rail_z``, the rail surface height under the wheel
        (irregularity + deflection; the compiler puts the deflection into the rail input)."""
        track = self.spec.track_spec(self.variant.name)
        if track is None:
            return None
        from .flextrack import POSITION_INPUT, FlexibleTrack

        on = [(w.name, w.position[0]) for w in self.spec.wheelsets if f"track.{w.name}.rail_left_z" in self.load_names]
        block = FlexibleTrack(track.bays, track.waves, on, track.lateral)
        self.load_syms.append(sp.Symbol("track_s", real=True))
        self.load_names.append(POSITION_INPUT)
        for w, _ in on:
            for label in ("left", "right"):
                self.outputs[f"{w}.{label}.rail_z"] = self.load_syms[self.load_names.index(f"track.{w}.rail_{label}_z")]
                if track.lateral:  # the rail head's lateral place under the wheel (irregularity + motion)
                    self.outputs[f"{w}.{label}.rail_y"] = \
                        self.load_syms[self.load_names.index(f"track.{w}.rail_{label}_y")]
        return block

    def creep_coefficients(self, ws: specmod.Wheelset, geom, Q, elastic: bool):
        """f11 ... (and the ellipse) of a wheel: given, or from Hertz + Kalker at the normal force
        (the actual one with elastic contact, the static Q/cos(delta) with rigid contact)."""
        choice = ws.contact
        extra = {"kA": self.p(ws.polach_kA), "kS": self.p(ws.polach_kS)} if choice["law"] == "polach2005" else {}
        if choice["creep_coefficients"] == "given":
            return {"f11": self.p(ws.f11), "f22": self.p(ws.f22)} | extra
        E, nu = self.p(ws.youngs_modulus), self.p(ws.poisson_ratio)
        if elastic:
            return lambda N: wheelrail.kalker_creep_coefficients(N, geom, E, nu) | extra
        return wheelrail.kalker_creep_coefficients(Q / sp.cos(geom.contact_angle), geom, E, nu) | extra

    # -- all together ------------------------------------------------------------------------
    def run(self) -> Derivation:
        t0 = time.perf_counter()
        self.add_ground()
        # axle-hung bodies after the wheelsets they hang on
        omit = set(self.variant.omit)
        for body in sorted(self.spec.bodies.values(), key=lambda b: bool(getattr(b, "hung_on", ""))):
            if body.name not in omit:
                self.add_body(body)
        for ws in self.spec.wheelsets:
            self.wheelset_moments[ws.name] = {"susp": sp.S.Zero, "bsat": sp.S.Zero}
        for e in self.spec.elements:
            if not omit & set(e.bodies):
                (self.add_spring_damper if e.type == "spring_damper" else self.add_yaw_spring)(e)
        for s in self.spec.shoes:
            if not omit & {s.wheelset, s.unit_on}:
                self.add_brake_shoe(s)
        for d in self.spec.discs:
            if not omit & {d.wheelset, d.caliper_on}:
                self.add_disc_brake(d)
        for d in self.spec.drives:
            if not omit & {d.wheelset, d.reaction_on}:
                self.add_drive(d)
        for ws in self.spec.wheelsets:
            if self.variant.coordinates.get(ws.name) or ws.name in self.variant.spin or self.speed_state:
                self.add_wheel_rail(ws)
            m = self.wheelset_moments[ws.name]
            self.outputs[f"{ws.name}.Msusp"] = m["susp"]
            self.outputs[f"{ws.name}.BSAT"] = m["bsat"]
            self.outputs[f"{ws.name}.Mres"] = m["susp"] + m["bsat"]
        if isinstance(self.track, CurvedTrack):  # the track geometry at every frame: inputs
            for frame, syms in self.track.inputs.items():
                for k in TRACK_INPUTS:
                    self.load_syms.append(syms[k])
                    self.load_names.append(f"track.{frame}.{k}")
        self.flexible_track = self.add_flexible_track()
        t1 = time.perf_counter()
        if not self.q:
            raise specmod.SpecError(self.spec.file, f"variants.{self.variant.name}", "no moving body")
        kd = [qi.diff() - ui for qi, ui in zip(self.q, self.u)]
        if self.speed_state:
            self.extra_u.append(self.V)
            self.speed_names.append("vehicle.speed")
        u_all = self.u + self.extra_u
        km = KanesMethod(self.N, q_ind=self.q, u_ind=u_all, kd_eqs=kd)
        km.kanes_equations(self.rigid_bodies, self.loads)
        # q' -> u by structural replacement: subs() would re-simplify every node (minutes)
        kdd = km.kindiffdict()
        M_kane, f_kane = km.mass_matrix, km.forcing
        if self.flexible:  # the elastic motion of flexible bodies (only when there are any)
            M_add, f_add = self.modal_inertia(u_all, kdd)
            M_kane, f_kane = M_kane + M_add, f_kane + f_add
        rates = ({}, {})
        if isinstance(self.track, CurvedTrack):  # d(curvature)/dt = V curvature_rate, ...
            rates = self.track.rate_substitutions()
        first = kdd | rates[0]
        if self.variant.speed == "prescribed":
            first = first | {self.V.diff(): self.accel}
            rates = (rates[0], rates[1] | {self.V: self.p(self.spec.speed)})
            self.load_syms.append(self.accel)
            self.load_names.append("vehicle.acceleration")

        def sub(e):
            return sp.sympify(e).xreplace(first).xreplace(rates[1])

        M = sub(M_kane)
        f = sub(f_kane)
        outputs = {k: sub(v) for k, v in self.outputs.items()}
        aux = {s: sub(e) for s, e in self.aux.items()}
        leftover = f.atoms(sp.Derivative) | M.atoms(sp.Derivative)
        leftover |= set().union(*(sp.sympify(e).atoms(sp.Derivative) for e in [*outputs.values(), *aux.values()]))
        assert not leftover, f"time derivatives left in the equations: {leftover}"
        t2 = time.perf_counter()
        states = {type(s).__name__ for s in self.q + u_all}
        placeholders = set()
        for e in [f, M, *outputs.values(), *aux.values()]:
            placeholders |= {type(a).__name__ for a in sp.sympify(e).atoms(AppliedUndef)} - states
        track_dofs = self.flexible_track.dof_names if self.flexible_track is not None else []
        return Derivation(
            flexible_track=self.flexible_track,
            placeholders=placeholders, aux=aux,
            q=self.q, u=u_all, dof_names=self.dof_names + track_dofs,
            speed_names=self.speed_names, speed_param=self.spec.speed,
            params=[self.sym[n] for n in self.param_names], param_names=self.param_names,
            loads=self.load_syms, load_names=self.load_names,
            mass_matrix=M, forcing=f, outputs=outputs,
            timings={"assemble_s": t1 - t0, "kane_s": t2 - t1},
        )


def derive(vspec: specmod.VehicleSpec, variant: str | None = None) -> Derivation:
    """Derive M(q, p) and f(q, u, p, loads) and the output expressions of a spec's variant."""
    vspec = vspec.resolved(variant)
    return _Assembler(vspec, vspec.variant(variant)).run()
