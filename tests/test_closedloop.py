"""Independent tests of the closed-loop simulator: python-control designs, limits, blocks, wiring, threads.

Expected values come from outside the code under test: python-control on the exact linear model,
hand formulas (delays of known signals, saturation times) and statistics of seeded noise. The
actuator, sensor, wind and environment blocks have their own files (test_actuators.py,
test_sensors.py, test_wind.py, test_environment.py).
"""

from __future__ import annotations

import math
import tracemalloc
from concurrent.futures import ThreadPoolExecutor

import casadi as ca
import control
import numpy as np
import pytest

import beaver_cas as bc
from beaver_cas import actuators, blocks, sensors, signals
from conftest import INPUT, STATE, sink

# FDC's pitch-attitude-hold gains at 45 m/s (spec/autopilot.md §7.2): K_theta, K_q [s], K_i [1/s].
K_THETA, K_Q, K_I = -0.5, -0.125, 0.5
THETA_STEP = math.radians(0.5)


def pah_controller(name: str = "pah") -> control.StateSpace:
    """de = K_theta (theta_ref - theta) - K_q q + integral of K_i K_theta (theta_ref - theta)."""
    A = [[0.0]]
    B = [[K_I * K_THETA, -K_I * K_THETA, 0.0]]
    C = [[1.0]]
    D = [[K_THETA, -K_THETA, -K_Q]]
    return control.ss(A, B, C, D, inputs=["theta_ref", "theta", "q"], outputs=["de"], name=name)


def step_response(sys: control.StateSpace, t: np.ndarray, amplitude: float, start: float) -> np.ndarray:
    """Outputs (n_out, len(t)) of ``sys`` for a step of ``amplitude`` at ``start`` (exact for a step)."""
    out = np.zeros((sys.noutputs, t.size))
    after = t >= start - 1e-12
    response = control.step_response(sys, T=t[after] - t[after][0])
    out[:, after] = amplitude * np.asarray(response.outputs).reshape(sys.noutputs, -1)
    return out


# -- 1, 2: a python-control design on the exact linear model ---------------------------------------
def test_pitch_attitude_hold_follows_the_linear_closed_loop(point: bc.TrimPoint) -> None:
    """Nonlinear closed loop vs python-control's linear closed loop: within 2 % of the peak."""
    pah = pah_controller()
    plant = bc.linearize(point, inputs=["de"], outputs=["theta", "q"])
    loop = control.interconnect([plant, pah], inputs=["theta_ref"], outputs=["theta", "q", "de"])
    errors = []
    for amplitude in (THETA_STEP, THETA_STEP / 2):
        run = bc.simulate(point, 20.0, {"theta_ref": signals.step(amplitude, 1.0)}, controllers=[pah])
        assert run.stopped is None
        lin = step_response(loop, run.t, amplitude, 1.0)
        nonlinear = [run["theta"] - point.x[STATE["theta"]], run["q"], run.signals["de"]]
        errors.append([np.max(np.abs(a - b)) / np.max(np.abs(b)) for a, b in zip(nonlinear, lin)])
        assert np.max(np.abs(run["de"] - point.u[INPUT["de"]] - run.signals["de"])) <= 1e-15
        assert np.max(np.abs(lin[0])) > 0.8 * amplitude  # the loop tracks the step
    full, half = errors
    assert full[0] <= 0.02 and full[1] <= 0.02
    # de drifts with the speed lost in the climb (0.75 m/s in 20 s): a quadratic effect of the amplitude,
    # so it stays within 5 % and halves with the step (a wiring or sign error would not scale so)
    assert full[2] <= 0.05
    assert all(h <= 0.6 * f for h, f in zip(half, full))


def test_discrete_pitch_attitude_hold_at_20_hz(point: bc.TrimPoint) -> None:
    """The controller sampled at 20 Hz (python-control's dt) against the ZOH-sampled linear loop."""
    Ts = 0.05
    pah_d = control.sample_system(pah_controller(), Ts)
    run = bc.simulate(point, 20.0, {"theta_ref": signals.step(THETA_STEP, 1.0)}, controllers=[pah_d])
    assert run.stopped is None
    plant_d = control.sample_system(bc.linearize(point, inputs=["de"], outputs=["theta", "q"]), Ts, method="zoh")
    loop_d = control.interconnect([plant_d, pah_d], inputs=["theta_ref"], outputs=["theta", "q", "de"])
    k = np.arange(round(20.0 / Ts) + 1)
    lin = control.forced_response(loop_d, k * Ts, np.where(k * Ts >= 1.0 - 1e-12, THETA_STEP, 0.0)).outputs
    at = np.searchsorted(run.t, k * Ts - 1e-9)
    assert np.allclose(run.t[at], k * Ts, atol=1e-9)
    theta = run["theta"][at] - point.x[STATE["theta"]]
    assert np.max(np.abs(theta - lin[0])) <= 0.02 * np.max(np.abs(lin[0]))
    assert np.max(np.abs(run["q"][at] - lin[1])) <= 0.02 * np.max(np.abs(lin[1]))
    # the command is held between samples: piecewise constant on [k Ts, (k + 1) Ts)
    de = run.signals["de"]
    slot = np.floor(run.t / Ts + 1e-9).astype(int)
    for j in (20, 21, 40, 100):
        values = de[slot == j]
        assert values.size == 5 and np.ptp(values) == 0.0
    assert np.max(np.abs(de[at] - lin[2])) <= 0.05 * np.max(np.abs(lin[2]))


# -- 3: limits --------------------------------------------------------------------------------------
@pytest.mark.parametrize("sign, t_final", [(1.0, 2.0), (-1.0, 3.0)], ids=["down", "up"])
def test_elevator_command_beyond_the_limit_is_held_at_the_limit(
    point: bc.TrimPoint, sign: float, t_final: float
) -> None:
    de_max = bc.default_model().aircraft.limits.de_max
    assert de_max == pytest.approx(math.radians(30.0))
    step = sign * math.radians(40.0)
    run = bc.simulate(point, t_final, {"de": signals.step(step, 1.0)})
    assert run.stopped is None
    after = run.t >= 1.0
    assert np.all(run.u[after, 0] == pytest.approx(sign * de_max, abs=1e-12))
    assert np.all(run.u[~after, 0] == pytest.approx(point.u[0], abs=1e-12))
    assert run.saturation["de"] == pytest.approx(t_final - 1.0, abs=0.01 + 1e-9)
    assert all(run.saturation[name] == 0.0 for name in ("da", "dr", "df", "n", "pz"))
    free = bc.simulate(point, t_final, {"de": signals.step(step, 1.0)}, limits=False)
    assert np.all(free.u[free.t >= 1.0, 0] == pytest.approx(point.u[0] + step, abs=1e-12))
    assert all(v == 0.0 for v in free.saturation.values())


def test_manifold_pressure_below_its_minimum_is_held_at_pz_min(point: bc.TrimPoint) -> None:
    """A command to −7 "Hg (absolute) is held at pz_min = 10 "Hg."""
    limits = bc.default_model().aircraft.limits
    pz0 = point.u[INPUT["pz"]]
    run = bc.simulate(point, 4.0, {"pz": signals.step(-7.0 - pz0, 1.0)})
    after = run.t >= 1.0
    assert np.all(run.u[after, INPUT["pz"]] == pytest.approx(limits.pz_min, abs=1e-12))
    assert run.saturation["pz"] == pytest.approx(3.0, abs=0.01 + 1e-9)
    assert np.all(run["pz"] >= limits.pz_min)
    with pytest.warns(bc.SimulationStoppedWarning, match="limits=False"):
        free = bc.simulate(point, 4.0, {"pz": signals.step(-7.0 - pz0, 1.0)}, limits=False)
    assert np.all(free["pz"][free.t >= 1.0] == pytest.approx(-7.0, abs=1e-12))
    assert free.stopped.startswith('pz = -7 "Hg is outside') and free.t[-1] < 1.0  # the model's domain ends at 0


# -- 4: transport delays --------------------------------------------------------------------------
def test_transport_delay_is_exact_on_the_sample_grid(point: bc.TrimPoint) -> None:
    """Output at t = the (known) input at t − 0.03 s, to 1e-12, also between output times of 5 ms."""
    amp, f = 0.02, 0.7
    raw = signals.sine(amp, f) + signals.ramp(0.01, 0.5, 1.0)

    def known(t: np.ndarray) -> np.ndarray:
        s = np.where(t >= 0.0, amp * np.sin(2 * math.pi * f * t), 0.0)
        return s + 0.01 * np.clip((t - 0.5) / 1.0, 0.0, 1.0)

    delay = blocks.transport_delay("d", "de_raw", "de", 0.03)
    run = bc.simulate(point, 3.0, {"de_raw": raw}, controllers=[delay], dt=0.005)
    t = run.t
    out = run.signals["de"]
    on_grid = np.abs(t / 0.01 - np.round(t / 0.01)) < 1e-7
    assert np.max(np.abs(out[on_grid] - known(t[on_grid] - 0.03))) <= 1e-12
    assert np.max(np.abs(run.signals["de_raw"] - known(t))) <= 1e-12
    # between samples: linear interpolation, error <= h^2/8 max|u''| (h = 0.01 s)
    bound = 0.01**2 / 8 * amp * (2 * math.pi * f) ** 2
    assert np.max(np.abs(out[~on_grid] - known(t[~on_grid] - 0.03))) <= bound + 1e-12
    assert np.max(np.abs(run["de"] - point.u[0] - known(t - 0.03))) <= bound + 1e-12


# -- 6: threads ----------------------------------------------------------------------------------
def test_threads_give_the_serial_results(point: bc.TrimPoint) -> None:
    kwargs = {
        "turbulence": bc.Dryden(1.0),
        "controllers": [pah_controller()],
        "inputs": {"theta_ref": signals.step(THETA_STEP, 1.0)},
    }
    seeds = [1, 2, 3, 1, 2, 3]
    serial = {s: bc.simulate(point, 10.0, seed=s, **kwargs) for s in (1, 2, 3)}
    with ThreadPoolExecutor(max_workers=3) as pool:
        runs = list(pool.map(lambda s: bc.simulate(point, 10.0, seed=s, **kwargs), seeds))
    for s, run in zip(seeds, runs):
        assert np.array_equal(run.x, serial[s].x)
        assert np.array_equal(run.u, serial[s].u)
        assert np.array_equal(run.signals["de"], serial[s].signals["de"])
    assert not np.array_equal(serial[1].x, serial[2].x)


# -- 7: the grid guard ---------------------------------------------------------------------------
@pytest.mark.parametrize("extra", [{}, {"turbulence": bc.Dryden(1.0)}], ids=["calm", "turbulent"])
def test_grid_guard_refuses_a_huge_horizon_at_once(point: bc.TrimPoint, extra: dict) -> None:
    """Refused before the grid is allocated: 1e7 s at 0.01 s would be 1e9 slots (8 GB a row)."""
    bc.simulate(point, 0.1, **extra)  # the loop is built before the allocations are measured
    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match="2000000") as info:
            bc.simulate(point, 1e7, **extra)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert "t_final" in str(info.value)
    assert peak < 50e6  # bytes: nothing of the horizon's size was allocated


# -- 8: the fast default against CVODES ----------------------------------------------------------
def test_rk4_default_agrees_with_tight_cvodes_in_turbulence(point: bc.TrimPoint) -> None:
    fast = bc.simulate(point, 60.0, turbulence=bc.Dryden(1.0), seed=3)
    ref = bc.simulate(point, 60.0, turbulence=bc.Dryden(1.0), seed=3, method="cvodes", rtol=1e-10, atol=1e-10)
    assert fast.stopped is None and ref.stopped is None
    assert np.array_equal(fast.t, ref.t)
    assert np.ptp(ref["V"]) > 0.1  # the turbulence moves the aircraft
    assert np.max(np.abs(fast["V"] - ref["V"])) <= 1e-6
    assert np.max(np.abs(fast["H"] - ref["H"])) <= 1e-4


# -- 9: wiring errors ----------------------------------------------------------------------------
def _gain(name: str, inp: str, out: str, k: float = 1.0) -> control.StateSpace:
    return control.ss(
        np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[k]], inputs=[inp], outputs=[out], name=name
    )


def test_unknown_input_label_is_named_with_the_available_ones(point: bc.TrimPoint) -> None:
    with pytest.raises(ValueError, match="thetta") as info:
        bc.simulate(point, 1.0, controllers=[_gain("k", "thetta", "de")])
    message = str(info.value)
    assert "available" in message and "theta" in message.replace("thetta", "")


def test_output_label_nothing_reads(point: bc.TrimPoint) -> None:
    with pytest.raises(ValueError, match="de_command") as info:
        bc.simulate(point, 1.0, controllers=[_gain("k", "theta", "de_command")])
    assert "read by nothing" in str(info.value)


def test_static_gains_feeding_each_other_are_an_algebraic_loop(point: bc.TrimPoint) -> None:
    loop = [_gain("a", "sig_b", "sig_a", 0.5), _gain("b", "sig_a", "sig_b", 0.5), _gain("c", "sig_a", "de")]
    with pytest.raises(ValueError, match="algebraic loop"):
        bc.simulate(point, 1.0, controllers=loop)


def test_feedthrough_from_nz_to_de_is_an_algebraic_loop(point: bc.TrimPoint) -> None:
    """nz depends on de directly (C_Z_de), so a static nz -> de gain closes an algebraic loop."""
    with pytest.raises(ValueError, match="algebraic loop"):
        bc.simulate(point, 1.0, controllers=[_gain("k", "nz", "de", -0.01)])
    # an actuator in between breaks the loop
    run = bc.simulate(point, 1.0, controllers=[_gain("k", "nz", "de_cmd", -0.01), actuators.first_order("de", 0.1)])
    assert run.stopped is None


def test_duplicate_block_names_are_refused(point: bc.TrimPoint) -> None:
    with pytest.raises(ValueError, match="k"):
        bc.simulate(point, 1.0, controllers=[_gain("k", "theta", "de"), _gain("k", "phi", "da")])


def test_output_label_naming_a_state_is_refused(point: bc.TrimPoint) -> None:
    with pytest.raises(ValueError, match="'theta'"):
        bc.simulate(point, 1.0, {"x_in": 0.0}, controllers=[_gain("k", "x_in", "theta")])


def test_input_signal_nothing_reads_is_refused(point: bc.TrimPoint) -> None:
    with pytest.raises(ValueError, match="theta_rf"):
        bc.simulate(point, 1.0, {"theta_rf": 0.0}, controllers=[pah_controller()])


def test_a_wind_rate_given_as_a_signal_is_refused(point: bc.TrimPoint) -> None:
    with pytest.raises(ValueError, match="ww_dot"):
        bc.simulate(point, 1.0, {"ww_dot": 1.0})


# -- 13: ILS noise -------------------------------------------------------------------------------
def _noise_free(ils: bc.ILS, run: bc.SimResult, name: str) -> np.ndarray:
    xe, ye, H = (ca.DM(run[n]) for n in ("xe", "ye", "H"))
    return np.asarray(ils.signals(xe, ye, H)[name]).ravel()


def test_ils_noise_sigma_and_seed(point: bc.TrimPoint) -> None:
    """AGARD filters: sigma 15 uA on both currents, so eps_gs noise 15/S_gs and Gamma_loc noise 15/S_loc."""
    ils = bc.ILS()
    seeds = list(range(1, 9))
    runs = bc.simulate_batch(point, 120.0, seeds=seeds, nav=ils, ils_noise="agard", dt=0.1)
    gs = np.concatenate([r.nav["eps_gs"] - _noise_free(ils, r, "eps_gs") for r in runs])
    loc = np.concatenate([r.nav["Gamma_loc"] - _noise_free(ils, r, "Gamma_loc") for r in runs])
    # correlation time L/V = 85/40 and 130/40 s: about 8 x 120 / (2 tau) independent samples of the variance
    assert np.std(gs) * ils.S_gs == pytest.approx(15.0, rel=0.15)
    assert np.std(loc) * ils.S_loc == pytest.approx(15.0, rel=0.18)
    again = bc.simulate(point, 120.0, nav=ils, ils_noise="agard", seed=1, dt=0.1)
    assert np.array_equal(again.nav["eps_gs"], runs[0].nav["eps_gs"])
    assert not np.array_equal(runs[1].nav["eps_gs"], runs[0].nav["eps_gs"])
    calm = bc.simulate(point, 120.0, nav=ils, dt=0.1)
    assert np.max(np.abs(calm.nav["eps_gs"] - _noise_free(ils, calm, "eps_gs"))) <= 1e-12


def test_ils_noise_needs_an_ils(point: bc.TrimPoint) -> None:
    with pytest.raises(ValueError, match="ILS"):
        bc.simulate(point, 1.0, ils_noise=True)


# -- labels that shadow each other ---------------------------------------------------------------
def test_input_signal_named_like_a_state_is_not_silently_ignored(point: bc.TrimPoint) -> None:
    """A block input 'r' reads the yaw-rate state; an input signal 'r' must then be refused, not dropped."""
    with pytest.raises(ValueError, match="'r'"):
        bc.simulate(point, 1.0, {"r": signals.step(1.0, 0.0)}, controllers=[sensors.delay("r", 0.1), sink("r_meas")])


def test_input_signal_named_like_a_block_output_is_not_silently_ignored(point: bc.TrimPoint) -> None:
    """An input signal 'de_cmd' while a block also writes 'de_cmd': refused, or added (as same labels add)."""
    zero = _gain("k", "theta", "de_cmd", 0.0)
    kwargs = {"inputs": {"de_cmd": signals.step(0.01, 0.0)}, "controllers": [zero, actuators.first_order("de", 0.1)]}
    try:
        run = bc.simulate(point, 2.0, **kwargs)
    except ValueError as exc:
        assert "de_cmd" in str(exc)
    else:
        assert run.signals["de"][-1] == pytest.approx(0.01, rel=1e-6)


def test_transfer_function_controller_equals_its_state_space(point: bc.TrimPoint) -> None:
    """A yaw damper as a TransferFunction and as its state space give the same run (any realisation)."""
    washout = control.tf([-1.0, 0.0], [1.0, 1.0], inputs="r", outputs="dr", name="yd")
    kwargs = {"inputs": {"da": signals.pulse(math.radians(3.0), 1.0, 1.0)}}
    by_tf = bc.simulate(point, 6.0, controllers=[washout], **kwargs)
    by_ss = bc.simulate(point, 6.0, controllers=[control.ss(washout)], **kwargs)
    free = bc.simulate(point, 6.0, **kwargs)
    assert np.max(np.abs(by_tf.x - by_ss.x)) <= 1e-10
    assert np.max(np.abs(by_tf["r"] - free["r"])) > 1e-3


def test_batch_runs_equal_single_runs(point: bc.TrimPoint) -> None:
    """simulate_batch over seeds gives, run by run, what simulate gives for that seed."""
    kwargs = {
        "turbulence": bc.Dryden(1.0),
        "controllers": [pah_controller()],
        "inputs": {"theta_ref": signals.step(THETA_STEP, 1.0)},
    }
    batch = bc.simulate_batch(
        point,
        10.0,
        seeds=[4, 5],
        inputs=[kwargs["inputs"]] * 2,
        turbulence=kwargs["turbulence"],
        controllers=kwargs["controllers"],
    )
    for seed, run in zip((4, 5), batch):
        single = bc.simulate(point, 10.0, seed=seed, **kwargs)
        assert np.array_equal(run.x, single.x)


# -- wiring that cannot lose a signal; saturation that tells the whole truth ---------------------
def test_block_state_names_that_join_into_one_key_are_refused(point: bc.TrimPoint) -> None:
    a = blocks.Controller("a", ["b_c"], ["theta"], ["z1"], lambda x, u: -x + u[0], lambda x, u: x)
    b = blocks.Controller("a_b", ["c"], ["theta"], ["z2"], lambda x, u: -x + u[0], lambda x, u: x)
    read = blocks.Controller("read", [], ["z1", "z2"], ["df"], None, lambda x, u: 0.0 * (u[0] + u[1]))
    for call in (
        lambda: bc.simulate(point, 1.0, controllers=[a, b, read]),
        lambda: bc.linearize(point, controllers=[a, b, read]),
    ):
        with pytest.raises(bc.ParameterError, match="repeats 'a_b_c'"):
            call()


@pytest.mark.parametrize("label", ["uw", "vw", "ww", "uw_dot", "vw_dot", "ww_dot"])
def test_a_block_may_not_write_the_wind(point: bc.TrimPoint, label: str) -> None:
    """A wind written by a block would get no rate (audit: 3 m/s and 39 m off the same wind as a signal)."""
    writer = blocks.Controller("w", ["s"], ["theta"], [label], lambda x, u: 0.0 * x + 1.0, lambda x, u: x)
    with pytest.raises(bc.ParameterError, match=f"output label '{label}' would write the wind"):
        bc.simulate(point, 1.0, controllers=[writer])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"inputs": ["theta_ref", "theta_ref"]}, "inputs = .* repeats 'theta_ref'"),
        ({"outputs": ["theta", "theta"]}, "outputs = .* repeats 'theta'"),
        ({"states": ["V", "V"]}, "states = .* repeats 'V'"),
        ({"inputs": []}, "inputs = \\[\\] is empty"),
        ({"outputs": []}, "outputs = \\[\\] is empty"),
        ({"limits": "no"}, "limits = 'no' must be True or False"),
        ({"limits": None}, "limits = None must be True or False"),
    ],
)
def test_closed_loop_linearisation_refuses_what_python_control_would_collapse(
    point: bc.TrimPoint, kwargs: dict, message: str
) -> None:
    with pytest.raises((ValueError, TypeError), match=message):
        bc.linearize(point, controllers=[pah_controller()], **kwargs)


def test_a_nav_signal_without_its_navaid_is_refused(point: bc.TrimPoint) -> None:
    law = control.ss([], [], [], [[0.1]], inputs=["Gamma_loc"], outputs=["da"], name="loc")
    for call in (lambda: bc.linearize(point, controllers=[law]), lambda: bc.simulate(point, 1.0, controllers=[law])):
        with pytest.raises(bc.ParameterError, match="nav signal 'Gamma_loc'.*nav=ILS"):
            call()
    assert bc.linearize(point, controllers=[law], nav=bc.ILS()).ninputs == 0  # given the ILS, the loop closes


def test_a_blocks_own_limit_is_reported(point: bc.TrimPoint) -> None:
    limit = 0.01
    law = blocks.Controller(
        "law",
        [],
        ["theta_ref"],
        ["de"],
        None,
        lambda x, u: blocks.saturate(u[0], -limit, limit),
        saturations={"output": lambda x, u: ca.fabs(u[0]) > limit},
    )
    run = bc.simulate(point, 3.0, {"theta_ref": signals.pulse(0.05, 1.0, 1.0)}, controllers=[law])
    assert run.saturation["law.output"] == pytest.approx(1.0, abs=0.011)
    assert np.max(np.abs(run["de"] - point.u[INPUT["de"]])) == pytest.approx(limit)


def test_a_singular_closed_loop_is_refused_not_returned_with_nan() -> None:
    """The aircraft right over the VOR: the NAV law's bearing has no derivative there."""
    over = bc.trim(bc.WingsLevel(45.0, 1000.0))  # at x_e = y_e = 0, the VOR's position
    ap = bc.autopilot.Autopilot(over, ("ALH", "NAV"), vor=bc.VOR(0.0, 0.0, 0.0, 0.0))
    with pytest.raises(bc.ParameterError, match="matrix is not finite at this operating point"):
        bc.linearize(over, controllers=ap.controllers(), nav=ap.nav, inputs=["H_ref"])
