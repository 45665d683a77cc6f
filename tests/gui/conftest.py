"""Panel test helpers: ``fsm-balance run`` with the panel as a subprocess, read its URL and summary."""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = Path(__file__).with_name("step_by_step.yaml")
sys.path.insert(0, str(Path(__file__).parent))


@dataclass
class PanelRun:
    """A running ``fsm-balance run`` with its panel."""

    proc: subprocess.Popen[str]
    summary: Path
    log: Path | None
    stderr: Path
    url: str = ""
    stdout: list[str] = field(default_factory=list)

    @property
    def port(self) -> int:
        return int(self.url.rsplit(":", 1)[1].split("/")[0])

    @property
    def ws_url(self) -> str:
        """The websocket address, with the panel's ``?token=`` when it has one."""
        return "ws" + self.url[len("http"):]

    def errors(self) -> str:
        return self.stderr.read_text()[-4000:] if self.stderr.exists() else ""

    def finish(self, timeout: float = 60.0, terminate: bool = False) -> dict[str, Any]:
        """Wait for the run to end (SIGTERM it first with ``terminate``); the summary JSON."""
        if terminate and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            code = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            pytest.fail(f"the run did not end within {timeout} s:\n{self.errors()}")
        assert code == 0, f"exit {code}:\n{self.errors()}"
        return json.loads(self.summary.read_text())


def start_run(tmp_path: Path, *args: str, duration: float | None = None, log: bool = True,
              scenario: Path = SCENARIO, timeout: float = 90.0) -> PanelRun:
    """Start the scenario with the panel on a free port and wait until the panel is up."""
    summary, log_path, stderr = tmp_path / "summary.json", tmp_path / "run.rrd", tmp_path / "stderr.txt"
    cmd = [sys.executable, "-m", "fsm_balance.cli", "run", str(scenario), "--port", "0", "--summary", str(summary)]
    cmd += ["--log", str(log_path)] if log else ["--no-log"]
    if duration is not None:
        cmd += ["--duration", str(duration)]
    cmd += list(args)
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=stderr.open("w"), text=True)
    run = PanelRun(proc, summary, log_path if log else None, stderr)
    found = threading.Event()

    def read() -> None:
        assert proc.stdout is not None
        for line in proc.stdout:
            run.stdout.append(line)
            m = re.search(r"panel: (http://\S+)", line)
            if m and not run.url:
                run.url = m.group(1)
                found.set()
        found.set()

    threading.Thread(target=read, daemon=True).start()
    t0 = time.monotonic()
    while not found.wait(0.2):
        if time.monotonic() - t0 > timeout:
            proc.kill()
            pytest.fail(f"no panel URL within {timeout} s:\n{run.errors()}")
    if not run.url:
        proc.wait(10)
        pytest.fail(f"the run ended without a panel (exit {proc.returncode}):\n{run.errors()}")
    return run


@pytest.fixture
def panel_run(tmp_path: Path) -> Iterator[Any]:
    """``panel_run(*args, duration=..., log=...)`` starts a run; every run is killed at teardown."""
    runs: list[PanelRun] = []

    def start(*args: str, **kwargs: Any) -> PanelRun:
        sub = tmp_path / f"run{len(runs)}"
        sub.mkdir()
        runs.append(start_run(sub, *args, **kwargs))
        return runs[-1]

    yield start
    for run in runs:
        if run.proc.poll() is None:
            run.proc.kill()
            run.proc.wait(10)


@contextmanager
def live_panel(ctl: Any) -> Iterator[tuple[Any, Any]]:
    """The panel on ``ctl`` driven from this process (free port; viser in its panel process) with one
    websocket client: (panel, client). The test ticks ``ctl`` itself, as the runner would."""
    from ws_client import ViserWsClient

    from fsm_balance.gui.panel import Panel

    panel = Panel(ctl, port=0)
    panel.start()
    client = ViserWsClient(f"ws://127.0.0.1:{panel.port}")
    try:
        yield panel, client
    finally:
        client.close()
        panel.stop()
