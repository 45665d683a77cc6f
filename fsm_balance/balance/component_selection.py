"""Whether a scenario runs the persistent balance (:class:`~fsm_balance.balance.component.BalanceComponent`),
and which states its FSM can enter: the scenario's ``balance:`` key, the FSM's states, and the
states that are a balance of their own (``replaces_balance``)."""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING

from fsm_balance.balance.component import BalanceComponent

if TYPE_CHECKING:
    from fsm_balance.control.controller import Controller

log = logging.getLogger("fsm_balance.balance")


def fsm_states(ctl: Controller) -> set[str]:
    """Every state definition the FSM can enter: the init and transition ends, and, recursively,
    the states a Parallel runs (``states``) and a Meta's own ``init`` and ``transitions``."""
    library = ctl.scenario.library
    todo = [ctl.scenario.init] + [n for t in ctl.scenario.transitions for n in (t.source, t.target)]
    seen: set[str] = set()
    while todo:
        name = todo.pop()
        if not isinstance(name, str) or name in seen or name not in library:
            continue
        seen.add(name)
        cfg = library.definition(name).config
        todo.extend(getattr(cfg, "states", None) or ())
        todo.append(getattr(cfg, "init", None))
        for row in getattr(cfg, "transitions", None) or ():
            todo.extend(row[0:3:2] if isinstance(row, (list, tuple)) else ())
    return seen


def replaced(ctl: Controller) -> str | None:
    """A state of the FSM whose type is a balance of its own (``replaces_balance``, e.g. the rigid
    baseline ``RigidStabilizer`` put under ``Balance`` by ``--set``), or None."""
    library = ctl.scenario.library
    return next((n for n in sorted(fsm_states(ctl)) if getattr(library.definition(n).cls, "replaces_balance", False)), None)


def from_scenario(ctl: Controller) -> BalanceComponent | None:
    """The component the scenario's ``balance:`` key asks for (started), or None: no key,
    ``enabled: false``, an FSM that runs a balance of its own (:func:`replaced`), or an FSM none
    of whose states derives from the named definition (``--set states.Balance.base=Stand``):
    the comparison baselines run as they would alone. The key was checked at load time."""
    key = ctl.config.balance
    if key is None or not key.enabled or key.state is None:
        return None
    other = replaced(ctl)
    if other is not None:
        log.info("balance component off: state '%s' runs a balance of its own", other)
        return None
    states = fsm_states(ctl)
    if not any(key.state in ctl.scenario.library.definition(n).chain for n in states):
        log.info("balance component off: no state of the FSM derives from '%s' (e.g. HalfSitting alone)", key.state)
        return None
    component = BalanceComponent("balance", ctl.scenario.library.definition(key.state).config, ctl)
    component.start(ctl)
    return component
