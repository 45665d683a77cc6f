"""Panel cost: does the control loop keep real time with the panel open, and what does the panel cost it?

For each mode the scenario runs in real time for ``--duration`` simulated seconds with the
runner's pacing (a tick is *late* when it starts more than one period behind schedule):

- ``baseline``: no panel (what the machine gives a real-time loop at all);
- ``panel``: the panel (drawn by its own process), one client connected (``--client ws``: a
  headless websocket client in another process; ``chromium``: headless Chromium through Playwright);
- ``ghost``: the same with the control-robot ghost shown (the client ticks its checkbox);
- ``connect``: the panel, the client connecting 2 s into the run (the scene replay to a new
  client happens while the loop runs).

Per mode it reports the ticks' timing, the control process's CPU time per tick (every thread:
the tick, the panel's sampler hook, its sender and receiver threads) and, with the panel, the
panel's tick hooks per tick (median, p99, max [us]) and the panel process's frame cost.

Then, in this process, on a viser server of its own with a websocket client connected, it times
each render step per frame (mjviser world, ghost, overlays, plots), the snapshot and its pickle,
and the alternatives the panel did not choose for the robot: viser's ViserUrdf (``update_cfg``)
and a "FastPoser" on its joint frames (a vectorised quaternion per revolute joint, only ``wxyz``
sent, one ``server.atomic()``).

    python benchmarks/bench_panel.py --duration 60 --client ws
"""

from __future__ import annotations

import argparse
import io
import json
import pickle
import statistics
import subprocess
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "gui"))

CHROMIUM_ARGS = ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]
GHOST = "Control robot (ghost)"


def _client(kind: str, port: int, seconds: float, ghost: bool = False) -> subprocess.Popen[bytes] | None:
    if kind == "none":
        return None
    if kind == "ws":
        tick = f"c.set_value({GHOST!r}, True, 'Checkbox'); " if ghost else ""
        code = (f"import sys, time; sys.path.insert(0, {str(ROOT / 'tests' / 'gui')!r}); from ws_client import ViserWsClient; "
                f"c = ViserWsClient('ws://127.0.0.1:{port}'); {tick}time.sleep({seconds})")
    else:
        tick = f"    pg.get_by_label({GHOST!r}).check()\n" if ghost else ""
        code = (f"from playwright.sync_api import sync_playwright\nimport time\nwith sync_playwright() as p:\n"
                f"    b = p.chromium.launch(executable_path='/usr/bin/chromium', headless=True, args={CHROMIUM_ARGS!r})\n"
                f"    pg = b.new_page(viewport={{'width': 1280, 'height': 800}}); pg.goto('http://127.0.0.1:{port}/')\n"
                f"{tick}    time.sleep({seconds}); b.close()")
    return subprocess.Popen([sys.executable, "-c", code])


def _realtime(ctl: Any, duration: float, at: float = float("inf"), action: Any = None) -> dict[str, Any]:
    """The runner's pacing loop, instrumented; ``action()`` runs once at simulated time ``at``."""
    late, lateness, ticks = 0, [], []
    next_tick = time.perf_counter()
    cpu0 = time.process_time()
    while ctl.time < duration - 1e-9:
        if ctl.time >= at and action is not None:
            action()
            action = None
        now = time.perf_counter()
        lateness.append(now - next_tick)
        if now > next_tick + ctl.dt:
            late += 1
        elif now < next_tick:
            time.sleep(next_tick - now)
        next_tick += ctl.dt
        t0 = time.perf_counter()
        ctl.tick()
        ticks.append(time.perf_counter() - t0)
    cpu = time.process_time() - cpu0
    lat, tk = 1e3 * np.array(lateness), 1e3 * np.array(ticks)
    return {"ticks": len(tk), "late_ticks": late, "lateness_ms_max": round(float(lat.max()), 1),
            "tick_ms_median": round(float(np.median(tk)), 3), "tick_ms_p99": round(float(np.percentile(tk, 99)), 2),
            "tick_ms_max": round(float(tk.max()), 1), "cpu_ms_per_tick": round(1e3 * cpu / len(tk), 3)}


class _Timed:
    """A tick hook, timed per call [us]."""

    def __init__(self, hook: Callable[[Any], None], us: list[float]) -> None:
        self.hook, self.us = hook, us

    def __call__(self, ctl: Any) -> None:
        t0 = time.perf_counter()
        self.hook(ctl)
        self.us.append(1e6 * (time.perf_counter() - t0))


def _time_hooks(ctl: Any, panel: Any) -> list[float]:
    """Wrap the panel's tick hooks; their summed cost per tick lands in the returned list (pairs summed later)."""
    us: list[float] = []
    hooks = ctl.tick_hooks
    for i, hook in enumerate(hooks):
        if hook is panel.sampler or hook is panel._ctl_messages:
            hooks[i] = _Timed(hook, us)
    return us


def _hook_stats(us: list[float]) -> dict[str, float]:
    per_tick = np.array(us[: len(us) // 2 * 2]).reshape(-1, 2).sum(axis=1) if us else np.zeros(1)
    return {"median": round(float(np.median(per_tick)), 1), "p99": round(float(np.percentile(per_tick, 99)), 1),
            "max": round(float(per_tick.max()), 1)}


def _ms(fn: Any, n: int) -> dict[str, float]:
    ts = []
    for i in range(n):
        t0 = time.perf_counter()
        fn(i)
        ts.append(1e3 * (time.perf_counter() - t0))
    return {"median": round(statistics.median(ts), 3), "p90": round(float(np.percentile(ts, 90)), 3)}


class _FastPoser:
    """The spike's alternative: ViserUrdf's joint frames, only the revolute joints' wxyz per frame."""

    def __init__(self, server: Any, urdf: Any, vu: Any) -> None:
        import viser.transforms as vtf

        self.server = server
        joints = vu._joint_map_values[: len(urdf.joint_map)]
        frames = vu._joint_frames[: len(joints)]
        self.names, self.handles, q0, axes = [], [], [], []
        for j, h in zip(joints, frames):
            T = np.eye(4) if j.origin is None else j.origin
            h.position = T[:3, 3]
            if j.type in ("revolute", "continuous"):
                self.names.append(j.name)
                self.handles.append(h)
                q0.append(vtf.SO3.from_matrix(T[:3, :3]).wxyz)
                axes.append(np.asarray(j.axis, float))
            else:
                h.wxyz = vtf.SO3.from_matrix(T[:3, :3]).wxyz
        self.q0, self.axes = np.array(q0), np.array(axes)

    def update(self, angles: np.ndarray) -> None:
        half = 0.5 * angles
        w2, v2 = np.cos(half), np.sin(half)[:, None] * self.axes
        w1, v1 = self.q0[:, 0], self.q0[:, 1:]
        q = np.column_stack([w1 * w2 - np.sum(v1 * v2, 1), w1[:, None] * v2 + w2[:, None] * v1 + np.cross(v1, v2)])
        with self.server.atomic():
            for h, qi in zip(self.handles, q):
                h.wxyz = qi


def frame_costs(ctl: Any, frames: int) -> dict[str, Any]:
    """Per-frame cost of each render step (a client connected), here on a server of this process, and of the URDF alternatives."""
    import viser
    import viser.transforms as vtf
    import yourdfpy
    from viser.extras import ViserUrdf
    from ws_client import ViserWsClient

    from fsm_balance.gui.element_values import ElementReader
    from fsm_balance.gui.snapshot import Frame, Sampler, capture
    from fsm_balance.gui.spec import build_spec
    from fsm_balance.gui.view import PanelView

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    view = PanelView(server, lambda _message: None)
    spec = build_spec(ctl)
    view.build(spec)
    client = ViserWsClient(f"ws://127.0.0.1:{server.get_port()}")
    sent: list[Frame] = []
    sampler = Sampler(list(spec.sensors), sent.append)
    ctl.tick_hooks.append(sampler)
    for _ in range(frames):
        sampler.request()
        for _ in range(8):  # 25 Hz frames of a 200 Hz loop
            ctl.tick()
    ctl.tick_hooks.remove(sampler)
    for frame in sent:
        view.receive(frame)  # the plots' rings as the panel process has them
    snaps = [frame.snapshot for frame in sent]
    reader = ElementReader()
    out: dict[str, Any] = {"capture (in the tick)": _ms(lambda i: capture(ctl, 0, reader), frames),
                           "pickle a frame (sender thread)": _ms(lambda i: pickle.dumps(("frame", sent[i])), frames)}
    out["world, moved bodies only (chosen)"] = _ms(lambda i: view.world.update(snaps[i]), frames)

    def world_all(i: int) -> None:
        view.world.bodies._sent_pos[:] = np.inf
        view.world.update(snaps[i])

    out["world, every body sent"] = _ms(world_all, frames)
    view.ghost.visible = True
    out["ghost, moved bodies only"] = _ms(lambda i: view.ghost.update(snaps[i]), frames)

    def ghost_all(i: int) -> None:
        view.ghost.bodies._sent_pos[:] = np.inf
        view.ghost.update(snaps[i])

    out["ghost, every body sent"] = _ms(ghost_all, frames)
    view.ghost.visible = False
    out["overlays"] = _ms(lambda i: view.overlays.update(snaps[i]), frames)
    out["folders"] = _ms(lambda i: (view.fsm.update(snaps[i]), view.tasks.update(snaps[i]), view.elements.update(snaps[i])), frames)
    out["plots (5 Hz)"] = _ms(lambda i: view.plots.update(snaps[i]), frames)
    out.update(_alternatives(ctl, server, spec.model, snaps, frames, vtf, yourdfpy, ViserUrdf))
    client.close()
    server.stop()
    return out


def _alternatives(ctl: Any, server: Any, model: Any, snaps: list[Any], frames: int, vtf: Any, yourdfpy: Any,
                  ViserUrdf: Any) -> dict[str, Any]:
    """mjviser's scene, ViserUrdf and the FastPoser on the same server."""
    from mjviser import ViserMujocoScene

    out: dict[str, Any] = {}
    t0 = time.perf_counter()
    mjv = ViserMujocoScene(server, model, num_envs=1)
    mjv.camera_tracking_enabled = False
    out["mjviser setup [ms]"] = round(1e3 * (time.perf_counter() - t0), 1)
    xmats = [vtf.SO3(s.body_xquat).as_matrix()[None] for s in snaps]
    out["mjviser update_from_arrays"] = _ms(lambda i: mjv.update_from_arrays(snaps[i].body_xpos[None], xmats[i]), frames)
    t0 = time.perf_counter()
    urdf = yourdfpy.URDF.load(io.BytesIO(ctl.module.urdf_text.encode()), build_scene_graph=True, load_meshes=True)
    server.scene.add_frame("/bench_urdf", show_axes=False, position=(0.0, 1.5, 0.0))
    vu = ViserUrdf(server, urdf, root_node_name="/bench_urdf")
    out["ViserUrdf setup [ms]"] = round(1e3 * (time.perf_counter() - t0), 1)
    names = vu.get_actuated_joint_names()
    rng = np.random.default_rng(0)
    cfgs = 0.3 * (rng.random((frames, len(names))) - 0.5)
    out["ViserUrdf.update_cfg"] = _ms(lambda i: vu.update_cfg(cfgs[i]), frames)
    fp = _FastPoser(server, urdf, vu)
    angles = 0.3 * (rng.random((frames, len(fp.names))) - 0.5)
    out["FastPoser (ViserUrdf frames)"] = _ms(lambda i: fp.update(angles[i]), frames)
    with warnings.catch_warnings():  # ViserUrdf.remove() removes children after their parents
        warnings.simplefilter("ignore")
        vu.remove()
    return out


def _mode(scenario: Any, mode: str, args: argparse.Namespace, report: dict[str, Any]) -> dict[str, Any]:
    """One real-time run of ``mode`` (see the module docstring)."""
    from fsm_balance.control.controller import Controller
    from fsm_balance.gui.panel import Panel

    ctl = Controller(scenario)
    if mode == "baseline":
        return _realtime(ctl, args.duration)
    t0 = time.perf_counter()
    panel = Panel(ctl, port=0)
    panel.start()
    report.setdefault("panel_start_s", round(time.perf_counter() - t0, 2))
    clients: list[Any] = []
    if mode != "connect":
        clients.append(_client(args.client, panel.port, args.duration + 15.0, ghost=mode == "ghost"))
        time.sleep(8.0 if args.client == "chromium" else 3.0)  # connected, initial scene sent
    us = _time_hooks(ctl, panel)
    if mode == "connect":
        port = panel.port
        result = _realtime(ctl, args.duration, 2.0, lambda: clients.append(_client(args.client, port, args.duration + 15.0)))
    else:
        result = _realtime(ctl, args.duration)
    result["panel_hooks_us_per_tick"] = _hook_stats(us)
    fm = sorted(panel.frame_ms)
    result["frame_ms_median"] = round(fm[len(fm) // 2], 2) if fm else None
    result["frames"] = len(fm)
    panel.stop()
    for client in clients:
        if client is not None:
            client.kill()
            client.wait()
    return result


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", type=Path, default=ROOT / "tests" / "gui" / "step_by_step.yaml")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds per mode")
    ap.add_argument("--client", choices=("ws", "chromium", "none"), default="ws")
    ap.add_argument("--modes", default="baseline,panel,ghost")
    ap.add_argument("--frames", type=int, default=150, help="frames timed per render step (0: skip)")
    ap.add_argument("--switch-interval", type=float, default=None, help="[s] sys.setswitchinterval for the whole run")
    args = ap.parse_args(argv)

    from fsm_balance.config.loader import load_scenario
    from fsm_balance.control.controller import Controller

    if args.switch_interval is not None:
        sys.setswitchinterval(args.switch_interval)
    scenario = load_scenario(args.scenario, [])
    report: dict[str, Any] = {"scenario": str(args.scenario), "client": args.client, "switch_interval_s": sys.getswitchinterval(),
                              "modes": {}}
    for mode in args.modes.split(","):
        result = _mode(scenario, mode, args, report)
        report["modes"][mode] = result
        print(mode, json.dumps(result), flush=True)
    if args.frames > 0:
        report["frame_costs_ms"] = frame_costs(Controller(scenario), args.frames)
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
