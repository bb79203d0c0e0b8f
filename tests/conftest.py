"""Shared fixtures: the model and FDC 1.3.3's stored results (copied from shared/reference)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

import beaver_cas as bc

# No per-example deadline: a loaded CI machine must not turn a slow first call into a failure.
settings.register_profile("beaver", deadline=None)
settings.load_profile("beaver")

REFERENCE = json.loads((Path(__file__).parent / "data" / "fdc13-stored-results.json").read_text())


def stored_point(entry: dict) -> tuple[np.ndarray, np.ndarray]:
    """(x, u) of a stored FDC trim or linear model, wind inputs zero."""
    u = np.r_[entry["uaero0"], entry["uprop0"], np.zeros(6)]
    return np.array(entry["xinco"], dtype=float), u


@pytest.fixture(scope="session")
def model() -> bc.BeaverModel:
    return bc.default_model()


@pytest.fixture(scope="session")
def lin_point() -> tuple[np.ndarray, np.ndarray]:
    return stored_point(REFERENCE["lin"]["cr4520.lin"])
