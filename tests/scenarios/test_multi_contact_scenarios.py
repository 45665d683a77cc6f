"""configs/two_hands_table.yaml (4 contacts, thesis §4.3.2 (b)) and configs/contact_sequence.yaml
(hands added and removed while the balance runs): both complete without a fall."""

from __future__ import annotations

import numpy as np
import pytest
from scenario_run import ROOT, Run, run

pytestmark = pytest.mark.slow


def _report(name: str, r: Run) -> None:
    s = r.summary
    print(f"\n{name}: fell={s['fell']} com_error_max={s['com_error_max']} contacts={s['contacts']} push_recovery={s['push_recovery']}")


def _state_at(r: Run, t: float, fsm: str) -> str:
    starts = [e for e in r.ctl.events if e["kind"] == "start" and e.get("fsm") == fsm and e["time"] <= t]
    return starts[-1]["state"]


def test_two_hands_table() -> None:
    r = run(ROOT / "configs/two_hands_table.yaml", 22.5)
    _report("two_hands_table", r)
    assert r.summary["fell"] is False
    done = r.events("add_contact_done")
    assert [(e["surface"], e["reason"]) for e in done] == [("LeftHand", "force"), ("RightHand", "force")]
    last = r.events("balance_reference")[-1]
    assert last["contacts"] == ["LeftFoot", "RightFoot", "LeftHand", "RightHand"]
    assert len(r.ctl.pushes) == 2 and all(p.time > last["time"] + 1.0 for p in r.ctl.pushes)  # both on 4 contacts
    after = r.window(r.ctl.pushes[0].time)
    for s in ("LeftFoot", "RightFoot", "LeftHand", "RightHand"):
        assert np.all(r.contacts[s]["normal_force"][after] >= r.ctl.metrics.min_normal_force), s


def test_contact_sequence() -> None:
    r = run(ROOT / "configs/contact_sequence.yaml", 28.0)
    _report("contact_sequence", r)
    assert r.summary["fell"] is False
    sets = [tuple(e["contacts"]) for e in r.events("balance_reference")]
    assert sets == [("LeftFoot", "RightFoot"), ("LeftFoot", "RightFoot", "LeftHand"),
                    ("LeftFoot", "RightFoot", "LeftHand", "RightHand"), ("LeftFoot", "RightFoot", "RightHand"),
                    ("LeftFoot", "RightFoot")]  # one balance state, re-captured at each change
    assert [e["state"] for e in r.ctl.events if e["kind"] == "start" and e["state"] == "Balance"] == ["Balance"]
    assert [(e["surface"], e["reason"]) for e in r.events("add_contact_done")] == [("LeftHand", "force"), ("RightHand", "force")]
    assert [e["surface"] for e in r.events("remove_contact_done")] == ["LeftHand", "RightHand"]
    stages = [_state_at(r, p.time, "Sequence") for p in r.ctl.pushes]
    assert stages == ["DwellL", "DwellLR", "DwellR", "DwellFeet"]  # a push in each stage
