"""The contact-estimates figure of ``fsm-balance report`` (``estimates.png``), for runs with ``model: {estimate: true}``.

One row per contact, one column per parameter shown: the normal stiffness Kfp z [N/m], the tilt
stiffnesses Ktp x, y [N.m/rad] and the normal damping Kfd z [N.s/m], each with its belief
(solid), estimate (dashed) and, in simulation, truth (dotted), from the balance state's
``estimation/<s>/<gain>/{belief,estimate,truth}`` entries
(:mod:`fsm_balance.balance.estimation_telemetry`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib.pyplot as plt

from fsm_balance.log.reader import RunLog

if TYPE_CHECKING:
    from fsm_balance.log.report import Figure, Marks

PANELS = (("Kfp", "z", "normal stiffness Kfp z [N/m]"), ("Ktp", "x", "tilt stiffness Ktp x [N.m/rad]"),
          ("Ktp", "y", "tilt stiffness Ktp y [N.m/rad]"), ("Kfd", "z", "normal damping Kfd z [N.s/m]"))
KINDS = (("belief", "-", "belief"), ("estimate", "--", "estimate"), ("truth", ":", "truth"))


def estimated_contacts(log: RunLog) -> list[str]:
    """Surfaces with an ``/estimation/<s>/Kfp/estimate`` series."""
    out = []
    for e in log.entities("/estimation"):
        parts = e.strip("/").split("/")
        if len(parts) >= 4 and parts[2:4] == ["Kfp", "estimate"] and parts[1] not in out:
            out.append(parts[1])
    return out


def figure_estimates(log: RunLog, out: Path, marks: Marks) -> Figure | None:
    """Belief, estimate and truth of each estimated contact over time; None when the log has none."""
    from fsm_balance.log.report import STYLE, WIDTH, _line, _mark, _save  # the report's own helpers (it imports this module)

    contacts = estimated_contacts(log)
    if not contacts:
        return None
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(len(contacts), len(PANELS), sharex=True, squeeze=False,
                                 figsize=(WIDTH * 1.5, 1.2 + 1.6 * len(contacts)))
        series = []
        for i, s in enumerate(contacts):
            for j, (gain, axis, title) in enumerate(PANELS):
                ax = axes[i, j]
                for kind, ls, label in KINDS:
                    entity = f"/estimation/{s}/{gain}/{kind}/{axis}"
                    if log.has(entity):
                        series.append(_line(ax, log, entity, 1.0, label, color=f"C{j}", ls=ls))
                if i == 0:
                    ax.set_title(title)
                if j == 0:
                    ax.set_ylabel(s)
            axes[i, 0].legend(loc="best", frameon=False)
        for j in range(len(PANELS)):
            axes[-1, j].set_xlabel("time [s]")
            _mark(axes[:, j], marks)
        fig.suptitle("Contact compliance: belief, online estimate and truth", y=1.02)
        fig.tight_layout()
        return _save(fig, out, "estimates", "contact estimates", series)
