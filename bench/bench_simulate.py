"""Benchmark of simulation: a 60 s elevator-pulse run and a 600 s turbulent run, against a baseline.

Run: ``python bench/bench_simulate.py``.  Baseline, measured in the same run on the same
problems: ``scipy.integrate.solve_ivp`` (same tolerances) calling ``model.f`` from
Python (the default RK45, and LSODA), the pulse handled by integrating piece by piece between its
breakpoints, output every 0.01 s.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

import beaver_cas as bc
from beaver_cas import signals

REPEAT = 7


def median_time(fn, repeat: int = REPEAT) -> float:  # type: ignore[no-untyped-def]
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def baseline_pulse(model: bc.BeaverModel, point: bc.TrimPoint, amplitude: float, method: str) -> np.ndarray:
    """solve_ivp piece by piece between the pulse's breakpoints, output every 0.01 s."""
    x, out = point.x.copy(), [point.x[None, :]]
    for lo, hi, level in ((0.0, 1.0, 0.0), (1.0, 2.0, amplitude), (2.0, 60.0, 0.0)):
        u = point.u.copy()
        u[0] += level
        t_eval = np.linspace(lo, hi, int(round((hi - lo) / 0.01)) + 1)[1:]
        sol = solve_ivp(lambda t, z, u=u: np.asarray(model.f(z, u)).ravel(), (lo, hi), x, method=method,
                        rtol=1e-8, atol=1e-8, t_eval=t_eval)  # fmt: skip
        out.append(sol.y.T)
        x = sol.y[:, -1]
    return np.vstack(out)


def main() -> None:
    model = bc.default_model()
    point = bc.trim(bc.WingsLevel(45.0, 1828.8), model)
    amplitude = math.radians(-2.0)
    pulse = {"de": signals.pulse(amplitude, 1.0, 1.0)}
    turb = bc.Dryden(sigma=1.0)

    bc.simulate(point, 60.0, pulse, model=model)  # build once
    bc.simulate(point, 60.0, turbulence=turb, seed=0, model=model)
    bc.simulate(point, 600.0, turbulence=turb, seed=0, model=model)

    t_pulse = median_time(lambda: bc.simulate(point, 60.0, pulse, model=model))
    t_calm = median_time(lambda: bc.simulate(point, 60.0, model=model))
    t_turb60 = median_time(lambda: bc.simulate(point, 60.0, turbulence=turb, seed=1, model=model))
    t_turb600 = median_time(lambda: bc.simulate(point, 600.0, turbulence=turb, seed=1, model=model), 3)
    bc.simulate(point, 60.0, pulse, model=model, compiled=True)  # compile once (cached on disk)
    bc.simulate(point, 60.0, turbulence=turb, seed=0, model=model, compiled=True)
    t_pulse_c = median_time(lambda: bc.simulate(point, 60.0, pulse, model=model, compiled=True))
    t_turb60_c = median_time(lambda: bc.simulate(point, 60.0, turbulence=turb, seed=1, model=model, compiled=True))
    seeds = list(range(32))
    bc.simulate_batch(point, 60.0, seeds=seeds[:16], turbulence=turb, model=model, progress=False)
    t_batch = median_time(lambda: bc.simulate_batch(point, 60.0, seeds=seeds, turbulence=turb, model=model,
                                                    progress=False), 3)  # fmt: skip
    t_full = median_time(lambda: bc.simulate(point, 60.0, pulse, model=model).y["P_kW"])
    t_rk45 = median_time(lambda: baseline_pulse(model, point, amplitude, "RK45"), 3)
    t_lsoda = median_time(lambda: baseline_pulse(model, point, amplitude, "LSODA"), 3)

    ours = bc.simulate(point, 60.0, pulse, model=model, rtol=1e-10, atol=1e-10).x
    base = baseline_pulse(model, point, amplitude, "RK45")
    print(f"60 s elevator pulse, CVODES (one call):   median {t_pulse * 1e3:8.2f} ms  ({60.0 / t_pulse:,.0f}x real time)")
    print(f"  same, with u and all 71 outputs at 6001 points evaluated: median {t_full * 1e3:8.2f} ms")
    print(f"60 s calm, no input:                      median {t_calm * 1e3:8.2f} ms")
    print(f"60 s turbulent (Dryden, Ts = {turb.sample_time} s):     median {t_turb60 * 1e3:8.2f} ms  "
          f"({t_turb60 / t_pulse:.1f}x the pulse run)")
    print(f"600 s turbulent:                          median {t_turb600 * 1e3:8.2f} ms  ({600.0 / t_turb600:,.0f}x real time)")
    print(f"Monte Carlo, 32 turbulent 60 s runs (simulate_batch, map on 2 threads): median {t_batch:.2f} s,"
          f" {t_batch / 32 * 1e3:.1f} ms per run")
    print(f"compiled DAE (compiled=True): 60 s pulse median {t_pulse_c * 1e3:.2f} ms, 60 s turbulent median"
          f" {t_turb60_c * 1e3:.2f} ms ({t_pulse / t_pulse_c:.2f}x and {t_turb60 / t_turb60_c:.2f}x faster than the VM)")
    print(f"baseline solve_ivp RK45 (default) + model.f from Python, 60 s pulse: median {t_rk45 * 1e3:8.1f} ms")
    print(f"baseline solve_ivp LSODA + model.f from Python, 60 s pulse:          median {t_lsoda * 1e3:8.1f} ms")
    print(f"ratio RK45 baseline / CVODES: {t_rk45 / t_pulse:.0f}x (compiled {t_rk45 / t_pulse_c:.0f}x);"
          f" LSODA baseline / CVODES: {t_lsoda / t_pulse:.0f}x;"
          f" max |state difference| to RK45 {np.abs(ours - base).max():.1e}")


if __name__ == "__main__":
    main()
