"""Shared fixtures and helpers: the model, the cruise point, FDC 1.3.3's stored results (copied from
shared/reference), state and input positions, and the block helpers of the closed-loop, actuator and
sensor tests."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
import pytest
from hypothesis import settings

import beaver_cas as bc

if TYPE_CHECKING:
    from beaver_cas import blocks

# No per-example deadline: a loaded CI machine must not turn a slow first call into a failure.
settings.register_profile("beaver", deadline=None)
settings.load_profile("beaver")

REFERENCE = json.loads((Path(__file__).parent / "data" / "fdc13-stored-results.json").read_text())

DEG = math.pi / 180.0
STATE = {name: i for i, name in enumerate(bc.STATE_NAMES)}
"""Position of each state in x, by name."""
INPUT = {name: i for i, name in enumerate(bc.INPUT_NAMES)}
"""Position of each input in u, by name."""


def stored_point(entry: dict) -> tuple[np.ndarray, np.ndarray]:
    """(x, u) of a stored FDC trim or linear model, wind inputs zero."""
    u = np.r_[entry["uaero0"], entry["uprop0"], np.zeros(6)]
    return np.array(entry["xinco"], dtype=float), u


def sink(label: str) -> blocks.Controller:
    """A block that reads ``label`` and writes nothing (zero flap deflection), so the label is read."""
    return bc.blocks.Controller(f"sink_{label}", [], [label], ["df"], None, lambda x, u: 0.0 * u[0])


def linear_parts(block: blocks.Controller) -> tuple[np.ndarray, ...]:
    """A, B, C, D of a block at the origin, from the Jacobians of its CasADi expressions."""
    x, u = ca.SX.sym("x", len(block.states)), ca.SX.sym("u", len(block.inputs) + block.noise)
    f, g = block.function(x, u)
    zero = ca.DM.zeros(x.numel() + u.numel())
    xu = ca.vertcat(x, u)
    parts = ((f, x), (f, u), (g, x), (g, u))
    return tuple(
        np.asarray(ca.evalf(ca.substitute(ca.jacobian(e, v), xu, zero))).reshape(e.numel(), v.numel()) for e, v in parts
    )


@pytest.fixture(scope="session")
def model() -> bc.BeaverModel:
    return bc.default_model()


@pytest.fixture(scope="session")
def lin_point() -> tuple[np.ndarray, np.ndarray]:
    return stored_point(REFERENCE["lin"]["cr4520.lin"])


@pytest.fixture(scope="module")
def cruise() -> bc.TrimPoint:
    """Wings level at 45 m/s and 1828.8 m (FDC's cruise point), trimmed once per test module."""
    return bc.trim(bc.WingsLevel(45.0, 1828.8))


@pytest.fixture(scope="module")
def point(cruise: bc.TrimPoint) -> bc.TrimPoint:
    """The cruise point under the name the closed-loop, actuator and sensor tests use."""
    return cruise
