"""Batch throughput and memory: the README's cluster recipe as written, in this process and on Dask.

Throughput (medians of REPEAT batches): the README's call exactly as shown,

    bc.simulate_batch(point, 60.0, seeds=range(RUNS), turbulence=bc.Dryden(sigma=1.0), dt=0.1, client=client)

(every signal kept; RUNS = 1000 as in the README) with ``client = None`` and ``Client(n_workers=2)``,
the same call keeping only the states (``signals=bc.BeaverModel.state_names``), a serial loop of
`simulate` at the same settings (the baseline), and a TRIMS-point trim sweep in this process and
on the 2 workers.

Memory (``memory``): the peak RSS of 60 s turbulent batches at the defaults (dt = 0.01 s, every
signal kept) of 20 and 100 runs, each in a fresh subprocess, against the estimate that
`simulate_batch` refuses by (runs × output times × (8 bytes × signals + 1) × MEMORY_OVERHEAD).

Outputs (``outputs``, issue 20 item 1): a 60 s turbulent `simulate` read in full (``to_frame()``)
against the same run reading only states (target ≤ 1.5×); `simulate_batch` at its defaults (every
signal, dt = 0.01 s) against states only (target ≥ 0.7× the throughput); `approach_batch` against a
loop of `ils_approach` (target: faster).

Stores (``store``): RUNS turbulent 60 s runs (dt = 0.01 s) into a batch store on 2 local Dask
workers, states only and every signal (``--signals``), by a client in a subprocess that is killed
half-way (``os._exit`` from its progress callback) and a second that resumes: each client's peak RSS
(target ≤ 1 GB), each worker's (≤ 1.5 GB), then every run checked present once and equal bit for bit
to its single `simulate` (``--check`` runs, all by default). ``scaling``: the same batch on 1 and on
2 workers (target ≥ 1.6×). ``reduced``: RUNS runs reduced to one crossing value and two extremes
each on 2 workers, the client's peak RSS (target < 500 MB).

    python bench/bench_batch.py [RUNS] [TRIMS]
    python bench/bench_batch.py memory [RUNS ...]
    python bench/bench_batch.py outputs [RUNS]
    python bench/bench_batch.py store [RUNS] [--signals states|default] [--check N]
    python bench/bench_batch.py scaling [RUNS]
    python bench/bench_batch.py reduced [RUNS]
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

import beaver_cas as bc
from beaver_cas import batch
from beaver_cas.batch import store as batch_store

sys.path.insert(0, str(Path(__file__).parent))
from timing import median_time

REPEAT = 3
T_FINAL = 60.0


def readme_call(point: bc.TrimPoint, runs: int, client: object, signals: tuple[str, ...] | None = None) -> object:
    """The README's call (its ``signals`` argument only when given: the states-only variant)."""
    keep = {} if signals is None else {"signals": signals}
    return bc.simulate_batch(
        point, 60.0, seeds=range(runs), turbulence=bc.Dryden(sigma=1.0), dt=0.1, client=client, **keep
    )


def throughput(runs: int, trims: int) -> None:
    from distributed import Client

    point = bc.trim(bc.WingsLevel(V=45.0, H=1828.8))
    states = bc.BeaverModel.state_names
    readme_call(point, 2, None)  # build or load the compiled loop
    serial = median_time(
        lambda: [bc.simulate(point, T_FINAL, dt=0.1, turbulence=bc.Dryden(sigma=1.0), seed=s) for s in range(runs)],
        REPEAT,
    )
    local_all = median_time(lambda: readme_call(point, runs, None), REPEAT)
    local_states = median_time(lambda: readme_call(point, runs, None, states), REPEAT)
    print(f"{runs} turbulent {T_FINAL:g} s runs at dt = 0.1 s, medians of {REPEAT}:")
    print(f"  serial simulate() loop                       {runs / serial:7.1f} runs/s  (baseline)")
    print(f"  README call, client=None (every signal)      {runs / local_all:7.1f} runs/s")
    print(f"  same, signals=BeaverModel.state_names        {runs / local_states:7.1f} runs/s")
    conditions = [
        bc.WingsLevel(V=v, H=h) for v, h in zip(np.linspace(36.0, 54.0, trims), np.tile([300.0, 1500.0, 3000.0], trims))
    ]
    with Client(n_workers=2) as client:  # the README's local cluster
        readme_call(point, 4, client)  # every worker loads the compiled loop
        dask_all = median_time(lambda: readme_call(point, runs, client), REPEAT)
        dask_states = median_time(lambda: readme_call(point, runs, client, states), REPEAT)
        sweep_dask = median_time(lambda: batch.trim_sweep(conditions, client=client, progress=False), REPEAT)
    print(f"  README call, Client(n_workers=2)             {runs / dask_all:7.1f} runs/s")
    print(f"  same, signals=BeaverModel.state_names        {runs / dask_states:7.1f} runs/s")
    sweep = median_time(lambda: batch.trim_sweep(conditions, progress=False), REPEAT)
    print(f"{trims}-point trim sweep: {sweep:.2f} s in process, {sweep_dask:.2f} s on 2 Dask workers")


def memory_child(runs: int) -> None:
    """One batch at the defaults in this (fresh) process; prints its sizes and peak RSS as JSON."""
    import psutil

    point = bc.trim(bc.WingsLevel(V=45.0, H=1828.8))
    turb = bc.Dryden(sigma=1.0)
    bc.simulate_batch(point, T_FINAL, seeds=[0], turbulence=turb, progress=False)  # build or load the compiled loop
    base = psutil.Process().memory_info().rss
    result = bc.simulate_batch(point, T_FINAL, seeds=range(runs), turbulence=turb, progress=False)
    peak = _peak_mb() * 2**20
    times, signals = result.t.size, len(result.units)
    kept = runs * times * (8 * signals + 1)
    print(
        json.dumps(
            {
                "runs": runs,
                "times": times,
                "signals": signals,
                "kept": kept,
                "base": base,
                "peak": peak,
                "estimate": batch.MEMORY_OVERHEAD * kept,
            }
        )
    )


def memory(sizes: list[int]) -> None:
    rows = []
    for runs in sizes:
        out = subprocess.run(
            [sys.executable, __file__, "_memory_child", str(runs)], capture_output=True, text=True, check=True
        )
        rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
    print(
        f"60 s turbulent runs at the defaults (dt = 0.01 s, every signal); MEMORY_OVERHEAD = {batch.MEMORY_OVERHEAD:g}"
    )
    print(" runs  times  signals   kept [MB]  estimate [MB]  peak RSS [MB]  peak - before [MB]  (peak - before) / kept")
    for r in rows:
        grown = r["peak"] - r["base"]
        print(
            f"{r['runs']:5d}  {r['times']:5d}  {r['signals']:7d}  {r['kept'] / 1e6:10.0f}  {r['estimate'] / 1e6:13.0f}"
            f"  {r['peak'] / 1e6:13.0f}  {grown / 1e6:18.0f}  {grown / r['kept']:22.2f}"
        )
    if len(rows) > 1:
        a, b = rows[0], rows[-1]
        marginal = (b["peak"] - a["peak"]) / (b["kept"] - a["kept"])
        print(
            f"marginal: {(b['peak'] - a['peak']) / (b['runs'] - a['runs']) / 1e6:.2f} MB per run, "
            f"{marginal:.2f} × the kept arrays"
        )


# -- issue 20: outputs at the speed of the integration ----------------------------------------------
def outputs(runs: int) -> None:
    from beaver_cas.approach import ils_approach

    point = bc.trim(bc.WingsLevel(V=45.0, H=1828.8))
    turb = bc.Dryden(sigma=1.0)
    states = bc.BeaverModel.state_names

    def one(full: bool) -> None:
        run = bc.simulate(point, T_FINAL, turbulence=turb, seed=1)
        run.to_frame() if full else run.x

    one(True)
    pairs = [(median_time(lambda: one(False), 5), median_time(lambda: one(True), 5)) for _ in range(3)]
    x_only, full = (float(np.median([p[i] for p in pairs])) for i in (0, 1))
    print(
        f"60 s turbulent simulate, dt = 0.01 s, medians: states only {1e3 * x_only:.1f} ms, read in full "
        f"(to_frame) {1e3 * full:.1f} ms: {full / x_only:.2f}× (target <= 1.5×)"
    )
    kw = {"seeds": range(runs), "turbulence": turb, "progress": False}
    bc.simulate_batch(point, T_FINAL, **kw)
    bc.simulate_batch(point, T_FINAL, signals=states, **kw)
    pairs = [  # interleaved, so that a slow minute of this shared machine slows both
        (
            median_time(lambda: bc.simulate_batch(point, T_FINAL, signals=states, **kw), 1),
            median_time(lambda: bc.simulate_batch(point, T_FINAL, **kw), 1),
        )
        for _ in range(2 * REPEAT + 1)
    ]
    t_states, t_all = (float(np.median([p[i] for p in pairs])) for i in (0, 1))
    ratios = sorted(s / a for s, a in pairs)
    print(
        f"simulate_batch of {runs} runs at its defaults: states only {runs / t_states:.1f} runs/s, every signal "
        f"{runs / t_all:.1f} runs/s (medians of {len(pairs)} interleaved pairs): {t_states / t_all:.2f}× "
        f"(target >= 0.7×; pairs {ratios[0]:.2f}–{ratios[-1]:.2f}×)"
    )
    n = max(2, runs // 8)
    bc.approach_batch(range(n), turbulence=turb, progress=False)
    loop = median_time(lambda: [ils_approach(turbulence=turb, seed=s).metrics() for s in range(n)], REPEAT)
    mc = median_time(lambda: bc.approach_batch(range(n), turbulence=turb, progress=False), REPEAT)
    print(
        f"{n} turbulent approaches: loop of ils_approach {loop:.2f} s, approach_batch {mc:.2f} s: "
        f"{loop / mc:.2f}× faster (target > 1)"
    )


# -- issue 20: stores on a local cluster --------------------------------------------------------------
def _peak_mb() -> float:
    """This process's own peak RSS [MB] (VmHWM; ``ru_maxrss`` would also hold the peak of the process that forked
    it, e.g. a large client for its Dask workers)."""
    with open("/proc/self/status") as status:
        return next(int(line.split()[1]) for line in status if line.startswith("VmHWM:")) / 1024.0


def _warm() -> None:
    """Build or load the compiled loop and outputs on a worker (imports inside: run by value on the worker)."""
    import beaver_cas

    point = beaver_cas.trim(beaver_cas.WingsLevel(V=45.0, H=1828.8))
    beaver_cas.simulate(point, 1.0, turbulence=beaver_cas.Dryden(sigma=1.0), seed=0).to_frame()


def store_child(path: str, runs: int, workers: int, signals: str, kill_at: int, reduced: bool) -> None:
    """One client in this (fresh) process: the batch into ``path`` on a local cluster; prints JSON; exits with 3
    from its progress callback once ``kill_at`` runs are done (0: never)."""
    import os
    import time

    from distributed import Client, LocalCluster

    from beaver_cas.batch.reduce import At, Max, Min

    point = bc.trim(bc.WingsLevel(V=45.0, H=1828.8))
    keep = bc.BeaverModel.state_names if signals == "states" and not reduced else None  # reduced: no trajectory
    extra = {"reduce": {"t_60": At("xe", 2000.0), "alpha_max": Max("alpha"), "q_min": Min("q")}} if reduced else {}

    def progress(done: int, total: int) -> None:
        if kill_at and done >= kill_at:
            print(json.dumps({"killed_at": done, "client_mb": _peak_mb()}), flush=True)
            os._exit(3)

    with (
        LocalCluster(n_workers=workers, processes=True, threads_per_worker=1, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        client.run(_warm)
        start = time.perf_counter()
        result = bc.simulate_batch(
            point,
            T_FINAL,
            seeds=range(runs),
            turbulence=bc.Dryden(sigma=1.0),
            signals=keep,
            client=client,
            store=None if reduced else path,
            progress=progress,
            **extra,
        )
        wall = time.perf_counter() - start
        worker_peaks = list(client.run(_peak_mb).values())
    print(json.dumps({"wall": wall, "client_mb": _peak_mb(), "workers_mb": worker_peaks, "runs": len(result)}))


def _child(*args: object) -> dict:
    out = subprocess.run([sys.executable, __file__, "_store_child", *map(str, args)], capture_output=True, text=True)
    if out.returncode == 3:
        return {"killed": True, **json.loads(out.stdout.strip().splitlines()[-1])}
    if out.returncode != 0:
        raise RuntimeError(out.stderr[-3000:])
    return json.loads(out.stdout.strip().splitlines()[-1])


def store(runs: int, signals: str, check: int | None) -> None:
    import shutil
    import tempfile

    folder = tempfile.mkdtemp(prefix="bench_store_")
    path = str(Path(folder) / "runs.zarr")
    try:
        first = _child(path, runs, 2, signals, runs // 2, 0)
        done = len(list((Path(path) / "runs").glob("chunk-*.json")))
        second = _child(path, runs, 2, signals, 0, 0)
        print(f"{runs} turbulent 60 s runs (dt = 0.01 s, signals: {signals}) into a store on 2 Dask workers:")
        print(f"  client killed half-way: {first}, {done} chunks of {batch.RUNS_PER_TASK} runs were written")
        print(
            f"  resumed: {second['wall']:.1f} s for the rest, client peak RSS {second['client_mb']:.0f} MB "
            f"(target <= 1024), workers {', '.join(f'{w:.0f}' for w in second['workers_mb'])} MB (target <= 1536)"
        )
        size = sum(f.stat().st_size for f in Path(path).rglob("*") if f.is_file())
        print(f"  store: {size / 1e9:.2f} GB on disk")
        opened = batch.BatchResult.open(path)
        assert len(opened) == runs and list(opened.runs["seed"]) == list(range(runs))
        assert (opened.runs["status"] == "ok").all()
        point = bc.trim(bc.WingsLevel(V=45.0, H=1828.8))
        wanted = set(range(runs) if check is None else np.linspace(0, runs - 1, check).astype(int).tolist())
        names = list(batch_store._layout(path)["signals"])
        step = batch.RUNS_PER_TASK
        for start in range(0, runs, step):  # a chunk of runs read at once, each against its single simulate
            seeds = [s for s in range(start, min(start + step, runs)) if s in wanted]
            if not seeds:
                continue
            values, samples = batch_store.read_runs(path, slice(start, start + step))
            for seed in seeds:
                single = bc.simulate(point, T_FINAL, turbulence=bc.Dryden(sigma=1.0), seed=seed)
                row, n = values[seed - start], int(samples[seed - start])
                assert n == single.t.size and all(np.array_equal(row[i, :n], single[m]) for i, m in enumerate(names))
        print(f"  every run present once; {len(wanted)} runs checked equal bit for bit to their single simulate")
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def scaling(runs: int) -> None:
    import shutil
    import tempfile

    walls = {}
    for workers in (1, 2):
        folder = tempfile.mkdtemp(prefix="bench_scaling_")
        try:
            walls[workers] = _child(str(Path(folder) / "runs.zarr"), runs, workers, "states", 0, 0)["wall"]
        finally:
            shutil.rmtree(folder, ignore_errors=True)
    print(
        f"{runs} turbulent 60 s runs into a store (states only): 1 worker {runs / walls[1]:.1f} runs/s, "
        f"2 workers {runs / walls[2]:.1f} runs/s: {walls[1] / walls[2]:.2f}× (target >= 1.6×)"
    )


def reduced(runs: int) -> None:
    r = _child("-", runs, 2, "states", 0, 1)
    print(
        f"{runs} turbulent 60 s runs reduced to one crossing value and two extremes on 2 workers: {r['wall']:.1f} s "
        f"({runs / r['wall']:.1f} runs/s), client peak RSS {r['client_mb']:.0f} MB (target < 500), workers "
        f"{', '.join(f'{w:.0f}' for w in r['workers_mb'])} MB"
    )


def main() -> None:
    args = sys.argv[1:]
    number = int(args[1]) if len(args) > 1 and args[1].isdigit() else None
    if args and args[0] == "_store_child":
        store_child(args[1], int(args[2]), int(args[3]), args[4], int(args[5]), bool(int(args[6])))
    elif args and args[0] == "outputs":
        outputs(number or 64)
    elif args and args[0] == "store":
        signals = args[args.index("--signals") + 1] if "--signals" in args else "states"
        check = int(args[args.index("--check") + 1]) if "--check" in args else None
        store(number or 20_000, signals, check)
    elif args and args[0] == "scaling":
        scaling(number or 2000)
    elif args and args[0] == "reduced":
        reduced(number or 100_000)
    elif len(sys.argv) > 1 and sys.argv[1] == "_memory_child":
        memory_child(int(sys.argv[2]))
    elif len(sys.argv) > 1 and sys.argv[1] == "memory":
        memory([int(a) for a in sys.argv[2:]] or [20, 100])
    else:
        throughput(int(sys.argv[1]) if len(sys.argv) > 1 else 1000, int(sys.argv[2]) if len(sys.argv) > 2 else 10_000)


if __name__ == "__main__":
    main()
