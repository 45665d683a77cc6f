"""The browser panel (viser): 3D view, FSM, push, tasks, live plots, and the states' own folders (``ctl.gui``).

:mod:`fsm_balance.gui.panel` is imported by the runner only when the panel is on, so headless
runs never import viser.
"""
