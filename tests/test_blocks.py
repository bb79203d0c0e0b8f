"""Blocks of a closed loop without simulating: python-control conversion, validation, presets."""

from __future__ import annotations

import math

import casadi as ca
import control
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from beaver_cas import actuators, blocks, sensors


def linear_parts(block: blocks.Controller) -> tuple[np.ndarray, ...]:
    """A, B, C, D of a block at the origin, from the Jacobians of its CasADi expressions."""
    x, u = ca.SX.sym("x", len(block.states)), ca.SX.sym("u", len(block.inputs) + block.noise)
    f, g = block.function(x, u)
    zero = ca.DM.zeros(x.numel() + u.numel())
    xu = ca.vertcat(x, u)
    return tuple(np.asarray(ca.evalf(ca.substitute(ca.jacobian(e, v), xu, zero))).reshape(e.numel(), v.numel())
                 for e, v in ((f, x), (f, u), (g, x), (g, u)))  # fmt: skip


@given(a=st.floats(0.1, 50.0), b=st.floats(-10.0, 10.0), k=st.floats(0.1, 5.0), sign=st.sampled_from([-1.0, 1.0]))
def test_transfer_function_block_has_the_transfer_functions_dc_gain_and_pole(a: float, b: float, k: float,
                                                                             sign: float) -> None:  # fmt: skip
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
    sys = control.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[2.0, -3.0]], inputs=["a", "b"],
                     outputs=["de"])  # fmt: skip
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
    args = {"name": "blk", "states": [], "inputs": ["a"], "outputs": ["de"], "dynamics": None,
            "output": lambda x, u: u[0]}  # fmt: skip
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


def test_actuator_factories_validate() -> None:
    with pytest.raises(ValueError, match="elevator"):
        actuators.first_order("elevator", 0.1)
    with pytest.raises(ValueError, match="tau"):
        actuators.first_order("de", 0.0)
    with pytest.raises(ValueError, match="zeta"):
        actuators.second_order("de", 20.0, -0.5)
    with pytest.raises(ValueError, match="rate"):
        actuators.rate_limit("de", -1.0)
    block = actuators.first_order("de", 0.1)
    assert block.inputs == ("de_cmd",) and block.outputs == ("de",)
    assert actuators.first_order("da", 0.1, command="ail").inputs == ("ail",)


def test_first_and_second_order_actuator_matrices() -> None:
    A, B, C, D = linear_parts(actuators.first_order("de", 0.25))
    assert (A[0, 0], B[0, 0], C[0, 0], D[0, 0]) == (-4.0, 4.0, 1.0, 0.0)
    A, B, C, D = linear_parts(actuators.second_order("dr", 10.0, 0.5))
    poles = np.sort_complex(np.linalg.eigvals(A))
    expected = np.sort_complex([-5.0 - 5.0 * math.sqrt(3) * 1j, -5.0 + 5.0 * math.sqrt(3) * 1j])
    assert poles == pytest.approx(expected, abs=1e-9)
    assert (D - C @ np.linalg.solve(A, B))[0, 0] == pytest.approx(1.0)


def test_fdc_actuator_labels() -> None:
    blocks_45 = actuators.fdc(45)
    assert [(b.inputs, b.outputs) for b in blocks_45] == [
        (("de_cmd", "qcV"), ("de",)), (("da_cmd", "pb2V"), ("da",)), (("dr_cmd", "rb2V"), ("dr",))]  # fmt: skip
    delays = actuators.fdc_delays()
    assert [(b.inputs, b.outputs, len(b.states) * b.dt) for b in delays] == [
        (("de_ref",), ("de_cmd",), pytest.approx(0.03)), (("da_ref",), ("da_cmd",), pytest.approx(0.03)),
        (("dr_ref",), ("dr_cmd",), pytest.approx(0.03))]  # fmt: skip


def test_sensor_factories_validate() -> None:
    with pytest.raises(ValueError, match="samples"):
        sensors.moving_average("H", 1, 0.01)
    with pytest.raises(ValueError, match="sigma"):
        sensors.noise("H", -1.0)
    with pytest.raises(ValueError, match="step"):
        sensors.quantizer("H", 0.0)
    assert sensors.quantizer("H", 1.0).outputs == ("H_meas",)
    assert sensors.noise("V", 0.1, output="V_noisy").outputs == ("V_noisy",)


@given(value=st.floats(-1e4, 1e4), step=st.floats(0.01, 100.0))
def test_quantizer_rounds_to_the_nearest_step(value: float, step: float) -> None:
    block = sensors.quantizer("H", step)
    _, g = block.function(ca.DM.zeros(0), ca.DM([value]))
    out = float(g)
    assert abs(out - value) <= step / 2 * (1 + 1e-12) + 1e-9
    assert abs(out / step - round(out / step)) <= 1e-9


def test_fdc_sensor_subsets() -> None:
    assert [b.outputs for b in sensors.fdc(("H",))] == [("H_meas",)]
    assert [b.outputs for b in sensors.fdc("V")] == [("V_meas",)]
    with pytest.raises(ValueError, match="alpha"):
        sensors.fdc(("alpha",))
