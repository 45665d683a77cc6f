"""LQR gains of SPEC §6, fast and cached.

``lqr_gain(A, B, Q, P, form, dt)`` returns K for u = −K y:
- continuous: CARE on (A, B), K = P⁻¹ BᵀX;
- discrete: A_d = I + A dt, B_d = B dt, DARE, K = (P + B_dᵀXB_d)⁻¹ B_dᵀXA_d (eq. 5.9–5.13).
Both are solved by structure-preserving doubling (``riccati.py``), checked by their relative
residual, and fall back to scipy with a warning when the iteration fails. Results are cached
by the bytes of their inputs, so a caller may ask for the gain at every reference, contact-set
or tuning change and pay only when something did change.
"""

from __future__ import annotations

import hashlib
import logging
import warnings
from collections import OrderedDict
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike

from fsm_balance.compliance import riccati
from fsm_balance.compliance.so3 import Array
from fsm_balance.errors import ModelError

log = logging.getLogger(__name__)
Form = Literal["continuous", "discrete"]
RESIDUAL_TOL = 1e-10  # relative Riccati residual accepted from the doubling iteration


class LqrError(ModelError):
    """The LQR problem is ill-posed (shapes, weights) or has no stabilising solution."""


@dataclass(frozen=True)
class LqrSolution:
    """A gain and how it was obtained."""

    K: Array  # gain, u = −K y
    X: Array  # Riccati solution
    method: str  # "sda" or "scipy"
    iterations: int  # doubling steps (0 for scipy)
    residual: float  # relative Riccati residual


@dataclass(frozen=True)
class CacheInfo:
    hits: int
    misses: int
    size: int
    maxsize: int


class GainCache:
    """A small LRU of LQR solutions keyed by a hash of the input bytes, form and dt."""

    def __init__(self, maxsize: int = 64) -> None:
        self.maxsize = maxsize
        self._store: OrderedDict[str, LqrSolution] = OrderedDict()
        self.hits = 0
        self.misses = 0

    def get(self, key: str) -> LqrSolution | None:
        sol = self._store.get(key)
        if sol is None:
            self.misses += 1
            return None
        self.hits += 1
        self._store.move_to_end(key)
        return sol

    def put(self, key: str, sol: LqrSolution) -> None:
        self._store[key] = sol
        self._store.move_to_end(key)
        while len(self._store) > self.maxsize:
            self._store.popitem(last=False)

    def info(self) -> CacheInfo:
        return CacheInfo(self.hits, self.misses, len(self._store), self.maxsize)

    def clear(self) -> None:
        self._store.clear()
        self.hits = 0
        self.misses = 0


_CACHE = GainCache()


def cache_info() -> CacheInfo:
    """Hits, misses and size of the module's gain cache."""
    return _CACHE.info()


def clear_cache() -> None:
    """Empty the module's gain cache and reset its counters."""
    _CACHE.clear()


def _key(arrays: tuple[Array, ...], form: str, dt: float | None) -> str:
    h = hashlib.blake2b(digest_size=20)
    for a in arrays:
        h.update(repr(a.shape).encode())
        h.update(a.tobytes())
    h.update(f"{form}|{dt!r}".encode())
    return h.hexdigest()


def _arrays(A: ArrayLike, B: ArrayLike, Q: ArrayLike, P: ArrayLike) -> tuple[Array, Array, Array, Array]:
    """float64 C-contiguous arrays with consistent shapes; P as a scalar or a vector means diagonal."""
    A = np.ascontiguousarray(A, dtype=float)
    B = np.ascontiguousarray(B, dtype=float)
    Q = np.ascontiguousarray(Q, dtype=float)
    n = A.shape[0] if A.ndim == 2 else -1
    if A.shape != (n, n) or B.ndim != 2 or B.shape[0] != n or Q.shape != (n, n):
        raise LqrError(f"inconsistent shapes A {A.shape}, B {B.shape}, Q {Q.shape}")
    m = B.shape[1]
    P = np.asarray(P, dtype=float)
    P = np.ascontiguousarray(P * np.eye(m) if P.ndim == 0 else np.diag(P) if P.ndim == 1 else P)
    if P.shape != (m, m):
        raise LqrError(f"P must be {m}x{m} (or a scalar / {m}-vector), got {P.shape}")
    return A, B, Q, P


def _validate(A: Array, B: Array, Q: Array, P: Array) -> None:
    """Finite entries, symmetric Q ⪰ 0 and P ≻ 0 (run on cache misses only)."""
    for name, X in (("A", A), ("B", B), ("Q", Q), ("P", P)):
        if not np.isfinite(X).all():
            raise LqrError(f"{name} has non-finite entries")
    for name, X in (("Q", Q), ("P", P)):
        if np.abs(X - X.T).max() > 1e-9 * max(1.0, np.abs(X).max()):
            raise LqrError(f"{name} must be symmetric")
    if not _is_psd(P, -1e-12):
        raise LqrError("P must be positive definite")
    if not _is_psd(Q, 1e-9):
        raise LqrError("Q must be positive semidefinite")


def _is_psd(X: Array, slack: float) -> bool:
    """Cholesky of X + slack·max|X|·I succeeds (cheaper than an eigendecomposition)."""
    try:
        np.linalg.cholesky(X + slack * max(1.0, float(np.abs(X).max())) * np.eye(X.shape[0]))
    except np.linalg.LinAlgError:
        return False
    return True


def _solve(A: Array, B: Array, Q: Array, P: Array, form: Form, max_iter: int) -> LqrSolution:
    residual_fn = riccati.care_residual if form == "continuous" else riccati.dare_residual
    try:
        solver = riccati.care_sda if form == "continuous" else riccati.dare_sda
        X, its = solver(A, B, Q, P, max_iter=max_iter)
        res = residual_fn(A, B, Q, P, X)
        if not res <= RESIDUAL_TOL:
            raise riccati.RiccatiNotConverged(f"relative residual {res:.3g} > {RESIDUAL_TOL:g}")
        np.linalg.cholesky(X + 1e-10 * np.linalg.norm(X) * np.eye(X.shape[0]))  # X ⪰ 0, else LinAlgError
        method = "sda"
    except (riccati.RiccatiNotConverged, np.linalg.LinAlgError) as exc:
        msg = f"structured {form} Riccati solver failed ({exc}); falling back to scipy"
        log.warning(msg)
        warnings.warn(msg, RuntimeWarning, stacklevel=3)
        try:
            scipy_fn = sla.solve_continuous_are if form == "continuous" else sla.solve_discrete_are
            X = scipy_fn(A, B, Q, P)
        except (np.linalg.LinAlgError, ValueError) as exc2:
            raise LqrError(f"no stabilising {form} LQR solution: {exc2}") from exc2
        X, its, method = 0.5 * (X + X.T), 0, "scipy"
        res = residual_fn(A, B, Q, P, X)
    if form == "continuous":
        K = np.linalg.solve(P, B.T @ X)
    else:
        K = np.linalg.solve(P + B.T @ X @ B, B.T @ X @ A)
    K.setflags(write=False)
    X.setflags(write=False)
    return LqrSolution(K=K, X=X, method=method, iterations=its, residual=res)


def lqr_solve(
    A: ArrayLike,
    B: ArrayLike,
    Q: ArrayLike,
    P: ArrayLike,
    form: Form = "continuous",
    dt: float | None = None,
    *,
    use_cache: bool = True,
    max_iter: int = 60,
) -> LqrSolution:
    """The LQR solution (gain, Riccati solution, method) for ``form``; see the module docstring."""
    if form not in ("continuous", "discrete"):
        raise LqrError(f"form must be 'continuous' or 'discrete', got {form!r}")
    A, B, Q, P = _arrays(A, B, Q, P)
    if form == "discrete":
        if dt is None or not np.isfinite(dt) or dt <= 0.0:
            raise LqrError(f"the discrete form needs a positive dt [s], got {dt}")
        dt = float(dt)
    else:
        dt = None
    key = _key((A, B, Q, P), form, dt) + f"|{max_iter}"
    if use_cache and (hit := _CACHE.get(key)) is not None:
        return hit
    _validate(A, B, Q, P)
    if form == "discrete":
        A, B = np.eye(A.shape[0]) + A * dt, B * dt  # eq. 5.9, 5.10
    sol = _solve(A, B, Q, P, form, max_iter)
    if use_cache:
        _CACHE.put(key, sol)
    return sol


def lqr_gain(
    A: ArrayLike,
    B: ArrayLike,
    Q: ArrayLike,
    P: ArrayLike,
    form: Form = "continuous",
    dt: float | None = None,
    *,
    use_cache: bool = True,
) -> Array:
    """K (read-only) with u = −K y minimising ∫ yᵀQy + uᵀPu (continuous) or its discrete sum."""
    return lqr_solve(A, B, Q, P, form, dt, use_cache=use_cache).K
