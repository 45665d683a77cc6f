"""Per-state CoM tracking and contact events of one headless run (issue 9's "real CoM vs plan
while moving", the palm contact time, the standing-still fall).

    python benchmarks/state_errors.py configs/hand_on_table.yaml 21
    python benchmarks/state_errors.py configs/hand_on_table.yaml 21 states.Compliant.external_wrenches=normal
    python benchmarks/state_errors.py configs/hand_on_table.yaml 200 --every 10   # standing still: a line every 10 s

Prints when each state starts, the contact events, the largest real-CoM error to ``ctl.com_reference``
per state (the balance's moving reference c*(t) while it runs), the push peaks and, with
``--every``, a line of CoM error and per-contact (normal force [N], friction ratio, CoP margin [mm]).
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

from fsm_balance.config.loader import load_scenario
from fsm_balance.control.controller import Controller
from fsm_balance.control.loop import Ending, run_controller

EVENTS = ("add_contact_done", "add_contact_timeout", "remove_contact_done", "push", "fault")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("config", type=Path)
    ap.add_argument("duration", type=float, help="[s] simulated")
    ap.add_argument("overrides", nargs="*", help="KEY=VALUE, as fsm-balance run --set")
    ap.add_argument("--every", type=float, default=None, help="[s] print a line this often")
    args = ap.parse_args()
    ctl = Controller(load_scenario(args.config, args.overrides))
    current: list[str | None] = [None]
    peak: dict[str, float] = defaultdict(float)
    due = [0.0]

    def tick(c: Controller) -> None:
        state = c.executor.curr_state
        if state != current[0]:
            print(f"{c.time:8.3f} s  state {state}")
            current[0] = state
        if c.com_error is not None:
            peak[state] = max(peak[state], c.com_error)
        if args.every is not None and c.time + 1e-9 >= due[0]:
            due[0] += args.every
            contacts = {s: (round(x.normal_force, 1), round(x.friction_ratio, 2), round(1e3 * x.cop_margin, 1))
                        for s, x in c.contact_samples.items()}
            print(f"{c.time:8.2f} s  com error {1e3 * (c.com_error or 0.0):6.1f} mm  {contacts}", flush=True)

    summary = run_controller(ctl, Ending(args.duration), tick).to_json()
    for e in ctl.events:
        if e["kind"] in EVENTS:
            print(f"{e['time']:8.3f} s  {e['kind']} {e.get('surface', e.get('force', ''))}")
    print(f"fell {summary['fell']} at {summary['sim_time']:.2f} s; com_error_max {1e3 * summary['com_error_max']:.1f} mm")
    for state, value in peak.items():
        print(f"  {state:14s} CoM error max {1e3 * value:6.1f} mm")
    for r in summary["push_recovery"]:
        print(f"  push at {r['time']:.2f} s: peak {1e3 * r['com_error_peak']:.1f} mm, settled in {r['settle_time']} s")


if __name__ == "__main__":
    main()
