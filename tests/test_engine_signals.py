"""Signals computed with the integration (fused RK4 chunks) equal those evaluated after it, bit for bit."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

import beaver_cas as bc
from beaver_cas import engine
from beaver_cas import signals as sig
from beaver_cas._fastcall import FastFunction
from beaver_cas.batch.reduce import At, Max, reads
from beaver_cas.engine import Plan, RunOptions
from beaver_cas.model import default_model

TURB = bc.Dryden(sigma=1.0)


@pytest.fixture(scope="module")
def cruise() -> bc.TrimPoint:
    return bc.trim(bc.WingsLevel(V=45.0, H=1828.8))


def _follower(actuator: bc.Controller) -> list:
    law = control.ss([], [], [], [[-1.0, 1.0]], inputs=["theta_ref", "theta"], outputs=["de_cmd"], name="follow")
    return [law, actuator]


def _held(period: float) -> bc.Controller:
    """A discrete block sampled every ``period`` s writing the flap (its state is held between samples)."""
    return bc.Controller("held", ["s"], ["theta"], ["df"], lambda x, u: 0.5 * x + 0.1 * u[0], lambda x, u: x, dt=period)


CASES = {
    "turbulence, 300 slots (a multiple of the chunk)": ({"turbulence": TURB}, None, 3.0),
    "gust off the output grid": ({"wind": bc.Gust(3.0, 60.0, start=0.4567)}, None, 2.0),
    "discrete block and rate limit": (
        {"controllers": [_held(0.05), *_follower(bc.actuators.rate_limit("de", 0.05))]},
        {"theta_ref": sig.step(0.1, 0.3)},
        2.0,
    ),
    "fast actuator (substeps)": (
        {"controllers": _follower(bc.actuators.first_order("de", 3e-3))},
        {"theta_ref": sig.step(0.02, 0.5)},
        1.5,
    ),
    "stopped on request": ({"turbulence": TURB, "stop_when": ("theta", ">=", 0.13)}, {"de": -0.05}, 4.0),
}


@pytest.mark.parametrize("case", list(CASES))
def test_signals_with_the_integration_equal_those_evaluated_after_it(cruise: bc.TrimPoint, case: str) -> None:
    options, inputs, t_final = CASES[case]
    opts = RunOptions.of(**options)
    plan = Plan.build(default_model(), cruise, t_final, [inputs] * 2, [1, 2], opts)
    assert np.count_nonzero(plan.out) >= engine.FUSED_SHARE * plan.T.size  # this case is fused
    fused, lazy = plan.run([0, 1], signals=True), plan.run([0, 1])
    for a, b in zip(fused, lazy):
        assert a._derived._values and not b._derived._values  # computed with the run / not yet
        assert a.stopped == b.stopped and np.array_equal(a.t, b.t) and np.array_equal(a.x, b.x)
        names = list(b.units())
        assert names == list(a.units())
        for name in names:
            assert np.array_equal(a[name], b[name], equal_nan=True), name
        assert a.saturation == b.saturation
        assert a.to_frame().equals(b.to_frame())
    if case == "stopped on request":
        assert fused[0].stopped_on_request and fused[0].t[-1] < t_final
    if case == "fast actuator (substeps)":
        assert fused[0].integration.substeps > 1


def test_a_coarse_output_grid_is_evaluated_after_the_run(cruise: bc.TrimPoint) -> None:
    """dt = 0.1 s over 0.01 s slots: a tenth of the points are outputs, so the signals are evaluated at those only."""
    plan = Plan.build(default_model(), cruise, 2.0, [None], [1], RunOptions.of(turbulence=TURB, dt=0.1))
    (run,) = plan.run([0], signals=True)
    assert not run._derived._values
    single = bc.simulate(cruise, 2.0, turbulence=TURB, dt=0.1, seed=1)
    assert run.to_frame().equals(single.to_frame())


def test_cvodes_runs_evaluate_their_signals_after_the_run(cruise: bc.TrimPoint) -> None:
    plan = Plan.build(default_model(), cruise, 0.5, [None], [None], RunOptions.of(method="cvodes"))
    (run,) = plan.run([0], signals=True)
    assert not run._derived._values and math.isfinite(run["nz"][-1])


def test_a_batch_equals_its_single_runs_in_every_signal(cruise: bc.TrimPoint) -> None:
    """Default signals at dt = max_step (the fused path) against lazily evaluated single runs."""
    b = bc.simulate_batch(cruise, 1.0, seeds=[4, 5, 6], turbulence=TURB, chunk=2, progress=False)
    for seed, run in zip([4, 5, 6], b):
        single = bc.simulate(cruise, 1.0, turbulence=TURB, seed=seed)
        assert all(np.array_equal(run[n], single[n], equal_nan=True) for n in single.units()), seed


def test_the_frame_is_one_block_with_every_signal(cruise: bc.TrimPoint) -> None:
    run = bc.simulate(cruise, 1.0, turbulence=TURB, seed=3)
    frame = run.to_frame()
    assert len(frame._mgr.blocks) == 1 and frame.shape == (run.t.size, len(run.units()))
    for name, unit in run.units().items():
        column = f"{name} [{unit}]" if unit else name
        assert np.array_equal(frame[column].to_numpy(), run[name])


def test_reads_names_the_signals_of_the_builtin_reductions() -> None:
    assert reads({"a": At("xe", 10.0, of="H"), "b": Max("alpha")}) == {"xe", "H", "alpha"}
    assert reads({"a": At("xe", 10.0)}) == {"xe"}  # the time is no signal
    assert reads({"a": Max("V"), "b": lambda run: 1.0}) is None  # a user's callable may read anything


def test_into_refuses_an_array_of_the_wrong_size_or_layout() -> None:
    import casadi as ca

    x = ca.SX.sym("x", 2)
    fn = FastFunction(ca.Function("f", [x], [ca.vertcat(x, 2 * x)]))
    out = np.empty(4)
    fn.into([out], np.array([1.0, 2.0]))
    assert list(out) == [1.0, 2.0, 2.0, 4.0]
    with pytest.raises(RuntimeError, match="result 0 of f"):
        fn.into([np.empty(3)], np.array([1.0, 2.0]))
    with pytest.raises(RuntimeError, match="C-contiguous"):
        fn.into([np.empty((4, 2))[:, 0]], np.array([1.0, 2.0]))  # the right size, strided


def test_a_dask_task_maps_runs_on_one_thread() -> None:
    """Each task of a worker uses one thread, so that n single-threaded workers use n cores."""
    from distributed import Client, LocalCluster

    assert engine.map_threads() == engine.MAP_THREADS
    with (
        LocalCluster(n_workers=1, processes=False, threads_per_worker=1, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        assert client.submit(engine.map_threads).result() == 1
    assert engine.map_threads() == engine.MAP_THREADS


@pytest.mark.filterwarnings("ignore::beaver_cas.errors.SimulationStoppedWarning")  # the single runs that land
def test_a_batch_assembled_in_place_equals_its_single_runs() -> None:
    """Every signal at dt = max_step (written by the integration into the batch's block): a complete run, one that
    hits the ground (NaN after its last sample) and a point that cannot be trimmed (NaN throughout)."""
    deg = math.pi / 180.0
    points = [bc.WingsLevel(V=45.0, H=30.0), bc.WingsLevel(V=45.0, H=3.0), bc.WingsLevel(V=45.0, H=1000.0, gamma=0.5)]
    nose_down = {"de": sig.step(5.0 * deg, 0.0)}
    b = bc.simulate_batch(None, 3.0, points=points, inputs=[nose_down], seeds=[7, 8], turbulence=TURB, progress=False)
    job_values = b.values("nz")  # a view of the block the integration wrote (qdyn: another column of it)
    assert np.may_share_memory(job_values, b.values("qdyn")) and not np.may_share_memory(job_values, b.values("V"))
    assert list(b.runs["status"]) == ["ok", "ok", "stopped", "stopped", "trim refused", "trim refused"]
    for k, (point, seed) in enumerate([(p, s) for p in points[:2] for s in (7, 8)]):
        single = bc.simulate(bc.trim(point), 3.0, nose_down, turbulence=TURB, seed=seed)
        run, n = b[k], single.t.size
        assert np.array_equal(run.t, single.t) and run.stopped == single.stopped
        for name in single.units():
            assert np.array_equal(run[name], single[name], equal_nan=True), (k, name)
            assert np.all(np.isnan(b.values(name)[k, n:])), (k, name)
    assert all(np.all(np.isnan(b.values(name)[4:])) for name in b.units)
    coarse = bc.simulate_batch(bc.trim(points[0]), 1.0, seeds=[1], dt=0.1, turbulence=TURB, progress=False)
    assert coarse.values("nz").strides[1] == 8  # a tenth of the grid points are outputs: copied, not in place
    assert job_values.strides[1] > 8
