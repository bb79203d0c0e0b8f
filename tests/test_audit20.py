"""Audit of issue 20's fused signals (commit 17fb2e6): fused against lazily evaluated signals in the cases the
commit's own tests leave out, batches against single runs, and the memory the fused path holds."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import pytest

import beaver_cas as bc
from beaver_cas import engine
from beaver_cas import signals as sig
from beaver_cas.engine import Plan, RunOptions
from beaver_cas.model import BeaverModel, default_model

TURB = bc.Dryden(sigma=1.0)


@pytest.fixture(scope="module")
def cruise() -> bc.TrimPoint:
    return bc.trim(bc.WingsLevel(V=45.0, H=1828.8))


def _held(period: float) -> bc.Controller:
    """A discrete block sampled every ``period`` s (off the 0.01 s grid) writing the flap."""
    return bc.Controller("held", ["s"], ["theta"], ["df"], lambda x, u: 0.5 * x + 0.1 * u[0], lambda x, u: x, dt=period)


def _non_finite() -> bc.Controller:
    """A static block whose flap command becomes NaN once θ exceeds 0.1 rad."""
    return bc.Controller("bad", [], ["theta"], ["df"], None, lambda x, u: ca.if_else(u[0] > 0.1, ca.log(-1.0), 0.0))


CASES: dict[str, tuple[dict[str, Any], dict[str, Any] | None, float]] = {
    "ILS with ILS noise": ({"nav": bc.ILS(), "ils_noise": True, "turbulence": TURB}, None, 1.0),
    "VOR": ({"nav": bc.VOR(x=10000.0, y=2000.0, H=0.0, course=0.3), "turbulence": TURB}, None, 0.8),
    "xfix": ({"xfix": "beta", "turbulence": TURB}, {"de": sig.doublet(0.02, 0.3, 0.2)}, 0.8),
    "limits=False, leaves the domain": ({"limits": False}, {"de": sig.step(-1.5, 0.2)}, 3.0),
    "a block's NaN stops the run": ({"controllers": [_non_finite()]}, {"de": -0.05}, 3.0),
    "t_final = SLOTS_PER_CALL slots": ({"turbulence": TURB}, None, 1.0),
    "t_final one slot short of a chunk": ({"turbulence": TURB}, None, 0.99),
    "t_final = 1e-3": ({"turbulence": TURB}, None, 1e-3),
    "off-grid samples (output columns not consecutive)": (
        {"controllers": [_held(0.037)], "turbulence": TURB},
        None,
        1.0,
    ),
    "stops at different times": ({"turbulence": bc.Dryden(sigma=3.0), "stop_when": ("p", ">=", 0.01)}, None, 4.0),
}


@pytest.mark.parametrize("case", list(CASES))
def test_fused_signals_equal_lazy_ones_bit_for_bit(cruise: bc.TrimPoint, case: str) -> None:
    """Runs given out of order (each run's columns found by its place in the call) and several stop times."""
    options, inputs, t_final = CASES[case]
    plan = Plan.build(default_model(), cruise, t_final, [inputs] * 3, [1, 2, 3], RunOptions.of(**options))
    fused, lazy = plan.run([2, 0, 1], signals=True), plan.run([2, 0, 1])
    assert all(a._derived._values for a in fused) and not any(b._derived._values for b in lazy)
    for a, b in zip(fused, lazy):
        assert a.stopped == b.stopped and np.array_equal(a.t, b.t) and np.array_equal(a.x, b.x)
        for name in b.units():
            assert np.array_equal(a[name], b[name], equal_nan=True), name
        assert a.saturation == b.saturation
        assert a.to_frame().equals(b.to_frame())
    if case == "stops at different times":
        assert len({float(r.t[-1]) for r in fused}) == 3  # three different ends in one call
    if "leaves" in case or "NaN" in case:
        assert all(r.stopped for r in fused)


def test_a_batch_of_aircraft_and_input_sets_equals_its_single_runs(cruise: bc.TrimPoint) -> None:
    """Two aircraft trimmed from one condition, two input sets on different channels, an off-grid gust."""
    base = bc.Aircraft.beaver()
    heavy = bc.Aircraft(**{**base.to_dict(), "m": base.m * 1.1, "limits": base.limits})
    condition = bc.WingsLevel(V=45.0, H=1000.0)
    inputs = [{"de": sig.step(-0.02, 0.333)}, {"da": sig.doublet(0.03, 0.2, 0.3), "dr": sig.ramp(0.01, 0.1, 0.4)}]
    options: dict[str, Any] = {"turbulence": TURB, "wind": bc.Gust(2.0, 30.0, start=0.2345)}
    b = bc.simulate_batch(
        condition, 0.6, seeds=[3], inputs=inputs, aircraft=[base, heavy], chunk=1, progress=False, **options
    )
    models = [BeaverModel(base), BeaverModel(heavy)]
    points = [bc.trim(condition, model=m) for m in models]
    for k, row in b.runs.iterrows():
        a, i = int(row["aircraft"]), int(row["inputs"])
        single = bc.simulate(points[a], 0.6, inputs[i], seed=3, model=models[a], **options)
        assert set(single.units()) <= set(b.units)
        for name in single.units():
            assert np.array_equal(b[k][name], single[name], equal_nan=True), (k, name)


def test_a_kept_approach_holds_only_its_own_signals() -> None:
    from beaver_cas.approach import ils_approaches

    approaches = ils_approaches([1, 2, 3, 4], turbulence=TURB, t_final=2.0)
    kept = approaches[0]
    del approaches
    own = sum(v.nbytes for v in kept.run._derived._values.values())
    bases: dict[int, int] = {}
    for value in kept.run._derived._values.values():
        while value.base is not None:
            value = value.base
        bases[id(value)] = value.nbytes
    assert sum(bases.values()) <= 1.5 * own  # 4 approaches: about 6 × now (4 runs, padded to whole chunks)


_CHILD = textwrap.dedent(
    """
    import json, sys, warnings
    import psutil
    import beaver_cas as bc
    from beaver_cas import batch
    warnings.simplefilter("ignore")
    point, turb = bc.trim(bc.WingsLevel(V=45.0, H=1828.8)), bc.Dryden(sigma=1.0)
    bc.simulate_batch(point, 20.0, seeds=[0], turbulence=turb, progress=False)
    base = psutil.Process().memory_info().rss
    result = bc.simulate_batch(point, 20.0, seeds=range(48), turbulence=turb, progress=False)
    # this process's own peak (VmHWM): ru_maxrss would also hold the peak of the process that forked it
    peak = next(int(ln.split()[1]) * 1024 for ln in open("/proc/self/status") if ln.startswith("VmHWM:"))
    kept = 48 * result.t.size * (8 * len(result.units) + 1)
    print(json.dumps({"growth": peak - base, "estimate": batch.MEMORY_OVERHEAD * kept}))
    """
)


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="the peak RSS is read from /proc (Linux)")
def test_the_memory_estimate_of_a_batch_bounds_its_peak() -> None:
    """48 turbulent 20 s runs at the defaults in a fresh process (the bench's `memory_child`, smaller): the growth
    of the peak RSS over the RSS before the batch is at most the estimate the guard refuses batches by."""
    out = subprocess.run([sys.executable, "-c", _CHILD], capture_output=True, text=True, check=True, timeout=300)
    measured = json.loads(out.stdout.strip().splitlines()[-1])
    assert measured["growth"] <= measured["estimate"]  # 236 MB against 117 MB before the fix


def test_fused_share_boundary_is_the_documented_one(cruise: bc.TrimPoint) -> None:
    """dt = 2 max_step: exactly half the grid points are outputs (fused); dt slightly above max_step: fewer (lazy)."""
    for dt, fused in ((0.02, True), (0.0101, False)):
        plan = Plan.build(default_model(), cruise, 0.5, [None], [1], RunOptions.of(turbulence=TURB, dt=dt))
        share = np.count_nonzero(plan.out) / plan.T.size
        assert (share >= engine.FUSED_SHARE) == fused
        (run,) = plan.run([0], signals=True)
        assert bool(run._derived._values) == fused
        single = bc.simulate(cruise, 0.5, turbulence=TURB, dt=dt, seed=1)
        assert run.to_frame().equals(single.to_frame())


def test_the_cli_batch_summary_prints_each_cause_as_written(tmp_path: Path) -> None:
    """Runs from the default trim (H = 0) that sink below the ground stop with 'H = # m is outside [#, #] m ...'."""
    from click.testing import CliRunner

    from beaver_cas.batch.results import BatchResult
    from beaver_cas.cli import main

    store = tmp_path / "runs.zarr"
    args = ["batch", "--t-final", "2", "--dt", "0.1", "--runs", "6", "--turbulence", "1", "--store", str(store)]
    result = CliRunner().invoke(main, args, terminal_width=200)
    assert result.exit_code == 0, result.output
    causes = [c for c in BatchResult.open(store).summary()["cause"] if c]
    assert causes and any("[" in c for c in causes)  # the stop reasons hold an interval
    for cause in causes:
        assert cause in result.output
