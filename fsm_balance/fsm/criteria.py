"""mc_rtc's completion criteria for tasks: ``timeout``, ``eval``, ``speed``, ``AND``, ``OR``.

``completion: {eval: 1e-3}`` completes when the task's error norm is below 1e-3;
``{AND: [{eval: 0.01}, {speed: 1e-3}]}`` when both hold; ``{timeout: 2.0}`` after 2 s in the
solver. The output string mirrors mc_rtc ("eval", "timeout", "eval AND speed").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from fsm_balance.config.strict import check, key, positive


class Evaluable(Protocol):
    def eval(self) -> float: ...

    def speed(self) -> float: ...


@dataclass(frozen=True, kw_only=True)
class CompletionConfig:
    """Exactly one of the keys; AND/OR take two nested criteria."""

    timeout: float | None = field(default=None, metadata=check(positive))  # [s]
    eval: float | None = field(default=None, metadata=check(positive))  # error norm threshold
    speed: float | None = field(default=None, metadata=check(positive))  # error-rate norm threshold
    AND: tuple[CompletionConfig, CompletionConfig] | None = field(default=None, metadata=key("AND"))
    OR: tuple[CompletionConfig, CompletionConfig] | None = field(default=None, metadata=key("OR"))

    def __check__(self) -> list[tuple[str, str]]:
        given = [k for k in ("timeout", "eval", "speed", "AND", "OR") if getattr(self, k) is not None]
        if len(given) != 1:
            return [(given[1] if len(given) > 1 else "timeout",
                     "a completion criterion needs exactly one of timeout, eval, speed, AND, OR"
                     + (f" (got {', '.join(given)})" if given else ""))]
        return []


class CompletionCriteria:
    """A built criterion: call :meth:`completed` each tick with the task; read :attr:`output`."""

    def __init__(self, config: CompletionConfig, dt: float) -> None:
        self.config = config
        self.dt = dt  # [s] control period
        self.elapsed = 0.0  # [s] since the criterion was built
        self.output = ""
        self._lhs = CompletionCriteria(config.AND[0] if config.AND else config.OR[0], dt) if (config.AND or config.OR) else None
        self._rhs = CompletionCriteria(config.AND[1] if config.AND else config.OR[1], dt) if (config.AND or config.OR) else None

    def tick(self) -> None:
        """Advance time by one control period (call once per tick before :meth:`completed`)."""
        self.elapsed += self.dt
        if self._lhs is not None and self._rhs is not None:
            self._lhs.tick()
            self._rhs.tick()

    def completed(self, task: Evaluable) -> bool:
        c = self.config
        self.output = ""
        if c.timeout is not None:
            done = self.elapsed >= c.timeout - 1e-9
            self.output = "timeout" if done else ""
            return done
        if c.eval is not None:
            done = task.eval() < c.eval
            self.output = "eval" if done else ""
            return done
        if c.speed is not None:
            done = task.speed() < c.speed
            self.output = "speed" if done else ""
            return done
        if self._lhs is None or self._rhs is None:
            return False
        if c.OR is not None:
            for side in (self._lhs, self._rhs):
                if side.completed(task):
                    self.output = side.output
                    return True
            return False
        if self._lhs.completed(task) and self._rhs.completed(task):
            self.output = f"{self._lhs.output} AND {self._rhs.output}"
            return True
        return False
