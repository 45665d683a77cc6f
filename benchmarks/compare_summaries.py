"""Behaviour unchanged? Compare two folders of run summaries scenario by scenario: same ``fell``,
same states visited and final state, CoM error peak and per-push peaks within 0.1 mm.

Make a folder of summaries from a tree (every shipped scenario, headless, no log):

    mkdir -p /tmp/before && for c in configs/*.yaml; do \\
        fsm-balance run $c --headless --no-log --summary /tmp/before/$(basename $c .yaml).json; done

then, after the change, the same into /tmp/after, and:

    python benchmarks/compare_summaries.py /tmp/before /tmp/after     # exit 1 when anything moved
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

TOLERANCE = 1e-4  # [m] on CoM peaks


def differences(before: dict[str, Any], after: dict[str, Any]) -> list[str]:
    out = [f"{k}: {before.get(k)} -> {after.get(k)}" for k in ("fell", "states_visited", "final_state") if before.get(k) != after.get(k)]
    b, a = before.get("com_error_max"), after.get("com_error_max")
    if b is not None and a is not None and abs(b - a) > TOLERANCE:
        out.append(f"com_error_max: {b * 1e3:.3f} -> {a * 1e3:.3f} mm")
    bp = [p.get("com_error_peak") for p in before.get("push_recovery", [])]
    ap = [p.get("com_error_peak") for p in after.get("push_recovery", [])]
    if len(bp) != len(ap) or any(x is not None and y is not None and abs(x - y) > TOLERANCE for x, y in zip(bp, ap)):
        out.append(f"push peaks: {bp} -> {ap}")
    return out


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    base, new = map(Path, argv)
    same = True
    for b in sorted(base.glob("*.json")):
        n = new / b.name
        if not n.exists():
            print(f"{b.stem}: missing in {new}")
            same = False
            continue
        before, after = json.loads(b.read_text()), json.loads(n.read_text())
        diff = differences(before, after)
        print(f"{b.stem}: {'same' if not diff else '; '.join(diff)}  (com_error_max {before.get('com_error_max')} -> {after.get('com_error_max')})")
        same &= not diff
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
