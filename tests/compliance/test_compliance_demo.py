"""reduced-demo (thesis §3.2.2) on a shortened run: force feedback must cut the steady force error."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fsm_balance.compliance.demo import build_models, main, run_demo


@pytest.fixture(scope="module")
def result(tmp_path_factory: pytest.TempPathFactory) -> dict:
    return run_demo(tmp_path_factory.mktemp("reduced_demo"), duration=5.0, dt=0.004)


def test_force_feedback_reduces_the_steady_force_error(result: dict) -> None:
    plain, feedback = result["runs"]["W=0"], result["runs"]["W=0.75"]
    assert plain["contact2_force_error_N"] > 1.0  # the modelling error is visible without feedback
    assert feedback["contact2_force_error_N"] < 0.5 * plain["contact2_force_error_N"]
    assert feedback["contact2_moment_error_Nm"] < plain["contact2_moment_error_Nm"]


def test_com_converges_in_both_runs(result: dict) -> None:
    for run in result["runs"].values():
        assert run["com_error_final_m"] < 5e-3


def test_four_figures_are_written(result: dict) -> None:
    paths = [Path(p) for p in result["figures"]]
    assert len(paths) == 4
    for p in paths:
        assert p.suffix == ".png" and p.stat().st_size > 1000
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_environment_shares_the_controllers_rest_pose_but_is_stiffer() -> None:
    ctrl, env = build_models()
    for c, e in zip(ctrl.contacts, env.contacts):
        np.testing.assert_allclose(e.rest_position, c.rest_position, atol=1e-12)
        np.testing.assert_allclose(e.rest_orientation, c.rest_orientation, atol=1e-12)
        np.testing.assert_allclose(c.Kfp, 0.9 * e.Kfp)
        np.testing.assert_allclose(c.Ktd, 0.9 * e.Ktd)


def test_main_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--json", "--duration", "0.2"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["runs"]) == {"W=0", "W=0.75"}
    assert out["thesis_W=0"] == {"force_error_N": 10.53, "moment_error_Nm": 0.73}
