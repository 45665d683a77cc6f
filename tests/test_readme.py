"""The README's scenario example and commands stay true."""

from __future__ import annotations

import re
from pathlib import Path

from fsm_balance.config.loader import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def test_readme_scenario_example_validates(tmp_path: Path) -> None:
    text = (ROOT / "README.md").read_text()
    block = text.split("## A scenario", 1)[1].split("```yaml", 1)[1].split("```", 1)[0]
    assert len(block.strip().splitlines()) <= 22
    cfg = tmp_path / "example.yaml"
    cfg.write_text(block)
    scenario = load_scenario(cfg)
    assert scenario.init == "Stand" and "Balance" in scenario.library.defs


def test_readme_commands_point_at_real_files() -> None:
    text = (ROOT / "README.md").read_text()
    setup = text.split("## Set up and run", 1)[1].split("```bash", 1)[1].split("```", 1)[0]
    commands = [line.split("#")[0].strip() for line in setup.strip().splitlines() if line.strip()]
    assert len(commands) == 2 and commands[0].startswith("pip install")
    for config in re.findall(r"configs/[\w.]+\.yaml", text):
        assert (ROOT / config).is_file(), config
