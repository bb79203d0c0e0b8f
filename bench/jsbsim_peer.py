"""JSBSim as the side-by-side peer of the simulation and trim benchmarks: its Cessna 172 (c172p).

Run: ``python bench/jsbsim_peer.py`` (prints medians of 5 and real-time factors).  Optional: needs
``jsbsim`` (the ``bench`` extra, ``pip install -e '.[bench]'``, which ``make bench`` installs);
`available` says whether it is importable.  The condition is the one the benchmarks quote for
JSBSim: 100 kt true airspeed at 4000 ft, wings level, trimmed with ``do_simple_trim``, stepped
from Python with ``fdm.run()`` at dt = 1/120 s.  Turbulence is JSBSim's Tustin discretisation of the
MIL-F-8785C Dryden model (``atmosphere/turb-type`` = 4) at severity 4 (probability of exceedance
1e-3, "moderate", whose wind at 20 ft is 30 kt).  The FGFDMExec is built and trimmed outside the
timed part; only the run (or the trim) is timed.
"""

from __future__ import annotations

import importlib.util
import statistics
import time
from typing import Any

DT = 1.0 / 120.0
"""JSBSim's integration step [s]."""
SPEED_KT = 100.0
"""True airspeed of the trim [kt]."""
ALTITUDE_FT = 4000.0
"""Altitude of the trim [ft]."""
SEVERITY = 4
"""MIL-F-8785C probability-of-exceedance index of the turbulence (4: 1e-3, moderate)."""
W20_KT = 30.0
"""Wind at 20 ft of moderate turbulence [kt] (MIL-F-8785C); it sets the intensity below 2000 ft."""
SEED = 1
"""Seed of JSBSim's turbulence noise."""
_FPS_PER_KT = 1852.0 / 3600.0 / 0.3048
REPEAT = 5


def available() -> bool:
    """Whether the ``jsbsim`` package is installed."""
    return importlib.util.find_spec("jsbsim") is not None


def _fdm(trimmed: bool = True, turbulence: bool = False) -> Any:
    """A c172p at the benchmark condition, engine running; trimmed, and turbulent, if asked."""
    import jsbsim

    jsbsim.FGJSBBase().debug_lvl = 0  # no start-up banner
    fdm = jsbsim.FGFDMExec(None)
    fdm.load_model("c172p")
    fdm.set_dt(DT)
    fdm["ic/h-sl-ft"] = ALTITUDE_FT
    fdm["ic/vt-kts"] = SPEED_KT
    fdm["ic/gamma-deg"] = 0.0
    fdm["ic/psi-true-deg"] = 0.0
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm["fcs/mixture-cmd-norm"] = 1.0
    if trimmed:
        fdm["simulation/do_simple_trim"] = 1
    if turbulence:
        fdm["atmosphere/randomseed"] = SEED
        fdm["atmosphere/turb-type"] = 4
        fdm["atmosphere/turbulence/milspec/severity"] = SEVERITY
        fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = W20_KT * _FPS_PER_KT
    return fdm


def _fly(fdm: Any, t_final: float, record: bool = False) -> list[tuple[float, float]]:
    """Step ``fdm`` over ``t_final`` seconds; (airspeed [kt], alpha [deg]) after each step if ``record``."""
    trace: list[tuple[float, float]] = []
    for _ in range(round(t_final / DT)):
        if not fdm.run():
            raise RuntimeError(f"JSBSim stopped at t = {fdm.get_sim_time():.3f} s")
        if record:
            trace.append((fdm["velocities/vtrue-kts"], fdm["aero/alpha-deg"]))
    return trace


def run_seconds(t_final: float = 60.0, turbulence: bool = False) -> float:
    """Wall time [s] of one trimmed c172p run of ``t_final`` simulated seconds, calm or turbulent."""
    fdm = _fdm(turbulence=turbulence)
    start = time.perf_counter()
    _fly(fdm, t_final)
    return time.perf_counter() - start


def trim_seconds() -> float:
    """Wall time [s] of one ``do_simple_trim`` (full longitudinal trim) at the benchmark condition."""
    fdm = _fdm(trimmed=False)
    start = time.perf_counter()
    fdm["simulation/do_simple_trim"] = 1
    return time.perf_counter() - start


def spread(t_final: float = 60.0, turbulence: bool = False) -> tuple[float, float]:
    """Standard deviations of airspeed [kt] and alpha [deg] over a run: a check that turbulence acts."""
    speeds, alphas = zip(*_fly(_fdm(turbulence=turbulence), t_final, record=True))
    return statistics.pstdev(speeds), statistics.pstdev(alphas)


def _median(fn: Any) -> float:
    return statistics.median(fn() for _ in range(REPEAT))


def main() -> None:
    """Print medians of 5 of the trim and of 60 s runs, calm and turbulent, with real-time factors."""
    if not available():
        print("jsbsim is not installed: pip install -e '.[bench]'")
        return
    t_final = 60.0
    rows = [
        ("do_simple_trim", _median(trim_seconds), None),
        (f"{t_final:g} s calm", _median(lambda: run_seconds(t_final)), t_final),
        (
            f"{t_final:g} s turbulent (Tustin, severity {SEVERITY})",
            _median(lambda: run_seconds(t_final, True)),
            t_final,
        ),
    ]
    print(f"JSBSim c172p, {SPEED_KT:g} kt at {ALTITUDE_FT:g} ft, dt = 1/{round(1 / DT)} s, medians of {REPEAT}:")
    for what, seconds, simulated in rows:
        factor = f"{simulated / seconds:8,.0f}x real time" if simulated else ""
        print(f"  {what:<40} {seconds * 1e3:9.2f} ms  {factor}")
    for label, turbulent in (("calm", False), ("turbulent", True)):
        sd_v, sd_alpha = spread(t_final, turbulent)
        print(f"  {label:<9} std of airspeed {sd_v:6.3f} kt, of alpha {sd_alpha:6.3f} deg")


if __name__ == "__main__":
    main()
