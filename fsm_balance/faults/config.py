"""The ``faults:`` list of a scenario: which fault, when, on what (frozen, built strictly).

Kinds and their targets:

- ``ft_nan``, ``ft_dropout``, ``sensor_freeze``: a robot contact surface with a force sensor
  (the F/T reading is NaN, missing, or repeats the sample taken when the fault started);
- ``imu_noise``: no target (white noise of standard deviation ``std`` on the observed base
  orientation [rad] and angular velocity [rad/s]);
- ``encoder_noise``: a joint, or no target for every joint (noise ``std`` [rad] on the observed
  joint angle);
- ``qp_fail``: no target (the whole-body QP reports a failure on every tick of the fault);
- ``joint_stuck``: a joint (the simulator holds it where it was when the fault started, whatever
  the command).

The targets are checked at load time by :func:`check_fault_targets` (file:line, did-you-mean).
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass, field
from typing import Literal

from fsm_balance.config.strict import check, non_negative, positive
from fsm_balance.config.yaml_io import MarkedList, MarkedMap
from fsm_balance.errors import ConfigError, Mark, UnknownNameError

FaultKind = Literal["ft_nan", "ft_dropout", "sensor_freeze", "imu_noise", "encoder_noise", "qp_fail", "joint_stuck"]

SENSOR_KINDS = frozenset({"ft_nan", "ft_dropout", "sensor_freeze"})  # target: a surface with a force sensor
JOINT_KINDS = frozenset({"joint_stuck", "encoder_noise"})  # target: a joint (optional for encoder_noise)
NOISE_KINDS = frozenset({"imu_noise", "encoder_noise"})
NO_TARGET_KINDS = frozenset({"imu_noise", "qp_fail"})


@dataclass(frozen=True)
class FaultConfig:
    """One injected fault, active on the ticks with ``at <= t < at + duration``."""

    at: float = field(metadata=check(non_negative))  # [s] simulated time the fault starts
    kind: FaultKind
    duration: float = field(default=0.1, metadata=check(positive))  # [s]
    target: str | None = None  # a force-sensor surface or a joint (see the module docstring)
    std: float = field(default=0.01, metadata=check(positive))  # noise kinds: [rad] and [rad/s]

    def __check__(self) -> list[tuple[str, str]]:
        if self.target is None and (self.kind in SENSOR_KINDS or self.kind == "joint_stuck"):
            what = "a contact surface with a force sensor" if self.kind in SENSOR_KINDS else "a joint"
            return [("target", f"a {self.kind} fault needs a target: {what}")]
        if self.target is not None and self.kind in NO_TARGET_KINDS:
            return [("target", f"a {self.kind} fault takes no target; remove 'target'")]
        return []

    @property
    def end(self) -> float:
        """[s] the first time the fault is no longer active."""
        return self.at + self.duration


def check_fault_targets(faults: Sequence[FaultConfig], raw: object, *, sensor_surfaces: Collection[str],
                        joints: Collection[str], mark: Mark) -> None:
    """Every fault's target names a surface with a force sensor or a joint, as its kind needs.
    ``raw`` is the YAML ``faults:`` list (for the line of each item), ``mark`` its own place."""
    for i, fault in enumerate(faults):
        if fault.target is None:
            continue
        item = raw[i] if isinstance(raw, MarkedList) and i < len(raw) else None
        where = item.mark_of("target") if isinstance(item, MarkedMap) and "target" in item else \
            raw.mark_of(i) if isinstance(raw, MarkedList) else mark
        path = f"faults[{i}].target"
        if fault.kind in SENSOR_KINDS and fault.target not in sensor_surfaces:
            if not sensor_surfaces:
                raise ConfigError(f"a {fault.kind} fault needs a surface with a force sensor; this robot has none",
                                  mark=where, path=path)
            raise UnknownNameError("surface with a force sensor", fault.target, sensor_surfaces, mark=where, path=path)
        if fault.kind in JOINT_KINDS and fault.target not in joints:
            raise UnknownNameError("joint", fault.target, joints, mark=where, path=path)


def check_on_fault(on_fault: str | None, states: Collection[str], *, mark: Mark) -> None:
    """The fallback state named by ``on_fault`` exists."""
    if on_fault is not None and on_fault not in states:
        raise UnknownNameError("state", on_fault, states, mark=mark, path="on_fault")
