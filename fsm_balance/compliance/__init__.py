"""The compliant-contact balance model and its LQR (SPEC §2–§6), pure numpy/scipy.

Knows nothing about robots, MuJoCo or the FSM:

    c = ContactModel(position=p, orientation=R_cb, Kfp=..., Kfd=..., Ktp=..., Ktd=..., force=f, moment=t)
    model = ReducedModel(mass=m, inertia=I, contacts=[c, ...], base_orientation=R)
    A, B = model.linearize();  M = model.force_jacobian()
    tr = TradeOff(model, w_force=[...], w_moment=[...])
    K = lqr_gain(tr.A_y, tr.B_y, tr.Q_y(Q), P, form="continuous")
    u = -K @ tr.y(x_delta, z_delta_from_wrenches_on_robot(model, R, forces, moments))
"""

from fsm_balance.compliance.linearize import force_jacobian, linearize
from fsm_balance.compliance.lqr import (
    CacheInfo,
    GainCache,
    LqrError,
    LqrSolution,
    cache_info,
    clear_cache,
    lqr_gain,
    lqr_solve,
)
from fsm_balance.compliance.model import GRAVITY, Contact, ContactModel, ReducedModel, State
from fsm_balance.compliance.tradeoff import TradeOff, TradeOffError
from fsm_balance.compliance.weights import input_weights, state_weights
from fsm_balance.compliance.wrench import (
    equilibrium_wrenches,
    z_delta_from_wrenches_on_environment,
    z_delta_from_wrenches_on_robot,
    wrench_lists,
    z_delta_of_state,
)

__all__ = [
    "GRAVITY",
    "CacheInfo",
    "Contact",
    "ContactModel",
    "GainCache",
    "LqrError",
    "LqrSolution",
    "ReducedModel",
    "State",
    "TradeOff",
    "TradeOffError",
    "cache_info",
    "clear_cache",
    "equilibrium_wrenches",
    "force_jacobian",
    "input_weights",
    "linearize",
    "lqr_gain",
    "lqr_solve",
    "state_weights",
    "z_delta_from_wrenches_on_environment",
    "z_delta_from_wrenches_on_robot",
    "wrench_lists",
    "z_delta_of_state",
]
