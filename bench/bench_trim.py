"""Benchmark of trim: Newton on the graph against IPOPT on the same graph, side by side with JSBSim.

Run: ``python bench/bench_trim.py``. Measured in the same run, medians:

- a single wings-level trim (V 45 m/s, H 1828.8 m) by ``bc.trim`` (Newton first, the default)
  and by ``bc.trim(..., method='ipopt')``;
- the 500-point envelope sweep (V 35–55 m/s, H 0–3000 m, γ ±5°, ψ̇ 0…±6°/s) by ``bc.trim_sweep``
  (mapped Newton, IPOPT where Newton does not settle) and by IPOPT alone (``method='ipopt'``,
  point by point, cold), with the check that both succeed on the same conditions and agree;
- JSBSim's ``do_simple_trim`` of its Cessna 172 (c172p, 100 kt, 4000 ft; optional ``bench``
  extra), a full longitudinal trim of another aircraft, for scale.
"""

from __future__ import annotations

import itertools
import math
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import beaver_cas as bc

sys.path.insert(0, str(Path(__file__).parent))
import jsbsim_peer
from timing import median_time

DEG = math.pi / 180.0
SINGLE = bc.WingsLevel(45.0, 1828.8)
REPEAT_SINGLE = 2000
REPEAT_SWEEP = 7
TARGET_SINGLE = 0.15e-3
TARGET_SWEEP = 0.15


def envelope() -> list[bc.SteadyTurn]:
    grid = itertools.product(
        (35.0, 40.0, 45.0, 50.0, 55.0),
        (0.0, 1000.0, 2000.0, 3000.0),
        (-5.0, -2.5, 0.0, 2.5, 5.0),
        (-6.0, -3.0, 0.0, 3.0, 6.0),
    )
    return [bc.SteadyTurn(V, H, turn_rate=r * DEG, gamma=g * DEG) for V, H, g, r in grid]


def ipopt_alone(conditions: list[bc.SteadyTurn], model: bc.BeaverModel) -> list[bc.TrimPoint | None]:
    out: list[bc.TrimPoint | None] = []
    for cond in conditions:
        try:
            out.append(bc.trim(cond, model, method="ipopt"))
        except bc.TrimError:
            out.append(None)
    return out


def main() -> None:
    warnings.simplefilter("ignore", bc.ValidityWarning)
    model = bc.default_model()
    conditions = envelope()
    bc.trim(SINGLE, model)
    bc.trim(SINGLE, model, method="ipopt")
    bc.trim_sweep(conditions, model, progress=False)  # build the problems and mapped calls once

    t_newton = median_time(lambda: bc.trim(SINGLE, model), REPEAT_SINGLE)
    t_ipopt = median_time(lambda: bc.trim(SINGLE, model, method="ipopt"), REPEAT_SINGLE // 10)
    point = bc.trim(SINGLE, model)
    print(f"single wings-level trim {SINGLE}")
    print(
        f"  Newton (default): median {t_newton * 1e3:.3f} ms, residual {point.residual:.1e}  "
        f"[target <= {TARGET_SINGLE * 1e3:.2f} ms: {'met' if t_newton <= TARGET_SINGLE else 'NOT met'}]"
    )
    print(f"  IPOPT alone:      median {t_ipopt * 1e3:.3f} ms   ratio IPOPT / Newton {t_ipopt / t_newton:.1f}x")

    t_sweep = median_time(lambda: bc.trim_sweep(conditions, model, progress=False), REPEAT_SWEEP)
    table = bc.trim_sweep(conditions, model, progress=False)
    start = time.perf_counter()
    alone = ipopt_alone(conditions, model)
    t_alone = time.perf_counter() - start
    ok = table["success"].to_numpy()
    same = bool(np.array_equal(ok, [p is not None for p in alone]))
    cols = ["alpha", "beta", "de", "da", "dr", "pz"]
    ipopt_w = np.array([[p.x[1], p.x[2], *p.u[:3], p.u[5]] for p in alone if p is not None])
    worst = float(np.max(np.abs(table.loc[ok, cols].to_numpy() - ipopt_w))) if ok.any() else math.nan
    status = table.loc[ok, "iterations"].eq(0).sum()
    print(f"sweep of {len(conditions)} (V 35-55 m/s, H 0-3000 m, gamma +-5 deg, turn rate 0..+-6 deg/s)")
    print(
        f"  trim_sweep (mapped Newton, IPOPT fallback): median {t_sweep * 1e3:.1f} ms, {int(ok.sum())} converged,"
        f" {int((~ok).sum())} refused, {status} by Newton alone  "
        f"[target <= {TARGET_SWEEP:.2f} s: {'met' if t_sweep <= TARGET_SWEEP else 'NOT met'}]"
    )
    print(f"  IPOPT alone, point by point: {t_alone * 1e3:.0f} ms   ratio IPOPT / sweep {t_alone / t_sweep:.1f}x")
    print(f"  same success set as IPOPT alone: {same}; largest difference of the unknowns {worst:.1e}")
    for message, count in table.loc[~ok, "message"].str.extract(r"(active bounds: .*)")[0].value_counts().items():
        print(f"  refused: {count} x {message}")

    if not jsbsim_peer.available():
        print("JSBSim: not installed (pip install -e '.[bench]'); no side-by-side figures")
        return
    t_jsb = statistics.median(jsbsim_peer.trim_seconds() for _ in range(9))
    print(
        f"JSBSim do_simple_trim (c172p, {jsbsim_peer.SPEED_KT:g} kt, {jsbsim_peer.ALTITUDE_FT:g} ft): median "
        f"{t_jsb * 1e3:.2f} ms"
    )
    print(f"  ratio beaver_cas Newton / JSBSim {t_newton / t_jsb:.3f}; IPOPT / JSBSim {t_ipopt / t_jsb:.2f}")


if __name__ == "__main__":
    main()
