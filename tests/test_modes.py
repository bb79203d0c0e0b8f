"""Modal analysis on hand-made systems with known modes, and its input checks."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import beaver_cas as bc


def test_a_damped_oscillator_and_a_real_mode() -> None:
    # x'' + 2 zeta wn x' + wn^2 x = 0 on (alpha, q), a decoupled real mode -0.5 on p.
    wn, zeta = 3.0, 0.4
    A = np.zeros((3, 3))
    A[0, 1] = 1.0
    A[1, 0], A[1, 1] = -(wn**2), -2 * zeta * wn
    A[2, 2] = -0.5
    found = bc.modes(control.ss(A, np.zeros((3, 1)), np.eye(3), np.zeros((3, 1)), states=["alpha", "q", "p"]))
    by_name = {m.name: m for m in found}
    assert set(by_name) == {"short period", "roll subsidence"}
    sp, roll = by_name["short period"], by_name["roll subsidence"]
    assert sp.natural_frequency == pytest.approx(wn, rel=1e-12) and sp.damping == pytest.approx(zeta, rel=1e-12)
    assert sp.period == pytest.approx(2 * math.pi / (wn * math.sqrt(1 - zeta**2)), rel=1e-12)
    assert roll.time_to_half == pytest.approx(math.log(2) / 0.5, rel=1e-12) and math.isinf(roll.period)
    assert roll.dominant == (("p", 1.0), ("alpha", 0.0), ("q", 0.0))


@given(st.floats(0.01, 2.0), st.floats(-1.0, 1.0).filter(lambda z: abs(z) > 1e-3))
def test_participation_fractions_sum_to_one(rate: float, coupling: float) -> None:
    A = np.array([[-rate, coupling], [0.0, -2.0 * rate]])
    for m in bc.modes(control.ss(A, [[0.0], [0.0]], np.eye(2), [[0.0], [0.0]], states=["p", "phi"]), n_dominant=2):
        assert sum(share for _, share in m.dominant) == pytest.approx(1.0, abs=1e-12)


class _OnlyA:
    def __init__(self, A: np.ndarray) -> None:
        self.A = A


@pytest.mark.parametrize(
    ("sys", "kwargs", "error", "message"),
    [
        (np.eye(2), {}, TypeError, "sys must be a control.StateSpace"),
        (_OnlyA(np.zeros((2, 3))), {"states": ["V", "q"]}, ValueError, r"non-empty square matrix, got shape \(2, 3\)"),
        (_OnlyA(np.array([[np.nan]])), {"states": ["V"]}, ValueError, "sys.A holds NaN or inf"),
        (_OnlyA(-np.eye(2)), {"states": ["V"]}, ValueError, r"states = \['V'\]: need 2 distinct names"),
        (_OnlyA(-np.eye(2)), {"states": ["V", "V"]}, ValueError, "distinct names"),
        (_OnlyA(-np.eye(2)), {"states": ["V", "q"], "n_dominant": 0}, ValueError, "n_dominant = 0 must be >= 1"),
        (_OnlyA(-np.eye(2)), {"states": ["V", "q"], "n_dominant": 2.5}, TypeError, "n_dominant = 2.5 must be an int"),
        (_OnlyA(-np.eye(2)), {"states": ["V", "q"], "n_dominant": True}, TypeError, "n_dominant = True"),
    ],
)
def test_bad_input_is_refused(sys: object, kwargs: dict, error: type, message: str) -> None:  # type: ignore[type-arg]
    with pytest.raises(error, match=message):
        bc.modes(sys, **kwargs)  # type: ignore[arg-type]


def test_one_state_name_as_a_string() -> None:
    (mode,) = bc.modes(_OnlyA(np.array([[-2.0]])), states="p")  # type: ignore[arg-type]
    assert mode.name == "roll subsidence" and mode.eigenvalue == -2.0 and mode.damping == 1.0


def test_modes_by_name_and_the_slow_pole_plot() -> None:
    import matplotlib

    matplotlib.use("Agg")
    point = bc.trim(bc.WingsLevel(45.0, 1828.8))
    found = bc.modes(bc.linearize(point))
    sp = found["short period"]
    assert sp.name == "short period" and sp is next(m for m in found if m.name == "short period")
    assert found[0] is list.__getitem__(found, 0)
    with pytest.raises(KeyError, match="no mode named 'dutch'.*short period"):
        found["dutch"]
    ax = found.plot(slow=True)
    slow = [m for m in found if m.natural_frequency < 0.5]
    lo, hi = ax.get_xlim()
    assert hi == pytest.approx(1.5 * max(abs(m.eigenvalue.real) for m in slow))
    assert hi < abs(sp.eigenvalue.real)  # the short period lies outside the zoomed view
