"""``fsm-balance tune``: parameter parsing, the YAML snippet, a 2-trial study on SQLite resumed to 4."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from fsm_balance.errors import ConfigError
from fsm_balance.sweep.cli import main
from fsm_balance.sweep.tune import Param, parse_param, yaml_snippet

ROOT = Path(__file__).resolve().parents[2]
CONFIG = str(ROOT / "configs" / "half_sitting.yaml")


def test_params() -> None:
    assert parse_param("states.C.P=0.3:2") == Param("states.C.P", 0.3, 2.0, False)
    assert parse_param("states.C.Q.com.position=1e5:1e8:log") == Param("states.C.Q.com.position", 1e5, 1e8, True)
    assert parse_param("states.C.contact_feedback=control,measured").choices == ("control", "measured")
    for bad in ("P", "P=1:0", "P=0:1:lin", "P=0:10:log", "P=a:b", "P=only"):
        with pytest.raises(ConfigError, match="--param"):
            parse_param(bad)


def test_cmaes_needs_a_continuous_space() -> None:
    optuna = pytest.importorskip("optuna", reason="Optuna is not installed (pip install -e '.[cluster]')")
    from fsm_balance.sweep.tune import make_sampler

    continuous = [parse_param("a=0:1"), parse_param("b=1:10:log")]
    assert isinstance(make_sampler(optuna, "cmaes", continuous, 0), optuna.samplers.CmaEsSampler)
    with pytest.raises(ConfigError, match="--sampler"):
        make_sampler(optuna, "cmaes", [*continuous, parse_param("c=x,y")], 0)


def test_yaml_snippet_nests_the_dotted_keys() -> None:
    text = yaml_snippet(["states.C.Q.com.position=2.5e6", "states.C.W={force: 0.3}", "states.C.contact_feedback=measured"])
    assert yaml.safe_load(text) == {"states": {"C": {"Q": {"com": {"position": 2.5e6}}, "W": {"force": 0.3},
                                                     "contact_feedback": "measured"}}}


@pytest.mark.slow
def test_a_study_on_sqlite_resumes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    optuna = pytest.importorskip("optuna", reason="Optuna is not installed (pip install -e '.[cluster]')")
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    args = ["tune", CONFIG, "--param", "states.Stand.com.stiffness=5:40:log", "--param", "states.Stand.com.weight=100,1000",
            "--storage", storage, "--study", "t", "--duration", "1.2", "--jobs", "2", "--best", str(tmp_path / "best.yaml")]
    assert main([*args, "--trials", "2"]) == 0
    study = optuna.load_study(study_name="t", storage=storage)
    assert len(study.trials) == 2
    assert main([*args, "--trials", "4"]) == 0
    study = optuna.load_study(study_name="t", storage=storage)
    assert [t.state for t in study.trials] == [optuna.trial.TrialState.COMPLETE] * 4
    best = study.best_trial
    assert yaml.safe_load((tmp_path / "best.yaml").read_text())["states"]["Stand"]["com"]["weight"] == int(best.params["states.Stand.com.weight"])
    out = capsys.readouterr().out
    assert " ".join(f"--set {s}" for s in best.user_attrs["set"]) in out
    assert all(r["rerun"].startswith("fsm-balance run") for r in best.user_attrs["runs"])
