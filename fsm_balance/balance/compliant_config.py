"""Typed configuration of the compliant balance law (thesis ch. 2–3, appendix C; SPEC §3–§6).

Per-contact overrides use the same dataclass as the defaults, with every field optional, and one
merge, :func:`overlay`: a later layer's non-None fields replace the earlier layer's. The
effective value for a contact is ``overlay(DEFAULTS, top_level, per_contact[surface])``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Literal, TypeVar

from fsm_balance.balance.estimation_config import EstimationConfig
from fsm_balance.balance.limits import LimitsConfig
from fsm_balance.config.strict import ScalarOrVec3, check, key, non_negative, positive, ref_keys

T = TypeVar("T")


def overlay(base: T, *layers: object | None) -> T:
    """``base`` with each layer's non-None fields (those ``base`` also has) laid over it, in order.

    The one merge of optional per-contact configs: a field left out (None) in a layer keeps the
    value below it; ``None`` layers are skipped."""
    names = [f.name for f in dataclasses.fields(base)]  # type: ignore[arg-type]
    out = base
    for layer in layers:
        if layer is None:
            continue
        given = {n: getattr(layer, n) for n in names if getattr(layer, n, None) is not None}
        out = dataclasses.replace(out, **given)  # type: ignore[type-var]
    return out


def unit_interval(value: float | tuple[float, ...]) -> str | None:
    """Check of a trade-off weight: every entry in [0, 1)."""
    vals = value if isinstance(value, tuple) else (value,)
    return None if all(0.0 <= x < 1.0 for x in vals) else "entries must be in [0, 1)"


def _input_weights(value: float | tuple[float, ...]) -> str | None:
    """P of eq. 2.31: positive, and a scalar, a 6-vector (each contact) or 6 entries per contact."""
    vals = value if isinstance(value, tuple) else (value,)
    if not all(v > 0 for v in vals):
        return "must be > 0"
    if isinstance(value, tuple) and (len(value) == 0 or len(value) % 6 != 0):
        return f"has {len(value)} entries: give a scalar, 6 (per contact) or 6 per balanced contact"
    return None


_input_weights.json_schema = {"exclusiveMinimum": 0}  # type: ignore[attr-defined]  # the sign the schema can say (the length: the loader)


@dataclass(frozen=True, kw_only=True)
class StiffnessConfig:
    """The controller's belief of a contact's compliance (3-vectors: contact-frame axes); None:
    the layer below (:data:`STIFFNESS_DEFAULTS`)."""

    Kfp: ScalarOrVec3 | None = field(default=None, metadata=key("Kfp", **check(positive)))  # [N/m]
    Kfd: ScalarOrVec3 | None = field(default=None, metadata=key("Kfd", **check(non_negative)))  # [N.s/m]
    Ktp: ScalarOrVec3 | None = field(default=None, metadata=key("Ktp", **check(non_negative)))  # [N.m/rad]
    Ktd: ScalarOrVec3 | None = field(default=None, metadata=key("Ktd", **check(non_negative)))  # [N.m.s/rad]


STIFFNESS_DEFAULTS = StiffnessConfig(Kfp=2.5e4, Kfd=300.0, Ktp=500.0, Ktd=1.0)


@dataclass(frozen=True, kw_only=True)
class ModelConfig(StiffnessConfig):
    """The belief: the stiffness keys (top level, then ``per_contact``), ``scale`` on the
    stiffnesses Kfp and Ktp of every contact (the thesis' robustness test, §4.3.1, scales the
    belief's stiffness), and ``estimate``: the belief follows the online estimates
    (:mod:`fsm_balance.balance.estimation`, tuned by ``estimation``)."""

    per_contact: dict[str, StiffnessConfig] = field(default_factory=dict, metadata=ref_keys("surface"))
    scale: float = field(default=1.0, metadata=check(positive))  # [-] on Kfp and Ktp of every contact
    estimate: bool = False  # estimate each balanced contact's compliance online; the belief follows it
    estimation: EstimationConfig = field(default_factory=EstimationConfig)


@dataclass(frozen=True, kw_only=True)
class WGains:
    """Force–kinematics trade-off of one contact (base axes): 0 = kinematics only, → 1 = forces."""

    force: ScalarOrVec3 | None = field(default=None, metadata=check(unit_interval))
    moment: ScalarOrVec3 | None = field(default=None, metadata=check(unit_interval))


W_DEFAULTS = WGains(force=0.0, moment=0.0)


@dataclass(frozen=True, kw_only=True)
class WConfig(WGains):
    per_contact: dict[str, WGains] = field(default_factory=dict, metadata=ref_keys("surface"))


@dataclass(frozen=True, kw_only=True)
class QComConfig:
    position: ScalarOrVec3 = field(default=1e6, metadata=check(non_negative))  # q_com
    orientation: ScalarOrVec3 = field(default=3e4, metadata=check(non_negative))  # q_R
    velocity: ScalarOrVec3 = field(default=300.0, metadata=check(non_negative))  # q_comdot
    angular_velocity: ScalarOrVec3 = field(default=3000.0, metadata=check(non_negative))  # q_w


@dataclass(frozen=True, kw_only=True)
class QContactConfig:
    """A contact's Q_c block; None: the layer below (:data:`Q_CONTACT_DEFAULTS`)."""

    position: ScalarOrVec3 | None = field(default=None, metadata=check(non_negative))  # q_c
    orientation: ScalarOrVec3 | None = field(default=None, metadata=check(non_negative))  # q_Rc
    velocity: ScalarOrVec3 | None = field(default=None, metadata=check(non_negative))  # q_cdot
    angular_velocity: ScalarOrVec3 | None = field(default=None, metadata=check(non_negative))  # q_wc


Q_CONTACT_DEFAULTS = QContactConfig(position=3e6, orientation=1e5, velocity=1e5, angular_velocity=1e4)
Q_BLOCKS = ("position", "orientation", "velocity", "angular_velocity")  # the order of a Q block


@dataclass(frozen=True, kw_only=True)
class QConfig:
    """Appendix C's Q: Q_com = (q_com, q_R, q_comdot, q_w), Q_c = (q_c, q_Rc, q_cdot, q_wc)."""

    com: QComConfig = field(default_factory=QComConfig)
    contact: QContactConfig = field(default_factory=QContactConfig)
    per_contact: dict[str, QContactConfig] = field(default_factory=dict, metadata=ref_keys("surface"))


@dataclass(frozen=True, kw_only=True)
class ReferenceConfig:
    """When to capture the reference (position mode; torque mode captures at once)."""

    settle_time: float = field(default=0.5, metadata=check(non_negative))  # [s] still for this long
    velocity_threshold: float = field(default=0.01, metadata=check(positive))  # [m/s] CoM speed "still"
    weight_tolerance: float = field(default=0.05, metadata=check(positive))  # still also means |Σf_z − m g| < this · m g
    timeout: float = field(default=5.0, metadata=check(positive))  # [s] capture anyway after this


@dataclass(frozen=True, kw_only=True)
class CompliantLawConfig:
    """The law's own keys (the state adds its tasks, contact set and duration)."""

    model: ModelConfig = field(default_factory=ModelConfig)
    W: WConfig = field(default_factory=WConfig)
    Q: QConfig = field(default_factory=QConfig)
    P: float | tuple[float, ...] = field(default=1.0, metadata=check(_input_weights))  # input weights: scalar, per-contact 6-vector, or 6 per contact
    lqr: Literal["continuous", "discrete"] = "continuous"
    reference: ReferenceConfig = field(default_factory=ReferenceConfig)
    max_acceleration: float | None = field(default=None, metadata=check(positive))  # [m/s^2] clamp on |u|
    switch_blend: float = field(default=0.3, metadata=check(non_negative))  # [s] old -> new commands after a re-capture; 0: at once
    limits: LimitsConfig = field(default_factory=LimitsConfig)  # contact limits inside the law (eq. C.1–C.2); default: none
