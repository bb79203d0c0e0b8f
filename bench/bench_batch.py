"""Batch throughput: turbulent 60 s runs per second serially, in this process (threads) and on Dask.

Prints medians of REPEAT batches of RUNS runs each (states kept, dt = 0.01 s; and every signal at
dt = 0.1 s), the Dask orchestration overhead against the in-process batch, the scaling from 1 to 2
workers, and a TRIMS-point trim sweep in this process and on 2 workers.

    python bench/bench_batch.py [RUNS] [TRIMS]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import beaver_cas as bc
from beaver_cas import batch

sys.path.insert(0, str(Path(__file__).parent))
from timing import median_time  # noqa: E402

REPEAT = 3
T_FINAL = 60.0


def main() -> None:
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 300
    trims = int(sys.argv[2]) if len(sys.argv) > 2 else 10_000
    from distributed import Client, LocalCluster

    point = bc.trim(bc.WingsLevel(V=45.0, H=1828.8))
    turb = bc.Dryden(sigma=1.0)
    seeds = list(range(runs))
    states = bc.BeaverModel.state_names

    def in_process(signals: tuple[str, ...] | None = states, dt: float = 0.01, client: object = None) -> object:
        return batch.simulate_batch(point, T_FINAL, seeds=seeds, turbulence=turb, dt=dt, signals=signals,
                                    client=client, progress=False)  # fmt: skip

    in_process()  # build or load the compiled loop
    serial = median_time(lambda: [bc.simulate(point, T_FINAL, turbulence=turb, seed=s) for s in seeds], REPEAT)
    threads = median_time(in_process, REPEAT)
    threads_all = median_time(lambda: in_process(None, 0.1), REPEAT)
    print(f"{runs} turbulent {T_FINAL:g} s runs, medians of {REPEAT}:")
    print(f"  serial simulate() loop        {runs / serial:7.1f} runs/s")
    print(f"  in-process batch (2 threads)  {runs / threads:7.1f} runs/s  (states, dt = 0.01 s)")
    print(f"  in-process batch, all signals {runs / threads_all:7.1f} runs/s  (dt = 0.1 s)")
    conditions = [bc.WingsLevel(V=v, H=h) for v, h in zip(np.linspace(36.0, 54.0, trims),
                                                          np.tile([300.0, 1500.0, 3000.0], trims)[:trims])]
    rates = {}
    for workers in (1, 2):
        with (LocalCluster(n_workers=workers, processes=True, threads_per_worker=1, dashboard_address=None) as cluster,
              Client(cluster) as client):  # fmt: skip
            in_process(client=client)  # every worker loads the compiled loop
            rates[workers] = runs / median_time(lambda: in_process(client=client), REPEAT)
            if workers == 2:
                dask_all = runs / median_time(lambda: in_process(None, 0.1, client), REPEAT)
                sweep_dask = median_time(lambda: batch.trim_sweep(conditions, client=client, progress=False), REPEAT)
    overhead = (1.0 / rates[2] - threads / runs) * 1e3
    print(f"  Dask, 1 worker                {rates[1]:7.1f} runs/s")
    print(f"  Dask, 2 workers               {rates[2]:7.1f} runs/s  ({100 * rates[2] * threads / runs:.0f} % of "
          f"in-process; orchestration {overhead:+.2f} ms per run)")  # fmt: skip
    print(f"  Dask, 2 workers, all signals  {dask_all:7.1f} runs/s  (dt = 0.1 s)")
    print(f"  scaling 1 -> 2 workers        {rates[2] / rates[1]:7.2f} x")
    sweep = median_time(lambda: batch.trim_sweep(conditions, progress=False), REPEAT)
    print(f"{trims}-point trim sweep: {sweep:.2f} s in process, {sweep_dask:.2f} s on 2 Dask workers (target 2 s)")


if __name__ == "__main__":
    main()
