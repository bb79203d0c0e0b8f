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

    python bench/bench_batch.py [RUNS] [TRIMS]
    python bench/bench_batch.py memory [RUNS ...]
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

import beaver_cas as bc
from beaver_cas import batch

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
    import resource

    import psutil

    point = bc.trim(bc.WingsLevel(V=45.0, H=1828.8))
    turb = bc.Dryden(sigma=1.0)
    bc.simulate_batch(point, T_FINAL, seeds=[0], turbulence=turb, progress=False)  # build or load the compiled loop
    base = psutil.Process().memory_info().rss
    result = bc.simulate_batch(point, T_FINAL, seeds=range(runs), turbulence=turb, progress=False)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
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


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "_memory_child":
        memory_child(int(sys.argv[2]))
    elif len(sys.argv) > 1 and sys.argv[1] == "memory":
        memory([int(a) for a in sys.argv[2:]] or [20, 100])
    else:
        throughput(int(sys.argv[1]) if len(sys.argv) > 1 else 1000, int(sys.argv[2]) if len(sys.argv) > 2 else 10_000)


if __name__ == "__main__":
    main()
