"""LQR weights from per-block entries, as in appendix C (eq. C.1).

Q = diag(Q_com, Q_c,1, …, Q_c,n) with Q_com = (q_com, q_R, q_comdot, q_w) and
Q_c,i = (q_c, q_Rc, q_cdot, q_wc); each entry is a scalar (isotropic) or a 3-vector (per axis,
in the coordinates of that state block). P is a scalar, a 6-vector per contact (p̈, ω̇_cb)
repeated over contacts, or the full 6n diagonal.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from fsm_balance.compliance.so3 import Array
from fsm_balance.errors import ModelError

BlockWeights = Sequence[ArrayLike]  # four entries, each scalar or 3-vector
COM_NAMES = ("q_com", "q_R", "q_comdot", "q_w")
CONTACT_NAMES = ("q_c", "q_Rc", "q_cdot", "q_wc")


def _block(entries: BlockWeights, names: tuple[str, ...], where: str) -> Array:
    if len(entries) != 4:
        raise ModelError(f"{where}: needs 4 entries {names}, got {len(entries)}")
    out = []
    for name, e in zip(names, entries):
        arr = np.asarray(e, dtype=float)
        arr = np.full(3, float(arr)) if arr.ndim == 0 else arr
        if arr.shape != (3,) or not np.isfinite(arr).all() or (arr < 0).any():
            raise ModelError(f"{where}: {name} must be a non-negative scalar or 3-vector, got {np.asarray(e).tolist()}")
        out.append(arr)
    return np.concatenate(out)


def state_weights(q_com: BlockWeights, q_contacts: Sequence[BlockWeights]) -> Array:
    """Q (12+12n square, diagonal) from the CoM block and one block per contact (``[q_c] * n``)."""
    blocks = [_block(q_com, COM_NAMES, "Q_com")]
    blocks += [_block(entries, CONTACT_NAMES, f"Q_c of contact {i}") for i, entries in enumerate(q_contacts)]
    return np.diag(np.concatenate(blocks))


def input_weights(p: ArrayLike, n_contacts: int) -> Array:
    """P (6n square, diagonal, positive) from a scalar, a per-contact 6-vector or a 6n-vector."""
    arr = np.asarray(p, dtype=float)
    nu = 6 * n_contacts
    if arr.ndim == 0:
        diag = np.full(nu, float(arr))
    elif arr.shape == (6,):
        diag = np.tile(arr, n_contacts)
    elif arr.shape == (nu,):
        diag = arr
    else:
        raise ModelError(f"P must be a scalar, a 6-vector or a {nu}-vector, got shape {arr.shape}")
    if not np.isfinite(diag).all() or (diag <= 0).any():
        raise ModelError(f"P must be positive, got {diag.tolist()}")
    return np.diag(diag)
