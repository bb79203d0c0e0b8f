"""Trajectory optimisation: the optimal turn, climb and glide-path capture against hand formulas,
trims and replays by CVODES; both transcriptions agree; failures and bad arguments are named."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import beaver_cas as bc
from beaver_cas import optimize as opt
from beaver_cas.errors import BeaverError

DEG = math.pi / 180.0
G0 = 9.80665
TURN = 90 * DEG
BANK = 45 * DEG


@pytest.fixture(scope="module")
def cruise() -> bc.TrimPoint:
    return bc.trim(bc.WingsLevel(45.0, 1828.8))


@pytest.fixture(scope="module")
def turns(cruise: bc.TrimPoint) -> dict[str, opt.Trajectory]:
    return {m: opt.heading_change(cruise, TURN, BANK, n_intervals=24, method=m) for m in opt.METHODS}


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


@pytest.mark.parametrize("method", opt.METHODS)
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
    second = prob.solve()
    assert prob._nlp.solver is solver
    assert second.cost == pytest.approx(first.cost, rel=1e-6)
    assert second.iterations < first.iterations
    prob.bound("phi", -10 * DEG, 10 * DEG)
    assert prob._nlp is None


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
