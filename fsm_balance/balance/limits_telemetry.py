"""The contact limits' log entries (``balance/limits/...``), registered with the law's other entries.

- ``balance/limits/status``: 0 inactive (u_lqr kept), 1 optimal, 2 softened (rows infeasible,
  least violation), 3 failed (solver error, u_lqr kept) — :data:`~fsm_balance.balance.limits.STATUS_CODE`;
- ``balance/limits/violation`` [N or N.m]: the largest row violation of the returned command;
- ``balance/limits/ms`` [ms]: the projection's wall time;
- ``balance/limits/du`` (6 per contact): u − u_lqr, the projection's change of the command.

Values of the ticks the law projected (NaN otherwise).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

from fsm_balance.balance.compliant_law import BalanceCommand, CompliantLaw
from fsm_balance.balance.limits import STATUS_CODE, LimitsOutcome
from fsm_balance.fsm.api import Ctl


class LimitsOwner(Protocol):
    law: CompliantLaw
    command: BalanceCommand | None


def register_limits_telemetry(owner: LimitsOwner, ctl: Ctl) -> None:
    """Log entries of the projection (nothing when the law keeps no limits)."""
    feedback = owner.law.feedback
    if feedback is None or feedback.limits is None:
        return

    def outcome(pick: Callable[[LimitsOutcome], Any]) -> Callable[[], Any]:
        def get() -> Any:
            cmd = owner.command
            return None if cmd is None or cmd.output.limits is None else pick(cmd.output.limits)
        return get

    ctl.logger.add(owner, "balance/limits/status", outcome(lambda o: float(STATUS_CODE[o.command.status])))
    ctl.logger.add(owner, "balance/limits/violation", outcome(lambda o: o.command.violation), unit="N")
    ctl.logger.add(owner, "balance/limits/ms", outcome(lambda o: o.ms), unit="ms")
    ctl.logger.add(owner, "balance/limits/du", outcome(lambda o: o.command.u - o.u_lqr),
                   size=feedback.model.nu)
