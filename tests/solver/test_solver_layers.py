"""The solver's modules import downwards only: the backends, the limits and the config never
import the facade (``solver/qp.py``), so there is no import circle between them."""

from __future__ import annotations

import subprocess
import sys

BELOW_THE_FACADE = (
    "fsm_balance.solver.config",
    "fsm_balance.solver.problem",
    "fsm_balance.solver.limits",
    "fsm_balance.solver.native",
    "fsm_balance.solver.placo_backend",
)


def test_backends_and_limits_do_not_import_the_facade() -> None:
    code = (
        "import importlib, sys\n"
        f"for name in {BELOW_THE_FACADE!r}:\n"
        "    importlib.import_module(name)\n"
        "print('fsm_balance.solver.qp' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False", out.stderr
