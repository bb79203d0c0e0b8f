"""Batches: product semantics, runs equal to single simulations, failures as rows, labelled results, Dask."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import beaver_cas as bc
from beaver_cas import batch
from beaver_cas import signals as sig
from beaver_cas.cli import main

DEG = math.pi / 180.0
TURB = bc.Dryden(sigma=1.0)


@pytest.fixture(scope="module")
def cruise() -> bc.TrimPoint:
    return bc.trim(bc.WingsLevel(V=45.0, H=1828.8))


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.array_equal(a, b, equal_nan=True))


def test_seed_batch_equals_single_runs_bit_for_bit(cruise: bc.TrimPoint) -> None:
    runs = batch.simulate_batch(cruise, 5.0, seeds=[1, 2, 3], dt=0.05, turbulence=TURB, chunk=2, progress=False)
    assert len(runs) == 3 and list(runs.runs["seed"]) == [1, 2, 3]
    for seed, run in zip([1, 2, 3], runs):
        single = bc.simulate(cruise, 5.0, dt=0.05, turbulence=TURB, seed=seed)
        assert np.array_equal(run.x, single.x) and np.array_equal(run.t, single.t)
        assert np.array_equal(run["nz"], single["nz"]) and np.array_equal(run.u, single.u)
    assert not np.array_equal(runs[0].x, runs[1].x)
    again = batch.simulate_batch(cruise, 5.0, seeds=[3, 1], dt=0.05, turbulence=TURB, chunk=1, progress=False)
    assert np.array_equal(again[1].x, runs[0].x)  # a run does not depend on its chunk or neighbours


def test_product_of_points_inputs_and_seeds() -> None:
    points = [bc.WingsLevel(V=40.0, H=1000.0), bc.WingsLevel(V=50.0, H=1000.0)]
    inputs = [None, {"de": sig.step(-1.0 * DEG, 0.5)}]
    b = batch.simulate_batch(None, 2.0, points=points, inputs=inputs, seeds=[7, 8], dt=0.1, turbulence=TURB,
                             progress=False)  # fmt: skip
    assert len(b) == 8
    assert list(b.runs["point"]) == [0, 0, 0, 0, 1, 1, 1, 1]
    assert list(b.runs["inputs"]) == [0, 0, 1, 1, 0, 0, 1, 1]
    assert list(b.runs["seed"]) == [7, 8, 7, 8, 7, 8, 7, 8]
    assert b.runs["condition"][5].startswith("WingsLevel(V=50")
    assert np.allclose(b.values("V")[:, 0], [40.0] * 4 + [50.0] * 4, rtol=0, atol=1e-9)
    # the elevator step (trailing edge up) pitches the nose up: q > 0 just after it, in both points
    i = np.searchsorted(b.t, 1.0)
    assert np.all(b.values("q")[[2, 3, 6, 7], i] > b.values("q")[[0, 1, 4, 5], i])
    point_b = bc.trim(points[1])
    single = bc.simulate(point_b, 2.0, inputs[1], dt=0.1, turbulence=TURB, seed=8)
    assert np.array_equal(b[7].x, single.x)


def test_aircraft_variants_heavier_flies_at_higher_alpha() -> None:
    base = bc.Aircraft.beaver()
    heavy = bc.Aircraft(**{**base.to_dict(), "m": base.m * 1.1, "limits": base.limits})
    b = batch.simulate_batch(bc.WingsLevel(V=45.0, H=1000.0), 1.0, aircraft=[base, heavy], dt=0.5, progress=False)
    assert list(b.runs["aircraft"]) == [0, 1]
    alpha = b.values("alpha")[:, 0]
    assert alpha[1] > alpha[0]
    # equal V and H: equal dynamic pressure, so the heavier aircraft needs more lift coefficient, more alpha
    assert b.values("qdyn")[0, 0] == pytest.approx(b.values("qdyn")[1, 0], rel=1e-12)
    with pytest.raises(ValueError, match="model and aircraft"):
        batch.simulate_batch(bc.WingsLevel(V=45.0, H=1000.0), 1.0, aircraft=[base], model=bc.default_model())


def test_failed_runs_are_rows_with_their_reason() -> None:
    points = [bc.WingsLevel(V=45.0, H=30.0), bc.WingsLevel(V=45.0, H=1000.0, gamma=40.0 * DEG)]
    b = batch.simulate_batch(None, 20.0, points=points, inputs=[None, {"de": sig.step(5.0 * DEG, 0.0)}], dt=0.1,
                             progress=False)  # fmt: skip
    assert list(b.runs["status"]) == ["ok", "stopped", "trim refused", "trim refused"]
    assert "H = " in b.runs["reason"][1] and "cannot trim" in b.runs["reason"][2]
    assert b.runs["t_end"][0] == 20.0 and 0.0 < b.runs["t_end"][1] < 20.0 and math.isnan(b.runs["t_end"][2])
    assert np.all(np.isnan(b.values("V")[2])) and b[2].t.size == 0 and b[2].stopped.startswith("cannot trim")
    counts = dict(zip(b.summary()["status"], b.summary()["runs"]))
    assert counts == {"ok": 1, "stopped": 1, "trim refused": 2}
    assert np.all(b[1]["H"] >= 0.0) and np.all(np.isnan(b.values("H")[1, b.t > b.runs["t_end"][1]]))


def test_dataset_units_coordinates_and_parquet_round_trip(tmp_path: Path, cruise: bc.TrimPoint) -> None:
    b = batch.simulate_batch(cruise, 2.0, seeds=[4, 5], dt=0.1, turbulence=TURB, progress=False)
    ds = b.to_dataset()
    assert ds["V"].dims == ("run", "time") and ds.sizes == {"run": 2, "time": 21}
    assert ds["V"].attrs["units"] == "m/s" and ds["alpha"].attrs["units"] == "rad" and ds["n"].attrs["units"] == "RPM"
    assert ds["pz"].attrs["units"] == '"Hg' and ds["time"].attrs["units"] == "s"
    assert list(ds["seed"].values) == [4, 5] and list(ds["status"].values) == ["ok", "ok"]
    assert np.allclose(ds["time"].values, np.arange(21) * 0.1, rtol=0, atol=1e-12)
    assert set(bc.BeaverModel.state_names) | set(bc.BeaverModel.input_names) | set(bc.BeaverModel.output_names) <= set(
        ds.data_vars
    )
    path = tmp_path / "runs.parquet"
    b.to_parquet(path)
    back = batch.BatchResult.load(path)
    assert back.units == b.units and back.runs.equals(b.runs) and np.array_equal(back.t, b.t)
    assert all(_same(back.values(n), b.values(n)) for n in b.units)
    assert np.array_equal(back[1].x, b[1].x)
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.table({"a": [1.0]}), str(tmp_path / "other.parquet"))
    with pytest.raises(ValueError, match="not a beaver_cas batch"):
        batch.BatchResult.load(tmp_path / "other.parquet")


def test_crossing_in_level_flight_is_where_xe_equals_V_t(cruise: bc.TrimPoint) -> None:
    """Calm, level, heading north at 45 m/s with the trim's sideslip beta: xe grows at 45 cos(beta) m/s."""
    b = batch.simulate_batch(cruise, 12.0, seeds=[1, 2], dt=0.5, progress=False)
    at = b.at(xe=450.0)
    assert list(at["crossed"]) == [True, True]
    expected = 450.0 / (45.0 * math.cos(cruise.x[2]))
    assert np.allclose(at["t"], expected, rtol=0, atol=1e-6) and np.allclose(at["V"], 45.0, rtol=0, atol=1e-6)
    assert not b.at(H=0.0)["crossed"].any() and math.isnan(b.at(H=0.0)["t"][0])
    with pytest.raises(TypeError, match="one signal=level"):
        b.at(H=1.0, V=2.0)


def test_quantiles_and_envelope_are_over_the_runs(tmp_path: Path, cruise: bc.TrimPoint) -> None:
    seeds = [1, 2, 3]
    b = batch.simulate_batch(cruise, 3.0, seeds=seeds, dt=0.1, turbulence=TURB, signals=["V", "H"], progress=False)
    singles = np.array([bc.simulate(cruise, 3.0, dt=0.1, turbulence=TURB, seed=s)["V"] for s in seeds])
    q = b.quantiles([0.0, 0.5, 1.0], "V")
    assert np.array_equal(q["V"].values[1], np.sort(singles, axis=0)[1])
    assert np.array_equal(q["V"].values[0], singles.min(axis=0)) and list(q["count"].values) == [3] * b.t.size
    env = b.envelope("V")
    assert np.all(env.lo <= env.median) and np.all(env.median <= env.hi) and env.unit == "m/s"
    env.plot(tmp_path / "env.png")
    assert (tmp_path / "env.png").stat().st_size > 1000
    assert set(b.units) == {"V", "H"}
    with pytest.raises(ValueError, match="not a kept signal"):
        b.values("alpha")


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"seeds": [1, None]}, ValueError, "every seed must be an int"),
        ({"seeds": [-1]}, ValueError, "seed = -1"),
        ({"chunk": 0}, ValueError, "chunk = 0 must be an int >= 1"),
        ({"client": "tcp://x"}, TypeError, "client = 'tcp://x' must be a dask.distributed.Client"),
        ({"signals": ["Vee"]}, ValueError, "'Vee' is not a signal of these runs"),
        ({"inputs": [5]}, TypeError, r"inputs\[0\] = 5 must be a mapping"),
        ({"points": [bc.WingsLevel(V=45.0, H=0.0)]}, ValueError, "point and points are both given"),
        ({"seeds": []}, TypeError, "seeds = \\[\\] must be a non-empty list"),
    ],
)
def test_bad_arguments_raise_clear_errors(cruise: bc.TrimPoint, kwargs: dict, error: type, message: str) -> None:
    with pytest.raises(error, match=message):
        batch.simulate_batch(cruise, 1.0, dt=0.5, progress=False, **kwargs)


def test_trim_sweep_in_chunks_keeps_order_and_failures() -> None:
    conditions = [bc.WingsLevel(V=v, H=500.0) for v in (38.0, 42.0, 46.0, 50.0)]
    conditions.insert(2, bc.WingsLevel(V=45.0, H=500.0, gamma=40.0 * DEG))
    frame = batch.trim_sweep(conditions, chunk=2, progress=False)
    assert list(frame.index) == [0, 1, 2, 3, 4]
    assert list(frame["success"]) == [True, True, False, True, True]
    assert np.allclose(frame["V"].to_numpy()[[0, 1, 3, 4]], [38.0, 42.0, 46.0, 50.0], rtol=0, atol=1e-12)
    assert frame["residual"].max() <= 1e-10


def test_cli_batch_writes_the_runs(tmp_path: Path, cruise: bc.TrimPoint) -> None:
    trim_file = tmp_path / "t.json"
    cruise.save(trim_file)
    out = tmp_path / "runs.parquet"
    args = ["batch", "--trim", trim_file, "--t-final", "2", "--turbulence", "1.0", "--runs", "3", "--out", out]
    result = CliRunner().invoke(main, [str(a) for a in args])
    assert result.exit_code == 0, result.output
    assert "wrote" in result.output and "ok" in result.output
    back = batch.BatchResult.load(out)
    assert list(back.runs["seed"]) == [1, 2, 3] and back.t[-1] == 2.0
    single = bc.simulate(cruise, 2.0, dt=0.1, turbulence=bc.Dryden(sigma=1.0), seed=2)
    assert np.array_equal(back[1].x, single.x)
    both = CliRunner().invoke(main, [str(a) for a in [*args, "--workers", "2", "--scheduler", "tcp://h:1"]])
    assert both.exit_code == 2 and "--scheduler and --workers" in both.output and "Traceback" not in both.output


@pytest.mark.cluster
def test_dask_equals_serial_and_survives_a_killed_worker(cruise: bc.TrimPoint) -> None:
    from distributed import Client, LocalCluster

    seeds = list(range(10))
    serial = batch.simulate_batch(cruise, 5.0, seeds=seeds, dt=0.1, turbulence=TURB, chunk=4, progress=False)
    conditions = [bc.WingsLevel(V=v, H=500.0) for v in (40.0, 45.0, 50.0)]
    with (LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster,
          Client(cluster) as client):  # fmt: skip
        remote = batch.simulate_batch(cruise, 5.0, seeds=seeds, dt=0.1, turbulence=TURB, chunk=1, client=client,
                                      progress=False)  # fmt: skip
        assert remote.runs.equals(serial.runs) and np.array_equal(remote.t, serial.t)
        assert all(_same(remote.values(n), serial.values(n)) for n in serial.units)
        killed: list[str] = []

        def kill_one(done: int, total: int) -> None:
            if not killed:
                killed.append(next(iter(client.scheduler_info()["workers"])))
                client.run(os._exit, 1, workers=killed, on_error="ignore")

        survived = batch.simulate_batch(cruise, 5.0, seeds=seeds, dt=0.1, turbulence=TURB, chunk=1, client=client,
                                        progress=kill_one)  # fmt: skip
        assert killed and killed[0] not in client.scheduler_info()["workers"]
        assert list(survived.runs["seed"]) == seeds and list(survived.runs["status"]) == ["ok"] * len(seeds)
        assert all(_same(survived.values(n), serial.values(n)) for n in serial.units)
        sweep = batch.trim_sweep(conditions, client=client, chunk=2, progress=False)
    assert list(sweep["success"]) == [True] * 3
    assert np.allclose(sweep["V"], [40.0, 45.0, 50.0], rtol=0, atol=1e-12) and sweep["residual"].max() <= 1e-10
