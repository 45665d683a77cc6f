"""The default view in a real headless Chromium: on hand_on_table the robot's legs are in view
(robot pixels in the lower half of the 3D view), not hidden behind the table."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from conftest import ROOT
from test_browser import ARGS, CHROMIUM, ONE_BROWSER_AT_A_TIME, orange_mask

pytestmark = [
    pytest.mark.slow,
    ONE_BROWSER_AT_A_TIME,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="no /usr/bin/chromium (apt-get install -y chromium)"),
]
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (pip install 'fsm-balance[test]')")

VIEW = 0.62  # the 3D view left of the floating control panel, as a fraction of the page width


def test_hand_on_table_legs_in_view(panel_run, tmp_path: Path) -> None:
    run = panel_run(duration=600.0, log=False, scenario=ROOT / "configs" / "hand_on_table.yaml")
    upper = lower = 0.0
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=ARGS)
        try:
            page = browser.new_page(viewport={"width": 800, "height": 600})
            page.goto(run.url)
            page.get_by_role("button", name="Pause", exact=True).wait_for(timeout=60_000)
            canvas = page.locator("canvas").first
            deadline = time.monotonic() + 90.0
            while time.monotonic() < deadline:  # meshes arrive, then the scene fades in
                shot = canvas.screenshot(timeout=90_000)
                orange = orange_mask(shot)
                h, w = orange.shape
                view = orange[:, : int(VIEW * w)]
                upper, lower = float(view[: h // 2].mean()), float(view[h // 2:].mean())
                if upper > 0.005 and lower > 0.005:
                    break
                page.wait_for_timeout(500)
            (tmp_path / "hand_on_table.png").write_bytes(shot)
        finally:
            browser.close()
    assert upper > 0.005, f"no robot in the upper half of the view (torso): {upper:.4f}; see {tmp_path / 'hand_on_table.png'}"
    assert lower > 0.005, f"no robot in the lower half of the view (legs hidden?): {lower:.4f}; see {tmp_path / 'hand_on_table.png'}"
    run.finish(timeout=60.0, terminate=True)
