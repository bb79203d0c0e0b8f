"""Blocks of a closed loop without simulating: python-control conversion, validation, transport delays
(the actuator and sensor factories and presets: test_actuators.py, test_sensors.py)."""

from __future__ import annotations

import casadi as ca
import control
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

import beaver_cas as bc
from beaver_cas import blocks
from conftest import linear_parts


@given(a=st.floats(0.1, 50.0), b=st.floats(-10.0, 10.0), k=st.floats(0.1, 5.0), sign=st.sampled_from([-1.0, 1.0]))
def test_transfer_function_block_has_the_transfer_functions_dc_gain_and_pole(
    a: float, b: float, k: float, sign: float
) -> None:
    """k (s + b)/(s + a): DC gain k b / a, pole −a, high-frequency gain k (hand values)."""
    assume(abs(a - b) > 1e-3)  # no pole-zero cancellation
    k *= sign
    tf = control.tf([k, k * b], [1.0, a], inputs="err", outputs="de_cmd")
    block = blocks.Controller.from_lti(tf, name="lead")
    A, B, C, D = linear_parts(block)
    assert block.inputs == ("err",) and block.outputs == ("de_cmd",) and not block.discrete
    assert np.linalg.eigvals(A) == pytest.approx([-a], rel=1e-9)
    assert D[0, 0] == pytest.approx(k, abs=1e-12)
    dc = D - C @ np.linalg.solve(A, B)
    assert dc[0, 0] == pytest.approx(k * b / a, rel=1e-9, abs=1e-12)


def test_discrete_state_space_keeps_its_sample_time() -> None:
    sys = control.ss([[0.5]], [[1.0]], [[2.0]], [[0.0]], dt=0.05, inputs="e", outputs="de")
    block = blocks.Controller.from_lti(sys, name="k")
    assert block.discrete and block.dt == 0.05
    A, B, C, D = linear_parts(block)
    assert (A[0, 0], B[0, 0], C[0, 0], D[0, 0]) == (0.5, 1.0, 2.0, 0.0)


def test_static_gain_block() -> None:
    sys = control.ss(
        np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[2.0, -3.0]], inputs=["a", "b"], outputs=["de"]
    )
    block = blocks.Controller.from_lti(sys, name="gain")
    assert block.states == ()
    _, g = block.function(ca.DM.zeros(0), ca.DM([1.0, 1.0]))
    assert float(g) == -1.0


def test_unspecified_sample_time_is_refused() -> None:
    sys = control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], dt=True, inputs="e", outputs="de", name="k")
    with pytest.raises(ValueError, match="dt=True"):
        blocks.Controller.from_lti(sys)


def test_non_lti_controllers_are_refused() -> None:
    with pytest.raises(TypeError, match="StateSpace"):
        blocks.Controller.from_lti([[1.0]])  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="Controller"):
        blocks.as_controller("pah")


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"name": "1st"}, "name"),
        ({"inputs": ["a", "a"]}, "repeat"),
        ({"inputs": ["a b"]}, "identifier"),
        ({"outputs": []}, "at least one output"),
        ({"inputs": ["de"], "outputs": ["de"]}, "both input and output"),
        ({"states": ["s"], "dynamics": None}, "no dynamics"),
        ({"output": lambda x, u: ca.vertcat(u[0], u[0])}, "2 elements, expected 1"),
        ({"output": lambda x, u: ca.SX.sym("free")}, "symbols other than x and u"),
        ({"hold": lambda x, y, s: y}, "only for discrete"),
        ({"dt": -0.1}, "-0.1"),
        ({"noise": 1}, "noise_sample_time"),
        ({"noise": -1}, "-1"),
        ({"states": ["s"], "dynamics": lambda x, u: -x, "initial": [1.0, 2.0]}, "initial"),
    ],
)
def test_controller_validation(kwargs: dict, match: str) -> None:
    args = {
        "name": "blk",
        "states": [],
        "inputs": ["a"],
        "outputs": ["de"],
        "dynamics": None,
        "output": lambda x, u: u[0],
    }
    args.update(kwargs)
    with pytest.raises((ValueError, TypeError), match=match):
        blocks.Controller(**args)


def test_transport_delay_needs_a_whole_number_of_samples() -> None:
    with pytest.raises(ValueError, match="0.025"):
        blocks.transport_delay("d", "a", "b", 0.025, sample_time=0.01)
    with pytest.raises(ValueError, match="delay"):
        blocks.transport_delay("d", "a", "b", 0.0)
    block = blocks.transport_delay("d", "a", "b", 0.03, sample_time=0.01)
    assert len(block.states) == 3 and block.dt == 0.01
    # its linear stand-in is a Padé delay: unit DC gain, phase -omega*delay at low frequency
    A, B, C, D = linear_parts(block.linear)
    w = 1.0
    H = (C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B) + D)[0, 0]
    assert abs(H) == pytest.approx(1.0, abs=1e-9)
    assert np.angle(H) == pytest.approx(-0.03 * w, abs=1e-9)


def test_block_definitions_are_refused_with_their_parameter() -> None:
    for bad in (lambda x, u: "abc", lambda x, u: None, lambda x, u: ca.MX.sym("q")):
        with pytest.raises(bc.ParameterTypeError, match="Controller 'k' output returned"):
            blocks.Controller("k", [], ["theta"], ["de"], None, bad)
    with pytest.raises(bc.ParameterError, match=r"Controller 'k'.initial = \('a',\) must be 1 finite numbers"):
        blocks.Controller("k", ["s"], ["theta"], ["de"], lambda x, u: x, lambda x, u: x, initial=("a",))
    twice = control.ss([], [], [], [[1.0, 2.0]], inputs=["theta", "theta"], outputs=["de"], name="k")
    with pytest.raises(bc.ParameterError, match=r"2 inputs but only the distinct labels \['theta'\]"):
        blocks.as_controller(twice)
    for order, error in ((-1, bc.ParameterError), (2.5, bc.ParameterTypeError)):
        with pytest.raises(error, match="pade_order"):
            blocks.transport_delay("d", "a", "b", 0.1, pade_order=order)
