"""Benchmark of trim: single solves and a 500-point envelope sweep, against a baseline.

Run: ``python bench/bench_trim.py``.  Baseline, measured in the same run on the same conditions:
``scipy.optimize.least_squares`` (trust-region reflective, 2-point finite differences, same
bounds and initial guess) on the same ``model.f`` and the same flight-path kinematics.
"""

from __future__ import annotations

import itertools
import math
import statistics
import time
import warnings

import numpy as np
from scipy.optimize import least_squares

import beaver_cas as bc
from beaver_cas.trim import _parameters, _problem, _structure

DEG = math.pi / 180.0
N_BASELINE = 60


def envelope() -> list[bc.SteadyTurn]:
    grid = itertools.product((35.0, 40.0, 45.0, 50.0, 55.0), (0.0, 1000.0, 2000.0, 3000.0),
                             (-5.0, -2.5, 0.0, 2.5, 5.0), (-6.0, -3.0, 0.0, 3.0, 6.0))  # fmt: skip
    return [bc.SteadyTurn(V, H, turn_rate=r * DEG, gamma=g * DEG) for V, H, g, r in grid]


def baseline(model: bc.BeaverModel, cond: bc.SteadyTurn) -> tuple[float, float]:
    """Solve time [s] and final max |xdot_1..6| of least_squares with finite differences."""
    problem = _problem(model, _structure(cond))
    P = _parameters(cond)

    def residual(w: np.ndarray) -> np.ndarray:
        x, u = problem.point(w, P)
        return np.asarray(model.f(x, u)).ravel()[:6]

    start = time.perf_counter()
    sol = least_squares(residual, problem.guess, bounds=(problem.lbx, problem.ubx), xtol=1e-15, ftol=1e-15, gtol=1e-15)
    return time.perf_counter() - start, float(np.max(np.abs(sol.fun)))


def main() -> None:
    warnings.simplefilter("ignore", bc.ValidityWarning)
    model = bc.default_model()
    conditions = envelope()
    bc.trim(conditions[0], model)  # build the solver once

    single = []
    for cond in conditions:
        start = time.perf_counter()
        try:
            bc.trim(cond, model)
        except bc.TrimError:
            continue
        single.append(time.perf_counter() - start)

    start = time.perf_counter()
    table = bc.trim_sweep(conditions, model, progress=False)
    sweep_time = time.perf_counter() - start
    ok = table["success"]

    rng = np.random.default_rng(1)
    sample = [conditions[i] for i in rng.choice(len(conditions), N_BASELINE, replace=False)]
    base = [baseline(model, c) for c in sample]
    base_times = [t for t, _ in base]
    base_ok = sum(r <= 1e-10 for _, r in base)

    t_single = statistics.median(single)
    t_base = statistics.median(base_times)
    print(f"single trim (IPOPT, exact derivatives, cold start): median {t_single * 1e3:.2f} ms over {len(single)}")
    print(f"sweep of {len(conditions)} (warm starts): {sweep_time:.2f} s, {sweep_time / len(conditions) * 1e3:.2f} ms/point,"
          f" {int(ok.sum())} converged to <= 1e-10, {int((~ok).sum())} refused")
    print(f"  median IPOPT time per sweep point: {table.loc[ok, 'solve_time'].median() * 1e3:.2f} ms,"
          f" median iterations {table.loc[ok, 'iterations'].median():.0f}, worst residual {table.loc[ok, 'residual'].max():.1e}")
    for message in table.loc[~ok, "message"].str.extract(r"(active bounds: .*)")[0].value_counts().items():
        print(f"  refused: {message[1]} x {message[0]}")
    print(f"baseline least_squares (2-point FD), {N_BASELINE} random points: median {t_base * 1e3:.2f} ms,"
          f" {base_ok}/{N_BASELINE} reached <= 1e-10")
    print(f"ratio baseline / IPOPT (median single trim): {t_base / t_single:.1f}x")


if __name__ == "__main__":
    main()
