"""FSM semantics on a light controller: transition types, DEFAULT, Meta, Parallel, criteria."""

from __future__ import annotations

import pytest

from fsm_balance.errors import ConfigError, UnknownKeyError, UnknownNameError

CHAIN = """
states:
  A: {base: Pause, duration: 0.05}
  B: {base: A}
  C: {base: Pause, duration: 0.1}
transitions:
  - [A, OK, B, {t1}]
  - [B, OK, C, {t2}]
{extra}
"""


def chain(fsm, t1="Auto", t2="Auto", extra=""):
    return fsm(CHAIN.replace("{t1}", t1).replace("{t2}", t2).replace("{extra}", extra))


def test_auto_chain_runs_in_order_and_last_state_is_kept(fsm):
    f = chain(fsm)
    f.run_until(lambda: f.executor.complete)
    assert f.visited == ["A", "B", "C"]
    assert f.executor.state is not None and f.executor.curr_state == "C"
    # durations: A 0.05, B 0.05 (inherited), C 0.1 -> done after ~0.2 s
    assert f.ctl.time == pytest.approx(0.21, abs=0.03)
    assert f.ctl.resets == 2  # posture reset at each state change, as mc_rtc


def test_step_by_step_is_auto_unless_flag_is_set(fsm):
    f = chain(fsm, "StepByStep", "StepByStep")
    f.run_until(lambda: f.executor.complete)
    assert f.visited == ["A", "B", "C"]

    f = chain(fsm, "StepByStep", "StepByStep", extra="StepByStep: true")
    f.tick(50)
    assert f.visited == ["A"] and f.executor.waiting and f.executor.next_state == "B"
    assert f.executor.state is not None  # the completed state keeps running while waiting
    assert f.executor.next()
    f.tick()
    assert f.visited == ["A", "B"]


def test_strict_waits_even_without_step_by_step(fsm):
    f = chain(fsm, "Strict", "Auto")
    f.tick(100)
    assert f.visited == ["A"] and f.executor.waiting
    f.executor.next()
    f.run_until(lambda: f.executor.complete)
    assert f.visited == ["A", "B", "C"]


def test_default_output_matches_anything_and_no_transition_ends(fsm):
    f = fsm("""
    states:
      Reach:
        base: MetaTasks
        tasks:
          t: {type: fake, tau: 0.05, completion: {eval: 0.01}}
        outputCriteriaTasks: [t]
    transitions:
      - [Reach, DEFAULT, Pause, Auto]
    """)
    f.run_until(lambda: f.executor.complete)
    assert f.visited == ["Reach", "Pause"]
    completed = [e for e in f.ctl.events if e["kind"] == "completed"]
    assert completed[0]["output"] == "t=eval"
    assert [e["kind"] for e in f.ctl.events].count("finished") == 1


def test_meta_tasks_criteria_and_cleanup(fsm):
    f = fsm("""
    states:
      Two:
        base: MetaTasks
        tasks:
          fast: {type: fake, tau: 0.02, completion: {eval: 0.01}}
          slow: {type: fake, tau: 0.5, completion: {OR: [{eval: 1.0e-6}, {timeout: 0.3}]}}
          both: {type: fake, tau: 0.05, completion: {AND: [{eval: 0.1}, {speed: 0.5}]}}
          free: {type: fake}
        outputCriteriaTasks: [slow, both]
    transitions:
      - [Two, DEFAULT, Pause, Auto]
    """)
    f.tick()
    names = sorted(t.name for t in f.ctl.solver.tasks if t.name != "posture")
    assert names == ["both", "fast", "free", "slow"]
    f.run_until(lambda: f.executor.curr_state == "Pause")
    assert f.ctl.time == pytest.approx(0.3, abs=0.03)  # the timeout decides
    out = [e for e in f.ctl.events if e["kind"] == "completed"][0]["output"]
    assert out == "slow=timeout, both=eval AND speed"
    assert [t.name for t in f.ctl.solver.tasks] == ["posture"]  # every added task removed


def test_meta_nested_fsm(fsm):
    f = fsm("""
    states:
      Inner1: {base: Pause, duration: 0.05}
      Inner2: {base: Pause, duration: 0.05}
      Sequence:
        base: Meta
        transitions:
          - [Inner1, OK, Inner2]
      After: {base: Pause}
    transitions:
      - [Sequence, OK, After, Auto]
    """)
    f.run_until(lambda: f.executor.complete)
    assert f.visited == ["Sequence", "Inner1", "Inner2", "After"]
    assert f.ctl.executors == [f.executor]  # the nested executor is gone with its Meta state


def test_parallel_delays_and_output_states(fsm):
    f = fsm("""
    states:
      Long: {base: Pause, duration: 0.2}
      Late: {base: Pause, duration: 0.05}
      Both:
        base: Parallel
        states: [Long, Late]
        delays: {Late: 0.1}
        outputStates: [Late]
    transitions:
      - [Both, "Late(OK)", Pause, Auto]
    """)
    f.tick(5)
    assert "Late" not in f.visited
    f.run_until(lambda: "Late" in f.visited)
    assert f.ctl.time == pytest.approx(0.11, abs=0.02)
    f.run_until(lambda: f.executor.curr_state == "Pause")
    assert f.ctl.time == pytest.approx(0.21, abs=0.03)


def test_parallel_per_state_configs_override(fsm):
    f = fsm("""
    states:
      Wait: {base: Pause, duration: 1.0}
      Both:
        base: Parallel
        states: [Wait]
        configs: {Wait: {duration: 0.05}}
    transitions:
      - [Both, OK, Pause, Auto]
    """)
    f.run_until(lambda: f.executor.curr_state == "Pause")
    assert f.ctl.time < 0.1


def test_configs_section_overrides_state(fsm):
    f = fsm("""
    states:
      A: {base: Pause, duration: 5.0}
    configs:
      A: {duration: 0.02}
    transitions:
      - [A, OK, Pause, Auto]
    """)
    f.run_until(lambda: f.executor.curr_state == "Pause")
    assert f.ctl.time < 0.05


def test_inheritance_deep_merge(fsm):
    f = fsm("""
    states:
      Base:
        base: MetaTasks
        tasks:
          t: {type: fake, tau: 0.1, initial_error: 2.0}
      Child:
        base: Base
        tasks:
          t: {tau: 0.2}
    transitions:
      - [Child, OK, Pause]
    """)
    cfg = f.library.definition("Child").config
    assert cfg.tasks["t"].config.tau == 0.2 and cfg.tasks["t"].config.initial_error == 2.0
    assert f.library.definition("Child").chain == ["MetaTasks", "Base", "Child"]


def test_force_transition_and_interrupt(fsm):
    f = chain(fsm, "Strict", "Strict")
    f.tick(3)
    f.executor.force_transition("C")
    f.tick(2)
    assert f.visited == ["A", "C"]
    f.executor.interrupt()
    f.tick(2)
    assert f.executor.state is None
    assert any(e["kind"] == "interrupted" for e in f.ctl.events)
    with pytest.raises(UnknownNameError):
        f.executor.force_transition("Nope")


def test_contacts_keys_on_any_state(fsm):
    f = fsm("""
    states:
      Touch:
        base: Pause
        duration: 0.02
        AddContacts: [{robot_surface: RightHand, env_surface: TableTop}]
        RemoveContactsAfter: [{robot_surface: RightHand, env_surface: TableTop}]
    transitions:
      - [Touch, OK, Pause, Auto]
    """)
    f.tick()
    assert ("RightHand", "TableTop") in f.ctl.contacts
    f.run_until(lambda: f.executor.curr_state == "Pause")
    assert ("RightHand", "TableTop") not in f.ctl.contacts


@pytest.mark.parametrize(
    ("text", "error", "needle", "line"),
    [
        ("states:\n  A: {base: Pause, duraton: 1}\ntransitions:\n  - [A, OK, Pause]\n", UnknownKeyError, "did you mean 'duration'", 2),
        ("states:\n  A: {base: Pause, duration: fast}\ntransitions:\n  - [A, OK, Pause]\n", ConfigError, "expected a number", 2),
        ("states:\n  A: {base: Pause}\ntransitions:\n  - [A, OK, Pasue]\n", UnknownNameError, "did you mean 'Pause'", 4),
        ("states:\n  A: {base: Paus}\ntransitions:\n  - [A, OK, Pause]\n", UnknownNameError, "did you mean 'Pause'", 2),
        ("states:\n  A: {base: B}\n  B: {base: A}\ntransitions:\n  - [A, OK, Pause]\n", ConfigError, "inheritance cycle", 2),
        ("states:\n  A: {base: Pause}\ntransitions:\n  - [A, OK, Pause, Sometimes]\n", UnknownNameError, "valid options: Auto, StepByStep, Strict", 4),
        ("states:\n  A:\n    base: MetaTasks\n    tasks:\n      t: {type: fak}\ntransitions:\n  - [A, OK, Pause]\n", UnknownNameError, "did you mean 'fake'", 5),
        ("states:\n  A:\n    base: MetaTasks\n    tasks:\n      t: {type: fake, completion: {eval: 1, timeout: 2}}\ntransitions:\n  - [A, OK, Pause]\n", ConfigError, "exactly one", 5),
        ("states:\n  A:\n    base: Pause\n    AddContacts: [{robot_surface: RightHnd}]\ntransitions:\n  - [A, OK, Pause]\n", UnknownNameError, "did you mean", 4),
    ],
)
def test_load_errors_name_file_line_and_suggest(fsm, text, error, needle, line):
    with pytest.raises(error) as info:
        fsm(text)
    message = str(info.value)
    assert needle in message
    assert f"fsm.yaml:{line}" in message


def test_posture_state_sets_targets_and_restores_stiffness(fsm):
    f = fsm("""
    states:
      Bend:
        base: Posture
        target: {WAIST_P: 0.3}
        stiffness: 20.0
        completion: {timeout: 0.05}
    transitions:
      - [Bend, OK, Pause, Auto]
    """)
    f.tick()
    assert f.ctl.posture_task.target == {"WAIST_P": 0.3} and f.ctl.posture_task.stiffness == 20.0
    f.run_until(lambda: f.executor.curr_state == "Pause")
    assert f.ctl.posture_task.stiffness == 1.0
    assert f.ctl.time == pytest.approx(0.06, abs=0.02)
