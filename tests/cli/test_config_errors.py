"""Bad scenarios fail at load time with file:line, the key path and a suggestion (exit 2),
before MuJoCo is even imported."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

GOOD = """\
robot: jvrc1
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
states:
  Stand:
    base: HalfSitting
    stiffness: 5.0
  Wait:
    base: Pause
    duration: 1.0
transitions:
  - [Stand, OK, Wait, Auto]
"""

PROBE = textwrap.dedent("""
    import sys
    from fsm_balance.cli import main
    rc = main(sys.argv[1:])
    print("MUJOCO_IMPORTED" if "mujoco" in sys.modules else "MUJOCO_NOT_IMPORTED")
    sys.exit(rc)
""")


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(
    ("replace", "by", "line", "needles"),
    [
        ("    stiffness: 5.0", "    stifness: 5.0", 8, ["unknown key 'stifness'", "did you mean 'stiffness'"]),
        ("  - [Stand, OK, Wait, Auto]", "  - [Stand, OK, Wiat, Auto]", 13, ["unknown state 'Wiat'", "did you mean 'Wait'"]),
        ("    stiffness: 5.0", "    stiffness: stiff", 8, ["expected a number", "stiffness"]),
        ("  - {robot_surface: LeftFoot, env_surface: floor}", "  - {robot_surface: LeftFot, env_surface: floor}", 3, ["unknown surface 'LeftFot'", "did you mean 'LeftFoot'"]),
        ("robot: jvrc1", "robot: jvrc2", 1, ["unknown robot 'jvrc2'", "did you mean 'jvrc1'"]),
    ],
)
def test_bad_config_exits_2_with_file_line_and_suggestion(tmp_path: Path, replace: str, by: str, line: int, needles: list[str]) -> None:
    text = GOOD.replace(replace, by)
    assert text != GOOD
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(text)
    proc = run_cli("run", str(cfg), "--headless", "--duration", "1", "--no-log")
    assert proc.returncode == 2, proc.stderr
    assert f"{cfg}:{line}" in proc.stderr
    for needle in needles:
        assert needle in proc.stderr
    assert "MUJOCO_NOT_IMPORTED" in proc.stdout


def test_set_override_goes_through_validation(tmp_path: Path) -> None:
    cfg = tmp_path / "good.yaml"
    cfg.write_text(GOOD)
    proc = run_cli("check", str(cfg), "--set", "solver.backend=placoo")
    assert proc.returncode == 2
    assert "--set solver.backend=placoo" in proc.stderr and "did you mean 'placo'" in proc.stderr
    proc = run_cli("check", str(cfg), "--set", "states.Wait.duration=long")
    assert proc.returncode == 2 and "expected a number" in proc.stderr
    ok = run_cli("check", str(cfg), "--set", "states.Wait.duration=2.5")
    assert ok.returncode == 0, ok.stderr
    assert "MUJOCO_NOT_IMPORTED" in ok.stdout


def test_robot_sections_merge_for_the_selected_robot(tmp_path: Path) -> None:
    from fsm_balance.config.loader import load_scenario

    cfg = tmp_path / "robots.yaml"
    cfg.write_text(GOOD + "robots:\n  talos:\n    states: {Wait: {duration: 2.0}}\n")
    assert load_scenario(cfg).library.definition("Wait").config.duration == 1.0
    assert load_scenario(cfg, ["robot=talos"]).library.definition("Wait").config.duration == 2.0
    assert load_scenario(cfg, ["robot=talos", "states.Wait.duration=3"]).library.definition("Wait").config.duration == 3.0
    cfg.write_text(GOOD + "robots:\n  taloss:\n    states: {Wait: {duration: 2.0}}\n")
    proc = run_cli("check", str(cfg))
    assert proc.returncode == 2 and "did you mean 'talos'" in proc.stderr and f"{cfg}:15" in proc.stderr


def test_control_mode_sections_merge_for_the_selected_mode(tmp_path: Path) -> None:
    from fsm_balance.config.loader import load_scenario

    cfg = tmp_path / "modes.yaml"
    cfg.write_text(GOOD + "control_modes:\n  torque:\n    states: {Wait: {duration: 4.0}}\nrobots:\n  talos:\n    states: {Wait: {duration: 2.0}}\n")
    assert load_scenario(cfg).library.definition("Wait").config.duration == 1.0
    assert load_scenario(cfg, ["simulation.control_mode=torque"]).library.definition("Wait").config.duration == 4.0
    assert load_scenario(cfg, ["robot=talos", "simulation.control_mode=torque"]).library.definition("Wait").config.duration == 4.0
    assert load_scenario(cfg, ["robot=talos"]).library.definition("Wait").config.duration == 2.0
    cfg.write_text(GOOD + "control_modes:\n  torqe:\n    states: {Wait: {duration: 4.0}}\n")
    proc = run_cli("check", str(cfg))
    assert proc.returncode == 2 and "did you mean 'torque'" in proc.stderr


def test_a_robot_section_carries_its_own_control_mode_sections(tmp_path: Path) -> None:
    """robots.<robot>.control_modes.<mode>: that robot in that mode only, over the scenario's own section."""
    from fsm_balance.config.loader import load_scenario

    cfg = tmp_path / "robot_modes.yaml"
    cfg.write_text(GOOD + "control_modes:\n  torque:\n    states: {Wait: {duration: 4.0}}\n"
                   "robots:\n  talos:\n    states: {Wait: {duration: 2.0}}\n    control_modes:\n      torque:\n"
                   "        states: {Wait: {duration: 5.0}}\n")
    duration = {(robot, mode): load_scenario(cfg, [f"robot={robot}", f"simulation.control_mode={mode}"]).library.definition("Wait").config.duration
                for robot in ("jvrc1", "talos") for mode in ("position", "torque")}
    assert duration == {("jvrc1", "position"): 1.0, ("jvrc1", "torque"): 4.0, ("talos", "position"): 2.0, ("talos", "torque"): 5.0}
    cfg.write_text(GOOD + "robots:\n  talos:\n    robots: {}\n")
    proc = run_cli("check", str(cfg))
    assert proc.returncode == 2 and "cannot set 'robots'" in proc.stderr



@pytest.mark.parametrize(("state", "keys"), [("AddContact", {"env_surface": "floor", "force": "20.0"}), ("RemoveContact", {"force": "5.0"})])
def test_check_catches_a_contact_state_without_force_sensor(tmp_path: Path, state: str, keys: dict[str, str]) -> None:
    """AddContact/RemoveContact with ``force`` need an F/T sensor on their surface: a load-time
    check (``check`` reports it at the state's ``force`` line), not a fault once running."""
    robot = tmp_path / "robot"
    robot.mkdir()
    module = (Path(__file__).resolve().parents[2] / "robots/jvrc1/robot.yaml").read_text()
    sensor = "  RightHandForceSensor: {surface: RightHand}\n"
    assert sensor in module
    (robot / "robot.yaml").write_text(module.replace(sensor, ""))
    touch = f"  Touch:\n    base: {state}\n    surface: RightHand\n" + "".join(f"    {k}: {v}\n" for k, v in keys.items())
    text = GOOD.replace("robot: jvrc1", f"robot: {robot}").replace("transitions:", touch + "transitions:")
    cfg = tmp_path / "touch.yaml"
    cfg.write_text(text)
    line = text.splitlines().index(f"    force: {keys['force']}") + 1
    proc = run_cli("check", str(cfg))
    assert proc.returncode == 2, proc.stderr
    assert f"{cfg}:{line}" in proc.stderr and "surface 'RightHand' has no force sensor" in proc.stderr and "force: null" in proc.stderr
    assert "MUJOCO_NOT_IMPORTED" in proc.stdout
    fixed = run_cli("check", str(cfg), "--set", "states.Touch.force=null")
    assert fixed.returncode == 0, fixed.stderr
