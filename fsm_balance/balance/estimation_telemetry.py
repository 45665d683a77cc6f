"""Belief, estimate and truth of each balanced contact's compliance: log entries, panel labels, summary.

Registered by the balance state next to its own telemetry (:mod:`~fsm_balance.balance.compliant_telemetry`),
under the state as the source, for the contacts being estimated:

- log ``estimation/<s>/<gain>/belief``, ``.../estimate``, ``.../truth`` for gain in Kfp, Kfd, Ktp,
  Ktd (contact-frame x, y, z; SI units), and ``estimation/<s>/valid`` (1: this tick's sample was
  fed). The truth is the gains of the simulator's pad under the surface (``ctl.sim.info.pads``);
  no pad (a real robot, a rigid floor): no truth entry;
- GUI category ``("Compliant balance", "estimates")``: one Label per contact;
- ``ctl.summary_sections["balance"]["estimates"]``: {s: {Kfp, Kfd, Ktp, Ktd}} (:func:`summarize`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from fsm_balance.balance.compliant_law import CompliantLaw
from fsm_balance.balance.estimation import GAINS, BalanceEstimation
from fsm_balance.telemetry import Label
from fsm_balance.fsm.api import Ctl

XYZ = ("x", "y", "z")
CATEGORY = ("Compliant balance", "estimates")
UNITS = {"Kfp": "N/m", "Kfd": "N.s/m", "Ktp": "N.m/rad", "Ktd": "N.m.s/rad"}


def pad_truth(ctl: Ctl, surface: str) -> dict[str, np.ndarray] | None:
    """{Kfp, Kfd, Ktp, Ktd} of the simulated pad placed under ``surface``, None without one."""
    info = getattr(getattr(ctl, "sim", None), "info", None)
    for pad in getattr(info, "pads", {}).values():
        if pad.under == surface:
            k, d = np.asarray(pad.stiffness, float), np.asarray(pad.damping, float)
            return {"Kfp": k[:3], "Kfd": d[:3], "Ktp": k[3:], "Ktd": d[3:]}
    return None


def _text(law: CompliantLaw, estimation: BalanceEstimation, truth: dict[str, np.ndarray] | None, s: str) -> str:
    c = estimation.contacts.get(s)
    if c is None:
        return f"**{s}**: not estimated"
    e, belief = c.estimate, law.stiffness(s)
    ready = {"Kfp": e.stiffness_ready[:3], "Ktp": e.stiffness_ready[3:], "Kfd": e.damping_ready[:3], "Ktd": e.damping_ready[3:]}
    rows = [f"**{s}** ({'fed' if c.valid else 'skipped'}; belief / estimate{' / truth' if truth else ''}, x y z)"]
    for n in GAINS:
        est = " ".join(f"{v:.4g}{'' if r else '*'}" for v, r in zip(getattr(e, n), ready[n]))
        cells = [" ".join(f"{v:.4g}" for v in np.broadcast_to(belief[n], (3,))), est]
        if truth:
            cells.append(" ".join(f"{v:.4g}" for v in truth[n]))
        rows.append(f"{n} [{UNITS[n]}]: " + " / ".join(cells))
    return "  \n".join(rows) + "  \n(* not ready: the prior)"


def register_estimation(owner: Any, ctl: Ctl, law: CompliantLaw, estimation: BalanceEstimation) -> None:
    """The entries and labels of ``estimation``'s contacts under ``owner`` (call after its own telemetry)."""
    labels = []
    for s in estimation.contacts:
        truth = pad_truth(ctl, s)

        def estimate(n: str, s: str = s) -> Callable[[], np.ndarray | None]:
            return lambda: getattr(estimation.contacts[s].estimate, n) if s in estimation.contacts else None

        for n in GAINS:
            base = f"estimation/{s}/{n}"
            ctl.logger.add(owner, f"{base}/belief", lambda n=n, s=s: np.broadcast_to(law.stiffness(s)[n], (3,)),
                           unit=UNITS[n], labels=XYZ)
            ctl.logger.add(owner, f"{base}/estimate", estimate(n), unit=UNITS[n], labels=XYZ)
            if truth is not None:
                ctl.logger.add(owner, f"{base}/truth", lambda v=truth[n]: v, unit=UNITS[n], labels=XYZ)
        ctl.logger.add(owner, f"estimation/{s}/valid",
                       lambda s=s: float(estimation.contacts[s].valid) if s in estimation.contacts else None)
        labels.append(Label(f"estimate {s}", lambda s=s, truth=truth: _text(law, estimation, truth, s)))
    ctl.gui.add(owner, CATEGORY, *labels)


def summarize(ctl: Ctl, estimation: BalanceEstimation) -> None:
    """The final estimates into the run summary (``extra.balance.estimates``), kept up to date each tick."""
    ctl.summary_sections.setdefault("balance", {})["estimates"] = estimation.estimates()
