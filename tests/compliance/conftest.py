"""Fixtures for the compliance tests (helpers live in compliance_helpers.py)."""

from __future__ import annotations

import pytest
from compliance_helpers import random_model

from fsm_balance.compliance import ReducedModel


@pytest.fixture(params=[(1, 11), (2, 12), (3, 13), (4, 14)], ids=lambda p: f"{p[0]}contacts")
def model(request: pytest.FixtureRequest) -> ReducedModel:
    n, seed = request.param
    return random_model(seed, n)
