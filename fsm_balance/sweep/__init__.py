"""Sweeps, robustness maps and automatic tuning (``fsm-balance sweep`` / ``fsm-balance tune``).

``runs`` runs one :class:`~fsm_balance.sweep.runs.RunSpec` into a row; ``grid`` parses the axes;
``search`` walks a push ladder (bisection, as ``fsm-balance compare``); ``executors`` runs specs
inline, on a process pool or on Ray; ``schedule`` drives the searches on an executor with the
``store`` (DIR/rows.jsonl, resumable); ``metrics``, ``figures``; ``plan`` turns a command line
into jobs and records, ``command`` is ``fsm-balance sweep``; ``score`` and ``tune`` (Optuna);
``cli`` the argparse wiring of both commands.
"""
