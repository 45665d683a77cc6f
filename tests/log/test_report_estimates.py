"""``fsm-balance report``'s estimates figure: present exactly when the run estimated its contacts, and
plotting the logged belief, estimate and truth."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from loghelpers import ROOT, logged_run

from fsm_balance.log.reader import read_scalars
from fsm_balance.log.report import make_report


def test_estimates_figure(tmp_path: Path) -> None:
    run = logged_run(tmp_path / "run", ROOT / "configs/compliant_standing.yaml", 1.5,
                     ["perturbations=[]", "states.Compliant.model.estimate=true"])
    report = make_report(run.rrd, tmp_path / "report")
    fig = report.figures["estimates"]
    entities = {p.entity for p in fig.series}
    for s in ("LeftFoot", "RightFoot"):
        assert {f"/estimation/{s}/Kfp/{kind}/z" for kind in ("belief", "estimate", "truth")} <= entities
    for p in fig.series:
        t, v = read_scalars(run.rrd, p.entity)
        np.testing.assert_array_equal(p.t, t)
        np.testing.assert_allclose(p.y, v, rtol=1e-12, equal_nan=True)
    truth = next(p for p in fig.series if p.entity == "/estimation/LeftFoot/Kfp/truth/z")
    np.testing.assert_array_equal(truth.y, 2.0e4)  # the scenario's pad, environment.floor.linear_stiffness
    belief = next(p for p in fig.series if p.entity == "/estimation/LeftFoot/Kfp/belief/z")
    assert belief.y[0] == 2.5e4  # the YAML's belief until an estimate is followed
    assert "(estimates.png)" in report.markdown.read_text()
