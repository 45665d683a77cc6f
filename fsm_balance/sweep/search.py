"""Push ladders: the rungs of one push direction, walked all, climbed, or bisected.

A ladder replaces the scenario's scripted perturbations by one push of each rung's magnitude
[N] along a world axis (``fsm-balance compare``'s ``push_override``). Survival is assumed
monotonic in the magnitude, so ``bisect`` needs about log2(n) runs per ladder and ``linear``
stops at the first failure; ``all`` runs every rung (a robustness map over the magnitude).

:func:`ladder_search` is the one walk, shared by ``compare``'s ``run_case`` and the sweep: a
generator yielding rung indices and receiving whether that rung was survived.
"""

from __future__ import annotations

from collections.abc import Callable, Generator
from dataclasses import dataclass

from fsm_balance.control.compare import parse_direction, parse_ladder, push_override
from fsm_balance.errors import ConfigError, Mark
from fsm_balance.sweep.grid import Level

SEARCHES = ("all", "bisect", "linear")
LadderWalk = Generator[int, bool, None]


def ladder_search(n: int, search: str) -> LadderWalk:
    """Yield the rung indices to run (0 = the smallest push); send back each rung's survival."""
    if search == "all":
        for i in range(n):
            yield i
    elif search == "linear":
        for i in range(n):
            if not (yield i):
                return
    elif search == "bisect":
        lo, hi = -1, n  # invariant: rung lo survived (or lo = -1), rung hi failed (or hi = n)
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if (yield mid):
                lo = mid
            else:
                hi = mid
    else:
        raise ConfigError(f"unknown search '{search}' ({', '.join(SEARCHES)})", mark=Mark("--search", 0))


def drive(walk: LadderWalk, survived: Callable[[int], bool]) -> None:
    """Run a walk to its end with a synchronous outcome (``compare``'s bisection)."""
    try:
        i = next(walk)
        while True:
            i = walk.send(survived(i))
    except StopIteration:
        pass


def expected_runs(n: int, search: str) -> int:
    """Runs a walk of ``n`` rungs takes (bisect: the worst case; linear: at most n)."""
    return max(1, (n).bit_length()) if search == "bisect" else n


@dataclass(frozen=True)
class Ladder:
    """One push direction's rungs: each a :class:`Level` overriding ``perturbations``."""

    direction: str
    magnitudes: tuple[float, ...]  # [N], ascending
    rungs: tuple[Level, ...]
    search: str


def parse_ladders(directions: str, ladder: str, body: str, at: float, duration: float, search: str) -> list[Ladder]:
    """``--directions x,-x --push-ladder 50:400:25`` → one :class:`Ladder` per direction."""
    if search not in SEARCHES:
        raise ConfigError(f"unknown search '{search}' ({', '.join(SEARCHES)})", mark=Mark("--search", 0))
    magnitudes = parse_ladder(ladder)
    out = []
    for d in (x.strip() for x in directions.split(",") if x.strip()):
        unit = parse_direction(d)
        rungs = tuple(Level(f"{d} {m:g} N", (push_override(body, [m * c for c in unit], at, duration),), m) for m in magnitudes)
        out.append(Ladder(d, magnitudes, rungs, search))
    if not out:
        raise ConfigError("give at least one direction", mark=Mark("--directions", 0))
    return out
