"""What the overlays and the Push folder compute: hulls, support polygon, CoP, push directions, plot buffer."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from fsm_balance.gui.commands import push_force
from fsm_balance.gui.host import PanelError
from fsm_balance.gui.scene import convex_hull_2d, support_polygon
from fsm_balance.control.metrics import ContactSample
from fsm_balance.gui.rings import Ring
from fsm_balance.gui.snapshot import ContactView, PlotRows


def _foot(x: float, y: float, fz: float = 300.0, torque: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> ContactView:
    return ContactView("Foot", "floor", np.eye(3), np.array([x, y, 0.0]), (0.1, 0.05),
                       np.array([0.0, 0.0, fz]), np.array(torque))


def test_convex_hull_drops_inner_and_collinear_points() -> None:
    pts = np.array([[0, 0], [1, 0], [2, 0], [2, 1], [0, 1], [1, 0.5], [1, 1]], dtype=float)
    hull = convex_hull_2d(pts)
    assert {tuple(p) for p in hull} == {(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (0.0, 1.0)}
    area = 0.5 * abs(sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(hull, np.roll(hull, -1, axis=0))))
    assert area == pytest.approx(2.0)
    assert len(convex_hull_2d(np.array([[0.0, 0.0], [1.0, 1.0]]))) == 2


def test_support_polygon_of_two_feet_and_of_a_lifted_one() -> None:
    left, right = _foot(0.0, 0.1), _foot(0.0, -0.1)
    hull = support_polygon([left, right])
    assert hull[:, 0].min() == pytest.approx(-0.1) and hull[:, 0].max() == pytest.approx(0.1)
    assert hull[:, 1].min() == pytest.approx(-0.15) and hull[:, 1].max() == pytest.approx(0.15)
    assert len(hull) == 4
    lifted = _foot(0.0, -0.1, fz=1.0)
    hull = support_polygon([left, lifted])
    assert hull[:, 1].min() == pytest.approx(0.05)
    assert len(support_polygon([lifted])) == 0


def test_cop_in_world() -> None:
    foot = _foot(1.0, 2.0, fz=100.0, torque=(2.0, -3.0, 0.0))  # CoP = (-ty/fz, tx/fz) = (0.03, 0.02)
    np.testing.assert_allclose(foot.cop_world(), [1.03, 2.02, 0.0])
    assert _foot(0.0, 0.0, fz=0.0).cop_world() is None


@pytest.mark.parametrize(("direction", "expected"), [("forward", (0, 1)), ("backward", (0, -1)), ("left", (-1, 0)), ("right", (1, 0))])
def test_push_presets_follow_the_heading(direction: str, expected: tuple[float, float]) -> None:
    yaw = math.pi / 2  # the robot faces +y
    q = np.zeros(7)
    q[3:7] = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
    np.testing.assert_allclose(push_force(q, direction, 50.0, (0.0, 0.0, 0.0)), [50 * expected[0], 50 * expected[1], 0.0], atol=1e-9)


def test_free_push_direction_is_a_normalised_world_vector() -> None:
    q = np.array([0, 0, 0, 0, 0, 0, 1.0])
    np.testing.assert_allclose(push_force(q, "free", 10.0, (0.0, 3.0, 4.0)), [0.0, 6.0, 8.0])
    with pytest.raises(PanelError):
        push_force(q, "free", 10.0, (0.0, 0.0, 0.0))


def test_plot_rows_in_batches_and_the_ring_window() -> None:
    rows, ring = PlotRows(["LeftFoot"], history=100), Ring(PlotRows(["LeftFoot"]).columns, history=100)
    real = SimpleNamespace(com=lambda: np.array([0.1, 0.0, 0.8]))
    sample = ContactSample(np.array([0.01, -0.02]), 0.05, 0.1, 300.0)
    for i in range(150):
        ctl = SimpleNamespace(time=0.01 * i, com_reference=np.array([0.0, 0.0, 0.8]), real=real, contact_samples={"LeftFoot": sample})
        rows.append(ctl)
        if i % 40 == 39 or i == 149:  # a frame takes the rows since the last one
            ring.extend(rows.drain())
    assert len(rows.drain()) == 0
    window = ring.window(0.5, 1000)
    assert window[0, 0] == pytest.approx(0.99) and window[-1, 0] == pytest.approx(1.49)  # oldest first, last 0.5 s
    np.testing.assert_allclose(window[-1, 1:], [0.1, 0.0, 0.0, 0.01, -0.02, 300.0])
    assert len(ring.window(10.0, 1000)) == 100  # the ring keeps its history
    assert len(ring.window(10.0, 10)) <= 10 and ring.window(10.0, 10)[-1, 0] == pytest.approx(1.49)
    ring.clear()
    assert len(ring.window(1.0, 10)) == 0
