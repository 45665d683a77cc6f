"""``fsm-balance tune``: search ``--set`` values for the lowest :mod:`~fsm_balance.sweep.score`
with Optuna; the study lives in an RDB storage (``--storage sqlite:///PATH``).

    fsm-balance tune configs/compliant_standing.yaml \
        --param states.Compliant.Q.com.position=1e5:1e8:log --param states.Compliant.P=0.3:2 \
        --param states.Compliant.contact_feedback=control,measured \
        --modes position,torque --mode-weight torque=0.5 --scenario configs/rigid_standing.yaml \
        --trials 200 --storage sqlite:///tune.db --jobs 2 --best best.yaml

Parameters: ``KEY=LO:HI`` (uniform float), ``KEY=LO:HI:log`` (log-uniform), ``KEY=V1,V2,...``
(categorical, YAML values as with ``--set``). A trial's score is the weighted sum over every
variant, each capped at the fall score: the scenarios (CONFIG and each ``--scenario``) × the
control modes (``--modes``; default: each scenario's own), with ``--mode-weight MODE=W``
(default 1). ``--trials N`` is the study's total: a resumed study (the same ``--storage`` and
``--study``) runs only the missing trials, and several processes (or machines sharing the
database) running the same command share the study until it has N finished trials. Samplers:
``tpe`` (default), ``cmaes`` (CMA-ES; every parameter continuous), ``random``. ``--jobs``/``--ray``
run the variants of up to workers / variants trials at once (Optuna's ask-and-tell).

At the end it prints the best trial's ``--set`` lines and a YAML snippet (``--best PATH`` writes
the snippet). ``optuna-dashboard sqlite:///PATH`` opens the study in a browser.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from fsm_balance.config.loader import load_scenario
from fsm_balance.config.yaml_io import parse_yaml, to_plain
from fsm_balance.errors import ConfigError, Mark
from fsm_balance.sweep.cli import PARAM_FORMS
from fsm_balance.sweep.executors import make_executor
from fsm_balance.sweep.grid import number_text, split_values
from fsm_balance.sweep.metrics import metrics
from fsm_balance.sweep.runs import RunSpec
from fsm_balance.sweep.schedule import point_job, run_jobs
from fsm_balance.sweep.score import FALL, WEIGHTS, row_score

EXIT_OK = 0
EXIT_INTERRUPTED = 130


@dataclass(frozen=True)
class Param:
    key: str
    low: float | None = None
    high: float | None = None
    log: bool = False
    choices: tuple[str, ...] = ()  # categorical: the YAML texts

    def suggest(self, trial: Any) -> str:
        """The override text of this parameter's value in ``trial``."""
        if self.choices:
            return f"{self.key}={trial.suggest_categorical(self.key, list(self.choices))}"
        value = trial.suggest_float(self.key, self.low, self.high, log=self.log)
        return f"{self.key}={number_text(float(f'{value:.6g}'))}"


def parse_param(text: str) -> Param:
    key, sep, raw = text.partition("=")
    key, raw = key.strip(), raw.strip()
    if not sep or not key or not raw:
        raise ConfigError(f"expected {PARAM_FORMS}, got '{text}'", mark=Mark("--param", 0))
    parts = raw.split(":")
    if len(parts) in (2, 3) and "," not in raw and "[" not in raw and "{" not in raw:
        if len(parts) == 3 and parts[2].strip() != "log":
            raise ConfigError(f"the third field can only be 'log'; expected {PARAM_FORMS}, got '{text}'", mark=Mark("--param", 0))
        try:
            low, high = float(parts[0]), float(parts[1])
        except ValueError:
            raise ConfigError(f"bounds are numbers; expected {PARAM_FORMS}, got '{text}'", mark=Mark("--param", 0)) from None
        log = len(parts) == 3
        if not (math.isfinite(low) and math.isfinite(high) and low < high) or (log and low <= 0):
            raise ConfigError(f"needs LO < HI (and LO > 0 with log), got '{text}'", mark=Mark("--param", 0))
        return Param(key, low, high, log)
    choices = tuple(split_values(raw))
    if len(choices) < 2 or any(not c for c in choices):
        raise ConfigError(f"a categorical parameter needs two values or more; expected {PARAM_FORMS}, got '{text}'",
                          mark=Mark("--param", 0))
    for c in choices:
        parse_yaml(c, f"--param {text}")
    return Param(key, choices=choices)


@dataclass(frozen=True)
class Variant:
    config: str
    mode_override: tuple[str, ...]  # () or ("simulation.control_mode=MODE",)
    weight: float
    n_pushes: int  # scripted pushes (the score's expected count)

    def label(self) -> str:
        return f"{self.config}" + (f" [{self.mode_override[0].split('=')[1]}]" if self.mode_override else "")


def variants(args: argparse.Namespace) -> list[Variant]:
    """Scenarios × modes, each checked with the common ``--set`` (before any physics)."""
    weights: dict[str, float] = {}
    for item in args.mode_weight:
        mode, _, w = item.partition("=")
        try:
            weights[mode.strip()] = float(w)
        except ValueError:
            raise ConfigError(f"expected MODE=WEIGHT, got '{item}'", mark=Mark("--mode-weight", 0)) from None
    modes = [m.strip() for m in args.modes.split(",") if m.strip()] if args.modes else [None]
    out = []
    for config in (args.config, *args.scenario):
        for mode in modes:
            extra = (f"simulation.control_mode={mode}",) if mode else ()
            scenario = load_scenario(config, [*args.overrides, *extra])
            out.append(Variant(str(config), extra, weights.get(mode or "", 1.0), len(scenario.config.perturbations)))
    return out


def _optuna() -> Any:
    try:
        import optuna
    except ImportError:
        raise ConfigError('Optuna is not installed: pip install -e ".[cluster]"', mark=Mark("tune", 0)) from None
    return optuna


def make_sampler(optuna: Any, name: str, params: list[Param], seed: int) -> Any:
    if name == "cmaes":
        if any(p.choices for p in params):
            raise ConfigError("CMA-ES needs every parameter continuous (no V1,V2,... lists)", mark=Mark("--sampler", 0))
        return optuna.samplers.CmaEsSampler(seed=seed)
    if name == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    return optuna.samplers.TPESampler(seed=seed)


def yaml_snippet(overrides: list[str]) -> str:
    """Dotted ``KEY=VALUE`` overrides as one nested YAML map."""
    tree: dict[str, Any] = {}
    for o in overrides:
        key, _, raw = o.partition("=")
        *parents, leaf = key.split(".")
        node = tree
        for k in parents:
            node = node.setdefault(k, {})
        node[leaf] = to_plain(parse_yaml(raw, o))
    return yaml.safe_dump(tree, default_flow_style=False, sort_keys=False)


def main_tune(args: argparse.Namespace) -> int:
    optuna = _optuna()
    params = [parse_param(p) for p in args.param]
    if len({p.key for p in params}) != len(params):
        raise ConfigError("each key may be tuned by one --param only", mark=Mark("--param", 0))
    if args.trials < 1:
        raise ConfigError("must be >= 1", mark=Mark("--trials", 0))
    weights = {**WEIGHTS, **(json.loads(args.weights) if args.weights else {})}
    runs = variants(args)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(study_name=args.study or f"tune-{Path(args.config).stem}", storage=args.storage,
                                sampler=make_sampler(optuna, args.sampler, params, args.seed), direction="minimize",
                                load_if_exists=True)
    executor = make_executor(args.jobs, args.ray)
    trials: list[Any] = []
    batch = max(1, executor.workers // len(runs))
    try:
        while (left := args.trials - _finished(optuna, study)) > 0:
            trials = [study.ask() for _ in range(min(batch, left))]
            sets = [[p.suggest(t) for p in params] for t in trials]
            jobs = [point_job(RunSpec(v.config, (*args.overrides, *s, *v.mode_override), args.duration, args.timeout))
                    for s in sets for v in runs]
            rows = [r for (r,) in run_jobs(jobs, executor, None, len(jobs))]
            for k, (trial, s) in enumerate(zip(trials, sets)):
                group = rows[k * len(runs):(k + 1) * len(runs)]
                total = sum(v.weight * row_score(r, v.n_pushes, weights) for v, r in zip(runs, group))
                trial.set_user_attr("set", s)
                trial.set_user_attr("runs", [{"variant": v.label(), "score": row_score(r, v.n_pushes, weights), "rerun": r["rerun"],
                                              **{m: x for m, x in metrics(r).items() if m in ("com_error_max", "peaks", "fell", "error")}}
                                             for v, r in zip(runs, group)])
                study.tell(trial, total)
                print(f"trial {trial.number}: score {total:.1f}  " + " ".join(s), file=sys.stderr, flush=True)
    except KeyboardInterrupt:
        for t in trials:  # asked, not told: failed, so that they do not count as running forever
            if study.get_trials(deepcopy=False)[t.number].state == optuna.trial.TrialState.RUNNING:
                study.tell(t, state=optuna.trial.TrialState.FAIL)
        print(f"interrupted: the study keeps its finished trials in {args.storage}; run the same command to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        executor.close()
    best = study.best_trial
    all_fell = best.value >= FALL * sum(v.weight for v in runs)
    print(f"best trial {best.number}: score {best.value:.1f}" + (" (every variant fell)" if all_fell else ""))
    print(" ".join(f"--set {shlex.quote(s)}" for s in best.user_attrs["set"]))
    snippet = yaml_snippet(best.user_attrs["set"])
    print(snippet, end="")
    if args.best is not None:
        args.best.write_text(snippet)
    return EXIT_OK


def _finished(optuna: Any, study: Any) -> int:
    return len(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,)))
