"""Re-linearisation of the compliant law around the moving reference, off the control tick.

A gain costs more than a tick (the reduced model, the trade-off and the discrete LQR: ~6–10 ms for
2–3 contacts on an idle core against a 5 ms period), so while the reference moves the
:class:`~fsm_balance.balance.component.BalanceComponent` does not re-capture inside the tick: it
hands the observation to :class:`Relinearization`, which captures it on a scratch
:class:`~fsm_balance.balance.CompliantLaw` in a worker thread (numpy/LAPACK release the GIL) and
gives the result back ``latency`` [s] later, at a fixed tick — the run stays deterministic; the
tick only waits if the worker is late (``wait_ms_max``: the longest wait). The owner then installs it with the switch
blend (:func:`install`), the PD targets unchanged. After a motion, :class:`AfterMotion` asks for one more
at rest.
"""

from __future__ import annotations

import dataclasses
import time as _time
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np

from fsm_balance.balance.blend import SwitchBlend
from fsm_balance.balance.compliant_law import CompliantLaw, GainInfo
from fsm_balance.balance.component_reference import relative_reference
from fsm_balance.balance.observation import BalanceObservation
from fsm_balance.balance.rest import RestDetector


@dataclasses.dataclass(frozen=True)
class Pending:
    """A capture under way: the worker's future, its scratch law and what installing needs."""

    future: Future[GainInfo]
    scratch: CompliantLaw
    surfaces: tuple[str, ...]
    due: float  # [s] the tick it is installed at
    offset: np.ndarray  # [m] δ at the capture
    rotation: np.ndarray  # R at the capture, world <- base


class Relinearization:
    """One worker thread; at most one capture under way."""

    def __init__(self, latency: float) -> None:
        self.latency = latency  # [s]
        self.pending: Pending | None = None
        self.wait_ms_max = 0.0  # [ms] the longest an install waited for the worker
        self._pool: ThreadPoolExecutor | None = None

    def submit(self, law: CompliantLaw, obs: BalanceObservation, surfaces: tuple[str, ...], offset: np.ndarray) -> None:
        """Capture ``obs`` (the real geometry, :func:`~.component_reference.true_geometry`) on a
        copy of ``law``'s tuning, installed ``latency`` after ``obs.time``."""
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="balance-gain")
        scratch = CompliantLaw(law.config, dt=law.dt, half_extents=law.half_extents)
        scratch.beliefs = {s: {n: v.copy() for n, v in b.items()} for s, b in law.beliefs.items()}
        scratch.W_override = dict(law.W_override)
        scratch.Q_scale = dict(law.Q_scale)
        future = self._pool.submit(scratch.capture, obs, surfaces)
        self.pending = Pending(future, scratch, surfaces, obs.time + self.latency, offset.copy(), obs.base_rotation.copy())

    def due(self, time: float) -> bool:
        return self.pending is not None and time >= self.pending.due - 1e-9

    def cancel(self) -> None:
        """The contact set changed: the capture under way is for the old one."""
        self.pending = None

    def take(self) -> tuple[Pending, GainInfo]:
        """The due capture (waits for the worker if it is late)."""
        pending, self.pending = self.pending, None
        t0 = _time.perf_counter()
        gain = pending.future.result()
        self.wait_ms_max = max(self.wait_ms_max, (_time.perf_counter() - t0) * 1e3)
        return pending, gain

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None


class AfterMotion:
    """One more re-linearisation once the robot is at rest after the reference moved.

    The periodic re-linearisations during a motion take the contacts' kinematics and wrenches as
    they are at that moment, deflected by the motion (:func:`~.component_reference.balanced_wrenches`
    corrects the wrenches to the equilibrium of c*(t), the kinematics stay). The last one stays the
    law's reference when the motion ends, and the law then holds a steady offset: after a CoM sway
    (states/excite.py) compliant_standing's CoM sat (−3.5, 3.3) mm off for good; one re-linearisation
    at rest brought it to (0.6, −0.4) mm. So after a motion (:meth:`moved`), once the reference is
    still and the robot at rest (the capture's test, :class:`~.rest.RestDetector`, for its
    ``settle_time``), :meth:`due` says so, once."""

    def __init__(self, rest: RestDetector) -> None:
        self.rest = rest  # its ``still`` test and ``settle_time``; its own counters are not used
        self.pending = False  # a motion has re-linearised since the last rest
        self.still_time = 0.0  # [s]

    def moved(self) -> None:
        self.pending = True
        self.still_time = 0.0

    def due(self, obs: BalanceObservation, dt: float, reference_moving: bool) -> bool:
        """Advance by ``dt`` [s]; True (once per motion) when the re-linearisation at rest is due."""
        if not self.pending or reference_moving or not self.rest.still(obs):
            self.still_time = 0.0
            return False
        self.still_time += dt
        if self.still_time < self.rest.config.settle_time:
            return False
        self.pending = False
        return True


def install(law: CompliantLaw, pending: Pending, gain: GainInfo, time: float) -> GainInfo:
    """Make the scratch law's feedback ``law``'s own, its reference in the moving frame, with the
    switch blend from the current one (eq. of :mod:`~fsm_balance.balance.blend`); the PD targets
    stay. Returns the new :class:`GainInfo` (``count`` continues ``law``'s)."""
    fb = pending.scratch.feedback
    fb = dataclasses.replace(fb, reference=relative_reference(fb.reference, pending.offset, pending.rotation))
    previous = law.feedback
    law.feedback = fb
    if previous is not None and law.targets is not None and law.config.switch_blend > 0.0:
        law.blend = SwitchBlend(previous, law.targets, law.targets, time, law.config.switch_blend)
    count = law.gain.count + 1 if law.gain is not None else 1
    law.gain = GainInfo(gain.ms, gain.method, count, gain.nx)
    return law.gain
