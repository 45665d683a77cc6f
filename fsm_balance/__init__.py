"""fsm_balance: an mc_rtc-style FSM controller framework for robots in compliant contact."""

__version__ = "0.1.0"
