"""Benchmark of the model Function: one call from Python and a batch of 10^5 points via f.map
(two threads, DM in and out; the numpy <-> DM conversion is timed separately).

Run: ``python bench/bench_model.py`` (or ``make bench``).  Prints medians over repeated runs and
the speed-up of the batch against a baseline measured in the same run: a Python loop of single
calls (per point).
"""

from __future__ import annotations

import statistics
import timeit

import casadi as ca
import numpy as np

import beaver_cas as bc

N_BATCH = 100_000
N_LOOP = 2_000
REPEAT = 7


def median_seconds(stmt, number: int) -> float:  # type: ignore[no-untyped-def]
    return statistics.median(timeit.repeat(stmt, number=number, repeat=REPEAT)) / number


def main() -> None:
    model = bc.BeaverModel()
    x0 = np.array([45.0, 0.126, -0.0137, 0, 0, 0, 0, 0.126, 0, 0, 0, 609.6])
    u0 = np.array([-0.029, 0.0093, -0.0442, 0, 1800.0, 22.66, 0, 0, 0, 0, 0, 0])
    rng = np.random.default_rng(0)
    X = x0[:, None] + rng.normal(scale=0.01, size=(12, N_BATCH))
    U = np.repeat(u0[:, None], N_BATCH, axis=1)
    f_map = model.f.map(N_BATCH, "thread", 2)
    Xd, Ud = ca.DM(X), ca.DM(U)
    f_map(Xd, Ud)

    single = median_seconds(lambda: model.f(x0, u0), 2000)
    loop = median_seconds(lambda: [model.f(X[:, i], U[:, i]) for i in range(N_LOOP)], 1) / N_LOOP
    batch = median_seconds(lambda: f_map(Xd, Ud), 1)
    batch_numpy = median_seconds(lambda: np.asarray(f_map(X, U)), 1)
    outputs = median_seconds(lambda: model.outputs(x0, u0), 2000)

    print(f"f, one call from Python (numpy in, DM out): median {single * 1e6:8.2f} us")
    print(f"outputs, one call from Python:               median {outputs * 1e6:8.2f} us")
    print(f"baseline: Python loop of f calls, per point:  median {loop * 1e6:8.2f} us")
    print(
        f"f.map({N_BATCH}) batch, per point:            median {batch / N_BATCH * 1e9:8.1f} ns"
        f"  (whole batch {batch * 1e3:.2f} ms)"
    )
    print(f"  same, numpy in and out (conversion included): {batch_numpy / N_BATCH * 1e9:8.1f} ns per point")
    print(f"ratio loop / map per point: {loop / (batch / N_BATCH):.0f}x")
    print(f"casadi {ca.__version__}, numpy {np.__version__}")


if __name__ == "__main__":
    main()
