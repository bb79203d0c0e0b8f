"""Trajectory optimisation: the optimal turn, climb and glide-path capture against hand formulas,
trims and replays by CVODES; both transcriptions agree; failures and bad arguments are named."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import beaver_cas as bc
from beaver_cas import optimize as opt
from beaver_cas.errors import BeaverError, ParameterError, ParameterTypeError

DEG = math.pi / 180.0
G0 = 9.80665
TURN = 90 * DEG
BANK = 45 * DEG


@pytest.fixture(scope="module")
def cruise() -> bc.TrimPoint:
    return bc.trim(bc.WingsLevel(45.0, 1828.8))


@pytest.fixture(scope="module")
def turns(cruise: bc.TrimPoint) -> dict[str, opt.Trajectory]:
    return {m: opt.heading_change(cruise, TURN, BANK, n_intervals=24, method=m) for m in opt.TRANSCRIPTIONS}


@pytest.fixture(scope="module")
def turn_replay(turns: dict[str, opt.Trajectory]) -> bc.SimResult:
    return turns["collocation"].replay()


def test_replayed_turn_reaches_the_heading_within_the_altitude_band(
    cruise: bc.TrimPoint, turns: dict[str, opt.Trajectory], turn_replay: bc.SimResult
) -> None:
    run = turn_replay
    assert run.stopped is None
    assert run.t[-1] == pytest.approx(turns["collocation"].t_final)
    assert abs(run["psi"][-1] - (cruise.x[6] + TURN)) < 1 * DEG
    H0 = cruise.x[11]
    assert np.all(np.abs(run["H"] - H0) <= 10.0 + 2.0)
    assert abs(run["H"][-1] - H0) <= 2.0
    assert np.all(np.abs(run["phi"]) <= BANK + 1 * DEG)


def test_optimal_turn_beats_a_steady_coordinated_turn_at_the_same_bank(turns: dict[str, opt.Trajectory]) -> None:
    # a coordinated turn at phi = 45 deg turns at psi_dot = g tan(phi) / V (g at 1828.8 m is 0.06 % below g0)
    V = 45.0
    coordinated = TURN / (G0 * math.tan(BANK) / V)
    assert coordinated == pytest.approx(7.208, abs=1e-3)
    for traj in turns.values():
        assert traj.t_final < coordinated
        # a cost of at least the time: the smoothing term is >= 0
        assert traj.cost >= traj.t_final


def test_collocation_and_multiple_shooting_reach_the_same_cost(turns: dict[str, opt.Trajectory]) -> None:
    col, ms = turns["collocation"].cost, turns["multiple_shooting"].cost
    assert abs(col - ms) <= 0.01 * ms


@pytest.mark.parametrize("method", opt.TRANSCRIPTIONS)
def test_turn_respects_every_bound_and_final_condition_on_the_grid(
    cruise: bc.TrimPoint, turns: dict[str, opt.Trajectory], method: str
) -> None:
    traj = turns[method]
    tol = 1e-6
    H0 = cruise.x[11]
    assert traj.x.shape == (25, 12) and traj.u.shape == (25, 12) and traj.t.shape == (25,)
    np.testing.assert_array_equal(traj.x[0], cruise.x)
    assert np.all(np.abs(traj["phi"]) <= BANK + tol)
    assert np.all(np.abs(traj["H"] - H0) <= 10.0 + tol)
    assert np.all(traj["nz"] <= 2.0 + tol)
    assert np.all((traj["V"] >= 35.0 - tol) & (traj["V"] <= 55.0 + tol))
    assert np.all((traj["alpha"] >= -5 * DEG - tol) & (traj["alpha"] <= 20 * DEG + tol))
    assert np.all(np.abs(traj["beta"]) <= 15 * DEG + tol)
    for name in ("de", "da", "dr"):
        assert np.all(np.abs(traj[name]) <= 30 * DEG + tol)
    assert np.all((traj["pz"] >= 10.0 - tol) & (traj["pz"] <= 36.0 + tol))
    # held controls stay at the start's values, no wind
    np.testing.assert_array_equal(traj["df"], cruise.u[3])
    np.testing.assert_array_equal(traj["n"], cruise.u[4])
    np.testing.assert_array_equal(traj.u[:, 6:], 0.0)
    assert traj["psi"][-1] == pytest.approx(cruise.x[6] + TURN, abs=1e-6)
    assert traj["H"][-1] == pytest.approx(H0, abs=1e-4)
    assert np.all(np.diff(traj.t) == pytest.approx(traj.t_final / 24))
    assert traj.status == "Solve_Succeeded" and traj.iterations > 0 and traj.solve_time > 0


def test_turn_in_wind_replays_to_the_heading(cruise: bc.TrimPoint) -> None:
    wind = bc.ConstantWind(10.0, from_deg=90.0)
    traj = opt.heading_change(cruise, TURN, BANK, n_intervals=20, wind=wind)
    # the wind's body components at the start: from the east, heading north -> vw = -10 m/s
    assert traj["vw"][0] == pytest.approx(-10.0, abs=1e-9)
    run = traj.replay()
    assert run.stopped is None
    assert abs(run["psi"][-1] - (cruise.x[6] + TURN)) < 1 * DEG
    assert np.all(np.abs(run["H"] - cruise.x[11]) <= 12.0)


def test_minimum_time_climb_beats_the_steady_full_throttle_climb(cruise: bc.TrimPoint) -> None:
    traj = opt.climb(cruise, 300.0, n_intervals=30)
    H0 = cruise.x[11]
    assert traj["H"][-1] == pytest.approx(H0 + 300.0, abs=1e-3)
    assert np.all(np.abs(traj["phi"]) <= 10 * DEG + 1e-6) and np.all(np.abs(traj["beta"]) <= 2 * DEG + 1e-6)
    # independent reference: the steady climb at full throttle trimmed at the start's speed and height
    # (the optimiser may also trade speed for height and pick its speed)
    steady = bc.trim(bc.WingsLevel(45.0, H0 + 150.0, pz=36.0))
    rate = steady.xdot[11]
    assert 0.0 < traj.t_final < 300.0 / rate
    # and no faster than climbing at that rate plus the zoom from 45 to 35 m/s: (45^2 - 35^2) / (2 g)
    zoom = (45.0**2 - 35.0**2) / (2 * G0)
    assert traj.t_final > (300.0 - zoom) / (2 * rate)
    run = traj.replay()
    assert run.stopped is None and abs(run["H"][-1] - (H0 + 300.0)) < 2.0


def test_glide_path_capture_ends_in_the_trimmed_descent(cruise: bc.TrimPoint) -> None:
    gamma = -3 * DEG
    traj = opt.glide_path_capture(cruise, gamma, 30.0, n_intervals=20)
    assert traj.t_final == 30.0 and traj.cost > 0.0
    assert traj["gamma"][-1] == pytest.approx(gamma, abs=1e-8)
    # independent: the steady descent trimmed at the end's height has the end's controls
    end = bc.trim(bc.WingsLevel(45.0, float(traj["H"][-1]), gamma=gamma, psi=float(cruise.x[6])))
    # (the end is steady to |xdot| <= 1e-6, not to the trim's 1e-10)
    np.testing.assert_allclose(traj.u[-1, [0, 5]], end.u[[0, 5]], rtol=1e-3, atol=1e-3)
    np.testing.assert_allclose(traj.x[-1, [0, 1, 2, 3, 4, 5, 6, 7, 8]], end.x[:9], atol=1e-3)
    run = traj.replay()
    assert run.stopped is None and run["gamma"][-1] == pytest.approx(gamma, abs=0.1 * DEG)


def test_impossible_turn_raises_naming_the_violated_constraints(cruise: bc.TrimPoint) -> None:
    prob = opt.TrajectoryProblem(cruise, 1.0, 20)
    prob.final(psi=cruise.x[6] + TURN).bound("phi", -BANK, BANK)
    with pytest.raises(opt.OptimizationError) as info:
        prob.solve()
    err = info.value
    assert isinstance(err, BeaverError) and isinstance(err, RuntimeError)
    assert err.status != "Solve_Succeeded" and err.status in str(err)
    assert any(v.startswith("final psi off by") for v in err.violations)
    assert "final psi off by" in str(err)


def test_solve_again_reuses_the_nlp_and_warm_starts(cruise: bc.TrimPoint) -> None:
    prob = opt.TrajectoryProblem(cruise, 20.0, 10).final(gamma=-3 * DEG).steady_end().minimize("effort")
    first = prob.solve()
    solver = prob._nlp.solver
    second = prob.solve(warm_start=first)
    assert prob._nlp.solver is solver
    assert second.cost == pytest.approx(first.cost, rel=1e-6)
    assert second.iterations < first.iterations
    # the warm start is explicit: a solve without one starts afresh and repeats the first to the bit
    again = prob.solve()
    np.testing.assert_array_equal(again.x, first.x)
    np.testing.assert_array_equal(again.u, first.u)
    assert again.cost == first.cost and again.iterations == first.iterations
    prob.bound("phi", -10 * DEG, 10 * DEG)
    assert prob._nlp is None
    # a solution from before a change still starts the changed problem (same decision vector)
    tightened = prob.solve(warm_start=first)
    assert np.all(np.abs(tightened["phi"]) <= 10 * DEG + 1e-6)
    with pytest.raises(ParameterTypeError, match="warm_start"):
        prob.solve(warm_start=True)  # type: ignore[arg-type]
    other = opt.TrajectoryProblem(cruise, 20.0, 10)
    with pytest.raises(ParameterError, match="warm_start") as info:
        other.solve(warm_start=first)
    assert info.value.parameter == "warm_start"


@pytest.mark.parametrize(("method", "t_final"), [("collocation", 10.0), ("multiple_shooting", 4.0)])
def test_solving_a_problem_twice_gives_the_same_trajectory_to_the_bit(
    cruise: bc.TrimPoint, method: str, t_final: float
) -> None:
    # audit: the second solve was warm-started from the first (1e-5 apart, 7 then 6 iterations)
    prob = opt.TrajectoryProblem(cruise, t_final, 8, method=method).final(psi=cruise.x[6] + 0.1)
    first = prob.solve()
    second = prob.solve()
    for name in ("t", "x", "u"):
        np.testing.assert_array_equal(getattr(second, name), getattr(first, name))
    assert second.cost == first.cost and second.iterations == first.iterations


_THREADS_CHILD = """
import hashlib, sys, threading
import beaver_cas as bc
from beaver_cas.optimize import TrajectoryProblem
P = bc.trim(bc.WingsLevel(45.0, 1828.8))
p = TrajectoryProblem(P, 10.0, 10).final(psi=float(P.x[6]) + 0.17)
digests = [hashlib.sha256(p.solve()._w.tobytes()).hexdigest()] if sys.argv[1] == "warm" else []
out = [None] * 3
def solve(k):
    out[k] = hashlib.sha256(p.solve()._w.tobytes()).hexdigest()
threads = [threading.Thread(target=solve, args=(k,)) for k in range(3)]
for t in threads:
    t.start()
for t in threads:
    t.join()
print(" ".join(digests + out))
"""


def test_threads_solving_one_problem_neither_crash_nor_differ() -> None:
    # audit class 8: three threads solving one problem aborted the interpreter ('malloc(): unaligned fastbin
    # chunk detected', segfaults), after a first solve in 8 of 8 processes; a crash is a negative return code
    modes = ("warm", "cold", "warm")
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _THREADS_CHILD, mode], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        for mode in modes
    ]
    results = []
    try:
        for proc in procs:
            out, err = proc.communicate(timeout=600)
            results.append((proc.returncode, out, err))
    finally:
        for proc in procs:
            proc.kill()
    digests = set()
    for mode, (code, out, err) in zip(modes, results):
        assert code == 0, f"{mode}: return code {code}: {err[-500:]}"
        words = out.split()
        assert len(words) == (4 if mode == "warm" else 3), out
        digests.update(words)
    # every solve, in any thread or process, is the same fresh solve
    assert len(digests) == 1


def test_callable_objective_at_the_end(cruise: bc.TrimPoint) -> None:
    # a terminal cost: end 50 m above the start after 10 s; climbing at 5 m/s is well within the
    # Beaver's reach (the zoom from 45 to 35 m/s alone gives 41 m), so the optimum hits it exactly
    H0 = cruise.x[11]
    prob = opt.TrajectoryProblem(cruise, 10.0, 10)
    prob.minimize(lambda s: (s["H"] - (H0 + 50.0)) ** 2, at_end=True)
    traj = prob.solve()
    assert traj["H"][-1] == pytest.approx(H0 + 50.0, abs=1e-3)
    with pytest.raises(TypeError, match="objective"):
        prob.minimize(lambda s: bc.BeaverModel.state_names)


def test_trajectory_frame_and_plot(turns: dict[str, opt.Trajectory], tmp_path) -> None:  # type: ignore[no-untyped-def]
    traj = turns["collocation"]
    frame = traj.to_frame()
    assert frame.shape[0] == 25 and "V [m/s]" in frame.columns and "nz [g]" in frame.columns
    np.testing.assert_array_equal(frame["phi [rad]"].to_numpy(), traj["phi"])
    assert frame.index.name == "t [s]"
    fig = traj.plot(str(tmp_path / "turn.png"))
    assert (tmp_path / "turn.png").stat().st_size > 0 and len(fig.axes) >= 14
    with pytest.raises(KeyError):
        traj["nope"]


# -- bad arguments ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def problem(cruise: bc.TrimPoint) -> opt.TrajectoryProblem:
    return opt.TrajectoryProblem(cruise, 10.0, 10)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_intervals": 1}, "n_intervals"),
        ({"t_final": 0.0}, "t_final"),
        ({"t_final": -1.0}, "t_final"),
        ({"t_final": math.nan}, "t_final"),
        ({"method": "shooting"}, "method"),
        ({"controls": ("de", "elevator")}, "controls"),
        ({"controls": ()}, "controls"),
        ({"smoothing": -1.0}, "smoothing"),
        ({"t_final": None, "t_guess": 1000.0}, "t_guess"),
    ],
)
def test_bad_problem_arguments_raise_value_error(cruise: bc.TrimPoint, kwargs: dict, match: str) -> None:
    args = {"t_final": 10.0, "n_intervals": 10, **kwargs}
    with pytest.raises(ValueError, match=match):
        opt.TrajectoryProblem(cruise, args.pop("t_final"), args.pop("n_intervals"), **args)


def test_bad_types_raise_type_error(cruise: bc.TrimPoint) -> None:
    with pytest.raises(TypeError, match="start"):
        opt.TrajectoryProblem((cruise.x, cruise.u), 10.0)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="n_intervals"):
        opt.TrajectoryProblem(cruise, 10.0, 10.5)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="wind"):
        opt.TrajectoryProblem(cruise, 10.0, wind=bc.Gust(5.0, 1.0, 10.0))  # type: ignore[arg-type]


def test_bad_signal_names_and_bounds_raise_value_error(problem: opt.TrajectoryProblem) -> None:
    with pytest.raises(ValueError, match="'bank'"):
        problem.bound("bank", -1.0, 1.0)
    with pytest.raises(ValueError, match="'heading'"):
        problem.final(heading=1.0)
    with pytest.raises(ValueError, match="controls="):
        problem.bound("df", 0.0, 0.1)  # held, not free
    with pytest.raises(ValueError, match="uw"):
        problem.final(uw=0.0)
    with pytest.raises(ValueError, match="limits"):
        problem.bound("de", -40 * DEG, 0.0)
    with pytest.raises(ValueError, match="final H"):
        problem.final(H=(1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="time"):
        problem.minimize("time")  # fixed t_final
    with pytest.raises(ValueError, match="objective"):
        problem.minimize("fuel")


@given(lo=st.floats(-1e3, 1e3), gap=st.floats(1e-6, 1e3))
def test_any_bound_with_lo_above_hi_is_refused(problem: opt.TrajectoryProblem, lo: float, gap: float) -> None:
    with pytest.raises(ValueError, match="lo = .* must not exceed hi"):
        problem.bound("phi", lo + gap, lo)


def test_start_outside_a_bound_is_refused(problem: opt.TrajectoryProblem, cruise: bc.TrimPoint) -> None:
    prob = opt.TrajectoryProblem(cruise, 10.0, 10).bound("H", 0.0, 1000.0)
    with pytest.raises(ValueError, match="start: H = 1828.8"):
        prob.solve()


def test_trim_of_another_aircraft_is_refused(cruise: bc.TrimPoint) -> None:
    heavy = bc.BeaverModel(dataclasses.replace(bc.Aircraft.beaver(), m=2500.0))
    point = bc.trim(bc.WingsLevel(45.0, 1828.8), model=heavy)
    with pytest.raises(ValueError, match="aircraft"):
        opt.TrajectoryProblem(point, 10.0)
    assert opt.TrajectoryProblem(point, 10.0, model=heavy).model is heavy


# -- audit class 4: costs, durations and the examples' ranges --------------------------------------
def test_cost_with_a_free_symbol_is_refused_naming_the_objective(problem: opt.TrajectoryProblem) -> None:
    # audit cost-free-symbol: CasADi's RuntimeError from Function::Function
    with pytest.raises(ParameterError, match="objective: .* depends on the symbols z") as info:
        problem.minimize(lambda s: s["V"] + ca.SX.sym("z"))
    assert info.value.parameter == "objective"
    with pytest.raises(ParameterError, match="'bank'") as info:
        problem.minimize(lambda s: s["bank"])
    assert info.value.parameter == "objective"
    with pytest.raises(ParameterTypeError, match="objective"):
        problem.minimize(lambda s: ca.MX.sym("m"))


@pytest.mark.parametrize(
    ("cost", "at_end", "match"),
    [
        (lambda s: math.nan, False, r"cost \(integrated over time\) is nan at the initial guess"),  # cost-returns-nan
        (lambda s: s["V"] * math.inf, False, "is inf at the initial guess"),  # cost-returns-inf
        (lambda s: s["H"] * math.nan, True, "cost at the end is nan"),
    ],
)
def test_non_finite_cost_at_the_initial_guess_is_refused_before_ipopt(
    cruise: bc.TrimPoint, cost: object, at_end: bool, match: str
) -> None:
    # audit: only IPOPT's Invalid_Number_Detected after 0 iterations
    prob = opt.TrajectoryProblem(cruise, 10.0, 10).minimize(cost, at_end=at_end)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match=match) as info:
        prob.solve()
    assert info.value.parameter == "objective" and info.value.value is cost


def test_cost_with_an_infinite_gradient_at_the_initial_guess_is_refused(cruise: bc.TrimPoint) -> None:
    # the guess holds the start's controls exactly: sqrt(pz - pz0) is 0 there, its derivative infinite
    pz0 = float(cruise.u[5])
    prob = opt.TrajectoryProblem(cruise, 10.0, 10).minimize(lambda s: ca.sqrt(s["pz"] - pz0))
    with pytest.raises(ParameterError, match="non-finite gradient components at the initial guess"):
        prob.solve()


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"t_final": 1e6}, "t_final"),
        ({"t_final": 600.001}, "t_final"),
        ({"t_final": 0.4}, "t_final"),
        ({"t_guess": 1e6}, "t_guess"),
    ],
)
def test_durations_outside_their_range_are_refused_by_the_problem(
    cruise: bc.TrimPoint, kwargs: dict, name: str
) -> None:
    # audit t_final-1e6-fixed: refused only by the initial guess's simulation, with a message about slots
    args = {"t_final": 10.0, **kwargs}
    with pytest.raises(ParameterError, match=rf"{name} = .* is outside the valid range \[0.5, 600\] s") as info:
        opt.TrajectoryProblem(cruise, args.pop("t_final"), 10, **args)
    assert info.value.parameter == name


def test_multiple_shooting_with_too_long_intervals_is_refused_with_the_numbers(cruise: bc.TrimPoint) -> None:
    # audit ms-long-interval: 300 s in 2 intervals solved after 270 s at max_iter=5, without a warning;
    # 300 s / 2 intervals / 0.1 s = 1500 RK4 steps per interval, and 5 s intervals need 300 / 5 = 60 of them
    with pytest.raises(ParameterError, match=r"n_intervals = 2 gives 1500 RK4 substeps .* n_intervals >= 60") as info:
        opt.TrajectoryProblem(cruise, 300.0, 2, method="multiple_shooting", max_iter=5)
    assert info.value.parameter == "n_intervals"
    assert opt.TrajectoryProblem(cruise, 300.0, 60, method="multiple_shooting")._substeps == 50
    assert opt.TrajectoryProblem(cruise, 300.0, 2)._substeps == 0  # collocation has no substeps


@given(t_final=st.floats(0.5, 600.0), n=st.integers(2, 200))
def test_multiple_shooting_is_accepted_exactly_up_to_max_substeps(cruise: bc.TrimPoint, t_final: float, n: int) -> None:
    steps = max(opt.SUBSTEPS, math.ceil(t_final / n / opt.RK4_MAX_STEP))
    if steps <= opt.MAX_SUBSTEPS:
        assert opt.TrajectoryProblem(cruise, t_final, n, method="multiple_shooting")._substeps == steps
    else:
        with pytest.raises(ParameterError, match=f"gives {steps} RK4 substeps"):
            opt.TrajectoryProblem(cruise, t_final, n, method="multiple_shooting")


def test_a_point_that_is_not_a_trim_point_is_refused_by_every_example(cruise: bc.TrimPoint) -> None:
    # audit heading-change-point-tuple: AttributeError: 'tuple' object has no attribute 'values'
    pair = (cruise.x, cruise.u)
    calls = (
        lambda: opt.heading_change(pair, 1.0, 0.5),  # type: ignore[arg-type]
        lambda: opt.climb(pair, 100.0),  # type: ignore[arg-type]
        lambda: opt.glide_path_capture(cruise.x),  # type: ignore[arg-type]
    )
    for call in calls:
        with pytest.raises(ParameterTypeError, match="point = a (tuple|ndarray) must be a TrimPoint") as info:
            call()
        assert info.value.parameter == "point"


@given(turn=st.floats(-1e6, 1e6).filter(lambda t: t == 0.0 or abs(t) > opt.TURN_MAX))
def test_heading_change_refuses_any_turn_outside_its_range(cruise: bc.TrimPoint, turn: float) -> None:
    with pytest.raises(ParameterError, match=r"turn = .* is outside the valid range 0 < \|turn\| <= 6.28319 rad"):
        opt.heading_change(cruise, turn, BANK)


@pytest.mark.parametrize(
    ("args", "name", "match"),
    [
        ((3600 * DEG, BANK), "turn", r"\(3600 deg\) is outside the valid range"),  # CLI --turn-deg 3600: exit 0
        ((-360.0001 * DEG, BANK), "turn", "outside the valid range"),
        ((TURN, 90 * DEG), "bank_max", r"\(90 deg\) is outside the valid range \(0, 1.5708\) rad"),
        ((TURN, 0.0), "bank_max", "outside the valid range"),
        ((TURN, BANK, {"nz_max": 1.0}), "nz_max", r"outside the valid range \(1, inf\) g"),
        ((TURN, BANK, {"dH_max": 0.0}), "dH_max", "must be a finite number > 0"),
    ],
)
def test_heading_change_refuses_values_outside_the_documented_ranges(
    cruise: bc.TrimPoint, args: tuple, name: str, match: str
) -> None:
    kwargs = args[2] if len(args) > 2 else {}
    with pytest.raises(ParameterError, match=match) as info:
        opt.heading_change(cruise, args[0], args[1], **kwargs)
    assert info.value.parameter == name


def test_heading_change_refuses_a_bank_too_shallow_to_turn_within_the_largest_final_time(
    cruise: bc.TrimPoint,
) -> None:
    # a steady level turn of 180 deg at 45 m/s within 600 s needs g tan(phi) / V >= pi / 600 s
    least = math.atan(math.pi * 45.0 / (G0 * 600.0))
    assert math.degrees(least) == pytest.approx(1.376, abs=1e-3)
    with pytest.raises(ParameterError, match=rf"bank_max >= {least:.4g} rad") as info:
        opt.heading_change(cruise, math.pi, 0.99 * least)
    assert info.value.parameter == "bank_max"
    # the same limit through the load factor: phi = arccos(1 / nz_max)
    with pytest.raises(ParameterError, match=rf"nz_max >= {1 / math.cos(least):.6g} g") as info:
        opt.heading_change(cruise, math.pi, BANK, nz_max=1.0 / math.cos(0.99 * least))
    assert info.value.parameter == "nz_max"


def test_climb_and_glide_refuse_values_outside_their_ranges(cruise: bc.TrimPoint) -> None:
    H0 = cruise.x[11]
    with pytest.raises(ParameterError, match="dH = .* is outside the valid range"):
        opt.climb(cruise, 11000.0 - H0 + 1.0)  # above the atmosphere model's 11 km
    # a sideslip bound beyond the aircraft's validity (|beta| <= 15 deg) would replace the validity range
    with pytest.raises(ParameterError, match="sideslip_max") as info:
        opt.climb(cruise, 100.0, sideslip_max=20 * DEG)
    assert info.value.parameter == "sideslip_max"
    with pytest.raises(ParameterError, match="bank_max"):
        opt.climb(cruise, 100.0, bank_max=math.pi / 2)
    with pytest.raises(ParameterError, match="gamma"):
        opt.glide_path_capture(cruise, 31 * DEG)
    with pytest.raises(ParameterError, match="t_final"):
        opt.glide_path_capture(cruise, -3 * DEG, 1e6)


def test_trajectory_repr_is_one_line(turns: dict[str, opt.Trajectory]) -> None:
    text = repr(turns["collocation"])
    assert "\n" not in text and text.startswith("Trajectory(t = 0 … ") and "status='Solve_Succeeded'" in text
