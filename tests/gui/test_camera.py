"""The default view's geometry: it frames every point and box and avoids looking through a box."""

from __future__ import annotations

import math

import numpy as np

from fsm_balance.gui.camera import GRAZE, default_view, segment_hits_box

FOV = math.radians(75.0)


def _robot() -> np.ndarray:
    """A column of points standing at the origin, 1.6 m tall, two legs."""
    z = np.linspace(0.1, 1.6, 16)
    return np.vstack([np.column_stack([np.zeros_like(z), np.full_like(z, y), z]) for y in (-0.1, 0.1)])


def _visible(eye: np.ndarray, look: np.ndarray, points: np.ndarray) -> bool:
    axis = (look - eye) / np.linalg.norm(look - eye)
    return all(math.acos(float(np.clip(axis @ ((p - eye) / np.linalg.norm(p - eye)), -1, 1))) < FOV / 2 for p in points)


def test_segment_box() -> None:
    lo, hi = np.zeros(3), np.ones(3)
    assert segment_hits_box(np.array([-1.0, 0.5, 0.5]), np.array([2.0, 0.5, 0.5]), lo, hi)
    assert not segment_hits_box(np.array([-1.0, 2.0, 0.5]), np.array([2.0, 2.0, 0.5]), lo, hi)
    assert not segment_hits_box(np.array([-1.0, 0.5, 0.5]), np.array([-0.5, 0.5, 0.5]), lo, hi)  # stops short


def test_view_avoids_a_table_on_the_front_right() -> None:
    robot = _robot()
    table = (np.array([0.23, -0.30, 0.0]), np.array([0.43, 0.0, 0.85]))
    view = default_view(robot, np.array([1.0, 0.0, 0.0]), [table], FOV)
    eye, look = np.array(view.position), np.array(view.look_at)
    assert view.occluded == 0
    core = (table[0] + GRAZE, table[1] - GRAZE)
    assert not any(segment_hits_box(eye, p, *core) for p in robot)
    assert eye[0] > 0.3 and eye[1] > 0.0, f"not a front-left view: {eye}"  # in front, on the side away from the table
    assert eye[2] > robot[:, 2].max() * 0.5  # from above the waist: the floor is seen
    assert _visible(eye, look, np.vstack([robot, table[0], table[1]]))


def test_view_follows_the_heading() -> None:
    robot = _robot()
    view = default_view(robot, np.array([0.0, 1.0, 0.0]), [], FOV)  # facing +y
    assert view.position[1] > 0.5, view
    assert _visible(np.array(view.position), np.array(view.look_at), robot)
