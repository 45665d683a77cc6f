"""Built-in robots plugin folder: files here are loaded by path through fsm_balance's registry."""
