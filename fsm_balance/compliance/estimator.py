"""Online estimate of one contact's stiffness and damping per axis (issue 13; SPEC §2).

SPEC §2 models each contact as a 6-axis spring-damper to a rest pose (p_r, R_r), diagonal in
the contact frame:

    f = −Kfp (p_c − p_r) − Kfd ṗ_c,    t = −Ktp Θ(R_c R_rᵀ) − Ktd ω_c

Expressed in the axes of a fixed contact frame R_0 (the rest frame, or any frame fixed to the
environment surface), every axis is then one scalar spring-damper, and
:class:`~fsm_balance.compliance.estimator_axis.AxesEstimator` fits them by gated recursive least
squares. The six axes are (x, y tangential, z normal, tilt about x, tilt about y, yaw); the
result is the model's four 3-vectors Kfp, Kfd, Ktp, Ktd, each with a std per entry.

Inputs (:func:`contact_signals`), per sample:

- deflection ``(R_0ᵀ (p_c − p_0), Θ(R_0ᵀ R_c))`` [m, rad] and rate ``(R_0ᵀ ṗ_c, R_0ᵀ ω_c)``
  [m/s, rad/s] of the robot surface (p_c, R_c) against the reference pose (p_0, R_0);
- the measured wrench, environment on robot, rotated into R_0: the estimator fits the wrench
  on the environment, ``y = −w`` (the spring's restoring sign of SPEC §2).

Where the deflection comes from:

- The robot surface pose and twist come from the kinematics and the base estimate (the
  observer's q, v through ``ctl.real.frame_pose`` / ``frame_velocity``), the wrench from the F/T
  sensors (``ctl.observation.wrenches``, surface frame, about the surface origin). A real robot
  has both; the estimator needs nothing else from the simulator.
- The rest pose does not have to be known: against any fixed reference pose p_0 the model is
  ``y = k (x − x_rest) + d ẋ`` and the constant ``−k x_rest`` (with the preload) is the axis'
  bias term c. So the surface's pose when the contact was made (AddContact) serves as p_0 on a
  real robot. In the simulator the pad's rest frame (``SceneInfo.pads[..].rest_position``,
  ``rest_rotation``: the pad's top-face centre, where its 3 slide + 3 hinge joints act) is also
  available and gives the same k and d. For the tilts, Θ against R_0 and against the rest
  orientation differ by a constant to first order, so the same holds at small angles.
- Measured this way, k and d are those of everything between the surface and the world: in
  MuJoCo the pad in series with the soft sole–pad contact (a slightly softer normal axis, and
  tangential creep of the sole on the pad). ``benchmarks/estimator_check.py`` compares them
  with the pad's own joint deflection and spring wrench, on which the estimator is exact.
- What the model cannot absorb is a contact that is not whole: a sole rolling on its edge
  (CoP at the border) deflects the surface without deflecting the environment, and may land
  back elsewhere on the pad. Such samples must be flagged ``valid=False`` by the caller
  (:meth:`ContactEstimator.update`); the preload, which holds the rest pose, is re-learnt when
  the contact is whole again.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from fsm_balance.compliance.estimator_axis import AxesEstimator, BoolArray, ParameterEstimate
from fsm_balance.compliance.estimator_config import EstimatorConfig
from fsm_balance.compliance.so3 import Array, theta

AXES = ("x", "y", "z", "tilt_x", "tilt_y", "yaw")  # contact frame: x, y tangential, z normal
DAMPING_STD_FLOOR = 0.01  # [-] a zero damping belief gets a prior std of this fraction of damping_max


@dataclass(frozen=True)
class ContactSignals:
    """One estimator sample in the axes of the contact's reference frame."""

    deflection: Array  # (6,) [m x3, rad x3] (R_0ᵀ (p_c − p_0), Θ(R_0ᵀ R_c))
    rate: Array  # (6,) [m/s x3, rad/s x3] (R_0ᵀ ṗ_c, R_0ᵀ ω_c)
    wrench: Array  # (6,) [N x3, N.m x3] environment on robot, about the surface origin


def contact_signals(surface_rotation: ArrayLike, surface_position: ArrayLike, linear_velocity: ArrayLike,
                    angular_velocity: ArrayLike, force: ArrayLike, moment: ArrayLike,
                    reference_rotation: ArrayLike, reference_position: ArrayLike) -> ContactSignals:
    """The estimator's inputs from the surface pose (world <- surface R_c, p_c [m]), its world twist
    [m/s, rad/s], the measured surface-frame wrench on the robot [N, N.m] and the reference (R_0, p_0)."""
    Rc, R0 = np.asarray(surface_rotation, float), np.asarray(reference_rotation, float)
    R0c = R0.T @ Rc
    deflection = np.concatenate([R0.T @ (np.asarray(surface_position, float) - np.asarray(reference_position, float)),
                                 theta(R0c)])
    rate = np.concatenate([R0.T @ np.asarray(linear_velocity, float), R0.T @ np.asarray(angular_velocity, float)])
    wrench = np.concatenate([R0c @ np.asarray(force, float), R0c @ np.asarray(moment, float)])
    return ContactSignals(deflection, rate, wrench)


@dataclass(frozen=True)
class ContactEstimate:
    """The handed-out estimate of one contact (SPEC §2 gains as contact-frame 3-vectors) and its confidence."""

    Kfp: Array  # (3,) [N/m]
    Kfd: Array  # (3,) [N.s/m]
    Ktp: Array  # (3,) [N.m/rad]
    Ktd: Array  # (3,) [N.m.s/rad]
    Kfp_std: Array  # (3,) [N/m] one standard deviation
    Kfd_std: Array  # (3,) [N.s/m]
    Ktp_std: Array  # (3,) [N.m/rad]
    Ktd_std: Array  # (3,) [N.m.s/rad]
    stiffness_ready: BoolArray  # (6,) per axis (AXES): enough excited samples, else the prior is handed out
    damping_ready: BoolArray  # (6,) per axis

    def as_dict(self) -> dict[str, list[float]]:
        """``{Kfp, Kfd, Ktp, Ktd}`` as lists (the run summary's ``extra.balance.estimates`` entry)."""
        return {k: [float(v) for v in getattr(self, k)] for k in ("Kfp", "Kfd", "Ktp", "Ktd")}


class ContactEstimator:
    """The six axes of one contact (:data:`AXES`), started from the controller's belief."""

    def __init__(self, config: EstimatorConfig, Kfp: ArrayLike, Kfd: ArrayLike, Ktp: ArrayLike, Ktd: ArrayLike) -> None:
        self.config = config
        stiffness = np.concatenate([np.broadcast_to(np.asarray(Kfp, float), 3), np.broadcast_to(np.asarray(Ktp, float), 3)])
        damping = np.concatenate([np.broadcast_to(np.asarray(Kfd, float), 3), np.broadcast_to(np.asarray(Ktd, float), 3)])
        configs = [config.axis(i) for i in range(6)]
        rel = config.prior_relative_std
        damping_std = rel * np.maximum(np.abs(damping), DAMPING_STD_FLOOR * np.array([c.damping_max for c in configs]))
        self.axes = AxesEstimator(configs, config.forgetting_factor, config.excitation_window, config.min_samples,
                                  stiffness, damping, rel * np.abs(stiffness), damping_std)
        self.invalid = 0  # samples the caller flagged outside the contact model
        self._interrupted = False  # an invalid stretch since the last valid sample

    def set_normal_stiffness(self, estimate: ParameterEstimate) -> None:
        """Start the normal axis from a first estimate (:func:`first_estimate_from_approach`)."""
        self.axes.set_stiffness(2, estimate.value, estimate.std)

    def update(self, signals: ContactSignals, *, valid: bool = True, moved: bool | None = None) -> BoolArray:
        """One sample; ``valid=False`` (partial contact, no load) skips it. When a skipped sample says
        the surface may have ``moved`` against the environment (default: every skipped sample; e.g.
        it lifted or rolled onto its edge), the next valid sample restarts the preload
        (:meth:`AxesEstimator.restart_contact`); a sample skipped only as a precaution (the CoP near,
        not at, the edge) keeps it.

        Returns the (6, 3) mask of the parameters (k, d, c) each axis updated.
        """
        if not valid:
            self.invalid += 1
            self._interrupted = self._interrupted or moved is None or moved
            return np.zeros((6, 3), dtype=bool)
        if self._interrupted:
            self.axes.restart_contact()
            self._interrupted = False
        return self.axes.update(signals.deflection, signals.rate, -np.asarray(signals.wrench, float))

    @property
    def rejected(self) -> int:
        """Samples with a non-finite entry, skipped."""
        return self.axes.rejected

    def estimate(self) -> ContactEstimate:
        k = [self.axes.stiffness(i) for i in range(6)]
        d = [self.axes.damping(i) for i in range(6)]
        kv, kd = np.array([p.value for p in k]), np.array([p.value for p in d])
        ks, ds = np.array([p.std for p in k]), np.array([p.std for p in d])
        return ContactEstimate(kv[:3], kd[:3], kv[3:], kd[3:], ks[:3], ds[:3], ks[3:], ds[3:],
                               np.array([p.ready for p in k]), np.array([p.ready for p in d]))
