"""Batch stores: runs written where they are computed, opened lazily, resumed, refused when foreign or damaged."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import beaver_cas as bc
from beaver_cas import batch
from beaver_cas.batch.results import BatchResult

TURB = bc.Dryden(sigma=1.0)
KW = {"seeds": range(6), "turbulence": TURB, "dt": 0.1, "chunk": 2, "progress": False}
T_FINAL = 2.0


@pytest.fixture(scope="module")
def cruise() -> bc.TrimPoint:
    return bc.trim(bc.WingsLevel(V=45.0, H=1828.8))


@pytest.fixture(scope="module")
def in_memory(cruise: bc.TrimPoint) -> batch.BatchResult:
    return batch.simulate_batch(cruise, T_FINAL, **KW)


@pytest.fixture(scope="module")
def stored(cruise: bc.TrimPoint, tmp_path_factory: pytest.TempPathFactory) -> batch.BatchResult:
    return batch.simulate_batch(cruise, T_FINAL, store=tmp_path_factory.mktemp("s") / "runs.zarr", **KW)


def _equal(a: batch.BatchResult, b: batch.BatchResult) -> None:
    assert len(a) == len(b) and a.runs.equals(b.runs) and np.array_equal(a.t, b.t)
    for k in range(len(a)):
        ra, rb = a[k], b[k]
        assert np.array_equal(ra.t, rb.t) and set(ra.units()) == set(rb.units())
        for name in ra.units():
            assert np.array_equal(ra[name], rb[name], equal_nan=True), (k, name)


def test_a_stored_batch_opens_lazily_and_equals_the_batch_in_memory(
    in_memory: batch.BatchResult, stored: batch.BatchResult, tmp_path: Path
) -> None:
    import dask.array as da

    assert isinstance(stored.values("V"), da.Array) and stored.store is not None
    _equal(in_memory, stored)
    assert stored.quantiles([0.1, 0.5, 0.9]).equals(in_memory.quantiles([0.1, 0.5, 0.9]))
    assert stored.at(xe=40.0).equals(in_memory.at(xe=40.0))
    assert stored.summary().equals(in_memory.summary())
    env_a, env_b = stored.envelope("H"), in_memory.envelope("H")
    assert np.array_equal(env_a.median, env_b.median) and np.array_equal(env_a.count, env_b.count)
    ds = stored.to_dataset()
    assert ds["V"].attrs["units"] == "m/s" and np.array_equal(ds["seed"].to_numpy(), np.arange(6))
    stored.to_parquet(tmp_path / "b.parquet")
    _equal(BatchResult.load(tmp_path / "b.parquet"), in_memory)
    _equal(BatchResult.open(stored.store), in_memory)  # type: ignore[arg-type]


def test_every_run_equals_its_single_simulate(cruise: bc.TrimPoint, stored: batch.BatchResult) -> None:
    run = bc.simulate(cruise, T_FINAL, dt=0.1, turbulence=TURB, seed=5)
    assert np.array_equal(stored[5].x, run.x) and np.array_equal(stored[5]["nz"], run["nz"])


_KILLED = """
import os, beaver_cas as bc
from beaver_cas import batch
point = bc.trim(bc.WingsLevel(V=45.0, H=1828.8))
def stop(done, total):
    if done >= 4:
        os._exit(3)  # the client killed after two of three chunks
batch.simulate_batch(point, {t_final}, seeds=range(6), turbulence=bc.Dryden(sigma=1.0), dt=0.1, chunk=2,
                     progress=stop, store={store!r})
"""


def test_a_killed_batch_resumes_computing_only_what_is_missing(
    cruise: bc.TrimPoint, in_memory: batch.BatchResult, tmp_path: Path
) -> None:
    store = tmp_path / "runs.zarr"
    script = textwrap.dedent(_KILLED.format(t_final=T_FINAL, store=str(store)))
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 3, done.stderr[-2000:]
    assert sorted(p.name for p in (store / "runs").glob("chunk-*.json")) == [
        "chunk-00000000.json",
        "chunk-00000001.json",
    ]
    with pytest.raises(bc.errors.BatchFileError, match="runs 4-5 are missing"):
        BatchResult.open(store)
    seen: list[int] = []
    resumed = batch.simulate_batch(cruise, T_FINAL, store=store, **{**KW, "progress": lambda d, n: seen.append(n)})
    assert seen == [2]  # only the missing chunk of two runs
    _equal(resumed, in_memory)


def test_a_store_of_another_batch_is_refused_naming_what_differs(
    cruise: bc.TrimPoint, stored: batch.BatchResult
) -> None:
    with pytest.raises(bc.ParameterError, match="its seeds differ") as info:
        batch.simulate_batch(cruise, T_FINAL, store=stored.store, **{**KW, "seeds": range(1, 7)})
    assert info.value.parameter == "store"
    with pytest.raises(bc.ParameterError, match="its options differ"):
        batch.simulate_batch(cruise, T_FINAL, store=stored.store, **{**KW, "turbulence": bc.Dryden(sigma=2.0)})
    with pytest.raises(bc.ParameterError, match="its signals differ"):
        batch.simulate_batch(cruise, T_FINAL, store=stored.store, **KW, signals=["V"])


def test_a_store_of_edited_code_is_refused(
    cruise: bc.TrimPoint, stored: batch.BatchResult, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The same version number, other sources (an edited install): its runs could differ, so no resume into it."""
    from beaver_cas.batch import runs as batch_runs

    version = batch_runs.code_version()
    assert version.startswith("beaver_cas ") and "casadi" in version
    monkeypatch.setattr(batch_runs, "code_version", lambda: version.replace("(", "(edited "))
    with pytest.raises(bc.ParameterError, match="its code differ"):
        batch.simulate_batch(cruise, T_FINAL, store=stored.store, **KW)


def test_a_batch_beyond_the_memory_limit_is_refused_with_its_estimate_and_the_store_advice(
    cruise: bc.TrimPoint,
) -> None:
    runs, times, signals = 6, int(T_FINAL / 0.1) + 1, 2
    need = batch.MEMORY_OVERHEAD * runs * times * (8 * signals + 1)  # × runs × times × (8 bytes × signals + 1)
    with pytest.raises(bc.ParameterError, match=f"needs about {need / 1e3:.3g} kB") as info:
        batch.simulate_batch(cruise, T_FINAL, **KW, signals=["V", "H"], max_memory=need / 2)
    assert "store='runs.zarr'" in str(info.value)
    batch.simulate_batch(cruise, T_FINAL, **KW, signals=["V", "H"], max_memory=need * 1.01)


def test_a_store_that_is_a_file_or_cannot_be_written_is_refused(cruise: bc.TrimPoint, tmp_path: Path) -> None:
    file = tmp_path / "runs.zarr"
    file.write_text("not a store")
    with pytest.raises(bc.ParameterError, match="is a file, not a batch store"):
        batch.simulate_batch(cruise, T_FINAL, store=file, **KW)
    with pytest.raises(OSError, match="cannot write the batch store") as info:
        batch.simulate_batch(cruise, T_FINAL, store=file / "inside.zarr", **KW)
    assert str(file / "inside.zarr") in str(info.value)
    with pytest.raises(bc.errors.BatchFileError, match="is a file, not a batch store"):
        BatchResult.open(file)
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "zarr.json").write_text('{"zarr_format": 3, "node_type": "group", "attributes": {}}')
    with pytest.raises(bc.errors.BatchFileError, match="not a beaver_cas batch store"):
        batch.simulate_batch(cruise, T_FINAL, store=foreign, **KW)


def test_a_truncated_chunk_is_reported_naming_the_store(cruise: bc.TrimPoint, tmp_path: Path) -> None:
    store = tmp_path / "runs.zarr"
    batch.simulate_batch(cruise, T_FINAL, store=store, **KW, signals=["V", "H"])
    chunks = sorted(p for p in (store / "values" / "c").rglob("*") if p.is_file())
    data = chunks[0].read_bytes()
    chunks[0].write_bytes(data[: len(data) // 2])
    opened = BatchResult.open(store)
    with pytest.raises(bc.errors.BatchFileError, match=f"batch store {store}: a chunk cannot be read"):
        opened.quantiles(0.5)
    with pytest.raises(bc.errors.BatchFileError, match="a chunk cannot be read"):
        opened[0]
    assert os.path.getsize(chunks[0]) == len(data) // 2  # nothing repaired behind the user's back


def test_a_stored_approach_batch_equals_the_one_in_memory_and_its_single_approaches(tmp_path: Path) -> None:
    from beaver_cas.approach import ils_approach

    kw = {"turbulence": TURB, "ils_noise": True, "t_final": 20.0, "chunk": 1, "progress": False}
    stored = batch.approach_batch([4, 7], store=tmp_path / "a.zarr", **kw)
    _equal(stored, batch.approach_batch([4, 7], **kw))
    single = ils_approach(turbulence=TURB, ils_noise=True, seed=7, t_final=20.0)
    assert np.array_equal(stored[1].x, single.x) and np.array_equal(stored[1]["yf"], single.y["yf"])


def test_a_stored_trim_sweep_equals_the_one_in_memory_and_resumes(tmp_path: Path) -> None:
    conditions = [bc.WingsLevel(V=v, H=500.0) for v in (38.0, 45.0, 52.0)] + ["not a condition"]
    in_memory = batch.trim_sweep(conditions, chunk=2, progress=False)
    seen: list[int] = []
    stored = batch.trim_sweep(conditions, chunk=2, progress=lambda d, n: seen.append(n), store=tmp_path / "t.zarr")
    again = batch.trim_sweep(conditions, chunk=2, progress=lambda d, n: seen.append(n), store=tmp_path / "t.zarr")
    assert seen == [4, 4]  # the second sweep solved nothing
    for frame in (stored, again):
        assert frame.drop(columns="solve_time").equals(in_memory.drop(columns="solve_time"))
        assert frame["condition"].tolist() == conditions  # the objects, not their reprs
    with pytest.raises(bc.ParameterError, match="its runs, conditions differ"):
        batch.trim_sweep(conditions[:3], chunk=2, progress=False, store=tmp_path / "t.zarr")
