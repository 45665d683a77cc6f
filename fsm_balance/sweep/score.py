"""The tuning score of one run (lower is better), ported from ``benchmarks/tune_compliant.py``.

    J = Σ_pushes 1e3 · peak [mm]                                     (per-push CoM error peaks)
      + Σ_pushes (2 · t_s + w_settle · max(0, t_s - 2))              (t_s: 3 mm settle time [s];
                                                                      a push that never settles: 3 s)
      + 100 · (pushes expected - pushes measured)                    (the run stopped early)
      + Σ_contacts (w_cop · 1e3 · max(0, 5 mm - CoP margin min)      (margin [m])
                    + w_lift · lifted ticks)
      + w_fric · max(0, friction ratio max - 0.3)                    (50 when unbounded or unknown)

and a fall or an error scores :data:`FALL`. Default weights :data:`WEIGHTS`
(``--weights '{"fric": 20}'`` changes some).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from fsm_balance.sweep.runs import Row

FALL = 1.0e6  # the score of a fall or a failed run
WEIGHTS = {"settle": 10.0, "lift": 3.0, "fric": 100.0, "cop": 2.0}
SETTLE_FREE = 2.0  # [s] settle time without the w_settle penalty
NEVER_SETTLED = 3.0  # [s] counted for a push that never settles
COP_MARGIN_TARGET = 0.005  # [m]
FRICTION_FREE = 0.3  # friction ratio without penalty
FRICTION_UNBOUNDED = 50.0  # the penalty of an unbounded (a sole unloaded) or unknown friction ratio
MISSING_PUSH = 100.0  # per expected push without a recovery window


def score(summary: Mapping[str, Any], n_pushes: int, weights: Mapping[str, float] = WEIGHTS) -> float:
    """J of one run summary (see the module docstring); ``n_pushes`` expected pushes."""
    w = {**WEIGHTS, **weights}
    if summary["fell"]:
        return FALL
    recovery = summary["push_recovery"]
    j = sum(1e3 * p["com_error_peak"] for p in recovery)
    for p in recovery:
        t = NEVER_SETTLED if p["settle_time"] is None else float(p["settle_time"])
        j += w["settle"] * max(0.0, t - SETTLE_FREE) + 2.0 * t
    j += MISSING_PUSH * max(0, n_pushes - len(recovery))
    for contact in summary["contacts"].values():
        margin = contact["cop_margin_min"]
        if margin is not None and margin < COP_MARGIN_TARGET:
            j += w["cop"] * 1e3 * (COP_MARGIN_TARGET - margin)
        j += w["lift"] * contact["lifted_ticks"]
    fr = summary.get("friction_ratio_max")
    if summary.get("friction_ratio_unbounded") or fr is None:
        j += FRICTION_UNBOUNDED
    elif fr > FRICTION_FREE:
        j += w["fric"] * (fr - FRICTION_FREE)
    return float(j)


def row_score(row: Row, n_pushes: int, weights: Mapping[str, float] = WEIGHTS) -> float:
    """The score of a row; :data:`FALL` for a row with an error."""
    if "error" in row or row.get("summary") is None:
        return FALL
    return min(FALL, score(row["summary"], n_pushes, weights))
