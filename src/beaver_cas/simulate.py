"""Closed-loop simulation of the nonlinear model: controllers, actuators, sensors, limits, environment.

The horizon is a grid of slots: the output times every ``dt``, at most ``max_step`` apart, with
every input-signal breakpoint, noise sample and discrete-block sample instant inserted. On a slot
the discrete blocks due at its start are updated (in wiring order), then the continuous state —
aircraft, turbulence and ILS-noise filters, continuous blocks — is integrated over the slot with
the exogenous signals in their exact local form c0 + c1 t + Σ a sin(ω t + φ) and the noise held.

Two methods share that graph (`beaver_cas.closedloop.Loop`):

- ``'rk4'`` (default): one classic RK4 step per slot, the whole horizon in one call — slots in
  chunks of `CHUNK`, generated C when a compiler is available (built once per configuration and
  cached on disk), CasADi's VM otherwise. Over a 60 s turbulent run it agrees with CVODES at
  rtol = atol = 1e-10 to about 1e-8 m/s in V and 1e-7 m in H (``bench/bench_simulate.py``).
- ``'cvodes'``: CVODES (Adams, functional iteration) over every slot, a fresh start per slot,
  at ``rtol``/``atol``: the accurate reference.

Every control is held within the aircraft file's limits unless ``limits=False``;
`SimResult.saturation` says for how long each limit was active. A run that leaves the model's
domain stops there with the reason and keeps its data up to that point. Loops are built once per
configuration and shared; runs may be made from several threads at once.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
import os
import sys
import tempfile
import threading
from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np
import pandas as pd
from scipy.linalg import cholesky, solve_continuous_lyapunov

from ._build import find_compiler, load_external
from ._checks import require_finite, require_range, require_seed
from ._fastcall import FastFunction
from .blocks import as_controllers
from .closedloop import Loop, LoopConfig, noise_filters
from .environment import Environment
from .model import BeaverModel, domain_violation, xfix_vector
from .nav import Navaid, ils_noise_model, navaids
from .signals import Piecewise, Signal
from .trimpoint import TrimPoint, operating_point, resolve_model
from .variables import DISPLAY_DEGREES, DISPLAY_DEGREES_PER_S, INPUTS, N_X, U, X
from .wind import Dryden, Gust, Wind

MAX_INTERVALS = 2_000_000
"""Largest number of grid slots in one run."""
CHUNK = 100
"""Slots per compiled call of the RK4 method (the horizon is a sequence of such chunks)."""
EVALUATE_CHUNK = 1000
"""Grid points per call when a result's inputs and outputs are evaluated."""
MIN_T_FINAL = 1e-6
"""Shortest run [s]."""
GROUND_TOLERANCE = 1e-9
"""Round-off below H = 0 [m] that a run starting on the ground (a trim at H = 0) may show without stopping."""
METHODS = ("rk4", "cvodes")
"""Integration methods of `simulate`."""


def _constant(value: float) -> Signal:
    return Piecewise((-math.inf,), (value,), (0.0,))


# -- the simulator of one configuration ------------------------------------------------------------
class _Simulator:
    """A `Loop` and its integration Functions (built on first use, shared by threads)."""

    def __init__(self, model: BeaverModel, cfg: LoopConfig, compiled: bool) -> None:
        self.loop = Loop(model, cfg)
        self.compiled = compiled
        self._lock = threading.RLock()
        self._functions: dict[tuple[Any, ...], Any] = {}

    def _cached(self, key: tuple[Any, ...], build):  # type: ignore[no-untyped-def]
        with self._lock:
            if key not in self._functions:
                self._functions[key] = build()
            return self._functions[key]

    def chunk(self) -> ca.Function:
        """CHUNK RK4 slots, as generated C when ``compiled``."""

        def build() -> ca.Function:
            fn = _broadcast(self.loop.rk4_slot().mapaccum("chunk", CHUNK), "chunk", CHUNK)
            if not self.compiled:
                return fn
            return load_external(["chunk"], [fn], "beaver_loop")[0]["chunk"]

        return self._cached(("chunk",), build)

    def runner(self, method: str, n_slots: int, runs: int, rtol: float, atol: float) -> FastFunction:
        """(zd0 (nzd, runs), W (nw, slots·runs), P (np, runs)) → the state after every slot."""

        def build() -> FastFunction:
            if method == "rk4":
                M = math.ceil(n_slots / CHUNK)
                steps, count = self.chunk(), M
            else:
                steps = self._cached(("cvodes", rtol, atol), lambda: self.loop.cvodes_slot(rtol, atol))
                count = n_slots
            run = _broadcast(steps.mapaccum("run", count), "run", count) if count > 1 else steps
            return FastFunction(run.map(runs, "thread", 2) if runs > 1 else run)

        return self._cached(("run", method, n_slots, runs, rtol, atol), build)

    def evaluate(self, key: str, z: np.ndarray, d_prev: np.ndarray, W: np.ndarray, p: np.ndarray) -> np.ndarray:
        """One group of the loop's signals at n grid points, in calls of `EVALUATE_CHUNK` points."""
        fn = self._cached(("signal", key), lambda: FastFunction(_broadcast(self.loop.signal[key].map(EVALUATE_CHUNK),
                                                                           key, EVALUATE_CHUNK)))  # fmt: skip
        n = z.shape[1]
        if n == 0:
            return np.zeros((self.loop.signal[key].size1_out(0), 0))
        parts = []
        for start in range(0, n, EVALUATE_CHUNK):
            idx = np.minimum(np.arange(start, start + EVALUATE_CHUNK), n - 1)
            parts.append(fn(z[:, idx], d_prev[:, idx], W[:, idx], p)[0])
        return np.hstack(parts)[:, :n]


def _broadcast(fn: ca.Function, name: str, count: int) -> ca.Function:
    """``fn`` (a map or mapaccum over ``count`` steps) with its last input, the run parameters p,
    given once instead of once per step."""
    args = [ca.MX.sym(f"a{i}", fn.sparsity_in(i)) for i in range(fn.n_in() - 1)]
    p = ca.MX.sym("p", fn.size1_in(fn.n_in() - 1), fn.size2_in(fn.n_in() - 1) // count)
    out = fn(*args, p)
    return ca.Function(name, [*args, p], out if isinstance(out, (list, tuple)) else [out])


def _simulator(model: BeaverModel, cfg: LoopConfig, compiled: bool) -> _Simulator:
    return model.cached(("simulator", cfg.key(), compiled), lambda: _Simulator(model, cfg, compiled))


# -- results --------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False)
class SimResult:
    """A simulation run.

    Attributes
    ----------
    t : numpy.ndarray
        Output times (N,) [s].
    x : numpy.ndarray
        Aircraft states (N, 12), SI units and radians.
    stopped : str or None
        Why the run ended before ``t_final`` (it left the model's domain, or the integrator
        failed); None for a complete run.
    u : numpy.ndarray
        Inputs the model saw (N, 12): limited controls, wind and turbulence (evaluated on first use).
    y : dict[str, numpy.ndarray]
        Every model output by name, (N,) each.
    nav : dict[str, numpy.ndarray]
        Signals of the navaids given to `simulate` (with ILS noise when it was on).
    signals : dict[str, numpy.ndarray]
        Every block output label (controller commands, actuator positions, measured signals) and
        every exogenous input signal, by name.
    states : dict[str, numpy.ndarray]
        Environment and block states by name (``turbulence_0``, ``<block>_<state>``); a discrete
        block's state is the one its output holds at each time (before that instant's update).
    saturation : dict[str, float]
        Per control input, the time [s] its command lay outside the aircraft's limits (the
        limit was active); all zeros with ``limits=False``.
    """

    t: np.ndarray
    x: np.ndarray
    stopped: str | None
    _derived: _Derived = dataclasses.field(repr=False)

    @property
    def u(self) -> np.ndarray:
        return self._derived.value("u").T

    @property
    def y(self) -> dict[str, np.ndarray]:
        return self._derived.named("y", self._derived.loop.model.output_names)

    @property
    def nav(self) -> dict[str, np.ndarray]:
        return self._derived.named("nav", self._derived.loop.nav_names)

    @property
    def signals(self) -> dict[str, np.ndarray]:
        d = self._derived
        return {**d.named("labels", d.loop.labels), **d.named("exo", d.loop.cfg.channels)}

    @property
    def states(self) -> dict[str, np.ndarray]:
        d = self._derived
        continuous = {n: d.z[N_X + i] for i, n in enumerate(d.loop.state_names()[N_X:])}
        d_prev = d.d_prev
        return {**continuous, **{n: d_prev[i] for n, i in d.loop.discrete_state_index().items()}}

    @property
    def saturation(self) -> dict[str, float]:
        return self._derived.saturation(self.t)

    def __getitem__(self, name: str) -> np.ndarray:
        """A state, input, output, nav signal, label or block state by name."""
        model = self._derived.loop.model
        if name in model.state_names:
            return self.x[:, model.state_names.index(name)]
        if name in model.input_names:
            return self.u[:, model.input_names.index(name)]
        for group in (self.y, self.nav, self.signals, self.states):
            if name in group:
                return group[name]
        raise KeyError(f"{name!r} is not a state, input, output, nav signal, label or block state of this run")

    def units(self) -> dict[str, str]:
        """Unit of every column of `to_frame` ('' where a block did not declare one)."""
        d = self._derived
        model = d.loop.model
        out = {n: model.signal(n).unit for n in (*model.state_names, *model.input_names, *model.output_names)}
        for item in d.loop.cfg.navs:
            out.update(item.units)
        block_units = {k: v for b in d.loop.cfg.blocks for k, v in b.units.items()}
        for name in self.signals:
            out[name] = block_units.get(name, model.signal(name).unit if name in model.input_names else "")
        out.update(dict.fromkeys(self.states, ""))
        return out

    def to_frame(self, units: bool = True) -> pd.DataFrame:
        """Time histories as a DataFrame indexed by time; columns ``'V [m/s]'`` (or ``'V'``)."""
        unit = self.units()
        data = {(f"{n} [{u}]" if units and u else n): self[n] for n, u in unit.items()}
        frame = pd.DataFrame(data, index=pd.Index(self.t, name="t [s]" if units else "t"))
        frame.attrs["units"] = unit
        return frame

    def plot(self, path: str | None = None, inputs: Sequence[str] = ("de", "da", "dr", "pz"),  # type: ignore[no-untyped-def]
             signals: Sequence[str] = ()):  # fmt: skip
        """FDC RESULTS-style panels (V, α, β, p, q, r, ψ, θ, φ, H, the inputs, then ``signals``).

        Angles in degrees. Saves a PNG when ``path`` is given; returns the matplotlib Figure.
        """
        import matplotlib

        if path is not None:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        names = ["V", "alpha", "beta", "p", "q", "r", "psi", "theta", "phi", "H", *inputs, *signals]
        unit_of = self.units()
        cols = 4
        rows = math.ceil(len(names) / cols)
        fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.4 * rows), sharex=True, squeeze=False)
        for ax, name in zip(axes.flat, names):
            values, unit = self[name], unit_of.get(name, "")
            if name in DISPLAY_DEGREES or unit == "rad":
                values, unit = np.degrees(values), "deg"
            elif name in DISPLAY_DEGREES_PER_S or unit == "rad/s":
                values, unit = np.degrees(values), "deg/s"
            ax.plot(self.t, values, lw=1.2)
            ax.set_title(f"{name} [{unit}]" if unit else name, fontsize=10)
            ax.grid(True, alpha=0.3)
        for ax in axes.flat[len(names) :]:
            ax.set_visible(False)
        for ax in axes[-1]:
            ax.set_xlabel("t [s]")
        if self.stopped:
            fig.suptitle(f"stopped early: {self.stopped}", color="red")
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=110)
        return fig


class _Derived:
    """Everything of a run beyond t and x, each group evaluated in mapped calls on first use."""

    def __init__(self, sim: _Simulator, z: np.ndarray, d_prev: np.ndarray, W: np.ndarray, p: np.ndarray) -> None:
        self.sim, self.loop = sim, sim.loop
        self.z, self.d_prev, self._args = z, d_prev, (z, d_prev, W, p)
        self._values: dict[str, np.ndarray] = {}
        self._lock = threading.Lock()

    def value(self, key: str) -> np.ndarray:
        """The group ``key`` of `beaver_cas.closedloop.SIGNALS` at every point, evaluated once on first use."""
        with self._lock:
            if key not in self._values:
                self._values[key] = self.sim.evaluate(key, *self._args)
            return self._values[key]

    def named(self, key: str, names: Sequence[str]) -> dict[str, np.ndarray]:
        values = self.value(key)
        return {name: values[i] for i, name in enumerate(names)}

    def saturation(self, t: np.ndarray) -> dict[str, float]:
        model = self.loop.model
        cmd = self.value("cmd")
        h = np.diff(t)
        out = {}
        for i, (name, (lo, hi)) in enumerate(model.aircraft.limits.input_bounds().items()):
            active = (cmd[i, :-1] < lo) | (cmd[i, :-1] > hi) if self.loop.cfg.limits else np.zeros(h.size, bool)
            out[name] = float(np.sum(h[active]))
        return out


# -- planning a run -------------------------------------------------------------------------------
def _signal(name: str, value: Signal | float) -> Signal:
    if isinstance(value, Signal):
        return value
    if isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, (bool, np.bool_)):
        return _constant(require_finite(f"inputs[{name!r}]", float(value)))
    raise TypeError(f"inputs[{name!r}] = {value!r} is not a signal (see beaver_cas.signals) or a number; "
                    "for feedback, give a controller")  # fmt: skip


def _grid(t_final: float, dt: float, max_step: float, events: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Slot boundaries (the output times, at most ``max_step`` apart, with ``events``) and the output mask."""
    h = dt / math.ceil(dt / max_step * (1 - 1e-12))
    n_base = int(math.floor(t_final / h * (1 + 1e-12)))
    if n_base + events.size > MAX_INTERVALS:
        raise ValueError(f"t_final = {t_final!r} s needs {n_base + events.size} integration slots (dt = {dt!r} s, "
                         f"max_step = {max_step!r} s), more than {MAX_INTERVALS}; shorten the run or enlarge the steps")  # fmt: skip
    base = np.arange(n_base + 1) * h
    T = np.unique(np.concatenate([base, [t_final], events]))
    tol = 1e-9 * max(1.0, t_final)
    T = T[np.r_[True, np.diff(T) > tol]]
    T[-1] = t_final
    ratio = T / dt
    out = (np.abs(ratio - np.round(ratio)) < 1e-7) | np.isin(np.round(T / tol), np.round(events / tol))
    out[-1] = True
    return T, out


@dataclasses.dataclass
class _Plan:
    """A set of runs of one configuration on one grid."""

    sim: _Simulator
    T: np.ndarray
    out: np.ndarray
    W: list[np.ndarray]  # per run (nw, slots + 1); the last column is the end point
    p: np.ndarray  # (runs, np)
    zd0: np.ndarray  # (runs, nzd)
    method: str
    rtol: float
    atol: float


def _multiple(t: np.ndarray, period: float) -> np.ndarray:
    r = t / period
    return (np.abs(r - np.round(r)) < 1e-7).astype(float)


def _coefficients(T: np.ndarray, sig: Signal, n_sines: int) -> np.ndarray:
    """(2 + 3 n_sines, len(T)): the local form of ``sig`` on the slot that starts at each T."""
    tol = 1e-9 * max(1.0, T[-1])
    starts = np.array(sorted({-math.inf, *[b for b in sig.breakpoints() if b <= T[-1] + tol]}))
    pieces = [sig.piece(float(s) if math.isfinite(s) else float(T[0]) - 1.0) for s in starts]
    which = np.searchsorted(starts, T + tol, side="right") - 1
    table = np.zeros((len(pieces), 2 + 3 * n_sines))
    for i, pc in enumerate(pieces):
        table[i, :2] = pc.c0, pc.c1
        for j, sine in enumerate(pc.sines):
            table[i, 2 + 3 * j : 5 + 3 * j] = sine
    return table[which].T


def _stationary(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Cholesky factor of the stationary covariance of ẋ = A x + B w (unit-PSD white noise w)."""
    P = solve_continuous_lyapunov(A, -B @ B.T)
    return cholesky(P + 1e-12 * np.eye(P.shape[0]), lower=True)


@functools.lru_cache(maxsize=64)
def _turbulence_factor(turbulence: Dryden, V: float) -> np.ndarray:
    fs = turbulence.filter_system(V)
    return _stationary(fs.A, fs.B)


@functools.lru_cache(maxsize=4)
def _noise_factors(kind: str | None) -> list[np.ndarray]:
    return [_stationary(np.asarray(f.A), np.asarray(f.B)) for f in (noise_filters(kind) if kind else ())]


def _plan(
    model: BeaverModel, point: Any, t_final: float, inputs_list: Sequence[Mapping[str, Any] | None],
    seeds: Sequence[int | None], *, dt: float, max_step: float, wind: Any, turbulence: Any, xfix: Any,
    controllers: Any, nav: Any, ils_noise: bool | str, limits: bool, method: str, rtol: float, atol: float,
    compiled: bool | None,
) -> _Plan:  # fmt: skip
    t_final, dt, max_step = (require_finite(n, v, positive=True) for n, v in
                             (("t_final", t_final), ("dt", dt), ("max_step", max_step)))  # fmt: skip
    require_range("t_final", t_final, MIN_T_FINAL, math.inf, "s")
    for name, tol in (("rtol", rtol), ("atol", atol)):
        tol = require_finite(name, tol, positive=True)
        if tol > 1e-3:
            raise ValueError(f"{name} = {tol!r} is outside the valid range (0, 1e-3]")
    if method not in METHODS:
        raise ValueError(f"method = {method!r}; valid: {', '.join(METHODS)}")
    if not isinstance(limits, bool):
        raise TypeError(f"limits = {limits!r} must be True or False")
    noise_kind = ils_noise_model(ils_noise)
    if compiled is None:
        compiled = method == "rk4" and find_compiler() is not None
    x0, u0 = operating_point(point, model)
    env = Environment.of(wind, turbulence)
    blocks = as_controllers(controllers)
    signals_list = []
    for inputs in inputs_list:
        if inputs is not None and not isinstance(inputs, Mapping):
            raise TypeError(f"inputs = {inputs!r} must be a mapping of signal name -> Signal or number")
        signals_list.append({str(k): _signal(str(k), v) for k, v in (inputs or {}).items()})
    read = {lab for b in blocks for lab in b.inputs}
    written = {lab: b.name for b in blocks for lab in b.outputs}
    navs = navaids(nav)
    physical = (*model.state_names, *model.output_names, *(n for item in navs for n in item.output_names))
    channels = sorted({k for s in signals_list for k in s})
    for ch in channels:
        if ch in written:
            raise ValueError(f"inputs: {ch!r} is an output of controller {written[ch]!r}; give the signal its own name "
                             f"(e.g. {ch + '_ref'!r}) and add it in a controller")  # fmt: skip
        if ch in model.input_names:
            continue
        if ch in physical:
            raise ValueError(f"inputs: {ch!r} names a state, model output or nav signal, which controllers read from "
                             f"the aircraft; name the reference signal differently (e.g. {ch + '_ref'!r})")  # fmt: skip
        if ch not in read:
            raise ValueError(f"inputs: {ch!r} is neither a model input ({', '.join(model.input_names)}) nor an input "
                             f"label of a controller ({', '.join(sorted(read)) or 'none given'})")  # fmt: skip
    n_sines = max((len(s.piece(float(b)).sines) for sigs in signals_list for s in sigs.values()
                   for b in (0.0, *s.breakpoints(), t_final) if math.isfinite(b)), default=0)  # fmt: skip
    cfg = LoopConfig(tuple(xfix_vector(xfix)), env, blocks, navs, noise_kind, limits, tuple(channels), n_sines)
    sim = _simulator(model, cfg, bool(compiled))
    loop = sim.loop
    # events: breakpoints, noise samples, discrete samples, gust starts
    periods = [s.sample_time for s in loop.noise_sources] + list(loop.rates)
    n_events = sum(int(t_final / period) for period in periods)
    if n_events > MAX_INTERVALS:
        raise ValueError(f"t_final = {t_final!r} s needs {n_events} noise and controller samples, more than "
                         f"{MAX_INTERVALS}; shorten the run")  # fmt: skip
    events = [np.arange(1, int(math.ceil(t_final / period))) * period for period in periods]
    events.append(np.array([b for sigs in signals_list for s in sigs.values() for b in s.breakpoints()
                            if 0.0 < b < t_final]))  # fmt: skip
    events.append(np.array([w.start for w in env.winds if isinstance(w, Gust) and 0.0 < w.start < t_final]))
    T, out = _grid(t_final, dt, max_step, np.concatenate(events) if events else np.zeros(0))
    n = T.size
    p = loop.run_parameters(x0, u0)
    V0 = float(x0[X.index("V")])
    W_list, zd0 = [], []
    fixed = np.vstack([T, np.r_[np.diff(T), 0.0], *[_multiple(T, r) for r in loop.rates]])
    for sigs, seed in zip(signals_list, seeds):
        rng = np.random.default_rng(seed)
        z_env: list[np.ndarray] = []
        if env.turbulence is not None:
            factor = _turbulence_factor(env.turbulence, V0)
            z_env.append(factor @ rng.standard_normal(factor.shape[0]))
        z_env += [factor @ rng.standard_normal(factor.shape[0]) for factor in _noise_factors(loop.cfg.ils_noise)]
        noise_rows = []
        for src in loop.noise_sources:
            count = int(math.floor(t_final / src.sample_time + 1e-9)) + 1
            samples = rng.standard_normal((count, src.count)) / math.sqrt(src.sample_time)
            index = np.minimum(np.floor(T / src.sample_time + 1e-9).astype(int), count - 1)
            noise_rows.append(samples[index].T)
        coef = [_coefficients(T, sigs[ch], n_sines) if ch in sigs else np.zeros((loop.n_coef, n)) for ch in channels]
        W_list.append(np.vstack([fixed, *noise_rows, *coef]))
        zd0.append(np.r_[x0, *z_env, loop.initial_blocks(), loop.initial_discrete()])
    return _Plan(sim, T, out, W_list, np.tile(p, (len(W_list), 1)), np.array(zd0), method, rtol, atol)


def _run(plan: _Plan, runs: Sequence[int], model: BeaverModel) -> list[SimResult]:
    """Integrate ``runs`` of the plan side by side and cut each where it left the model's domain."""
    loop = plan.sim.loop
    n_slots = plan.T.size - 1
    if plan.method == "rk4":
        width = math.ceil(n_slots / CHUNK) * CHUNK
        pad = lambda W: np.hstack([W[:, :n_slots], np.repeat(W[:, -1:], width - n_slots, axis=1)])  # noqa: E731
    else:
        width = n_slots
        pad = lambda W: W[:, :n_slots]  # noqa: E731
    fn = plan.sim.runner(plan.method, n_slots, len(runs), plan.rtol, plan.atol)
    W = np.hstack([pad(plan.W[r]) for r in runs])
    valid = [n_slots] * len(runs)
    stopped: list[str | None] = [None] * len(runs)
    try:
        with _captured_stderr() if plan.method == "cvodes" else contextlib.nullcontext():
            (traj,) = fn(plan.zd0[list(runs)].T, W, plan.p[list(runs)].T)
    except RuntimeError:  # CVODES failed: keep what integrates, run by run and slot by slot
        if plan.method != "cvodes":
            raise
        traj = np.full((loop.nz + loop.nd, width * len(runs)), np.nan)
        for k, r in enumerate(runs):
            block, valid[k], stopped[k] = _slot_by_slot(plan, r)
            traj[:, k * width : k * width + valid[k]] = block
    results = []
    for k, r in enumerate(runs):
        block = traj[:, k * width : k * width + valid[k]]  # the state after each slot
        keep = np.flatnonzero(plan.out[: valid[k] + 1])  # output points; point j follows slot j - 1
        cols = block[:, np.maximum(keep - 1, 0)]
        if keep.size and keep[0] == 0:
            cols[:, 0] = plan.zd0[r]
        z, d_prev = cols[: loop.nz], cols[loop.nz :]
        x = z[:N_X].T.copy()
        h = X.index("H")
        x[:, h] = np.where((x[:, h] < 0.0) & (x[:, h] >= -GROUND_TOLERANCE), 0.0, x[:, h])
        cut = domain_violation(x)
        why = stopped[k]
        if cut is not None:
            n, reason = cut
            why = f"{reason} at t = {plan.T[keep][n]:.4g} s"
            keep = keep[:n]
        n = keep.size
        derived = _Derived(plan.sim, z[:, :n], d_prev[:, :n], plan.W[r][:, keep], plan.p[r])
        if not loop.cfg.limits:  # without the aircraft's limits, stop where a command leaves the model's domain
            hit = domain_violation(derived.value("cmd").T, INPUTS[U.slice("controls")])
            if hit is not None:
                n, reason = hit
                why = f"{reason} at t = {plan.T[keep][n]:.4g} s (limits=False)"
                keep = keep[:n]
                derived = _Derived(plan.sim, z[:, :n], d_prev[:, :n], plan.W[r][:, keep], plan.p[r])
        results.append(SimResult(plan.T[keep], z[:N_X, :n].T.copy(), why, derived))
    return results


def _slot_by_slot(plan: _Plan, run: int) -> tuple[np.ndarray, int, str]:
    """The states after each slot up to the one where the integrator fails, their count, and why."""
    fn = plan.sim.runner(plan.method, 1, 1, plan.rtol, plan.atol)
    zd, out = plan.zd0[run], []
    W = plan.W[run]
    for j in range(plan.T.size - 1):
        try:
            with _captured_stderr() as err:
                (zd,) = fn(zd, W[:, j], plan.p[run])
        except RuntimeError as exc:
            lines = [*err.lines(), *str(exc).strip().splitlines()]
            summary = lines[-1][:160] if lines else "no message"
            why = f"integrator failed after t = {plan.T[j]:.4g} s ({summary}; {len(lines)} lines of solver output)"
            return (np.array(out).T if out else np.zeros((zd.size, 0))), len(out), why
        zd = zd.ravel()
        out.append(zd)
    return np.array(out).T, len(out), "integrator failed (the whole horizon failed, each slot alone did not)"


class _Stderr:
    """What C code wrote to standard error inside `_captured_stderr`."""

    def __init__(self) -> None:
        self.file = tempfile.TemporaryFile(mode="w+b")

    def lines(self) -> list[str]:
        self.file.seek(0)
        return [ln for ln in self.file.read().decode(errors="replace").splitlines() if ln.strip()]


_STDERR_LOCK = threading.Lock()


@contextlib.contextmanager
def _captured_stderr():  # type: ignore[no-untyped-def]
    """Send file descriptor 2 (CasADi's and the solvers' C-level messages) to a temporary file."""
    err = _Stderr()
    with _STDERR_LOCK:
        sys.stderr.flush()
        saved = os.dup(2)
        os.dup2(err.file.fileno(), 2)
        try:
            yield err
        finally:
            os.dup2(saved, 2)
            os.close(saved)


def simulate(
    point: TrimPoint | tuple[np.ndarray, np.ndarray],
    t_final: float,
    inputs: Mapping[str, Signal | float] | None = None,
    dt: float = 0.01,
    wind: Wind | Sequence[Wind] | None = None,
    turbulence: Dryden | None = None,
    xfix: str | Sequence[str] | np.ndarray | None = None,
    seed: int | None = None,
    rtol: float = 1e-8,
    atol: float = 1e-8,
    model: BeaverModel | None = None,
    nav: Navaid | Sequence[Navaid] | None = None,
    compiled: bool | None = None,
    *,
    controllers: Sequence[Any] | None = None,
    limits: bool = True,
    method: str = "rk4",
    max_step: float = 0.01,
    ils_noise: bool | str = False,
) -> SimResult:
    """Simulate the nonlinear model from an operating point, open or closed loop.

    Parameters
    ----------
    point : TrimPoint or (x, u)
        Initial state and the constant part of the input (the operating point).
    t_final : float
        End time [s].
    inputs : dict of name → Signal or number, optional
        Model-input deviations added to the point's input (e.g. ``{'de': doublet(...)}``), and
        the reference signals of the controllers by their input labels (e.g. ``'theta_ref'``).
        A raw ``uw``, ``vw`` or ``ww`` gets its body-axis rate by differentiation.
    dt : float
        Output spacing [s]. Breakpoints and noise samples between output times are added.
    wind : Wind or list of Wind, optional
        Deterministic wind (`ConstantWind`, `BoundaryLayerWind`, `Gust`), summed.
    turbulence : Dryden, optional
        Body-axis turbulence driven by seeded band-limited white noise.
    xfix : FIXSTATE spec, optional
        States held at their initial values (`xfix_vector`); the wind's rate follows the held ẋ.
    seed : int, optional
        Seed of every noise (turbulence, ILS noise, sensor noise): same seed, same run.
    rtol, atol : float
        CVODES tolerances, in (0, 1e-3] (``method='cvodes'``).
    model : BeaverModel, optional
        The bundled Beaver by default.
    nav : ILS, VOR or a sequence of them, optional
        Navaids whose signals become columns (``result.nav``) and controller input labels.
    compiled : bool, optional
        Run the RK4 horizon as generated C (built once per configuration into the cache folder,
        `beaver_cas._build.cache_dir`); by default whenever gcc is available.
    controllers : sequence of Controller or python-control systems, optional
        Blocks wired by their labels (see `beaver_cas.closedloop`): controllers, actuators
        (`beaver_cas.actuators`), sensors (`beaver_cas.sensors`). A python-control system's
        ``dt`` makes it a discrete controller sampled and held on the grid.
    limits : bool
        Hold every control within the aircraft file's limits (the default); False studies the
        model without them.
    method : ``'rk4'`` or ``'cvodes'``
        Fixed-step RK4 per slot (fast, the default) or CVODES per slot (the accurate reference).
    max_step : float
        Largest slot [s] (the RK4 step).
    ils_noise : bool, ``'nasa'`` or ``'agard'``
        Add ILS noise (filter states in the graph, seeded) to the ILS signals; needs an ILS in
        ``nav``. True is the NASA model (`beaver_cas.nav.ILS_NOISE_MODELS`).

    Returns
    -------
    SimResult
        Truncated, with ``stopped`` set, where the run left the model's domain
        (`beaver_cas.model.DOMAIN`: the ground, |α|, |β| or |θ| ≥ 90°, ...) or the integrator failed.
    """
    model = resolve_model(model)
    plan = _plan(model, point, t_final, [inputs], [require_seed(seed)], dt=dt, max_step=max_step, wind=wind,
                 turbulence=turbulence, xfix=xfix, controllers=controllers, nav=nav, ils_noise=ils_noise,
                 limits=limits, method=method, rtol=rtol, atol=atol, compiled=compiled)  # fmt: skip
    return _run(plan, [0], model)[0]

