"""Every subcommand's ``--help`` shows its own options; ``schema --out`` writes the committed schema;
``--duration`` refuses non-finite and non-positive values before anything is loaded."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "fsm_balance.cli", *args], capture_output=True, text=True, timeout=120, cwd=ROOT)


@pytest.mark.parametrize(("command", "option"), [
    ("run", "--headless"), ("check", "--set"), ("schema", "--states-path"),
    ("compare", "--ladder"), ("report", "--out"), ("reduced-demo", "--json"),
])
def test_subcommand_help_shows_its_options(command: str, option: str) -> None:
    r = _cli(command, "--help")
    assert r.returncode == 0, r.stderr
    assert option in r.stdout


@pytest.mark.parametrize("value", ["nan", "inf", "-1", "0"])
def test_duration_must_be_positive_and_finite(value: str) -> None:
    r = _cli("run", "configs/half_sitting.yaml", "--headless", f"--duration={value}")
    assert r.returncode == 2 and "--duration" in r.stderr and "Traceback" not in r.stderr


def test_schema_out_matches_the_committed_file(tmp_path: Path) -> None:
    out = tmp_path / "s.json"
    r = _cli("schema", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert out.read_text() == (ROOT / "configs" / "scenario.schema.json").read_text()
