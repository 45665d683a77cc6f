"""``CompliantBalance``: the thesis' balance–force controller on a whole-body QP.

Per tick (thesis fig. 3.7 / 5.2, SPEC §5–§8):
1. the reduced-model state error x^Δ: CoM, base orientation and their rates from the observed
   ("real") robot; each contact's pose and velocity relative to the CoM (eq. 5.1–5.4) from the
   QP's own integrated robot in position mode (from the measured robot in torque mode);
2. z^Δ from the F/T wrenches (scaled by the controller's stiffness, base axes), y^Δ =
   (I − W) x^Δ + W z^Δ, and u = −K_y y^Δ: CoM-frame contact accelerations;
3. the CoM and base-orientation PD tasks of eq. 5.7–5.8 (low weight) give c̈ and ω̇_b, which
   turn u into world-frame targets of one ``contact_acceleration`` task per contact (eq. 5.5–5.6,
   highest weight). The kinematic contact constraints of those surfaces are released while the
   state runs (their motion is what the LQR commands); wrench variables stay in torque mode.

The reference (state and wrenches) is captured once the robot has settled (``reference``), and
again whenever the balanced contact set changes; the gain is recomputed then (and cached by
its inputs), and the contact-task targets and PD targets move from the previous controller's
(still evaluated on its own reference) to the new one's over ``switch_blend`` [s], so q̈ does not
step at the switch. Everything a tuner needs is published each tick (``ctl.publish``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from fsm_balance.compliance import ContactModel, ReducedModel, TradeOff, input_weights, lqr_solve, state_weights
from fsm_balance.compliance.wrench import z_delta_from_wrenches_on_robot
from fsm_balance.config.strict import ScalarOrVec3, check, key, non_negative, positive, ref, ref_keys
from fsm_balance.errors import ConfigError
from fsm_balance.fsm.state import State, StateConfig


def _theta(R: np.ndarray) -> np.ndarray:
    """Θ(R) = ½ vec(R − Rᵀ) (SPEC §1)."""
    return 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])


@dataclass(frozen=True, kw_only=True)
class StiffnessConfig:
    """The controller's belief of a contact's compliance (3-vectors: contact-frame axes)."""

    Kfp: ScalarOrVec3 = field(default=2.5e4, metadata=key("Kfp", **check(positive)))  # [N/m]
    Kfd: ScalarOrVec3 = field(default=300.0, metadata=key("Kfd", **check(non_negative)))  # [N.s/m]
    Ktp: ScalarOrVec3 = field(default=500.0, metadata=key("Ktp", **check(non_negative)))  # [N.m/rad]
    Ktd: ScalarOrVec3 = field(default=1.0, metadata=key("Ktd", **check(non_negative)))  # [N.m.s/rad]


@dataclass(frozen=True, kw_only=True)
class PartialStiffness:
    Kfp: ScalarOrVec3 | None = field(default=None, metadata=key("Kfp", **check(positive)))
    Kfd: ScalarOrVec3 | None = field(default=None, metadata=key("Kfd", **check(non_negative)))
    Ktp: ScalarOrVec3 | None = field(default=None, metadata=key("Ktp", **check(non_negative)))
    Ktd: ScalarOrVec3 | None = field(default=None, metadata=key("Ktd", **check(non_negative)))


@dataclass(frozen=True, kw_only=True)
class ModelConfig(StiffnessConfig):
    per_contact: dict[str, PartialStiffness] = field(default_factory=dict, metadata=ref_keys("surface"))


def _unit_interval(v: Any) -> str | None:
    vals = v if isinstance(v, tuple) else (v,)
    return None if all(0.0 <= x < 1.0 for x in vals) else "entries must be in [0, 1)"


@dataclass(frozen=True, kw_only=True)
class PartialW:
    force: ScalarOrVec3 | None = field(default=None, metadata=check(_unit_interval))
    moment: ScalarOrVec3 | None = field(default=None, metadata=check(_unit_interval))


@dataclass(frozen=True, kw_only=True)
class WConfig:
    """Force–kinematics trade-off per contact (base axes): 0 = kinematics only."""

    force: ScalarOrVec3 = field(default=0.0, metadata=check(_unit_interval))
    moment: ScalarOrVec3 = field(default=0.0, metadata=check(_unit_interval))
    per_contact: dict[str, PartialW] = field(default_factory=dict, metadata=ref_keys("surface"))


@dataclass(frozen=True, kw_only=True)
class QComConfig:
    position: ScalarOrVec3 = field(default=1e6, metadata=check(non_negative))  # q_com
    orientation: ScalarOrVec3 = field(default=3e4, metadata=check(non_negative))  # q_R
    velocity: ScalarOrVec3 = field(default=300.0, metadata=check(non_negative))  # q_comdot
    angular_velocity: ScalarOrVec3 = field(default=3000.0, metadata=check(non_negative))  # q_w


@dataclass(frozen=True, kw_only=True)
class QContactConfig:
    position: ScalarOrVec3 = field(default=3e6, metadata=check(non_negative))  # q_c
    orientation: ScalarOrVec3 = field(default=1e5, metadata=check(non_negative))  # q_Rc
    velocity: ScalarOrVec3 = field(default=1e5, metadata=check(non_negative))  # q_cdot
    angular_velocity: ScalarOrVec3 = field(default=1e4, metadata=check(non_negative))  # q_wc


@dataclass(frozen=True, kw_only=True)
class PartialQContact:
    position: ScalarOrVec3 | None = field(default=None, metadata=check(non_negative))
    orientation: ScalarOrVec3 | None = field(default=None, metadata=check(non_negative))
    velocity: ScalarOrVec3 | None = field(default=None, metadata=check(non_negative))
    angular_velocity: ScalarOrVec3 | None = field(default=None, metadata=check(non_negative))


@dataclass(frozen=True, kw_only=True)
class QConfig:
    """Appendix C's Q: Q_com = (q_com, q_R, q_comdot, q_w), Q_c = (q_c, q_Rc, q_cdot, q_wc)."""

    com: QComConfig = field(default_factory=QComConfig)
    contact: QContactConfig = field(default_factory=QContactConfig)
    per_contact: dict[str, PartialQContact] = field(default_factory=dict, metadata=ref_keys("surface"))


@dataclass(frozen=True, kw_only=True)
class ReferenceConfig:
    """When to capture the reference (position mode; torque mode captures at once)."""

    settle_time: float = field(default=0.5, metadata=check(non_negative))  # [s] still for this long
    velocity_threshold: float = field(default=0.01, metadata=check(positive))  # [m/s] CoM speed "still"
    weight_tolerance: float = field(default=0.05, metadata=check(positive))  # still also means |Σf_z − m g| < this · m g
    timeout: float = field(default=5.0, metadata=check(positive))  # [s] capture anyway after this


@dataclass(frozen=True, kw_only=True)
class PDTaskConfig:
    stiffness: float = field(default=100.0, metadata=check(non_negative))  # [1/s^2] k_p of eq. 5.7/5.8
    damping: float = field(default=30.0, metadata=check(non_negative))  # [1/s] k_d
    weight: float = field(default=10.0, metadata=check(non_negative))


@dataclass(frozen=True, kw_only=True)
class ConstraintsConfig:
    """Beyond the thesis (its "future work"): keep the contact wrenches predicted by the
    controller's compliance model ``horizon`` ahead inside friction pyramids / the CoP inside the
    surface rectangles, as linear rows on q̈ (native backend). Rows the measured wrench already
    violates are relaxed to "no worse than now" so the QP stays feasible after a push."""

    friction: float | None = field(default=None, metadata=check(positive))  # Coulomb μ
    cop: bool = False
    horizon: float = field(default=0.05, metadata=check(positive))  # [s] prediction horizon
    min_force: float = field(default=0.0, metadata=check(non_negative))  # [N] normal force floor


@dataclass(frozen=True, kw_only=True)
class CompliantBalanceConfig(StateConfig):
    contacts: tuple[str, ...] = field(default=(), metadata=ref("surface"))  # () = the controller's contacts
    model: ModelConfig = field(default_factory=ModelConfig)
    W: WConfig = field(default_factory=WConfig)
    Q: QConfig = field(default_factory=QConfig)
    P: float | tuple[float, ...] = field(default=1.0)
    lqr: Literal["continuous", "discrete"] = "continuous"
    reference: ReferenceConfig = field(default_factory=ReferenceConfig)
    force_noise: float = field(default=0.0, metadata=check(non_negative))  # [N] std, added to measured forces
    torque_noise: float = field(default=0.0, metadata=check(non_negative))  # [N.m] std
    com_task: PDTaskConfig = field(default_factory=PDTaskConfig)
    base_task: PDTaskConfig = field(default_factory=PDTaskConfig)
    contact_weight: float = field(default=1e4, metadata=check(positive))
    max_acceleration: float | None = field(default=None, metadata=check(positive))  # [m/s^2] clamp on |u|
    constraints: ConstraintsConfig = field(default_factory=ConstraintsConfig)
    duration: float | None = field(default=None, metadata=check(positive))  # [s] complete after; None: never
    contact_feedback: Literal["control", "measured"] = "control"  # contact kinematics: the QP robot (thesis fig. 3.7) or the observed one
    enabled: bool = True
    switch_blend: float = field(default=0.3, metadata=check(non_negative))  # [s] old -> new commands after a re-capture; 0: at once


class PredictedWrenchLimits:
    """Linear rows G q̈ ≤ h keeping each balanced contact's predicted wrench admissible.

    With the surface's acceleration a = J q̈ + J̇v held for ``T`` (world axes), the controller's
    model predicts f(T) = f_meas − K_p (v T + a T²/2) − K_d a T (and the same with the angular
    gains for the moment); the admissible set is the contact's friction pyramid and CoP rectangle
    in the surface frame (``Contact.wrench_inequalities``).
    """

    def __init__(self, name: str, balance: CompliantBalance, ctl: Any) -> None:
        self.name = name
        self.balance = balance
        self.ctl = ctl

    def rows(self, model: Any) -> tuple[np.ndarray, np.ndarray]:
        cfg = self.balance.config.constraints
        T = cfg.horizon
        G_all, h_all = [], []
        for i, s in enumerate(self.balance.reference["surfaces"]):
            c = self.balance.model.contacts[i]
            w = self.ctl.measured_wrench(s)
            if w is None:
                continue
            R = model.frame_pose(s)[0]
            v, om = model.frame_velocity(s)
            Rw = self.ctl.real.frame_pose(s)[0]
            f_w, t_w = Rw @ np.asarray(w[0], float), Rw @ np.asarray(w[1], float)
            w0 = np.concatenate([f_w - c.Kfp @ v * T, t_w - c.Ktp @ om * T])  # world, a = 0
            Wa = np.zeros((6, 6))
            Wa[:3, :3] = -(0.5 * T * T * c.Kfp + T * c.Kfd)
            Wa[3:, 3:] = -(0.5 * T * T * c.Ktp + T * c.Ktd)
            Rt = np.zeros((6, 6))
            Rt[:3, :3] = R.T
            Rt[3:, 3:] = R.T
            G, h = _wrench_rows(self.ctl.module.surfaces[s].size, cfg)
            GR = G @ Rt
            now = G @ np.concatenate([np.asarray(w[0], float), np.asarray(w[1], float)])
            h = np.maximum(h, now)  # already violated by the measured wrench: do not ask for more than "no worse"
            J, b = model.frame_jacobian(s), model.frame_jdot_v(s)
            G_all.append(GR @ Wa @ J)
            h_all.append(h - GR @ (w0 + Wa @ b))
        if not G_all:
            return np.zeros((0, model.nv)), np.zeros(0)
        return np.vstack(G_all), np.concatenate(h_all)


def _wrench_rows(size: tuple[float, float], cfg: ConstraintsConfig) -> tuple[np.ndarray, np.ndarray]:
    """G w ≤ h on a surface-frame wrench w = (force, torque): f_z ≥ f_min, pyramid, CoP."""
    rows: list[list[float]] = [[0.0, 0.0, -1.0, 0.0, 0.0, 0.0]]
    rhs = [-cfg.min_force]
    if cfg.friction is not None:
        mu = cfg.friction / np.sqrt(2.0)  # inscribed pyramid
        rows += [[1.0, 0.0, -mu, 0, 0, 0], [-1.0, 0.0, -mu, 0, 0, 0], [0.0, 1.0, -mu, 0, 0, 0], [0.0, -1.0, -mu, 0, 0, 0]]
        rhs += [0.0] * 4
    if cfg.cop:
        hl, hw = 0.5 * size[0], 0.5 * size[1]
        rows += [[0, 0, -hw, 1.0, 0, 0], [0, 0, -hw, -1.0, 0, 0], [0, 0, -hl, 0, 1.0, 0], [0, 0, -hl, 0, -1.0, 0]]
        rhs += [0.0] * 4
    return np.array(rows, dtype=float), np.array(rhs, dtype=float)


class CompliantBalance(State):
    """The compliant balance controller (thesis ch. 2, 3 and 5)."""

    Config = CompliantBalanceConfig

    @classmethod
    def validate_definition(cls, definition: Any, library: Any) -> None:
        c = definition.config.constraints
        backend = library.ctx.services.get("solver_backend")
        if (c.friction is not None or c.cop) and backend not in (None, "native"):
            raw = definition.raw.get("constraints")
            mark = raw.mark if hasattr(raw, "mark") else definition.mark
            raise ConfigError("constraints (friction/cop) need solver.backend: native (PlaCo takes no extra rows)",
                              mark=mark, path=f"states.{definition.name}.constraints")

    def start(self, ctl: Any) -> None:
        cfg = self.config
        self.enabled = cfg.enabled
        self.elapsed = 0.0  # [s]
        self.still_time = 0.0  # [s]
        self.captured = False
        self.law: _Law | None = None  # the feedback law around the current reference
        self.gain_ms = 0.0
        self.gain_method = ""
        self.gain_count = 0
        self._rng = np.random.default_rng(0)
        self.W_override: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.Q_scale = {"com": 1.0, "contact": 1.0}
        self.com_task = self.add_task(ctl, ctl.new_task("com", f"{self.name}_com", {"weight": cfg.com_task.weight, "stiffness": cfg.com_task.stiffness, "damping": cfg.com_task.damping}))
        self.base_task = self.add_task(ctl, ctl.new_task("orientation", f"{self.name}_base", {"weight": cfg.base_task.weight, "stiffness": cfg.base_task.stiffness, "damping": cfg.base_task.damping, "body": ctl.module.root_link}))
        self.contact_tasks: dict[str, Any] = {}
        self.active: tuple[str, ...] = ()
        self._previous: _PreviousController | None = None  # the controller before a re-capture
        self._blend: _Blend | None = None  # the running old -> new command blend
        ctl.com_reference = ctl.real.com().copy()
        ctl.balance = self

    @property
    def model(self) -> Any:
        """The reduced model around the current reference (None before the capture)."""
        return self.law.model if self.law is not None else None

    @property
    def trade(self) -> Any:
        return self.law.trade if self.law is not None else None

    @property
    def K(self) -> np.ndarray | None:
        return self.law.K if self.law is not None else None

    @property
    def reference(self) -> dict[str, Any]:
        return self.law.reference if self.law is not None else {}

    # -- the contact set ---------------------------------------------------------------------
    def wanted_contacts(self, ctl: Any) -> tuple[str, ...]:
        current = [c.robot_surface for c in ctl.contacts.values()]
        if self.config.contacts:
            return tuple(s for s in self.config.contacts if s in current)
        return tuple(current)

    def _release(self, ctl: Any, surfaces: tuple[str, ...]) -> None:
        for s in surfaces:
            if ctl.solver.has_contact(s):
                ctl.solver.contact(s).set_dof((0.0,) * 6)

    def _restore(self, ctl: Any, surfaces: tuple[str, ...]) -> None:
        for s in surfaces:
            spec = next((c for c in ctl.contacts.values() if c.robot_surface == s), None)
            if spec is not None and ctl.solver.has_contact(s):
                ctl.solver.remove_contact(s)
                ctl.solver.add_contact(spec)

    # -- reference and gain ------------------------------------------------------------------
    def _stiffness(self, surface: str) -> dict[str, Any]:
        m = self.config.model
        out = {"Kfp": m.Kfp, "Kfd": m.Kfd, "Ktp": m.Ktp, "Ktd": m.Ktd}
        over = m.per_contact.get(surface)
        if over is not None:
            out.update({k: getattr(over, k) for k in out if getattr(over, k) is not None})
        return {k: np.asarray(v, dtype=float) for k, v in out.items()}

    def effective_w(self, surface: str) -> tuple[np.ndarray, np.ndarray]:
        """(w_force, w_moment) of ``surface``: the panel's override, else the config's (base axes)."""
        if surface in self.W_override:
            return self.W_override[surface]
        w = self.config.W
        force, moment = w.force, w.moment
        over = w.per_contact.get(surface)
        if over is not None:
            force = over.force if over.force is not None else force
            moment = over.moment if over.moment is not None else moment
        return np.broadcast_to(np.asarray(force, float), (3,)).copy(), np.broadcast_to(np.asarray(moment, float), (3,)).copy()

    def _q_contact(self, surface: str) -> list[Any]:
        q = self.config.Q
        base = {k: getattr(q.contact, k) for k in ("position", "orientation", "velocity", "angular_velocity")}
        over = q.per_contact.get(surface)
        if over is not None:
            base.update({k: getattr(over, k) for k in base if getattr(over, k) is not None})
        s = self.Q_scale["contact"]
        return [np.asarray(base[k], float) * s for k in ("position", "orientation", "velocity", "angular_velocity")]

    def world_wrench(self, ctl: Any, surface: str) -> tuple[np.ndarray, np.ndarray]:
        """Measured wrench on the robot at ``surface``, world axes (about the surface origin)."""
        w = ctl.measured_wrench(surface)
        if w is None:
            raise ConfigError(f"{self.name}: surface '{surface}' has no force sensor; the balance needs one per contact")
        f, t = np.asarray(w[0], float), np.asarray(w[1], float)
        if self.config.force_noise > 0:
            f = f + self._rng.normal(0.0, self.config.force_noise, 3)
        if self.config.torque_noise > 0:
            t = t + self._rng.normal(0.0, self.config.torque_noise, 3)
        R = ctl.real.frame_pose(surface)[0]
        return R @ f, R @ t

    def capture(self, ctl: Any) -> None:
        """Take the current state and wrenches as the reference; recompute the gain."""
        t0 = time.perf_counter()
        if self.captured and self._previous is None:
            self._previous = _PreviousController.of(self)
        surfaces = self.active
        real = ctl.real
        R, _ = _base_state(real)
        com = real.com().copy()
        contacts = []
        kin = {}
        for s in surfaces:
            p, R_cb, _pd, _w = _contact_state(self, ctl, self.contact_tasks[s])
            f, t = self.world_wrench(ctl, s)
            k = self._stiffness(s)
            contacts.append(ContactModel(position=p, orientation=R_cb, Kfp=k["Kfp"], Kfd=k["Kfd"], Ktp=k["Ktp"], Ktd=k["Ktd"], force=f, moment=t, name=s))
            kin[s] = (p.copy(), R_cb.copy())
        inertia = _body_inertia(real, R)
        model = ReducedModel(mass=real.mass, inertia=inertia, contacts=contacts, base_orientation=R, com=com)
        A, B = model.linearize()
        wf = [self.effective_w(s)[0] for s in surfaces]
        wt = [self.effective_w(s)[1] for s in surfaces]
        trade = TradeOff(model, w_force=wf, w_moment=wt)
        qc = self.config.Q.com
        sc = self.Q_scale["com"]
        Q = state_weights([np.asarray(getattr(qc, k), float) * sc for k in ("position", "orientation", "velocity", "angular_velocity")],
                          [self._q_contact(s) for s in surfaces])
        P = input_weights(np.asarray(self.config.P, float), len(surfaces))
        sol = lqr_solve(trade.A_y, trade.B_y, trade.Q_y(Q), P, form=self.config.lqr, dt=ctl.dt)
        self.law = _Law(model, trade, sol.K, {"com": com, "R": R, "kin": kin, "time": ctl.time, "surfaces": surfaces},
                        dict(self.contact_tasks))
        self.com_task.set_target(ctl.robot.com())
        self.base_task.reset()
        self._start_blend(ctl)
        self.gain_ms = (time.perf_counter() - t0) * 1e3
        self.gain_method = sol.method
        self.gain_count += 1
        self.captured = True
        self._release(ctl, surfaces)
        c = self.config.constraints
        if (c.friction is not None or c.cop) and not ctl.solver.has_constraint(f"{self.name}_wrench"):
            ctl.solver.add_constraint(PredictedWrenchLimits(f"{self.name}_wrench", self, ctl))
        ctl.com_reference = com.copy()
        ctl.fsm_event("balance_reference", {"state": self.name, "contacts": list(surfaces), "gain_ms": self.gain_ms, "method": sol.method})
        ctl.summary_sections["balance"] = {"gain_ms": self.gain_ms, "gain_method": sol.method, "captures": self.gain_count,
                                           "contacts": list(surfaces), "nx": model.nx}

    def x_delta(self, ctl: Any) -> np.ndarray:
        """x^Δ of SPEC §3: CoM/base from the observed robot, contacts from the kinematic robot."""
        return self.law.x_delta(self, ctl)

    def z_delta(self, ctl: Any) -> np.ndarray:
        return self.law.z_delta(self, ctl)

    # -- contact-set switches: old and new commands blended --------------------------------------
    def _start_blend(self, ctl: Any) -> None:
        """After a re-capture, start from the previous controller's commands (its contact
        accelerations and CoM/base PD targets) and move to the new ones over ``switch_blend``:
        re-capturing resets x^Δ, z^Δ and the PD targets and changes K, which would otherwise
        step every contact-task target (and q̈) at the switch."""
        prev, self._previous = self._previous, None
        self._blend = None
        if prev is None or self.config.switch_blend <= 0.0:
            return
        self._blend = _Blend(prev, ctl.time, self.com_task.target.copy(), self.base_task.target_rotation.copy())
        self.com_task.set_target(prev.com_target)
        self.base_task.set_target(prev.base_target)

    def _blend_commands(self, ctl: Any) -> None:
        """Mix this tick's contact-task targets with the previous controller's (a contact new to
        the set starts from zero acceleration: what its rigid contact constraint imposed), then
        move the PD targets on for the next tick; drop the previous controller once done."""
        blend = self._blend
        if blend is None:
            return
        tau = min(1.0, (ctl.time + ctl.dt - blend.start) / self.config.switch_blend)
        a = tau * tau * (3.0 - 2.0 * tau)  # smoothstep: continuous rate at both ends
        u_old = blend.previous.command(self, ctl)
        com_acc = self.com_task.desired_acceleration()
        base_wdot = self.base_task.desired_acceleration()
        for s in self.reference["surfaces"]:
            task = self.contact_tasks[s]
            new = task.target_acceleration.copy()
            if s in u_old:
                task.set_com_frame_acceleration(u_old[s][:3], u_old[s][3:], com_acc, base_wdot)
                old = task.target_acceleration.copy()
            else:
                old = np.zeros(6)
            mixed = (1.0 - a) * old + a * new
            task.set_world_acceleration(mixed[:3], mixed[3:])
        nxt = min(1.0, (ctl.time + 2.0 * ctl.dt - blend.start) / self.config.switch_blend)
        b = nxt * nxt * (3.0 - 2.0 * nxt)
        self.com_task.set_target((1.0 - b) * blend.previous.com_target + b * blend.com_target)
        self.base_task.set_target(blend.previous.base_target @ pin.exp3(b * pin.log3(blend.previous.base_target.T @ blend.base_target)))
        ctl.publish("balance/switch_blend", a)
        if tau >= 1.0:
            self._blend = None

    # -- lifecycle -----------------------------------------------------------------------------
    def _sync_contacts(self, ctl: Any) -> bool:
        """Follow the controller's contact set; True when it changed (a new reference is due)."""
        wanted = self.wanted_contacts(ctl)
        if wanted == self.active:
            return False
        if self.captured:
            self._previous = _PreviousController.of(self)  # before its contact tasks go
        for s in [s for s in self.active if s not in wanted]:
            self.remove_task(ctl, self.contact_tasks.pop(s))
        for s in [s for s in wanted if s not in self.active]:
            self.contact_tasks[s] = self.add_task(ctl, ctl.new_task("contact_acceleration", f"{self.name}_{s}", {"surface": s, "weight": self.config.contact_weight}))
        self._restore(ctl, tuple(s for s in self.active if s not in wanted))
        self.active = wanted
        if ctl.control_mode == "torque":  # compliant feet move: no rigid kinematic rows in torque mode
            self._release(ctl, wanted)
        return True

    def _still(self, ctl: Any) -> bool:
        """At rest for a reference: slow CoM and contact forces carrying the weight (a captured
        wrench that does not balance gravity would be a biased reference)."""
        cfg = self.config.reference
        if float(np.linalg.norm(ctl.real.com_velocity())) >= cfg.velocity_threshold:
            return False
        fz = 0.0
        for s in self.active:
            w = ctl.measured_wrench(s)
            if w is None:
                return False
            fz += float((ctl.real.frame_pose(s)[0] @ np.asarray(w[0], float))[2])
        weight = ctl.real.mass * 9.81  # [N]
        return abs(fz - weight) < cfg.weight_tolerance * weight

    def _feed_measured_wrenches(self, ctl: Any) -> None:
        """Torque mode: the floating-base equation uses the F/T wrenches of the balanced contacts
        (eq. 3.16 with the measured F_B), not free wrench variables a rigid-contact QP would pick."""
        for s in self.active:
            w = ctl.measured_wrench(s)
            if w is not None and ctl.solver.has_contact(s):
                ctl.solver.contact(s).measured_wrench = np.concatenate([np.asarray(w[0], float), np.asarray(w[1], float)])

    def run(self, ctl: Any) -> bool:
        cfg = self.config
        self.elapsed += ctl.dt
        changed = self._sync_contacts(ctl)
        if ctl.control_mode == "torque":
            self._feed_measured_wrenches(ctl)
        if changed and self.captured:
            self.capture(ctl)
        if not self.captured:
            self.still_time = self.still_time + ctl.dt if self._still(ctl) else 0.0
            for task in self.contact_tasks.values():
                task.set_world_acceleration(np.zeros(3), np.zeros(3))
            # torque mode: nothing else holds a robot on compliant contacts (a rigid-contact QP
            # fights them, thesis §4.3.1), so the reference is the starting state
            settled = self.still_time >= cfg.reference.settle_time or ctl.control_mode == "torque"
            if self.active and (settled or self.elapsed >= cfg.reference.timeout):
                self.capture(ctl)
        if self.captured and self.enabled:
            self._control(ctl)
            self._blend_commands(ctl)
        elif self.captured:
            for task in self.contact_tasks.values():
                task.set_world_acceleration(np.zeros(3), np.zeros(3))
        if cfg.duration is not None and self.elapsed >= cfg.duration:
            self.output("OK")
            return True
        return False

    def _control(self, ctl: Any) -> None:
        x, z, y, u = self.law.evaluate(self, ctl)
        com_acc = self.com_task.desired_acceleration()
        base_wdot = self.base_task.desired_acceleration()
        for i, s in enumerate(self.reference["surfaces"]):
            self.contact_tasks[s].set_com_frame_acceleration(u[6 * i:6 * i + 3], u[6 * i + 3:6 * i + 6], com_acc, base_wdot)
        fref, tref = self.model.reference_wrenches()
        ctl.publish("balance/x", x)
        ctl.publish("balance/z", z)
        ctl.publish("balance/y", y)
        ctl.publish("balance/u", u)
        for i, s in enumerate(self.reference["surfaces"]):
            f, t = self.world_wrench(ctl, s)
            ctl.publish(f"balance/{s}/force", f)
            ctl.publish(f"balance/{s}/moment", t)
            ctl.publish(f"balance/{s}/force_ref", fref[i])
            ctl.publish(f"balance/{s}/moment_ref", tref[i])

    def teardown(self, ctl: Any) -> None:
        ctl.solver.remove_constraint(f"{self.name}_wrench")
        self._restore(ctl, self.active)
        if getattr(ctl, "balance", None) is self:
            ctl.balance = None

    # -- live tuning (panel) -------------------------------------------------------------------
    def set_w(self, surface: str, force: np.ndarray, moment: np.ndarray) -> None:
        self.W_override[surface] = (np.asarray(force, float), np.asarray(moment, float))

    def recompute(self, ctl: Any) -> float:
        """Recompute the gain around the current reference (after a tuning change) [ms]."""
        if self.captured:
            self.capture(ctl)
        return self.gain_ms


@dataclass
class _Law:
    """u = −K_y y^Δ around one reference: the reduced model, its trade-off and gain."""

    model: Any  # ReducedModel
    trade: Any  # TradeOff
    K: np.ndarray
    reference: dict[str, Any]  # com, R (world <- base), kin {surface: (p, R_cb)}, time, surfaces
    tasks: dict[str, Any]  # the contact tasks of its surfaces (kinematics of the QP robot)

    def x_delta(self, balance: CompliantBalance, ctl: Any) -> np.ndarray:
        ref_, real = self.reference, ctl.real
        R, w = _base_state(real)
        x = np.zeros(self.model.nx)
        x[0:3] = real.com() - ref_["com"]
        x[3:6] = _theta(R @ ref_["R"].T)
        x[6:9] = real.com_velocity()
        x[9:12] = w
        for i, s in enumerate(ref_["surfaces"]):
            p, R_cb, pd, wcb = _contact_state(balance, ctl, self.tasks[s])
            p0, R0 = ref_["kin"][s]
            o = 12 + 12 * i
            x[o:o + 3] = p - p0
            x[o + 3:o + 6] = _theta(R_cb @ R0.T)
            x[o + 6:o + 9] = pd
            x[o + 9:o + 12] = wcb
        return x

    def z_delta(self, balance: CompliantBalance, ctl: Any) -> np.ndarray:
        R, _ = _base_state(ctl.real)
        forces, moments = zip(*(balance.world_wrench(ctl, s) for s in self.reference["surfaces"]))
        return z_delta_from_wrenches_on_robot(self.model, R, np.array(forces), np.array(moments))

    def evaluate(self, balance: CompliantBalance, ctl: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(x^Δ, z^Δ, y^Δ, u) now; u clipped to ``max_acceleration`` when set."""
        x, z = self.x_delta(balance, ctl), self.z_delta(balance, ctl)
        y = self.trade.y(x, z)
        u = -self.K @ y
        if balance.config.max_acceleration is not None:
            u = np.clip(u, -balance.config.max_acceleration, balance.config.max_acceleration)
        return x, z, y, u


def _contact_state(balance: CompliantBalance, ctl: Any, task: Any) -> tuple[np.ndarray, ...]:
    """(p, R_cb, ṗ, ω_cb) of a contact relative to the CoM, base axes (eq. 5.1–5.4): on the QP
    robot (thesis fig. 3.7), or on the observed one with ``contact_feedback: measured``."""
    if balance.config.contact_feedback == "measured" and ctl.control_mode == "position":
        return task.com_frame_state(ctl.real)
    return task.com_frame_state()


@dataclass
class _PreviousController:
    """The balance controller as it was before a re-capture: enough to keep computing its u."""

    law: _Law
    com_target: np.ndarray  # [m]
    base_target: np.ndarray  # world <- base target

    @classmethod
    def of(cls, balance: CompliantBalance) -> _PreviousController:
        return cls(balance.law, balance.com_task.target.copy(), balance.base_task.target_rotation.copy())

    def command(self, balance: CompliantBalance, ctl: Any) -> dict[str, np.ndarray]:
        """u = −K y^Δ of this controller now, per surface (6,): CoM-frame linear, angular [m/s², rad/s²]."""
        u = self.law.evaluate(balance, ctl)[3]
        return {s: u[6 * i:6 * i + 6] for i, s in enumerate(self.law.reference["surfaces"])}


@dataclass
class _Blend:
    """A running switch blend: the previous controller and the new PD targets it moves to."""

    previous: _PreviousController
    start: float  # [s]
    com_target: np.ndarray  # [m]
    base_target: np.ndarray


def _base_state(model: Any) -> tuple[np.ndarray, np.ndarray]:
    """(R world <- base, ω [rad/s] world) of the free-flyer."""
    R = pin.Quaternion(np.asarray(model.q[3:7])).toRotationMatrix()
    return R, R @ model.v[3:6]


def _body_inertia(model: Any, R: np.ndarray) -> np.ndarray:
    """Composite rigid-body inertia about the CoM in base axes [kg.m^2] (the reduced model's I)."""
    pin.ccrba(model.model, model.data, model.q, model.v)
    Ig = model.data.Ig.inertia  # world-aligned, about the CoM
    return R.T @ Ig @ R


STATES = {"CompliantBalance": CompliantBalance}
