"""The panel in a real headless Chromium: the page loads, the robot is drawn, "Push" pushes it."""

from __future__ import annotations

import io
import time
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
# The browser tests share one xdist group, so they never run at the same time: each Chromium
# rasterizes WebGL in software (swiftshader) on a full core while the run it watches paces itself to
# real time; two at once on two cores starve both runs.
ONE_BROWSER_AT_A_TIME = pytest.mark.xdist_group("chromium")

pytestmark = [
    pytest.mark.slow,
    ONE_BROWSER_AT_A_TIME,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="no /usr/bin/chromium (apt-get install -y chromium)"),
]
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (pip install 'fsm-balance[test]')")


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def orange_mask(png: bytes) -> np.ndarray:
    """(H, W) True where a canvas screenshot shows JVRC-1's orange."""
    a = _pixels(png)
    r, g, b = a[..., 0], a[..., 1], a[..., 2]
    return (r > 150) & (g > 50) & (g < 190) & (b < 90) & (r - g > 50)


def canvas_stats(png: bytes) -> dict[str, float]:
    """Pixel statistics of a canvas screenshot: distinct colours; orange (JVRC-1) pixels where the robot
    stands (the middle of the view, left of the control panel) and in a patch of floor."""
    a = _pixels(png)
    orange = orange_mask(png)
    h, w = orange.shape
    return {"colors": len(np.unique((a // 8).reshape(-1, 3), axis=0)), "std": float(a.std()),
            "orange_robot": float(orange[h // 4: 3 * h // 4, w // 4: 62 * w // 100].mean()),  # fraction of the region
            "orange_floor": float(orange[3 * h // 4:, : w // 4].mean())}


def test_page_shows_the_robot_and_push_works(panel_run, tmp_path: Path) -> None:
    run = panel_run(duration=300.0, log=False)
    stats: dict[str, float] = {}
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=ARGS)
        try:
            page = browser.new_page(viewport={"width": 800, "height": 600})
            page.goto(run.url)
            push = page.get_by_role("button", name="Push", exact=True)
            push.wait_for(timeout=60_000)
            canvas = page.locator("canvas").first
            deadline = time.monotonic() + 90.0
            while time.monotonic() < deadline:  # meshes arrive, then the scene fades in
                shot = canvas.screenshot(timeout=90_000)
                stats = canvas_stats(shot)
                if stats["orange_robot"] > 0.01 and stats["colors"] > 300:
                    break
                page.wait_for_timeout(500)
            (tmp_path / "panel.png").write_bytes(shot)
            push.click()
            page.get_by_text("late ticks", exact=False).first.wait_for(timeout=10_000)
            page.wait_for_timeout(1000)  # the next ticks apply the push
        finally:
            browser.close()
    assert stats["colors"] > 300 and stats["std"] > 10.0, f"blank canvas? {stats}"
    assert stats["orange_robot"] > 0.01, f"no robot in the middle of the view: {stats}"
    assert stats["orange_floor"] < 0.001, f"orange everywhere, not a robot: {stats}"
    s = run.finish(timeout=60.0, terminate=True)
    assert s["status"] == "stopped by SIGTERM"
    assert s["pushes"] == 1 and s["push_log"][0]["source"] == "panel", s["push_log"]
