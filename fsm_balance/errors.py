"""The exception tree of fsm_balance.

Every error a user can cause derives from :class:`FsmBalanceError`. Errors that come from
a configuration file carry where they come from (file, line, key path) and, when the
problem is a name, the valid options and the closest match.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True)
class Mark:
    """A place in a configuration source: a YAML file and line, or a command-line override."""

    source: str  # file path, or "--set" for command-line overrides
    line: int  # 1-based line, 0 when unknown

    def __str__(self) -> str:
        return f"{self.source}:{self.line}" if self.line else self.source


def suggest(name: str, options: Iterable[str]) -> str | None:
    """The closest option to ``name`` (difflib), or None when nothing is close."""
    matches = difflib.get_close_matches(str(name), [str(o) for o in options], n=1, cutoff=0.6)
    return matches[0] if matches else None


def options_text(name: str, options: Iterable[str]) -> str:
    """``did you mean 'x'? valid options: a, b, c`` for an unknown ``name``."""
    opts = sorted({str(o) for o in options})
    hint = suggest(name, opts)
    parts = []
    if hint is not None:
        parts.append(f"did you mean '{hint}'?")
    parts.append("valid options: " + (", ".join(opts) if opts else "(none)"))
    return " ".join(parts)


class FsmBalanceError(Exception):
    """Root of every error fsm_balance raises on purpose."""


class ConfigError(FsmBalanceError):
    """A configuration value is wrong: names the source, the key path and what is expected."""

    def __init__(self, message: str, *, mark: Mark | None = None, path: str = "") -> None:
        self.mark = mark
        self.path = path
        self.detail = message
        where = str(mark) if mark is not None else "<config>"
        key = f" [{path}]" if path else ""
        super().__init__(f"{where}{key}: {message}")


class UnknownKeyError(ConfigError):
    """A mapping holds a key its schema does not define."""


class MissingKeyError(ConfigError):
    """A required key is absent."""


class TypeMismatchError(ConfigError):
    """A value has the wrong type (a string where a number is expected, ...)."""


class UnknownNameError(ConfigError):
    """A name (state, task type, robot, surface, body, joint, ...) that does not exist."""

    def __init__(
        self,
        kind: str,
        name: str,
        options: Iterable[str],
        *,
        mark: Mark | None = None,
        path: str = "",
    ) -> None:
        self.kind = kind
        self.name = name
        self.options = sorted({str(o) for o in options})
        super().__init__(f"unknown {kind} '{name}'; {options_text(name, self.options)}", mark=mark, path=path)


class PluginError(FsmBalanceError):
    """A plugin folder or file (states, tasks, robots) cannot be loaded."""


class RobotModuleError(FsmBalanceError):
    """A robot module is inconsistent (missing URDF, frame not in the model, ...)."""


class ModelError(FsmBalanceError):
    """The reduced compliance model is ill-posed (singular N, bad stiffness, ...)."""


class SolverError(FsmBalanceError):
    """The whole-body QP could not be solved."""


class SimulationError(FsmBalanceError):
    """The physics diverged or produced non-finite values."""


class RuntimeFault(FsmBalanceError):
    """A fault while the simulation runs (after the first tick): a state, a task, the QP or the
    physics failed on a scenario that passed validation. ``fsm-balance run`` ends with exit 4 and
    still writes the summary and the log."""


# The exit status of ``fsm-balance`` for each way a command ends (README, cli.py).
EXIT_OK = 0  # normal end
EXIT_BAD_INPUT = 2  # an FsmBalanceError before any physics: file:line (or the flag) and the fix
EXIT_FELL = 3  # the robot fell or the physics diverged
EXIT_FAULT = 4  # a RuntimeFault while running
