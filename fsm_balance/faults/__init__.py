"""Injected faults (``faults:`` in a scenario), their detection and their declared outcomes."""
