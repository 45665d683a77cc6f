"""The real ``yaml-language-server`` (npm) reads the shipped configs' schema line: typos and wrong
types are flagged on their lines, and completion inside a CompliantBalance state offers its keys."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from lsp_client import LspClient

ROOT = Path(__file__).resolve().parents[2]
SERVER = shutil.which("yaml-language-server")
pytestmark = pytest.mark.skipif(SERVER is None, reason="yaml-language-server is not installed (npm install -g yaml-language-server; .ci/run does)")


def _copy(tmp_path: Path, name: str) -> list[str]:
    shutil.copy(ROOT / "configs" / "scenario.schema.json", tmp_path / "scenario.schema.json")
    return (ROOT / "configs" / name).read_text().splitlines()


def _line_of(lines: list[str], needle: str) -> int:
    return next(i for i, line in enumerate(lines) if needle in line)


@pytest.fixture()
def client(tmp_path: Path) -> LspClient:
    c = LspClient([str(SERVER), "--stdio"])
    c.initialize(tmp_path.as_uri())
    yield c
    c.close()


def test_misspelt_key_and_wrong_type_are_flagged_on_their_lines(client: LspClient, tmp_path: Path) -> None:
    lines = _copy(tmp_path, "compliant_standing.yaml")
    assert lines[0].startswith("# yaml-language-server: $schema=")
    base = _line_of(lines, "base: CompliantBalance")
    lines.insert(base + 1, "    Wx: {force: 0.5}")  # a misspelt key in a state
    ts = _line_of(lines, "timestep:")
    lines[ts] = "timestep: fast"  # a wrong type
    path = tmp_path / "edited.yaml"
    path.write_text("\n".join(lines) + "\n")
    client.open(path.as_uri(), path.read_text())
    diags = client.diagnostics(path.as_uri())
    by_line = {d["range"]["start"]["line"]: d["message"] for d in diags}
    assert base + 1 in by_line and "Wx" in by_line[base + 1], by_line
    assert ts in by_line and "number" in by_line[ts].lower(), by_line


def test_completion_in_a_compliant_balance_state(client: LspClient, tmp_path: Path) -> None:
    lines = _copy(tmp_path, "compliant_standing.yaml")
    states = _line_of(lines, "states:")
    lines[states + 1:states + 1] = ["  Fresh:", "    base: CompliantBalance", "    "]
    path = tmp_path / "complete.yaml"
    path.write_text("\n".join(lines) + "\n")
    client.open(path.as_uri(), path.read_text())
    labels = client.completion(path.as_uri(), states + 3, 4)
    assert {"W", "Q", "model"} <= set(labels), labels
