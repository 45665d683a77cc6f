"""The compliant balance law as a component (thesis ch. 2–3 and 5): capture, gain, commands.

``CompliantLaw`` owns no task and knows no robot model: an owner (a state today, a persistent
balance component later) builds a :class:`~fsm_balance.balance.observation.BalanceObservation`
each tick and applies the :class:`BalanceCommand` it gets back:

1. before a reference exists, :meth:`CompliantLaw.waiting` says when the robot is at rest
   (:mod:`~fsm_balance.balance.rest`);
2. :meth:`CompliantLaw.capture` takes the observation as the reference (state and wrenches),
   builds the reduced model (SPEC §2), its trade-off W (eq. 2.27) and the LQR gain
   (``lqr_solve``, cached by its inputs); a re-capture while running (a new contact set, a
   tuning change) starts the switch blend (:mod:`~fsm_balance.balance.blend`);
3. :meth:`CompliantLaw.command` evaluates u = −K_y y^Δ (:mod:`~fsm_balance.balance.feedback`),
   projected onto admissible contact wrenches when ``limits`` are configured (eq. C.1–C.2,
   :mod:`~fsm_balance.balance.limits`, built at each capture from the same Riccati solution), and
   returns per-contact CoM-frame accelerations and the CoM/base PD targets (eq. 5.5–5.8).

The live-tuning knobs (``W_override``, ``Q_scale``) and the belief set by :meth:`CompliantLaw.set_belief`
(the online estimation, :mod:`~fsm_balance.balance.estimation`) act at the next capture.
"""

from __future__ import annotations

import time as _time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from fsm_balance.balance.blend import PDTargets, SwitchBlend
from fsm_balance.balance.compliant_config import (
    Q_BLOCKS,
    Q_CONTACT_DEFAULTS,
    STIFFNESS_DEFAULTS,
    W_DEFAULTS,
    CompliantLawConfig,
    overlay,
)
from fsm_balance.balance.feedback import BalanceReference, Feedback, LawOutput
from fsm_balance.balance.limits import LimitStats, build_limits
from fsm_balance.balance.observation import BalanceObservation
from fsm_balance.balance.rest import RestDetector
from fsm_balance.compliance import ContactModel, ReducedModel, TradeOff, input_weights, lqr_solve, state_weights


@dataclass(frozen=True)
class GainInfo:
    """How the last gain was obtained."""

    ms: float  # [ms] wall time of the capture (model, trade-off, LQR, contact limits)
    method: str  # lqr_solve's method ("sda", "scipy", ...)
    count: int  # captures so far
    nx: int  # state dimension


@dataclass(frozen=True)
class BalanceCommand:
    """What the owner applies this tick."""

    output: LawOutput  # x^Δ, z^Δ, y^Δ, u of the current law (before the blend)
    accelerations: dict[str, np.ndarray]  # surface -> (6,) CoM-frame (p̈ [m/s²], ω̇_cb [rad/s²]), base axes
    scale: dict[str, float]  # surface -> factor on its world target (≠ 1 only for a contact new during a blend)
    targets: PDTargets  # the CoM / base PD targets to hold from this tick's QP on (set them after
    # converting ``accelerations`` with eq. 5.5–5.6, which uses the tasks' current ones)
    blend: float | None  # the switch blend's weight a, None outside a blend


class CompliantLaw:
    """See the module docstring."""

    def __init__(self, config: CompliantLawConfig, *, dt: float, capture_at_once: bool = False,
                 half_extents: Mapping[str, tuple[float, float]] | None = None) -> None:
        self.config = config
        self.dt = dt  # [s] control period (discrete LQR, blend timing)
        self.half_extents = dict(half_extents or {})  # [m] surface -> CoP rectangle (limits.cop)
        self.limit_stats = LimitStats()  # the projection's outcomes over the run
        self.rest = RestDetector(config.reference, at_once=capture_at_once)
        self.feedback: Feedback | None = None
        self.targets: PDTargets | None = None  # the PD targets as the tasks hold them
        self.blend: SwitchBlend | None = None
        self.gain: GainInfo | None = None
        self.W_override: dict[str, tuple[np.ndarray, np.ndarray]] = {}  # surface -> (w_force, w_moment) from the panel
        self.Q_scale = {"com": 1.0, "contact": 1.0}
        self.beliefs: dict[str, dict[str, np.ndarray]] = {}  # surface -> {Kfp, Kfd, Ktp, Ktd} replacing the config's

    @property
    def captured(self) -> bool:
        return self.feedback is not None

    @property
    def reference(self) -> BalanceReference | None:
        return self.feedback.reference if self.feedback is not None else None

    def observed_surfaces(self, active: tuple[str, ...]) -> tuple[str, ...]:
        """The contacts an observation must hold: ``active``, the current law's (it becomes the
        previous one at a re-capture) and, during a blend, the previous law's."""
        extra = self.feedback.reference.surfaces if self.feedback is not None else ()
        if self.blend is not None:
            extra += self.blend.previous.reference.surfaces
        return active + tuple(dict.fromkeys(s for s in extra if s not in active))

    # -- per-contact parameters (one merge: defaults, top level, per contact) ---------------------
    def stiffness(self, surface: str) -> dict[str, np.ndarray]:
        """The belief of ``surface``: :meth:`set_belief`'s, else the config's (stiffnesses × ``model.scale``)."""
        if surface in self.beliefs:
            return {n: v.copy() for n, v in self.beliefs[surface].items()}
        m = self.config.model
        k = overlay(STIFFNESS_DEFAULTS, m, m.per_contact.get(surface))
        scale = {"Kfp": m.scale, "Ktp": m.scale}
        return {n: scale.get(n, 1.0) * np.asarray(getattr(k, n), dtype=float) for n in ("Kfp", "Kfd", "Ktp", "Ktd")}

    def set_belief(self, surface: str, stiffness: dict[str, np.ndarray]) -> None:
        """Replace the belief of ``surface`` ({Kfp, Kfd, Ktp, Ktd}, contact-frame 3-vectors); used at the next capture."""
        self.beliefs[surface] = {n: np.broadcast_to(np.asarray(stiffness[n], float), (3,)).copy() for n in ("Kfp", "Kfd", "Ktp", "Ktd")}

    def effective_w(self, surface: str) -> tuple[np.ndarray, np.ndarray]:
        """(w_force, w_moment) of ``surface``: the panel's override, else the config's (base axes)."""
        if surface in self.W_override:
            return self.W_override[surface]
        w = overlay(W_DEFAULTS, self.config.W, self.config.W.per_contact.get(surface))
        return (np.broadcast_to(np.asarray(w.force, float), (3,)).copy(),
                np.broadcast_to(np.asarray(w.moment, float), (3,)).copy())

    def q_contact(self, surface: str) -> list[np.ndarray]:
        q = self.config.Q
        block = overlay(Q_CONTACT_DEFAULTS, q.contact, q.per_contact.get(surface))
        return [np.asarray(getattr(block, n), float) * self.Q_scale["contact"] for n in Q_BLOCKS]

    # -- lifecycle ---------------------------------------------------------------------------------
    def waiting(self, obs: BalanceObservation) -> bool:
        """Before the first capture, once a tick: True when the reference is due now."""
        return self.rest.update(obs, self.dt)

    def capture(self, obs: BalanceObservation, surfaces: tuple[str, ...]) -> GainInfo:
        """Take ``obs`` as the reference of the contacts ``surfaces``; recompute the gain."""
        t0 = _time.perf_counter()
        previous = (self.feedback, self.targets) if self.feedback is not None and self.targets is not None else None
        contacts, kin = [], {}
        for s in surfaces:
            c = obs.contact(s)
            contacts.append(ContactModel(position=c.position, orientation=c.rotation, force=c.force, moment=c.moment,
                                         name=s, **self.stiffness(s)))
            kin[s] = (c.position.copy(), c.rotation.copy())
        R = obs.base_rotation.copy()
        com = obs.com.copy()
        model = ReducedModel(mass=obs.mass, inertia=obs.inertia, contacts=contacts, base_orientation=R, com=com)
        ws = [self.effective_w(s) for s in surfaces]
        trade = TradeOff(model, w_force=[w[0] for w in ws], w_moment=[w[1] for w in ws])
        qc, sc = self.config.Q.com, self.Q_scale["com"]
        Q = state_weights([np.asarray(getattr(qc, n), float) * sc for n in Q_BLOCKS], [self.q_contact(s) for s in surfaces])
        P = input_weights(np.asarray(self.config.P, float), len(surfaces))
        sol = lqr_solve(trade.A_y, trade.B_y, trade.Q_y(Q), P, form=self.config.lqr, dt=self.dt)
        reference = BalanceReference(obs.time, com, R, kin, tuple(surfaces))
        limits = build_limits(self.config.limits, model, sol, P, trade, [self.half_extents.get(s) for s in surfaces],
                              form=self.config.lqr, dt=self.dt)
        self.feedback = Feedback(model, trade, sol.K, reference, self.config.max_acceleration, limits)
        new_targets = PDTargets(obs.plan_com.copy(), obs.plan_base_rotation.copy())
        self.blend = None
        self.targets = new_targets
        if previous is not None and self.config.switch_blend > 0.0:
            self.blend = SwitchBlend(previous[0], previous[1], new_targets, obs.time, self.config.switch_blend)
            self.targets = previous[1]
        count = self.gain.count + 1 if self.gain is not None else 1
        self.gain = GainInfo((_time.perf_counter() - t0) * 1e3, sol.method, count, model.nx)
        return self.gain

    def command(self, obs: BalanceObservation) -> BalanceCommand:
        """This tick's commands (after a capture); advances the blend."""
        if self.feedback is None or self.targets is None:
            raise RuntimeError("CompliantLaw.command before capture")
        out = self.feedback.evaluate(obs)
        if out.limits is not None:
            self.limit_stats.record(out.limits)
        surfaces = self.feedback.reference.surfaces
        u = out.per_contact(surfaces)
        blend = self.blend
        if blend is None:
            return BalanceCommand(out, u, {s: 1.0 for s in surfaces}, self.targets, None)
        a = blend.weight(obs.time, self.dt)
        old = blend.previous.evaluate(obs).per_contact(blend.previous.reference.surfaces)
        mixed, scale = blend.mix(old, u, a)
        self.targets = blend.pd_targets(blend.weight(obs.time + self.dt, self.dt))  # the PD targets of the next tick
        if blend.done(obs.time, self.dt):
            self.blend = None
        return BalanceCommand(out, mixed, scale, self.targets, a)
