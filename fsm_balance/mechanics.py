"""Contact mechanics in one place: gravity, the wrench type, the zero-force rule, wrench cones.

Every room that reasons about a contact wrench (the solver's wrench variables, the metrics, the
``cop`` task, AddContact's levelling, both balance laws, the panel) uses these, so a CoP or a
friction ratio means the same number everywhere.

Conventions (DESIGN.md "Conventions"): a contact wrench is the wrench the environment exerts on
the robot at a surface, expressed in the surface frame, about the surface origin; its normal
force ``force[2]`` is positive when the surface is pushed on.

**The zero-force rule.** A wrench whose normal force is at most :data:`ZERO_FORCE` [N] has no
centre of pressure and no friction ratio: :meth:`Wrench.cop` returns ``(nan, nan)`` and
:meth:`Wrench.friction_ratio` returns ``inf``. A caller that needs a point anyway says which one
with :meth:`Wrench.cop_or` (the rigid stabilizer uses the sole centre). "Loaded" (carrying part
of the weight) is a different, larger threshold that belongs to each use (metrics, panel).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

GRAVITY_ACCELERATION = 9.81  # [m/s^2] standard gravity's magnitude
GRAVITY = np.array([0.0, 0.0, -GRAVITY_ACCELERATION])  # [m/s^2] world frame, z up
ZERO_FORCE = 1e-9  # [N] normal force at or below which a wrench has no CoP (the zero-force rule)


def _vec3(v: np.ndarray | tuple[float, ...] | list[float]) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,):
        raise ValueError(f"a wrench's force and torque are 3-vectors, got shape {a.shape}")
    return a


@dataclass(frozen=True)
class Wrench:
    """A force [N] and a torque [N.m] about one point, in one frame (the frame is the caller's)."""

    force: np.ndarray
    torque: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "force", _vec3(self.force))
        object.__setattr__(self, "torque", _vec3(self.torque))

    @classmethod
    def zero(cls) -> Wrench:
        return cls(np.zeros(3), np.zeros(3))

    @classmethod
    def from_vector(cls, w: np.ndarray) -> Wrench:
        """From ``(force (3), torque (3))``."""
        a = np.asarray(w, dtype=float)
        if a.shape != (6,):
            raise ValueError(f"a wrench vector is (force, torque), shape (6,), got {a.shape}")
        return cls(a[:3], a[3:])

    def vector(self) -> np.ndarray:
        """``(force, torque)``, shape (6,)."""
        return np.concatenate([self.force, self.torque])

    @property
    def normal_force(self) -> float:
        """f_z [N] (surface frame: positive when the environment pushes on the robot)."""
        return float(self.force[2])

    def has_cop(self) -> bool:
        """The zero-force rule: a CoP exists when f_z > :data:`ZERO_FORCE`."""
        return self.normal_force > ZERO_FORCE

    def cop(self) -> np.ndarray:
        """CoP (x, y) [m] in the frame, for a wrench about its origin: ``(-τ_y/f_z, τ_x/f_z)``;
        ``(nan, nan)`` without normal force (the zero-force rule)."""
        fz = self.normal_force
        if fz <= ZERO_FORCE:
            return np.array([math.nan, math.nan])
        return np.array([-self.torque[1] / fz, self.torque[0] / fz])

    def cop_or(self, default: np.ndarray) -> np.ndarray:
        """:meth:`cop`, or ``default`` (2,) when the wrench has no normal force."""
        return self.cop() if self.has_cop() else np.asarray(default, dtype=float).copy()

    def friction_ratio(self) -> float:
        """|f_xy| / f_z; ``inf`` without normal force (the zero-force rule)."""
        fz = self.normal_force
        if fz <= ZERO_FORCE:
            return math.inf
        return float(math.hypot(self.force[0], self.force[1]) / fz)

    def rotated(self, R: np.ndarray) -> Wrench:
        """The same wrench in other axes: ``R`` maps this frame's coordinates to the new ones."""
        return Wrench(R @ self.force, R @ self.torque)

    def about(self, offset: np.ndarray) -> Wrench:
        """The same wrench about another point, ``offset`` [m] = old point − new point (same axes):
        τ' = τ + offset × f."""
        return Wrench(self.force, self.torque + np.cross(offset, self.force))

    def to_world(self, R: np.ndarray, p: np.ndarray) -> Wrench:
        """A surface-frame wrench about the surface origin → world axes, about the world origin,
        for a surface at ``(R world <- surface, p [m])``."""
        f = R @ self.force
        return Wrench(f, R @ self.torque + np.cross(p, f))

    def __add__(self, other: Wrench) -> Wrench:
        return Wrench(self.force + other.force, self.torque + other.torque)


def cop_margin(cop: np.ndarray, half_extents: tuple[float, float]) -> float:
    """Distance [m] from a CoP to the nearest edge of a centred rectangle; negative outside, and
    ``-max(half_extents)`` for a CoP that does not exist (NaN), so it never passes as inside."""
    if not np.all(np.isfinite(cop)):
        return -float(max(half_extents))
    return float(min(half_extents[0] - abs(cop[0]), half_extents[1] - abs(cop[1])))


def zmp(force: np.ndarray, moment: np.ndarray, height: float) -> np.ndarray:
    """The point of the plane z = ``height`` about which a world wrench (moment about the world
    origin) has no horizontal moment [m]; the normal force is floored at :data:`ZERO_FORCE`."""
    fz = max(float(force[2]), ZERO_FORCE)
    return np.array([(height * force[0] - moment[1]) / fz, (moment[0] + height * force[1]) / fz, height])


def wrench_cone(*, friction: float | None = None, half_extents: tuple[float, float] | None = None,
                min_force: float = 0.0, yaw: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """``(G, h)`` with ``G w ≤ h`` on a surface-frame wrench ``w = (force, torque)`` about the surface
    centre: the admissible contact wrenches of a rectangular surface.

    Rows, in this order (each block present when asked for):
    1. unilaterality with a floor: ``f_z ≥ min_force`` (always);
    2. ``friction`` μ: the inscribed pyramid ``|f_x|, |f_y| ≤ μ' f_z`` with μ' = μ/√2, whose edges lie
       on the Coulomb cone (4 rows);
    3. ``half_extents`` (X, Y) [m]: the CoP in the rectangle, ``|τ_x| ≤ Y f_z``, ``|τ_y| ≤ X f_z`` (4 rows);
       (0, 0) is a point contact: τ_x = τ_y = 0 (and τ_z = 0 with the yaw rows), a force only;
    4. ``yaw``: the torsional bounds τ_min ≤ τ_z ≤ τ_max of Caron, Pham and Nakamura 2015 (mc_rtc's
       ``wrenchFaceMatrix``), 8 rows; needs both ``friction`` and ``half_extents``.
    """
    rows: list[list[float]] = [[0.0, 0.0, -1.0, 0.0, 0.0, 0.0]]
    mu = friction / math.sqrt(2.0) if friction is not None else 0.0
    if friction is not None:
        if not friction > 0.0:
            raise ValueError(f"friction must be positive, got {friction}")
        rows += [[1.0, 0.0, -mu, 0.0, 0.0, 0.0], [-1.0, 0.0, -mu, 0.0, 0.0, 0.0],
                 [0.0, 1.0, -mu, 0.0, 0.0, 0.0], [0.0, -1.0, -mu, 0.0, 0.0, 0.0]]
    if half_extents is not None:
        X, Y = (float(v) for v in half_extents)
        if not (X >= 0.0 and Y >= 0.0):
            raise ValueError(f"CoP rows need non-negative half extents, got {half_extents}")
        rows += [[0.0, 0.0, -Y, 1.0, 0.0, 0.0], [0.0, 0.0, -Y, -1.0, 0.0, 0.0],
                 [0.0, 0.0, -X, 0.0, 1.0, 0.0], [0.0, 0.0, -X, 0.0, -1.0, 0.0]]
    if yaw:
        if friction is None or half_extents is None:
            raise ValueError("the yaw rows of a wrench cone need both friction and half_extents")
        for s1 in (1.0, -1.0):
            for s2 in (1.0, -1.0):
                # τ_min: −μ(X+Y) f_z + s1 (Y f_x − μ τ_x) + s2 (X f_y − μ τ_y) − τ_z ≤ 0
                rows.append([s1 * Y, s2 * X, -mu * (X + Y), -s1 * mu, -s2 * mu, -1.0])
                # τ_max: τ_z + s1 (Y f_x + μ τ_x) + s2 (X f_y + μ τ_y) − μ(X+Y) f_z ≤ 0
                rows.append([s1 * Y, s2 * X, -mu * (X + Y), s1 * mu, s2 * mu, 1.0])
    G = np.array(rows, dtype=float)
    h = np.zeros(len(rows))
    h[0] = -float(min_force)
    return G, h
