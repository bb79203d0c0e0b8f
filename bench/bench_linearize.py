"""Benchmark of linearisation: exact Jacobians against FDC's approach, in the same run.

Run: ``python bench/bench_linearize.py``.  Baseline: FDC/linmod's one-sided differences, 24
extra calls of ``model.f`` from Python (step 1e-5 (1 + 1e-3 |z|)) at the same point.
"""

from __future__ import annotations

import statistics
import timeit

import numpy as np

import beaver_cas as bc

REPEAT = 7


def fdc_differences(model: bc.BeaverModel, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    f0 = np.asarray(model.f(x, u)).ravel()
    A, B = np.empty((12, 12)), np.empty((12, 12))
    for M, z, other, first in ((A, x, u, True), (B, u, x, False)):
        for i in range(12):
            zp = z.copy()
            h = 1e-5 * (1 + 1e-3 * abs(z[i]))
            zp[i] += h
            fp = model.f(zp, other) if first else model.f(other, zp)
            M[:, i] = (np.asarray(fp).ravel() - f0) / h
    return A, B


def median(stmt, number: int) -> float:  # type: ignore[no-untyped-def]
    return statistics.median(timeit.repeat(stmt, number=number, repeat=REPEAT)) / number


def main() -> None:
    model = bc.default_model()
    point = bc.trim(bc.WingsLevel(45.0, 609.6), model)
    x, u = point.x, point.u
    bc.jacobians(point, model)
    bc.linearize(point, model=model)
    t_ab = median(lambda: bc.jacobians((x, u), model), 2000)
    t_ss = median(lambda: bc.linearize(point, model=model), 200)
    t_fd = median(lambda: fdc_differences(model, x, u), 100)
    print(f"exact A and B (jacobians), from Python:           median {t_ab * 1e6:8.1f} us")
    print(f"full linearize -> named control.StateSpace:       median {t_ss * 1e6:8.1f} us")
    print(f"baseline FDC one-sided differences (24 f calls):  median {t_fd * 1e6:8.1f} us")
    print(f"ratio baseline / exact A,B: {t_fd / t_ab:.1f}x")


if __name__ == "__main__":
    main()
