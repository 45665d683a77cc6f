"""``fsm-balance compare``: argument parsing, bad input before physics, a tiny ladder's table."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fsm_balance.cli import main as cli_main
from fsm_balance.config.loader import load_scenario
from fsm_balance.control.compare import CaseResult, RunResult, floor_overrides, parse_direction, parse_ladder, run_case
from fsm_balance.errors import ConfigError

SCENARIO = Path(__file__).with_name("rigid_standing.yaml")


def test_ladder_and_directions() -> None:
    assert parse_ladder("50:150:25") == (50.0, 75.0, 100.0, 125.0, 150.0)
    assert parse_ladder("200,50,100,50") == (50.0, 100.0, 200.0)
    assert parse_direction("-x") == (-1.0, 0.0, 0.0) and parse_direction("+y") == (0.0, 1.0, 0.0)
    for bad in ("50:10:5", "50:100:0", "a,b", "-5,10", ""):
        with pytest.raises(ConfigError, match="--ladder"):
            parse_ladder(bad)
    with pytest.raises(ConfigError, match="--directions"):
        parse_direction("forward")


def test_floor_overrides_switch_and_keep_pad_gains() -> None:
    rigid = load_scenario(SCENARIO)
    pads = floor_overrides(rigid, "pads", None)
    on_pads = load_scenario(SCENARIO, pads)
    assert on_pads.config.environment.floor.type == "pads"
    assert on_pads.config.environment.floor.linear_stiffness == 2.0e4
    custom = load_scenario(SCENARIO, floor_overrides(rigid, "pads", (3e4, 1000.0, 400.0, 15.0)))
    assert custom.config.environment.floor.angular_stiffness == 400.0
    back = load_scenario(SCENARIO, [*pads, *floor_overrides(custom, "rigid", None)])
    assert back.config.environment.floor.type == "rigid" and back.config.environment.floor.linear_stiffness is None
    kept = floor_overrides(custom, "pads", None)  # a scenario on pads keeps its own gains
    assert kept == ["environment.floor.type=pads"]


@pytest.mark.parametrize("args", [
    ["--controllers", "Rigid,Nope"],
    ["--selector", "Missing"],
    ["--floor", "ice"],
    ["--ladder", "10:5:1"],
    ["--set", "states.Rigid.dcm_tracking.prp=1"],
])
def test_bad_input_exits_2_before_physics(args: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert cli_main(["compare", str(SCENARIO), *args]) == 2
    assert "error:" in capsys.readouterr().err


def test_bisection_finds_the_largest_survived_rung(monkeypatch: pytest.MonkeyPatch) -> None:
    """Bisection over a monotone outcome: log2(n) runs, the boundary rungs reported."""
    import fsm_balance.control.compare as compare

    calls: list[float] = []

    def fake(case: object, magnitude: float) -> RunResult:
        calls.append(magnitude)
        ok = magnitude <= 130.0
        return RunResult(magnitude, ok, not ok, "", 0.0, 0.01, 0.001, 0.1, 0.02 if ok else -0.1, 0, 0, 0.0)

    monkeypatch.setattr(compare, "run_push", fake)
    case = compare.Case(str(SCENARIO), (), "Rigid", "rigid", "x", (1.0, 0.0, 0.0), "WAIST_R_S", 2.0, 0.1, 1.0,
                        parse_ladder("25:400:25"), "bisect")
    result: CaseResult = run_case(case)
    assert (result.max_survived, result.min_failed) == (125.0, 150.0)
    assert len(calls) <= 5 and sorted(calls) == [r.magnitude for r in result.runs]
    linear = run_case(compare.Case(**{**case.__dict__, "search": "linear"}))
    assert (linear.max_survived, linear.min_failed) == (125.0, 150.0) and len(linear.runs) == 6


@pytest.mark.slow
def test_compare_prints_a_table(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cmp.json"
    code = cli_main(["compare", str(SCENARIO), "--controllers", "Rigid", "--directions", "x", "--ladder", "60,1000",
                     "--floor", "rigid", "--push-at", "1.5", "--tail", "1.0", "--json", str(out)])
    assert code == 0
    text = capsys.readouterr().out
    assert "criterion: survived = no fall" in text
    header = next(line for line in text.splitlines() if line.startswith("controller"))
    for column in ("floor", "dir", "survived [N]", "failed [N]", "CoM err max [mm]", "friction max", "CoP margin min [mm]"):
        assert column in header
    row = next(line for line in text.splitlines() if line.startswith("Rigid"))
    assert row.split()[:5] == ["Rigid", "rigid", "x", "60", "1000"]
    data = json.loads(out.read_text())
    (case,) = data["cases"]
    assert case["max_survived"] == 60.0 and case["min_failed"] == 1000.0
    assert [r["magnitude"] for r in case["runs"]] == [60.0, 1000.0]
    assert case["runs"][0]["survived"] and case["runs"][0]["cop_margin_min"] > 0.0
    assert case["runs"][1]["fell"]
