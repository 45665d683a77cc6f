"""The browser panel (viser): 3D view, FSM, push, tasks, live plots, and the states' own folders (``ctl.gui``).

:mod:`fsm_balance.gui.panel` is imported by the runner only when the panel is on; it is the
control process's side and imports no viser: viser runs in the panel process
(:mod:`fsm_balance.gui.child`), so headless runs and the control loop never import it.
"""
