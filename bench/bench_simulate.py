"""Benchmark of simulation: calm, turbulent and closed-loop runs, side by side with JSBSim.

Run: ``python bench/bench_simulate.py`` (``make bench`` installs the optional JSBSim peer).
Everything is measured in the same run on this machine and reported as medians:

- a 60 s elevator-pulse run (calm) and a 60 s run in Dryden turbulence σ = 1 m/s with the fast
  default (RK4 as generated C), their ratio (target ≤ 2) and the turbulent run's time (target ≤ 6 ms);
- the fast default's error against ``method='cvodes'`` at rtol = atol = 1e-10 over the 60 s
  turbulent run (targets ≤ 1e-6 m/s in V, ≤ 1e-4 m in H);
- a 300 s closed loop (pitch attitude hold, roll attitude hold, turn coordinator, altitude hold;
  FDC's actuator-and-cable models; FDC's 0.4 s altitude-sensor delay; turbulence), target ≤ 60 ms;
- JSBSim's c172p, calm and turbulent (Milspec severity 4), 60 s, in the same window, and the ratios;
- the baseline: ``scipy.integrate.solve_ivp`` (RK45, rtol = atol = 1e-8) calling ``model.f`` on
  the calm pulse run.
"""

from __future__ import annotations

import math
import statistics
import sys
from pathlib import Path

import control
import numpy as np
from scipy.integrate import solve_ivp

import beaver_cas as bc
from beaver_cas import actuators, sensors, signals

sys.path.insert(0, str(Path(__file__).parent))
import jsbsim_peer
from timing import median_time

REPEAT = 9


def baseline_pulse(model: bc.BeaverModel, point: bc.TrimPoint, amplitude: float) -> np.ndarray:
    """solve_ivp piece by piece between the pulse's breakpoints, output every 0.01 s."""
    x, out = point.x.copy(), [point.x[None, :]]
    for lo, hi, level in ((0.0, 1.0, 0.0), (1.0, 2.0, amplitude), (2.0, 60.0, 0.0)):
        u = point.u.copy()
        u[0] += level
        t_eval = np.linspace(lo, hi, int(round((hi - lo) / 0.01)) + 1)[1:]
        sol = solve_ivp(
            lambda t, z, u=u: np.asarray(model.f(z, u)).ravel(), (lo, hi), x, rtol=1e-8, atol=1e-8, t_eval=t_eval
        )
        out.append(sol.y.T)
        x = sol.y[:, -1]
    return np.vstack(out)


def autopilot_blocks() -> list:  # type: ignore[type-arg]
    """PAH, RAH, turn coordinator and ALH with FDC's gains at 45 m/s, FDC's actuators, the H sensor delay."""
    k_theta, k_q, k_i = -0.5, -0.125, 0.5
    pah = control.ss(
        [[0.0]],
        [[k_i * k_theta, -k_i * k_theta, 0.0]],
        [[1.0]],
        [[k_theta, -k_theta, -k_q]],
        inputs=["theta_ref", "theta", "q"],
        outputs=["de_cmd"],
        name="pah",
    )
    rah = control.ss(
        [[0.0]], [[0.25 * 0.55, 0.0]], [[1.0]], [[0.55, 0.165]], inputs=["phi", "r"], outputs=["da_cmd"], name="rah"
    )
    k_r, d_rr, g_over_V = -4.0, -0.185, 9.80665 / 45.0
    coordinator = control.ss(
        [], [], [], [[k_r * g_over_V, d_rr - k_r]], inputs=["phi", "r"], outputs=["dr_cmd"], name="turn_coordinator"
    )
    k_H = math.radians(-0.125)
    alh = control.ss([], [], [], [[-k_H / k_theta]], inputs=["H_meas"], outputs=["theta_ref"], name="alh")
    return [pah, rah, coordinator, alh, *actuators.fdc(45), *sensors.fdc(["H"])]


def main() -> None:
    model = bc.default_model()
    point = bc.trim(bc.WingsLevel(45.0, 1828.8), model)
    pulse = {"de": signals.pulse(math.radians(-2.0), 1.0, 1.0)}
    turb = bc.Dryden(sigma=1.0)
    blocks = autopilot_blocks()
    calm = lambda: bc.simulate(point, 60.0, pulse, model=model)  # noqa: E731
    rough = lambda: bc.simulate(point, 60.0, turbulence=turb, seed=3, model=model)  # noqa: E731
    loop = lambda: bc.simulate(point, 300.0, controllers=blocks, turbulence=turb, seed=3, model=model)  # noqa: E731
    for fn in (calm, rough, loop):
        fn()  # build and compile once
    reference = bc.simulate(point, 60.0, turbulence=turb, seed=3, model=model, method="cvodes", rtol=1e-10, atol=1e-10)
    fast = rough()
    err_V = float(np.max(np.abs(fast.x[:, 0] - reference.x[:, 0])))
    err_H = float(np.max(np.abs(fast.x[:, 11] - reference.x[:, 11])))
    t_calm, t_rough, t_loop = (median_time(fn, REPEAT) for fn in (calm, rough, loop))
    t_base = median_time(lambda: baseline_pulse(model, point, math.radians(-2.0)), 3)
    print(f"60 s elevator pulse, calm        : {t_calm * 1e3:7.2f} ms  ({60.0 / t_calm:,.0f}x real time)")
    print(
        f"60 s Dryden sigma = 1 m/s        : {t_rough * 1e3:7.2f} ms  ({60.0 / t_rough:,.0f}x real time; "
        f"target <= 6 ms)"
    )
    print(f"  ratio turbulent / calm         : {t_rough / t_calm:7.2f}     (target <= 2)")
    print(f"  error vs CVODES 1e-10          : V {err_V:.1e} m/s (<= 1e-6), H {err_H:.1e} m (<= 1e-4)")
    print(
        f"300 s closed loop, 4 controllers, FDC actuators, H delay, turbulence: {t_loop * 1e3:7.2f} ms "
        "(target <= 60 ms)"
    )
    print(f"baseline solve_ivp RK45 on the calm pulse: {t_base * 1e3:7.1f} ms -> {t_base / t_calm:.0f}x")
    if not jsbsim_peer.available():
        print("JSBSim not installed (pip install '.[bench]'): side-by-side skipped")
        return
    j_calm = statistics.median(jsbsim_peer.run_seconds(60.0, turbulence=False) for _ in range(5))
    j_rough = statistics.median(jsbsim_peer.run_seconds(60.0, turbulence=True) for _ in range(5))
    print(
        f"JSBSim c172p 60 s calm           : {j_calm * 1e3:7.1f} ms ({60.0 / j_calm:,.0f}x real time); "
        f"beaver_cas / JSBSim = {t_calm / j_calm:.3f}"
    )
    print(
        f"JSBSim c172p 60 s turbulent      : {j_rough * 1e3:7.1f} ms ({60.0 / j_rough:,.0f}x real time); "
        f"beaver_cas / JSBSim = {t_rough / j_rough:.3f}"
    )


if __name__ == "__main__":
    main()
