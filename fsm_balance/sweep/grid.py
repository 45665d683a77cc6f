"""Sweep axes: ``--grid KEY=VALUES`` and push ladders, crossed into lists of ``--set`` overrides.

``VALUES`` takes one of three forms (values are YAML, as with ``--set``):

- a list ``V1,V2,...`` (split on commas outside ``[]``/``{}``, so lists and maps can be swept),
  each item kept verbatim as the override text;
- a linear range ``lo:hi:step`` (hi included when it falls on the grid; integers stay integers);
- a log range ``log:lo:hi:n``: ``n`` values geometrically spaced from lo to hi (both > 0),
  rounded to 4 significant digits.

An axis is a tuple of :class:`Level`; a level is a label and the overrides it applies (a floor
level sets several keys). :func:`cross` gives every combination, the first axis varying slowest.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from fsm_balance.config.yaml_io import parse_yaml, to_plain
from fsm_balance.errors import ConfigError, Mark

FORMS = "KEY=V1,V2,... (a list of YAML values), KEY=lo:hi:step (a range) or KEY=log:lo:hi:n (n log-spaced values)"
LOG_DIGITS = 4  # significant digits of a log-range value


@dataclass(frozen=True)
class Level:
    """One value of an axis: its label (for tables and figures) and the overrides it applies."""

    label: str
    overrides: tuple[str, ...]
    value: object = None  # the parsed value (a number for numeric axes), for figures


@dataclass(frozen=True)
class Axis:
    name: str  # the swept key, or a name such as "floor" / "push"
    levels: tuple[Level, ...]
    log: bool = False  # log-spaced: figures use a log scale

    def numeric(self) -> bool:
        return all(isinstance(lv.value, (int, float)) and not isinstance(lv.value, bool) for lv in self.levels)


def _bad(text: str, why: str) -> ConfigError:
    return ConfigError(f"{why} in '{text}'; expected {FORMS}", mark=Mark("--grid", 0))


def split_values(text: str) -> list[str]:
    """Split on commas outside ``[]`` / ``{}``."""
    out, depth, cur = [], 0, ""
    for ch in text:
        depth += ch in "[{"
        depth -= ch in "]}"
        if ch == "," and depth == 0:
            out.append(cur.strip())
            cur = ""
        else:
            cur += ch
    return [*out, cur.strip()]


def number_text(value: float | int) -> str:
    """YAML text of a number that reads back as the same number (floats keep a dot)."""
    if isinstance(value, int):
        return str(value)
    text = repr(float(value))
    return text if "." in text or "e" not in text else text.replace("e", ".0e", 1)


def _numbers(text: str, parts: list[str]) -> list[float]:
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise _bad(text, "a range bound is not a number") from None
    if not all(math.isfinite(v) for v in values):
        raise _bad(text, "a range bound is not finite")
    return values


def _range_values(text: str, raw: str) -> tuple[list[float | int], bool]:
    parts = raw.split(":")
    if parts[0].strip().lower() == "log":
        if len(parts) != 4:
            raise _bad(text, "a log range has three fields after 'log:'")
        lo, hi, n = _numbers(text, parts[1:])
        if lo <= 0 or hi <= 0 or n < 1 or n != int(n):
            raise _bad(text, "a log range needs lo > 0, hi > 0 and an integer n >= 1")
        values = [float(f"{v:.{LOG_DIGITS}g}") for v in np.geomspace(lo, hi, int(n))]
        return sorted(set(values), key=values.index), True
    if len(parts) != 3:
        raise _bad(text, "a range is lo:hi:step")
    lo, hi, step = _numbers(text, parts)
    if step <= 0 or hi < lo:
        raise _bad(text, "a range needs step > 0 and hi >= lo")
    count = int(math.floor((hi - lo) / step + 1e-9)) + 1
    integral = all(p.strip().lstrip("+-").isdigit() for p in parts)
    values: list[float | int] = [int(lo) + i * int(step) if integral else float(f"{lo + i * step:.12g}") for i in range(count)]
    return values, False


def parse_grid(text: str) -> Axis:
    """``KEY=VALUES`` → an :class:`Axis` (see the module docstring for the forms)."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key or not raw.strip():
        raise _bad(text, "no KEY=VALUES")
    if any(not k for k in key.split(".")):
        raise _bad(text, f"the key '{key}' has an empty part")
    looks_like_range = ":" in raw and "[" not in raw and "{" not in raw and "," not in raw
    if looks_like_range:
        numbers, log = _range_values(text, raw.strip())
        levels = tuple(Level(number_text(v), (f"{key}={number_text(v)}",), v) for v in numbers)
        return Axis(key, levels, log)
    items = split_values(raw)
    if any(not item for item in items):
        raise _bad(text, "an empty value")
    levels = []
    for item in items:
        value = to_plain(parse_yaml(item, f"--grid {text}"))
        levels.append(Level(item, (f"{key}={item}",), value))
    return Axis(key, tuple(levels))


def cross(axes: list[Axis]) -> list[tuple[Level, ...]]:
    """Every combination of one level per axis (the first axis varies slowest)."""
    return list(itertools.product(*(a.levels for a in axes)))


def overrides_of(point: tuple[Level, ...]) -> tuple[str, ...]:
    return tuple(o for level in point for o in level.overrides)
