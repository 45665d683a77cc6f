"""The LIPM stabilizer's log entries (``rigid/...``) and panel elements ("Rigid stabilizer").

Entries (world axes unless said): ``rigid/dcm`` ξ, ``rigid/dcm_error`` e_ξ, ``rigid/dcm_average_error``
ē_ξ, ``rigid/dcm_velocity_error`` ė_ξ, ``rigid/com_acc_desired`` c̈_d, ``rigid/com_acc_command``,
``rigid/com_command``, ``rigid/zmp_desired`` / ``zmp_measured`` / ``zmp_distributed``,
``rigid/wrench_desired`` (force, moment about the origin), ``rigid/dfz_error``, ``rigid/vdc_error``;
per foot ``rigid/<s>/force_target``, ``cop_target``, ``force``, ``cop`` (surface frame).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from fsm_balance.balance.lipm import CoMCommand, DCMFeedback
from fsm_balance.mechanics import Wrench
from fsm_balance.telemetry import Checkbox, Label
from fsm_balance.fsm.api import Ctl

XYZ = ("x", "y", "z")
CATEGORY = ("Rigid stabilizer",)


class StabilizerOwner(Protocol):
    name: str
    enabled: bool
    feet: tuple[str, ...]
    dcm: DCMFeedback
    com_command: CoMCommand
    com_acc: np.ndarray
    desired_force: np.ndarray
    zmp_desired: np.ndarray
    zmp_measured: np.ndarray
    zmp_distributed: np.ndarray
    dfz_error: float
    vdc_error: float
    distribution_failures: int
    foot_tasks: dict[str, Any]
    wrenches: dict[str, Any]


def register_telemetry(owner: StabilizerOwner, ctl: Ctl) -> None:
    real = ctl.real
    vectors: dict[str, Callable[[], np.ndarray]] = {
        "dcm": lambda: owner.dcm.dcm(real.com(), real.com_velocity()),
        "dcm_error": lambda: owner.dcm.dcm_error,
        "dcm_average_error": lambda: owner.dcm.dcm_average,
        "dcm_velocity_error": lambda: owner.dcm.dcm_velocity_error,
        "com_acc_desired": lambda: owner.com_acc,
        "com_acc_command": lambda: owner.com_command.acceleration,
        "com_command": lambda: owner.com_command.position,
        "zmp_desired": lambda: owner.zmp_desired,
        "zmp_measured": lambda: owner.zmp_measured,
        "zmp_distributed": lambda: owner.zmp_distributed,
    }
    units = {"dcm_velocity_error": "m/s", "com_acc_desired": "m/s^2", "com_acc_command": "m/s^2"}
    for name, get in vectors.items():
        ctl.logger.add(owner, f"rigid/{name}", get, unit=units.get(name, "m"), labels=XYZ)
    ctl.logger.add(owner, "rigid/wrench_desired", lambda: np.concatenate([owner.desired_force, np.cross(real.com(), owner.desired_force)]), size=6)
    ctl.logger.add(owner, "rigid/dfz_error", lambda: owner.dfz_error, unit="N")
    ctl.logger.add(owner, "rigid/vdc_error", lambda: owner.vdc_error, unit="m")
    for s in owner.feet:
        task = owner.foot_tasks[s]
        ctl.logger.add(owner, f"rigid/{s}/force_target", lambda task=task: task.target_force, unit="N", labels=XYZ)
        ctl.logger.add(owner, f"rigid/{s}/cop_target", lambda task=task: task.target_cop, unit="m", labels=("x", "y"))
        ctl.logger.add(owner, f"rigid/{s}/force", lambda s=s: np.asarray(owner.wrenches[s][0], float), unit="N", labels=XYZ)
        ctl.logger.add(owner, f"rigid/{s}/cop", lambda s=s: Wrench(*owner.wrenches[s]).cop_or(np.zeros(2)), unit="m", labels=("x", "y"))

    def status() -> str:
        return (f"**{owner.name}**: {'running' if owner.enabled else 'holding the reference'}, feet {', '.join(owner.feet)}  \n"
                f"ω {owner.dcm.omega:.2f} 1/s, distribution failures {owner.distribution_failures}")

    def set_enabled(value: bool) -> None:
        owner.enabled = bool(value)

    ctl.gui.add(owner, CATEGORY, Label("status", status),
                Checkbox("Enabled", lambda: owner.enabled, set_enabled, hint="off: DCM feedback and foot targets off (the CoP admittance stays as started)"))
