"""Minimum-time 90° heading change of the Beaver at constant altitude, replayed by CVODES.

Run: ``python examples/optimal_turn.py [out.png]``.
"""

from __future__ import annotations

import math
import sys

import beaver_cas as bc
from beaver_cas import optimize

DEG = math.pi / 180.0

point = bc.trim(bc.WingsLevel(V=45.0, H=1828.8))
for method in optimize.TRANSCRIPTIONS:
    traj = optimize.heading_change(point, 90 * DEG, 45 * DEG, method=method)
    print(
        f"{method:18s} {traj.t_final:.3f} s  cost {traj.cost:.4f}  {traj.iterations} iterations  "
        f"{traj.solve_time:.2f} s solve"
    )
coordinated = 90 * DEG / (9.80665 * math.tan(45 * DEG) / 45.0)
run = traj.replay()
print(f"steady coordinated turn at 45 deg bank: {coordinated:.3f} s")
print(
    f"replay: heading change {math.degrees(run['psi'][-1] - point.x[6]):.3f} deg, "
    f"altitude {run['H'].min() - point.x[11]:+.2f} ... {run['H'].max() - point.x[11]:+.2f} m"
)
if len(sys.argv) > 1:
    traj.plot(sys.argv[1], signals=["nz"])
