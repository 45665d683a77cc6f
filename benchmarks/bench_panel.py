"""Panel cost: does the control loop keep real time with the panel open, and what does a frame cost?

For each mode the scenario runs in real time for ``--duration`` simulated seconds with the
runner's pacing (a tick is *late* when it starts more than one period behind schedule):

- ``baseline``: no panel (what the machine gives a real-time loop at all);
- ``panel``: the panel, one client connected (``--client ws``: a headless websocket client in
  another process; ``chromium``: headless Chromium through Playwright);
- ``ghost``: the same with the control-robot ghost shown;
- ``connect``: the panel, the client connecting 2 s into the run (the scene replay to a new
  client happens while the loop runs).

Then, with a client connected, it times each render step per frame (mjviser world, ghost,
overlays, plots) and the alternative the panel did not choose for the robot: viser's
ViserUrdf (``update_cfg``) and a "FastPoser" on its joint frames (a vectorised quaternion per
revolute joint, only ``wxyz`` sent, one ``server.atomic()``).

    python benchmarks/bench_panel.py --duration 10 --client ws
"""

from __future__ import annotations

import argparse
import io
import json
import statistics
import subprocess
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "gui"))

CHROMIUM_ARGS = ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]


def _client(kind: str, port: int, seconds: float) -> subprocess.Popen[bytes] | None:
    if kind == "none":
        return None
    if kind == "ws":
        code = (f"import sys, time; sys.path.insert(0, {str(ROOT / 'tests' / 'gui')!r}); from ws_client import ViserWsClient; "
                f"c = ViserWsClient('ws://127.0.0.1:{port}'); time.sleep({seconds})")
    else:
        code = (f"from playwright.sync_api import sync_playwright\nimport time\nwith sync_playwright() as p:\n"
                f"    b = p.chromium.launch(executable_path='/usr/bin/chromium', headless=True, args={CHROMIUM_ARGS!r})\n"
                f"    pg = b.new_page(viewport={{'width': 1280, 'height': 800}}); pg.goto('http://127.0.0.1:{port}/')\n"
                f"    time.sleep({seconds}); b.close()")
    return subprocess.Popen([sys.executable, "-c", code])


def _realtime(ctl: Any, duration: float, at: float = float("inf"), action: Any = None) -> dict[str, Any]:
    """The runner's pacing loop, instrumented; ``action()`` runs once at simulated time ``at``."""
    late, lateness, ticks = 0, [], []
    next_tick = time.perf_counter()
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
    lat, tk = 1e3 * np.array(lateness), 1e3 * np.array(ticks)
    return {"ticks": len(tk), "late_ticks": late, "lateness_ms_max": round(float(lat.max()), 1),
            "tick_ms_median": round(float(np.median(tk)), 2), "tick_ms_p99": round(float(np.percentile(tk, 99)), 2),
            "tick_ms_max": round(float(tk.max()), 1)}


def _ms(fn: Any, n: int) -> dict[str, float]:
    ts = []
    for i in range(n):
        t0 = time.perf_counter()
        fn(i)
        ts.append(1e3 * (time.perf_counter() - t0))
    return {"median": round(statistics.median(ts), 2), "p90": round(float(np.percentile(ts, 90)), 2)}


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


def frame_costs(ctl: Any, panel: Any, frames: int) -> dict[str, Any]:
    """Per-frame cost of each render step (client connected), and of the URDF alternatives."""
    import viser.transforms as vtf
    import yourdfpy
    from viser.extras import ViserUrdf

    from fsm_balance.gui.snapshot import capture

    snaps = []
    for _ in range(frames):
        for _ in range(8):  # 25 Hz frames of a 200 Hz loop
            ctl.tick()
        snaps.append(capture(ctl, 0))
    out: dict[str, Any] = {"capture (in the tick)": _ms(lambda i: capture(ctl, 0), frames)}
    out["world, moved bodies only (chosen)"] = _ms(lambda i: panel.world.update(snaps[i]), frames)

    def world_all(i: int) -> None:
        panel.world.bodies._sent_pos[:] = np.inf
        panel.world.update(snaps[i])

    out["world, every body sent"] = _ms(world_all, frames)
    panel.ghost.visible = True
    out["ghost, moved bodies only"] = _ms(lambda i: panel.ghost.update(snaps[i]), frames)

    def ghost_all(i: int) -> None:
        panel.ghost.bodies._sent_pos[:] = np.inf
        panel.ghost.update(snaps[i])

    out["ghost, every body sent"] = _ms(ghost_all, frames)
    panel.ghost.visible = False
    out["overlays"] = _ms(lambda i: panel.overlays.update(snaps[i]), frames)
    out["folders"] = _ms(lambda i: (panel.fsm.update(snaps[i]), panel.tasks.update(snaps[i]), panel.elements.update(snaps[i])), frames)
    out["plots (5 Hz)"] = _ms(lambda i: panel.plots.update(snaps[i]), frames)

    server = panel.server
    from mjviser import ViserMujocoScene

    t0 = time.perf_counter()
    mjv = ViserMujocoScene(server, panel.model, num_envs=1)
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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", type=Path, default=ROOT / "tests" / "gui" / "step_by_step.yaml")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds per mode")
    ap.add_argument("--client", choices=("ws", "chromium", "none"), default="ws")
    ap.add_argument("--modes", default="baseline,panel,ghost")
    ap.add_argument("--frames", type=int, default=150)
    args = ap.parse_args(argv)

    from fsm_balance.config.loader import load_scenario
    from fsm_balance.control.controller import Controller
    from fsm_balance.gui.panel import Panel

    scenario = load_scenario(args.scenario, [])
    report: dict[str, Any] = {"scenario": str(args.scenario), "client": args.client, "modes": {}}
    for mode in args.modes.split(","):
        ctl = Controller(scenario)
        panel = client = None
        if mode != "baseline":
            t0 = time.perf_counter()
            panel = Panel(ctl, port=0)
            panel.start()
            report.setdefault("panel_start_s", round(time.perf_counter() - t0, 2))
            panel.ghost.visible = mode == "ghost"
            if mode != "connect":
                client = _client(args.client, panel.port, args.duration + 15.0)
                time.sleep(8.0 if args.client == "chromium" else 3.0)  # connected, initial scene sent
        clients: list[Any] = []
        if mode == "connect" and panel is not None:
            port = panel.port
            result = _realtime(ctl, args.duration, 2.0, lambda: clients.append(_client(args.client, port, args.duration + 15.0)))
            client = clients[0] if clients else None
        else:
            result = _realtime(ctl, args.duration)
        if panel is not None:
            fm = sorted(panel.frame_ms)
            result["frame_ms_median"] = round(fm[len(fm) // 2], 2) if fm else None
            result["frames"] = len(fm)
            if mode == "panel":
                report["frame_costs_ms"] = frame_costs(ctl, panel, args.frames)
            panel.stop()
        if client is not None:
            client.kill()
            client.wait()
        report["modes"][mode] = result
        print(mode, json.dumps(result), flush=True)
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
