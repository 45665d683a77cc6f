"""The balance's online contact estimation (issue 13): the law's belief follows the estimated compliance.

One :class:`~fsm_balance.compliance.estimator.ContactEstimator` per balanced contact, started
from the law's belief of that contact (or, for a contact AddContact just made, with the normal
stiffness its guarded approach measured: :func:`approach_key` in ``ctl.datastore``; it becomes the
belief too when its std is below ``confidence`` × its value). Each tick
(:meth:`BalanceEstimation.tick`):

1. every balanced contact gets one sample (:func:`contact_signals`): the observed robot's surface
   pose and twist (kinematics and base estimate) against the surface's pose at the contact's
   first sample, and the wrench of the law's observation (F/T sensors, noise included). It is
   *valid* (fed) only while the contact is whole: normal force ≥ ``min_force`` and CoP at least
   ``cop_margin`` inside the sole (:func:`whole`);
2. an estimate is *followed* when its axis is in ``follow``, it is ready and its std is below
   ``confidence`` × its value. Once a followed estimate is more than ``threshold`` (relative) from
   the belief, ``delay`` [s] later every followed estimate of every contact becomes the belief
   (:meth:`CompliantLaw.set_belief`): at most once every ``min_interval`` [s], never during a
   switch blend;
3. once the law has a reference, a belief update recomputes the gain around the *held*
   reference (:func:`held_reference`: the same c*, R*, contact kinematics, reference wrenches and
   PD targets; only K and the model's gains change), and the owner's capture blends from the
   old law to the new one (:mod:`~fsm_balance.balance.blend`): nothing jumps. Before the first
   capture, the belief is simply what that capture uses.

Followed entries are copied as estimated (the estimator clips them to its physical bounds);
entries of axes not followed, or not ready, keep the belief.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from fsm_balance.balance.compliant_law import CompliantLaw
from fsm_balance.balance.estimation_config import EstimationConfig
from fsm_balance.balance.observation import BalanceObservation, ContactObservation
from fsm_balance.compliance.estimator import AXES, ContactEstimate, ContactEstimator, contact_signals
from fsm_balance.compliance.estimator_axis import ParameterEstimate
from fsm_balance.compliance.estimator_config import EstimatorConfig
from fsm_balance.mechanics import Wrench, cop_margin
from fsm_balance.fsm.api import Ctl

GAINS = ("Kfp", "Kfd", "Ktp", "Ktd")  # the belief's keys (contact-frame 3-vectors)
Belief = dict[str, np.ndarray]


def approach_key(surface: str) -> str:
    """``ctl.datastore`` key of the normal stiffness AddContact measured on ``surface`` (a ParameterEstimate)."""
    return f"AddContact::{surface}::normal_stiffness"


@dataclass(frozen=True)
class SurfaceSample:
    """What one tick tells the estimator of one contact: the observed surface and its wrench."""

    rotation: np.ndarray  # world <- surface, observed robot
    position: np.ndarray  # [m] world
    linear_velocity: np.ndarray  # [m/s] world
    angular_velocity: np.ndarray  # [rad/s] world
    force: np.ndarray  # [N] on the robot, world axes
    moment: np.ndarray  # [N.m] on the robot, world axes, about the surface origin
    half_extents: tuple[float, float]  # [m] sole


def whole(sample: SurfaceSample, config: EstimationConfig) -> tuple[bool, bool]:
    """(valid, moved): the contact model holds (loaded, the CoP ``cop_margin`` inside the sole,
    surface frame); and, when it does not, whether the surface may have moved against the
    environment (unloaded, or the CoP within ``restart_margin`` of the edge)."""
    R = sample.rotation
    w = Wrench(R.T @ sample.force, R.T @ sample.moment)
    loaded = w.force[2] >= config.min_force
    margin = cop_margin(w.cop(), sample.half_extents)
    restart = config.cop_margin if config.restart_margin is None else config.restart_margin
    valid = bool(loaded and margin >= config.cop_margin)
    return valid, bool(not valid and (not loaded or margin < restart))


def belief_vector(belief: Belief) -> tuple[np.ndarray, np.ndarray]:
    """(stiffness, damping) (6,) per :data:`AXES` of a belief {Kfp, Kfd, Ktp, Ktd}."""
    b = {n: np.broadcast_to(np.asarray(belief[n], float), (3,)) for n in GAINS}
    return np.concatenate((b["Kfp"], b["Ktp"])), np.concatenate((b["Kfd"], b["Ktd"]))


class ContactEstimation:
    """One contact's estimator, its reference pose (the first sample's) and its last estimate."""

    def __init__(self, surface: str, config: EstimatorConfig, belief: Belief, approach: ParameterEstimate | None) -> None:
        self.surface = surface
        self.estimator = ContactEstimator(config, *(belief[n] for n in GAINS))
        if approach is not None:
            self.estimator.set_normal_stiffness(approach)
        self.approach = approach
        self.reference: tuple[np.ndarray, np.ndarray] | None = None  # (R_0, p_0) world
        self.valid = False  # this tick's sample was fed
        self.estimate: ContactEstimate = self.estimator.estimate()

    def feed(self, sample: SurfaceSample, valid: bool, moved: bool | None = None) -> None:
        if self.reference is None:
            self.reference = (sample.rotation.copy(), sample.position.copy())
        R = sample.rotation
        s = contact_signals(R, sample.position, sample.linear_velocity, sample.angular_velocity,
                            R.T @ sample.force, R.T @ sample.moment, *self.reference)
        self.estimator.update(s, valid=valid, moved=moved)
        self.valid = valid
        self.estimate = self.estimator.estimate()

    def confident(self, follow: np.ndarray, confidence: float) -> tuple[np.ndarray, np.ndarray]:
        """(stiffness, damping) (6,) masks per :data:`AXES`: followed, ready and std < ``confidence`` × value."""
        e = self.estimate
        k_e, d_e = np.concatenate((e.Kfp, e.Ktp)), np.concatenate((e.Kfd, e.Ktd))
        k_ok = follow & e.stiffness_ready & (np.concatenate((e.Kfp_std, e.Ktp_std)) < confidence * k_e)
        d_ok = follow & e.damping_ready & (np.concatenate((e.Kfd_std, e.Ktd_std)) < confidence * d_e)
        return k_ok, d_ok

    def followed(self, belief: Belief, follow: np.ndarray, confidence: float) -> tuple[Belief, float]:
        """The belief with the followed entries replaced (module docstring), and the largest relative move [-]."""
        e = self.estimate
        k_b, d_b = belief_vector(belief)
        k_e, d_e = np.concatenate((e.Kfp, e.Ktp)), np.concatenate((e.Kfd, e.Ktd))
        k_ok, d_ok = self.confident(follow, confidence)
        k, d = np.where(k_ok, k_e, k_b), np.where(d_ok, d_e, d_b)
        moved = max(_relative(k, k_b), _relative(d, d_b))
        return {"Kfp": k[:3], "Kfd": d[:3], "Ktp": k[3:], "Ktd": d[3:]}, moved


def _relative(new: np.ndarray, old: np.ndarray) -> float:
    """max |new − old| / max(|new|, |old|) over the entries (0 where both are 0)."""
    scale = np.maximum(np.abs(new), np.abs(old))
    return float(np.max(np.where(scale > 0.0, np.abs(new - old) / np.where(scale > 0.0, scale, 1.0), 0.0)))


def held_reference(law: CompliantLaw, obs: BalanceObservation) -> BalanceObservation:
    """An observation at ``obs.time`` that *is* the law's reference (state at rest there, reference
    wrenches, the PD targets the law is heading to): capturing it changes the gain and nothing else."""
    fb = law.feedback
    if fb is None or law.targets is None:
        raise RuntimeError("held_reference before the law's first capture")
    ref = fb.reference
    wrenches = fb.reference_wrenches()
    zero = np.zeros(3)
    contacts = tuple(ContactObservation(s, ref.kinematics[s][0].copy(), ref.kinematics[s][1].copy(), zero, zero,
                                        wrenches[s][0].copy(), wrenches[s][1].copy()) for s in ref.surfaces)
    targets = law.blend.targets if law.blend is not None else law.targets
    return BalanceObservation(time=obs.time, com=ref.com.copy(), com_velocity=zero, base_rotation=ref.base_rotation.copy(),
                              base_angular_velocity=zero, mass=fb.model.mass, inertia=fb.model.inertia.copy(), contacts=contacts,
                              plan_com=targets.com.copy(), plan_base_rotation=targets.base_rotation.copy())


class BalanceEstimation:
    """The estimators of the balanced contacts and the belief updates (module docstring)."""

    def __init__(self, config: EstimationConfig, estimator: EstimatorConfig | None = None) -> None:
        self.config = config
        self.estimator_config = estimator or EstimatorConfig()
        self.follow = np.array([a in config.follow for a in AXES])
        self.contacts: dict[str, ContactEstimation] = {}
        self.updates = 0  # belief updates so far
        self.last_update = -np.inf  # [s]
        self.pending_since: float | None = None  # [s] when a followed estimate first crossed the threshold

    def sync(self, law: CompliantLaw, surfaces: Iterable[str], approach: Callable[[str], ParameterEstimate | None]) -> None:
        """Follow the balanced contact set; a new contact's normal belief is its approach's estimate when
        that is confident (std < ``confidence`` × value), and its estimator starts from it in any case."""
        surfaces = tuple(surfaces)
        for s in [s for s in self.contacts if s not in surfaces]:
            del self.contacts[s]
        for s in surfaces:
            if s in self.contacts:
                continue
            first = approach(s)
            belief = law.stiffness(s)
            if first is not None and first.std < self.config.confidence * first.value:
                belief["Kfp"] = np.broadcast_to(belief["Kfp"], (3,)).copy()
                belief["Kfp"][2] = first.value
                law.set_belief(s, belief)
            self.contacts[s] = ContactEstimation(s, self.estimator_config, belief, first)

    def feed(self, samples: dict[str, SurfaceSample]) -> None:
        for s, sample in samples.items():
            if s in self.contacts:
                self.contacts[s].feed(sample, *whole(sample, self.config))

    def propose(self, law: CompliantLaw, time: float) -> dict[str, Belief] | None:
        """The new beliefs when a followed ready estimate moved past the threshold (rate-limited), else None."""
        cfg = self.config
        moves = {s: c.followed(law.stiffness(s), self.follow, cfg.confidence) for s, c in self.contacts.items()}
        if not any(moved > cfg.threshold for _b, moved in moves.values()):
            self.pending_since = None
            return None
        if self.pending_since is None:
            self.pending_since = time
        due = time - self.pending_since >= cfg.delay - 1e-9 and time - self.last_update >= cfg.min_interval - 1e-9
        if not due or law.blend is not None:
            return None
        self.updates += 1
        self.last_update = time
        self.pending_since = None
        return {s: b for s, (b, _m) in moves.items()}

    def tick(self, law: CompliantLaw, obs: BalanceObservation, samples: dict[str, SurfaceSample],
             approach: Callable[[str], ParameterEstimate | None]) -> BalanceObservation | None:
        """Feed this tick's samples and move the belief; the observation to capture when the gain is due."""
        self.sync(law, samples, approach)
        self.feed(samples)
        beliefs = self.propose(law, obs.time)
        if beliefs is None:
            return None
        for s, b in beliefs.items():
            law.set_belief(s, b)
        return held_reference(law, obs) if law.captured else None

    def ready(self) -> bool:
        """True when every balanced contact's followed stiffness estimates are ready and confident
        (std < ``confidence`` × value): what an identification motion (states/excite.py) waits for."""
        return bool(self.contacts) and all(
            np.array_equal(c.confident(self.follow, self.config.confidence)[0], self.follow) for c in self.contacts.values())

    def estimates(self) -> dict[str, dict[str, list[float]]]:
        """``extra.balance.estimates``: {surface: {Kfp, Kfd, Ktp, Ktd}} [SI], the current estimates."""
        return {s: c.estimate.as_dict() for s, c in self.contacts.items()}


def surface_samples(ctl: Ctl, obs: BalanceObservation, surfaces: Iterable[str]) -> dict[str, SurfaceSample]:
    """This tick's samples from ``ctl.real`` (the observed robot) and the law's observation (wrenches)."""
    out = {}
    for s in surfaces:
        R, p = ctl.real.frame_pose(s)
        v, w = ctl.real.frame_velocity(s)
        c = obs.contact(s)
        out[s] = SurfaceSample(np.asarray(R, float), np.asarray(p, float), np.asarray(v, float), np.asarray(w, float),
                               c.force, c.moment, tuple(ctl.module.surfaces[s].half_extents))
    return out
