"""``com``: the centre of mass towards a world target (thesis eq. 5.7).

e = c* − c [m], ė = ċ* − ċ, J = J_com (3, nv), J̇ v = the CoM acceleration at q̈ = 0.
The target defaults to the CoM when the task is created; mc_rtc's keys set it (below). ``above``
reads the surfaces on :func:`~fsm_balance.fsm.api.placement_robot`: the observed robot while the
balance runs, whose law moves the control robot's contact limbs by centimetres after a push, so a
target placed over the control feet at a state's start would inherit that (hand_on_table: a +x push
in Shift put Lift's target 37 mm further forward); else (and without a controller) the control robot.

    type: com
    weight: 100.0
    stiffness: 20.0
    target: [0.0, 0.0, 0.80]     # absolute target [m] (else the current CoM); mc_rtc's `com:` also works
    above: [LeftFoot, RightFoot] # x, y at the middle of these surfaces (z kept)
    move_com: [0.0, 0.0, -0.02]  # then displaced by this offset [m] (world)
    dimWeight: [1, 1, 0.1]
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from fsm_balance.config.strict import Vec3, ref
from fsm_balance.fsm.api import Ctl, placement_robot
from fsm_balance.robot.model import RobotModel
from fsm_balance.solver.task import Array, Task, TaskConfig


@dataclass(frozen=True, kw_only=True)
class CoMConfig(TaskConfig):
    target: Vec3 | None = None  # [m] world
    com: Vec3 | None = None  # [m] world, mc_rtc's spelling of `target`
    above: list[str] = field(default_factory=list, metadata=ref("surface"))
    move_com: Vec3 = (0.0, 0.0, 0.0)  # [m] world offset applied last

    def __check__(self) -> list[tuple[str, str]]:
        if self.target is not None and self.com is not None:
            return [("com", "give the target once: 'target' or its mc_rtc spelling 'com'")]
        return []


class CoMTask(Task):
    fixed_dimension = 3
    """Centre-of-mass position task (3 rows, world axes)."""

    Config: ClassVar[type[TaskConfig]] = CoMConfig
    placo_kind: ClassVar[str | None] = "com"

    def __init__(self, name: str, config: CoMConfig, model: RobotModel, ctl: Ctl = None) -> None:
        super().__init__(name, config, model, ctl)
        self._init_dim_weight(3)
        given = config.target if config.target is not None else config.com
        target = model.com() if given is None else np.array(given, dtype=float)
        if config.above:
            placed = model if ctl is None else placement_robot(ctl)
            target[:2] = np.mean([placed.frame_pose(s)[1][:2] for s in config.above], axis=0)
        self.target: Array = target + np.asarray(config.move_com, dtype=float)  # [m]
        self.target_velocity: Array = np.zeros(3)  # [m/s]
        self.target_acceleration: Array = np.zeros(3)  # [m/s^2]

    def set_target(self, com: Array) -> None:
        """Absolute world target [m]."""
        self.target = np.array(com, dtype=float).reshape(3)
        self.invalidate()

    def reset(self) -> None:
        """Target = the current CoM, zero target velocity and acceleration."""
        self.target = self.model.com()
        self.target_velocity = np.zeros(3)
        self.target_acceleration = np.zeros(3)
        self.invalidate()

    def move_target(self, offset: Array) -> None:
        """Displace the target by ``offset`` [m] (world)."""
        self.target = self.target + np.asarray(offset, dtype=float)
        self.invalidate()

    def set_target_velocity(self, velocity: Array) -> None:
        self.target_velocity = np.array(velocity, dtype=float).reshape(3)
        self.invalidate()

    def set_target_acceleration(self, acceleration: Array) -> None:
        self.target_acceleration = np.array(acceleration, dtype=float).reshape(3)
        self.invalidate()

    def compute(self) -> None:
        m = self.model
        self._error = self.target - m.com()
        self._error_dot = self.target_velocity - m.com_velocity()
        self._jacobian = m.com_jacobian()
        self._jdot_v = m.com_jdot_v()
        self._feedforward = self.target_acceleration


TASKS = {"com": CoMTask}
