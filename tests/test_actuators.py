"""Actuator blocks (`beaver_cas.actuators`): factories, their matrices, FDC's presets, and their responses,
limits and stops in a closed-loop run.

Expected values come from outside the code under test: hand formulas (first- and second-order step
responses, a rate-limited ramp, poles of a second-order lag) and FDC's stored actuator matrices (DC gains;
poles of spec §7.5).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

import beaver_cas as bc
from beaver_cas import actuators, signals
from conftest import INPUT, REFERENCE, STATE, linear_parts


# -- the blocks, without a run --------------------------------------------------------------------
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
        (("de_cmd", "qcV"), ("de",)),
        (("da_cmd", "pb2V"), ("da",)),
        (("dr_cmd", "rb2V"), ("dr",)),
    ]
    delays = actuators.fdc_delays()
    assert [(b.inputs, b.outputs, len(b.states) * b.dt) for b in delays] == [
        (("de_ref",), ("de_cmd",), pytest.approx(0.03)),
        (("da_ref",), ("da_cmd",), pytest.approx(0.03)),
        (("dr_ref",), ("dr_cmd",), pytest.approx(0.03)),
    ]


# -- in a closed-loop run -------------------------------------------------------------------------
def test_first_order_actuator_step_response(point: bc.TrimPoint) -> None:
    tau, amp = 0.2, 0.01
    run = bc.simulate(point, 3.0, {"de_cmd": signals.step(amp, 1.0)}, controllers=[actuators.first_order("de", tau)])
    s = np.clip(run.t - 1.0, 0.0, None)
    expected = amp * (1.0 - np.exp(-s / tau))
    # RK4 at h = 0.01 s: global error about (t/tau) (h/tau)^4 / 120 = 8e-8 of the step
    assert np.max(np.abs(run.signals["de"] - expected)) <= 1e-7 * amp
    assert np.max(np.abs(run["de"] - point.u[0] - expected)) <= 1e-7 * amp


def test_second_order_actuator_step_response(point: bc.TrimPoint) -> None:
    omega, zeta, amp = 20.0, 0.6, 0.01
    run = bc.simulate(
        point, 2.0, {"da_cmd": signals.step(amp, 0.5)}, controllers=[actuators.second_order("da", omega, zeta)]
    )
    s = np.clip(run.t - 0.5, 0.0, None)
    wd = omega * math.sqrt(1 - zeta**2)
    expected = amp * (1 - np.exp(-zeta * omega * s) / math.sqrt(1 - zeta**2) * np.sin(wd * s + math.acos(zeta)))
    assert np.max(np.abs(run.signals["da"] - expected)) <= 1e-5 * amp
    assert np.max(run.signals["da"]) == pytest.approx(
        amp * (1 + math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))), rel=1e-3
    )


def test_rate_limit_slope(point: bc.TrimPoint) -> None:
    rate, amp = 0.1, 0.02
    run = bc.simulate(point, 2.0, {"dr_cmd": signals.step(amp, 1.0)}, controllers=[actuators.rate_limit("dr", rate)])
    expected = np.clip(rate * (run.t - 1.0), 0.0, amp)
    assert np.max(np.abs(run.signals["dr"] - expected)) <= 1e-12
    slope = np.diff(run.signals["dr"]) / np.diff(run.t)
    assert np.max(slope) == pytest.approx(rate, rel=1e-9)


def test_fdc_actuators_dc_gains(point: bc.TrimPoint) -> None:
    """Aircraft held (all 12 states fixed, rate inputs zero): deflection/command -> FDC's DC gains."""
    stored = REFERENCE["actuator_models"]["actmod45.dat"]
    expected = {}
    for sig, key, scale in (("de", "elv", 1.0), ("da", "ail", 2.0), ("dr", "rud", 1.0)):
        A, B, C, D = (np.array(stored[f"{m}{key}"], dtype=float) for m in "ABCD")
        expected[sig] = scale * float((D - C @ np.linalg.solve(A, B))[0, 0])
    assert [round(expected[s], 3) for s in ("de", "da", "dr")] == [1.900, 1.429, 0.661]  # spec §7.5
    cmd = 0.01
    run = bc.simulate(
        point,
        5.0,
        {f"{s}_cmd": signals.step(cmd, 0.0) for s in ("de", "da", "dr")},
        controllers=actuators.fdc(45),
        xfix=list(STATE),
    )
    assert np.max(np.abs(run.x - point.x)) == 0.0
    for s in ("de", "da", "dr"):
        assert run.signals[s][-1] / cmd == pytest.approx(expected[s], rel=1e-6)
        assert (run[s][-1] - point.u[INPUT[s]]) / cmd == pytest.approx(expected[s], rel=1e-6)


def test_fdc_actuator_poles_at_45() -> None:
    """Poles of the blocks (Jacobian of their dynamics) against spec §7.5."""
    spec = {
        "de": [-14.56, -8.29 + 23.15j, -8.29 - 23.15j],
        "da": [-10.43, -9.90 + 24.47j, -9.90 - 24.47j],
        "dr": [-9.42, -25.07 + 12.76j, -25.07 - 12.76j],
    }
    for block in actuators.fdc(45):
        x, u = ca.SX.sym("x", len(block.states)), ca.SX.sym("u", len(block.inputs))
        f, _ = block.function(x, u)
        A = np.asarray(ca.evalf(ca.substitute(ca.jacobian(f, x), ca.vertcat(x, u), ca.DM.zeros(x.numel() + u.numel()))))
        poles = np.sort_complex(np.linalg.eigvals(A))
        assert np.allclose(poles, np.sort_complex(spec[block.outputs[0]]), atol=0.006)


def test_fdc_actuators_refuse_other_speeds() -> None:
    with pytest.raises(ValueError, match="40"):
        actuators.fdc(40)


def test_rate_limit_time_is_reported(point: bc.TrimPoint) -> None:
    """A 0.2 rad step through a 0.1 rad/s rate limit: the limit acts for 0.2/0.1 = 2 s."""
    run = bc.simulate(point, 4.0, {"de_cmd": signals.step(0.2, 0.5)}, controllers=[actuators.rate_limit("de", 0.1)])
    assert run.saturation["de_rate_limit.rate"] == pytest.approx(2.0, abs=0.025)  # within two 0.01 s samples
    assert run.saturation["de"] == 0.0  # the aircraft's ±30° was never reached


def test_actuator_stops_hold_the_position_and_are_reported(point: bc.TrimPoint) -> None:
    """First- and second-order actuators with stops at +0.02 rad (a deviation from the trim)."""
    for act in (
        actuators.first_order("de", 0.05, limits=(-0.1, 0.02)),
        actuators.second_order("de", 30.0, 0.7, limits=(-0.1, 0.02)),
    ):
        run = bc.simulate(point, 3.0, {"de_cmd": signals.step(0.2, 0.5)}, controllers=[act])
        de = run["de"] - point.u[INPUT["de"]]
        assert de.max() == pytest.approx(0.02, abs=1e-12)
        # a first-order lag reaches 0.02 of a 0.2 step after tau*ln(0.2/0.18) = 5.3 ms; at the stop the rest
        assert run.saturation["de_actuator.position"] == pytest.approx(2.5, abs=0.1)
    with pytest.raises(bc.ParameterError, match="lower limit must be below"):
        actuators.first_order("de", 0.05, limits=(0.1, -0.1))


def test_fdc_actuators_accept_a_float_speed_and_check_their_commands() -> None:
    assert [b.key for b in actuators.fdc(45.0)] == [b.key for b in actuators.fdc(45)]
    with pytest.raises(bc.ParameterError, match="commands = .* must be three labels"):
        actuators.fdc(45, commands=("a", "b"))  # type: ignore[arg-type]
