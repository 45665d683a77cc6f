"""A tiny real sweep of configs/half_sitting.yaml: rows with the exact overrides, figures, resume,
a bad value as an error row, a timeout as an error row, identical rows inline / pool / Ray."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path
from typing import Any

import pytest

from fsm_balance.config.loader import load_scenario
from fsm_balance.sweep.cli import main
from fsm_balance.sweep.executors import InlineExecutor, PoolExecutor
from fsm_balance.sweep.runs import RunSpec, run_spec
from fsm_balance.sweep.schedule import point_job, run_jobs
from fsm_balance.sweep.store import read_rows

ROOT = Path(__file__).resolve().parents[2]
CONFIG = str(ROOT / "configs" / "half_sitting.yaml")
DURATION = 1.2  # [s]: past the metrics' 1 s settle time, so contacts have samples
GRID = ["--grid", "states.Stand.com.stiffness=10,30", "--grid", "solver.qp_solver=daqp,nope"]

pytestmark = pytest.mark.slow


def _sweep(out: Path, *extra: str) -> int:
    return main(["sweep", CONFIG, *GRID, "--duration", str(DURATION), "--out", str(out), *extra])


@pytest.fixture(scope="module")
def swept(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("sweep")
    assert _sweep(out, "--jobs", "2") == 0
    return out


def _comparable(summary: dict[str, Any]) -> dict[str, Any]:
    """A summary without its wall-clock numbers."""
    return {k: v for k, v in summary.items() if k != "timing"}


def test_rows_carry_the_exact_overrides_and_rerun(swept: Path) -> None:
    rows = read_rows(swept)
    assert sorted(tuple(r["overrides"]) for r in rows) == sorted(
        (f"states.Stand.com.stiffness={k}", f"solver.qp_solver={s}") for k in (10, 30) for s in ("daqp", "nope"))
    good = [r for r in rows if "error" not in r]
    assert len(good) == 2
    for r in good:
        assert r["summary"]["status"] == "completed" and r["summary"]["sim_time"] == pytest.approx(DURATION)
        assert r["summary"]["overrides"] == r["overrides"]
        words = shlex.split(r["rerun"])
        assert words[:3] == ["fsm-balance", "run", CONFIG] and words[words.index("--duration") + 1] == f"{DURATION:g}"
        assert [words[i + 1] for i, w in enumerate(words) if w == "--set"] == r["overrides"]
        scenario = load_scenario(CONFIG, r["overrides"])  # the row's overrides reproduce the row's scenario
        assert scenario.config.solver.qp_solver == "daqp"
    stiff = {r["overrides"][0]: r["summary"]["contacts"] for r in good}
    assert all(c["samples"] > 0 for cs in stiff.values() for c in cs.values())


def test_a_bad_value_is_a_row_with_its_error(swept: Path) -> None:
    bad = [r for r in read_rows(swept) if "error" in r]
    assert len(bad) == 2
    assert all("solver.qp_solver" in r["error"] and "daqp" in r["error"] and r["summary"] is None for r in bad)


def test_figures_are_written(swept: Path) -> None:
    pngs = sorted(p.name for p in swept.glob("*.png"))
    assert pngs == ["heat_states_Stand_com_stiffness_solver_qp_solver.png", "map_states_Stand_com_stiffness.png"]
    assert all((swept / p).read_bytes()[:4] == b"\x89PNG" for p in pngs)


def test_resume_skips_the_rows_already_done(swept: Path, capsys: pytest.CaptureFixture[str]) -> None:
    lines = (swept / "rows.jsonl").read_text().splitlines()
    assert _sweep(swept, "--jobs", "1") == 0
    assert (swept / "rows.jsonl").read_text().splitlines() == lines
    assert "4 rows" in capsys.readouterr().out


def test_retry_errors_reruns_only_the_failed_rows(swept: Path) -> None:
    before = len((swept / "rows.jsonl").read_text().splitlines())
    assert _sweep(swept, "--jobs", "1", "--retry-errors") == 0
    after = [json.loads(x) for x in (swept / "rows.jsonl").read_text().splitlines()]
    assert len(after) == before + 2 and all("error" in r for r in after[before:])


def test_a_timeout_is_a_row_with_its_error() -> None:
    row = run_spec(RunSpec(CONFIG, (), 30.0, timeout=0.5))
    assert row["error"].startswith("timeout") and row["summary"] is None


def _rows(executor: Any) -> list[dict[str, Any]]:
    specs = [RunSpec(CONFIG, (f"states.Stand.com.stiffness={k}", "solver.qp_solver=daqp"), DURATION) for k in (10, 30)]
    try:
        rows = run_jobs([point_job(s) for s in specs], executor, None, len(specs))
    finally:
        executor.close()
    return [_comparable(r["summary"]) for (r,) in rows]


def test_identical_rows_inline_and_on_the_pool(swept: Path) -> None:
    pool = {r["overrides"][0]: _comparable(r["summary"]) for r in read_rows(swept) if "error" not in r}
    inline = _rows(InlineExecutor())
    assert inline == [pool[f"states.Stand.com.stiffness={k}"] for k in (10, 30)]
    assert _rows(PoolExecutor(2)) == inline


def test_identical_rows_on_ray(monkeypatch: pytest.MonkeyPatch) -> None:
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install -e '.[cluster]')")
    from fsm_balance.sweep.executors import RayExecutor

    # a cluster of this test's own: without address="local" (and with RAY_ADDRESS set), ray.init
    # joins the latest cluster that `ray start` left on this machine, another process's workers
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        assert _rows(RayExecutor("auto")) == _rows(InlineExecutor())
    finally:
        ray.shutdown()


def test_a_bisected_ladder_gives_compare_s_table(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``compare`` is a preset: the same case as a sweep finds the same limits and numbers."""
    from fsm_balance.cli import main as cli_main

    scenario = str(ROOT / "tests" / "control" / "rigid_standing.yaml")
    push = ["--directions", "x", "--push-at", "1.5", "--tail", "1.0", "--criterion", "fall"]
    assert cli_main(["compare", scenario, "--controllers", "Rigid", "--ladder", "60,1000", "--floor", "rigid",
                     "--json", str(tmp_path / "cmp.json"), *push]) == 0
    (case,) = json.loads((tmp_path / "cmp.json").read_text())["cases"]
    capsys.readouterr()
    assert main(["sweep", scenario, "--grid", "states.Balance.base=Rigid", "--floor", "rigid", "--push-ladder", "60,1000",
                 "--search", "bisect", "--jobs", "1", "--out", str(tmp_path / "sweep"), *push]) == 0
    rows = {json.loads(line)["overrides"][-1]: json.loads(line) for line in (tmp_path / "sweep" / "rows.jsonl").read_text().splitlines()}
    assert len(rows) == len(case["runs"]) == 2
    for run, row in zip(case["runs"], sorted(rows.values(), key=lambda r: len(r["overrides"][-1]))):
        assert row["summary"]["fell"] == run["fell"] and row["summary"]["com_error_max"] == run["com_error_max"]
        assert row["summary"]["sim_time"] == run["sim_time"]
    header, _, line, *_ = capsys.readouterr().out.splitlines()
    assert re.split(r"\s{2,}", header)[:5] == ["states.Balance.base", "floor", "direction", "survived [N]", "failed [N]"]
    assert line.split()[:5] == ["Rigid", "rigid", "x", f"{case['max_survived']:g}", f"{case['min_failed']:g}"]


def test_a_crash_is_a_row_with_its_error(tmp_path: Path) -> None:
    """A run killed by a signal (a plugin aborting the process) costs its row only."""
    (tmp_path / "crash").mkdir()
    (tmp_path / "crash" / "boom.py").write_text("import os\n\nos.abort()\n")
    config = tmp_path / "crash.yaml"
    config.write_text(Path(CONFIG).read_text() + "StatesPaths: [crash]\n")
    row = run_spec(RunSpec(str(config), ("timestep=0.005",), DURATION))
    assert row["error"] == "crashed: exit code -6 (SIGABRT)" and row["summary"] is None
    assert row["overrides"] == ["timestep=0.005"]
