"""Bad scenario files give a ConfigError at the offending file:line (exit 2 from the CLI), never a
traceback, a hang or unbounded memory: encodings, nesting, huge numbers, non-scalar keys, alias
bombs, plugin errors, init states, duplicated contacts, and sections the run does not select."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from fsm_balance.config.loader import load_every_variant, load_scenario
from fsm_balance.errors import ConfigError

MINIMAL = """\
robot: jvrc1
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
states:
  Stand: {base: HalfSitting}
init: Stand
"""


def _write(tmp_path: Path, text: str | bytes, name: str = "s.yaml") -> Path:
    p = tmp_path / name
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text)
    return p


def _error(path: Path) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        load_every_variant(path)
    return info.value


def test_minimal_loads(tmp_path: Path) -> None:
    assert load_scenario(_write(tmp_path, MINIMAL)).init == "Stand"


def test_latin1_comment(tmp_path: Path) -> None:
    p = _write(tmp_path, MINIMAL.encode() + "# réglage\n".encode("latin-1"))
    err = _error(p)
    assert "not UTF-8" in str(err) and err.mark.line == MINIMAL.count("\n") + 1


def test_deep_nesting(tmp_path: Path) -> None:
    err = _error(_write(tmp_path, MINIMAL + "extra: " + "[" * 5000 + "]" * 5000 + "\n"))
    assert "nesting deeper" in str(err)


def test_huge_integer(tmp_path: Path) -> None:
    err = _error(_write(tmp_path, MINIMAL.replace("robot: jvrc1\n", "robot: jvrc1\ntimestep: " + "9" * 400 + "\n")))
    assert "digits" in str(err) and err.mark.line == 2


def test_list_as_a_key(tmp_path: Path) -> None:
    err = _error(_write(tmp_path, MINIMAL + "? [a, b]\n: 1\n"))
    assert "mapping key" in str(err)


def test_alias_bomb_stops(tmp_path: Path) -> None:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 10)]
    err = _error(_write(tmp_path, MINIMAL + "\n".join(lines) + "\n"))
    assert "alias" in str(err)


def test_plugin_syntax_error_points_at_the_plugin_line_and_its_key(tmp_path: Path) -> None:
    folder = tmp_path / "my_tasks"
    folder.mkdir()
    (folder / "broken.py").write_text("x = 1\ndef f(:\n")
    text = MINIMAL + "StatesPaths: []\nTasksPaths: [my_tasks]\n"
    err = _error(_write(tmp_path, text))
    assert "broken.py:2" in str(err)
    assert err.mark.line == text.splitlines().index("TasksPaths: [my_tasks]") + 1


def test_plugin_runtime_error_line(tmp_path: Path) -> None:
    folder = tmp_path / "my_states"
    folder.mkdir()
    (folder / "bad.py").write_text("import math\n\nraise RuntimeError('nope')\n")
    err = _error(_write(tmp_path, MINIMAL + "StatesPaths: [my_states]\n"))
    assert "bad.py:3" in str(err) and "nope" in str(err)


def test_init_state_type_needing_keys(tmp_path: Path) -> None:
    text = MINIMAL.replace("init: Stand", "init: AddContact")
    err = _error(_write(tmp_path, text))
    assert "cannot run without configuration" in str(err) and err.mark.line == text.splitlines().index("init: AddContact") + 1


def test_contact_listed_twice(tmp_path: Path) -> None:
    text = MINIMAL.replace("contacts:\n", "contacts:\n  - {robot_surface: LeftFoot, env_surface: floor}\n")
    err = _error(_write(tmp_path, text))
    assert "listed twice" in str(err)


def test_negative_friction(tmp_path: Path) -> None:
    err = _error(_write(tmp_path, MINIMAL.replace("env_surface: floor}", "env_surface: floor, friction: -0.5}", 1)))
    assert "must be > 0" in str(err) and err.mark.line == 3


def test_typo_in_a_section_the_run_does_not_select(tmp_path: Path) -> None:
    text = MINIMAL + "control_modes:\n  torque:\n    solver: {regularisation: 1.0e-6}\n"
    load_scenario(_write(tmp_path, text))  # position mode: the torque section is not merged
    err = _error(tmp_path / "s.yaml")
    assert "regularisation" in str(err) and "regularization" in str(err)  # the did-you-mean
    assert err.mark.line == text.splitlines().index("    solver: {regularisation: 1.0e-6}") + 1


def test_cli_check_exit_2_without_traceback(tmp_path: Path) -> None:
    p = _write(tmp_path, MINIMAL.encode() + b"# \xe9\n")
    r = subprocess.run([sys.executable, "-m", "fsm_balance.cli", "check", str(p)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and "not UTF-8" in r.stderr


@pytest.mark.parametrize(("value", "needle"), [("-1", "must be > 0"), ("[1, 2]", "has 2 entries")])
def test_balance_input_weights_checked_at_load(value: str, needle: str) -> None:
    root = Path(__file__).resolve().parents[2]
    with pytest.raises(ConfigError, match=needle):
        load_every_variant(root / "configs" / "compliant_standing.yaml", [f"states.Compliant.P={value}"])


@pytest.mark.parametrize(("task", "value"), [("com", "[1, 2]"), ("torso", "[1, 1, 1, 1]")])
def test_task_dim_weight_length_checked_at_load(task: str, value: str) -> None:
    root = Path(__file__).resolve().parents[2]
    with pytest.raises(ConfigError, match="dimWeight has"):
        load_scenario(root / "configs" / "hand_on_table.yaml", [f"states.Shift.tasks.{task}.dimWeight={value}"])


def test_an_objects_contact_timeconst_below_two_physics_steps(tmp_path: Path) -> None:
    table = ("environment:\n  objects:\n    Table: {size: [0.2, 0.3, 0.8], position: [0.4, 0, 0.4], "
             "contact_timeconst: 0.001}\n")
    err = _error(_write(tmp_path, MINIMAL + table))
    assert "objects.Table.contact_timeconst must be >= 2 * simulation.timestep (0.002 s)" in str(err)
    assert err.mark.line == MINIMAL.count("\n") + 1
