"""The simulation engine: a configuration's loop compiled once, a plan of runs on one grid, their integration.

`RunOptions` holds every setting of a run but the point, the horizon, the inputs and the seed;
`Plan.build` makes the grid of slots — the output times every ``dt``, at most ``max_step`` apart,
with every input-signal breakpoint, noise sample and discrete-block sample instant — the per-slot
inputs W, the run parameters and the start of every run, and chooses the RK4 step from the loop's
fastest dynamics; `Plan.run` integrates runs side by side and cuts each where it stops. On a slot
the discrete blocks due at its start are updated (in wiring order), then the continuous state —
aircraft, turbulence and ILS-noise filters, continuous blocks — is integrated over the slot with
the exogenous signals in their exact local form c0 + c1 t + Σ a sin(ω t + φ) and the noise held.

Two methods share that graph (`beaver_cas.closedloop.Loop`):

- ``'rk4'`` (default): RK4 steps per slot (more than one where the loop's fastest mode needs
  them, `RK4_ACCURACY`), the whole horizon in one call — slots in chunks of `SLOTS_PER_CALL`, generated C
  when a compiler is available (built once per configuration and cached on disk), CasADi's VM
  otherwise (`Simulator`, the horizon beside the loop's slot functions).
- ``'cvodes'``: CVODES over every slot, a fresh start per slot, at ``rtol``/``atol``: the
  accurate reference (BDF with Newton iterations for a stiff loop, Adams otherwise).

`beaver_cas.simulate.simulate` is one plan of one run; `beaver_cas.batch` makes plans of many.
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
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any, TypeVar

import casadi as ca
import numpy as np

from ._build import find_compiler, load_external
from ._checks import _real, require_bool, require_finite, require_range
from ._fastcall import FastFunction
from .blocks import Controller, as_controllers
from .closedloop import GROUND_TOLERANCE, SIGNALS, Loop, LoopConfig, noise_filters
from .environment import Environment
from .errors import ParameterError, ParameterTypeError
from .model import BeaverModel, domain_violation, xfix_vector
from .nav import Navaid, ils_noise_model, navaids
from .results import Derived, Integration, SimResult
from .signals import Piecewise, Signal
from .trimpoint import operating_point
from .variables import INPUTS, N_X, U, X
from .wind import Dryden, Gust

MAX_SLOTS = 2_000_000
"""Largest number of grid slots in one run."""
SLOTS_PER_CALL = 100
"""Slots per compiled call of the RK4 method (the horizon is a sequence of such chunks)."""
POINTS_PER_CALL = 1000
"""Grid points per call when a result's inputs and outputs are evaluated."""
TAIL_POINTS = 50
"""Grid points per call for the last points of a result (fewer than `POINTS_PER_CALL`)."""
MIN_T_FINAL = 1e-6
"""Shortest run [s]."""
INTEGRATORS = ("rk4", "cvodes")
"""Integration methods of `simulate`."""
RK4_ACCURACY = 1.0
"""Largest |λ|·h that an RK4 step takes for the loop's fastest mode at the operating point (and ω·h for the
fastest sine of an input signal).

RK4 is stable up to |λh| ≈ 2.8 on the negative real axis and ≈ 2.8 on the imaginary one. At
|λh| ≤ 1 the aircraft's motion behind a 3 ms actuator, a 1000 rad/s second-order actuator or a
lightly damped 300 rad/s one agrees with CVODES at rtol = atol = 1e-10 to about 2e-8 rad in θ and
1e-6 m/s in V over 5 s, as without the fast block (``tests/test_simulate.py``); at |λh| = 2 the error
grows tenfold."""
MAX_SUBSTEPS = 64
"""Most RK4 substeps per slot; a loop that needs more is refused (use ``method='cvodes'``)."""
STEP_MEMORY = 64
"""Starts per configuration whose fastest mode a simulator remembers."""
TIME_RESOLUTION = 1e-9
"""Instants closer than this fraction of max(1 s, t_final) are one grid point."""

_T = TypeVar("_T")


def _constant(value: float) -> Signal:
    return Piecewise((-math.inf,), (value,), (0.0,))


# -- the simulator of one configuration ------------------------------------------------------------
class Simulator:
    """A `Loop` and its integration Functions (built on first use, shared by threads).

    Parameters
    ----------
    model : the aircraft model. cfg : the loop's configuration (`beaver_cas.closedloop.LoopConfig`).
    compiled : whether the RK4 chunks run as generated C (else in CasADi's VM).
    """

    def __init__(self, model: BeaverModel, cfg: LoopConfig, compiled: bool) -> None:
        self.loop = Loop(model, cfg)
        self.compiled = compiled
        self._lock = threading.RLock()
        self._functions: dict[tuple[Any, ...], Any] = {}
        self._modes: dict[tuple[bytes, ...], tuple[float, str]] = {}

    def _cached(self, key: tuple[Any, ...], build: Callable[[], _T]) -> _T:
        with self._lock:
            if key not in self._functions:
                self._functions[key] = build()
            return self._functions[key]

    def fastest_mode(self, zd0: np.ndarray, w0: np.ndarray, p0: np.ndarray) -> tuple[float, str]:
        """`_fastest_mode` at the start ``zd0`` (a trajectory column), ``w0`` (the first slot's inputs) and ``p0``
        (the run's parameters), remembered for the last `STEP_MEMORY` starts."""
        key = (zd0.tobytes(), w0.tobytes(), p0.tobytes())
        with self._lock:
            found = self._modes.get(key)
        if found is None:
            found = _fastest_mode(self.loop, zd0, w0, p0)
            with self._lock:
                if len(self._modes) >= STEP_MEMORY:
                    self._modes.pop(next(iter(self._modes)))
                self._modes[key] = found
        return found

    def chunk(self, substeps: int, signals: bool = False) -> ca.Function:
        """SLOTS_PER_CALL RK4 slots of ``substeps`` steps each, as generated C when ``compiled``; with ``signals``,
        also every group of the loop's signals at each slot's start (`beaver_cas.closedloop.Loop.rk4_slot`)."""

        def build() -> ca.Function:
            slot = self.loop.rk4_slot(substeps, signals)
            fn = _broadcast(slot.mapaccum("chunk", SLOTS_PER_CALL), "chunk", SLOTS_PER_CALL)
            if not self.compiled:
                return fn
            return load_external(["chunk"], [fn], "beaver_loop")[0]["chunk"]

        return self._cached(("chunk", substeps, signals), build)

    def runner(self, plan: Plan, n_slots: int, runs: int, signals: bool = False) -> FastFunction:
        """(zd0 (n_traj, runs), W (nw, slots·runs), P (np, runs)) → the trajectory column after every slot (and,
        with ``signals``, the stacked signal groups at every slot's start; RK4 only).

        The Function for ``n_slots`` slots of ``runs`` runs side by side, by the method and step of ``plan``, on
        `map_threads` threads.
        """
        method, step, rtol, atol = plan.options.method, plan.step, plan.options.rtol, plan.options.atol
        threads = map_threads()

        def build() -> FastFunction:
            if method == "rk4":
                steps, count = self.chunk(step.substeps, signals), math.ceil(n_slots / SLOTS_PER_CALL)
            else:
                key = ("cvodes", rtol, atol, step.stiff)
                steps = self._cached(key, lambda: self.loop.cvodes_slot(rtol, atol, step.stiff))
                count = n_slots
            run = _broadcast(steps.mapaccum("run", count), "run", count) if count > 1 else steps
            return FastFunction(run.map(runs, "thread", threads) if runs > 1 else run)

        key = ("run", method, n_slots, runs, rtol, atol, step.substeps, step.stiff, signals, threads)
        return self._cached(key, build)

    def evaluate_one(self, key: str, z: np.ndarray, d_prev: np.ndarray, w: np.ndarray, p: np.ndarray) -> np.ndarray:
        """One group ``key`` of the loop's signals (`beaver_cas.closedloop.SIGNALS`) at one grid point: its
        continuous state ``z``, discrete state ``d_prev`` before the point's update, slot inputs ``w`` and the
        run's parameters ``p`` (a diagnosis, not a whole run)."""
        fn = self._cached(("signal one", key), lambda: FastFunction(self.loop.signal[key]))
        return fn(z, d_prev, w, p)[0].ravel()

    def signal_functions(self) -> tuple[FastFunction, FastFunction]:
        """Every group of the loop's signals (`beaver_cas.closedloop.SIGNALS`, one output each) over
        `POINTS_PER_CALL` and over `TAIL_POINTS` grid points, the run's parameters given once: generated C when
        ``compiled`` (one library, built once per configuration and cached on disk by the hash of its source, as
        the integration), CasADi's VM otherwise. The groups share their subexpressions (the model is evaluated
        once per point)."""

        def build() -> tuple[FastFunction, FastFunction]:
            names = ("signals", "signals_tail")
            fns = [
                _broadcast(self.loop.signals.map(n), name, n) for n, name in zip((POINTS_PER_CALL, TAIL_POINTS), names)
            ]
            if self.compiled:
                loaded = load_external(names, fns, "beaver_signals")[0]
                fns = [loaded[name] for name in names]
            return FastFunction(fns[0]), FastFunction(fns[1])

        return self._cached(("signals",), build)

    def signal_sizes(self) -> list[int]:
        """Rows of each group of `beaver_cas.closedloop.SIGNALS`."""
        return [self.loop.signals.size1_out(i) for i in range(len(SIGNALS))]

    def evaluate(self, z: np.ndarray, d_prev: np.ndarray, W: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
        """Every group of the loop's signals at n grid points, by group name ((size, n) each), in calls of
        `POINTS_PER_CALL` points and the rest in calls of `TAIL_POINTS`: ``z`` (nz, n), ``d_prev`` (nd, n) and
        ``W`` (nw, n) as for `evaluate_one`, the run's parameters ``p``. The results are written where they are
        returned (column-major arrays: a signal's row is strided)."""
        n, sizes = z.shape[1], self.signal_sizes()
        flat = np.empty(n * sum(sizes))  # one allocation: numpy asks for huge pages (fewer faults) from 4 MiB
        ends = np.cumsum([0, *sizes]) * n
        outs = [flat[a:b].reshape(n, size) for a, b, size in zip(ends[:-1], ends[1:], sizes)]
        full, tail = self.signal_functions()
        start = 0
        while start < n:
            fn, block = (full, POINTS_PER_CALL) if n - start >= POINTS_PER_CALL else (tail, TAIL_POINTS)
            stop = min(start + block, n)
            if stop - start == block:
                fn.into([o[start:stop] for o in outs], z[:, start:stop], d_prev[:, start:stop], W[:, start:stop], p)
            else:  # the last points, padded with the last one
                idx = np.minimum(np.arange(start, start + block), n - 1)
                for o, value in zip(outs, fn(z[:, idx], d_prev[:, idx], W[:, idx], p)):
                    o[start:stop] = value[:, : stop - start].T
            start = stop
        return {key: o.T for key, o in zip(SIGNALS, outs)}


FUSED_SHARE = 0.5
"""Least share of a run's grid points that are output times for its signals to be computed with the integration
(`Plan.run` with ``signals``); with fewer, evaluating them at the output times afterwards costs less."""
MAP_THREADS = 2
"""Threads of the compiled map that integrates runs side by side in a process of its own."""


def map_threads() -> int:
    """Threads the compiled map of runs uses here: 1 in a task of a Dask worker (the worker's threads are its
    parallelism, so that n single-threaded workers use n cores), else `MAP_THREADS`."""
    if "distributed" in sys.modules:
        from distributed import get_worker

        try:
            get_worker()
        except ValueError:
            return MAP_THREADS
        return 1
    return MAP_THREADS


def _broadcast(fn: ca.Function, name: str, count: int) -> ca.Function:
    """``fn`` (a map or mapaccum over ``count`` steps) with its last input, the run parameters p,
    given once instead of once per step."""
    args = [ca.MX.sym(f"a{i}", fn.sparsity_in(i)) for i in range(fn.n_in() - 1)]
    p = ca.MX.sym("p", fn.size1_in(fn.n_in() - 1), fn.size2_in(fn.n_in() - 1) // count)
    out = fn(*args, p)
    return ca.Function(name, [*args, p], out if isinstance(out, (list, tuple)) else [out])


def simulator(model: BeaverModel, cfg: LoopConfig, compiled: bool) -> Simulator:
    """The `Simulator` of ``model``, ``cfg`` and ``compiled``, built once per model and configuration."""
    return model.cached(("simulator", cfg.key(), compiled), lambda: Simulator(model, cfg, compiled))


# -- planning a run -------------------------------------------------------------------------------
def _signal(name: str, value: Signal | float) -> Signal:
    if isinstance(value, Signal):
        return value
    if _real(value) is not None:
        return _constant(require_finite(f"inputs[{name!r}]", value))
    raise ParameterTypeError(
        f"inputs[{name!r}]",
        value,
        f"inputs[{name!r}] = {value!r} is not a signal (see "
        "beaver_cas.signals) or a number; for feedback, give a controller",
    )


def _grid(
    t_final: float, dt: float, max_step: float, instants: Sequence[np.ndarray]
) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Slot boundaries, the output mask, and the grid point of every one of ``instants``.

    The boundaries are the output times k·dt (and t_final), a base grid at most ``max_step``
    apart and every instant (breakpoints, noise and controller samples, gust starts); instants
    closer than `TIME_RESOLUTION` (relative) are one point. Each instant is assigned to its point
    by construction, so a sample is neither lost nor taken twice however its period relates to dt.
    """
    h = dt / math.ceil(dt / max_step * (1 - 1e-12))
    n_base = int(math.floor(t_final / h * (1 + 1e-12)))
    _require_slots(t_final, dt, max_step, (), sum(a.size for a in instants))
    outputs = np.r_[np.arange(int(math.floor(t_final / dt * (1 + 1e-12))) + 1) * dt, t_final]
    outputs = outputs[outputs <= t_final]
    T = np.unique(np.concatenate([np.arange(n_base + 1) * h, outputs, *instants]))
    T = T[t_final >= T]
    tol = TIME_RESOLUTION * max(1.0, t_final)
    T = T[np.r_[True, np.diff(T) > tol]]
    T[-1] = t_final
    position = lambda times: np.maximum(np.searchsorted(T, times + tol, side="right") - 1, 0)  # noqa: E731
    out = np.zeros(T.size, bool)
    out[position(outputs)] = True
    return T, out, [position(a) for a in instants]


def _require_slots(t_final: float, dt: float, max_step: float, periods: Sequence[float], extra: int = 0) -> None:
    """A `ParameterError` naming t_final if the grid would need more than `MAX_SLOTS` slots: the base
    grid, the samples of every period and ``extra`` instants; checked before anything is allocated."""
    n_base = t_final / (dt / math.ceil(dt / max_step * (1 - 1e-12)))
    count = n_base + extra + sum(t_final / period for period in periods)
    if count > MAX_SLOTS:
        raise ParameterError(
            "t_final",
            t_final,
            f"t_final = {t_final!r} s needs {count:.0f} integration slots "
            f"(dt = {dt!r} s, max_step = {max_step!r} s, noise and controller samples), more than "
            f"{MAX_SLOTS}; shorten the run or enlarge the steps",
        )


@dataclasses.dataclass(frozen=True)
class _Step:
    """The RK4 step chosen for a configuration (see `Integration`)."""

    substeps: int
    stiff: bool
    fastest: float
    fastest_in: str


@dataclasses.dataclass
class Plan:
    """A set of runs of one configuration on one grid: `Plan.build` it, then `Plan.run` some or all of its runs.

    Attributes
    ----------
    sim : the configuration's `Simulator`. T : the grid points [s] (slots + 1).
    out : which grid points are output times (bool, slots + 1).
    W : per run, the slot inputs (nw, slots + 1); the last column is the end point.
    p : the runs' parameters (runs, np). zd0 : the runs' starts, trajectory columns (runs, n_traj).
    options : the runs' settings. step : the RK4 step chosen for the loop's fastest dynamics.
    """

    sim: Simulator
    T: np.ndarray
    out: np.ndarray
    W: list[np.ndarray]
    p: np.ndarray
    zd0: np.ndarray
    options: RunOptions
    step: _Step

    @classmethod
    def build(
        cls,
        model: BeaverModel,
        point: Any,
        t_final: float,
        inputs_list: Sequence[Mapping[str, Any] | None],
        seeds: Sequence[int | None],
        options: RunOptions,
    ) -> Plan:
        """The grid, the per-slot inputs W, the run parameters and the start of every run (one per
        element of ``inputs_list`` and ``seeds``), and the RK4 step the loop's fastest dynamics need.

        Parameters
        ----------
        model : the aircraft model. point : the operating point (a `TrimPoint` or (x, u)).
        t_final : the end time [s]. options : the runs' settings (`RunOptions.of`).
        """
        t_final = require_finite("t_final", t_final, positive=True)
        require_range("t_final", t_final, MIN_T_FINAL, math.inf, "s")
        dt, max_step, method, env = options.dt, options.max_step, options.method, options.env
        x0, u0 = operating_point(point, model)
        blocks, navs = options.controllers, options.navs
        signals_list = []
        for inputs in inputs_list:
            if inputs is not None and not isinstance(inputs, Mapping):
                raise ParameterTypeError(
                    "inputs", inputs, f"inputs = {inputs!r} must be a mapping of signal name -> Signal or number"
                )
            signals_list.append({str(k): _signal(str(k), v) for k, v in (inputs or {}).items()})
        read = {lab for b in blocks for lab in b.inputs}
        written = {lab: b.name for b in blocks for lab in b.outputs}
        physical = (*model.state_names, *model.output_names, *(n for item in navs for n in item.output_names))
        channels = sorted({k for s in signals_list for k in s})
        for ch in channels:
            if ch in written:
                raise ParameterError(
                    f"inputs[{ch!r}]",
                    ch,
                    f"inputs: {ch!r} is an output of controller "
                    f"{written[ch]!r}; give the signal its own name (e.g. {ch + '_ref'!r}) and add it in "
                    "a controller",
                )
            if ch in model.input_names:
                continue
            if ch in physical:
                raise ParameterError(
                    f"inputs[{ch!r}]",
                    ch,
                    f"inputs: {ch!r} names a state, model output or nav signal, "
                    "which controllers read from the aircraft; name the reference signal differently "
                    f"(e.g. {ch + '_ref'!r})",
                )
            if ch not in read:
                raise ParameterError(
                    f"inputs[{ch!r}]",
                    ch,
                    f"inputs: {ch!r} is neither a model input "
                    f"({', '.join(model.input_names)}) nor an input label of a controller "
                    f"({', '.join(sorted(read)) or 'none given'})",
                )
        n_sines = max(
            (
                len(s.piece(float(b)).sines)
                for sigs in signals_list
                for s in sigs.values()
                for b in (0.0, *s.breakpoints(), t_final)
                if math.isfinite(b)
            ),
            default=0,
        )
        cfg = LoopConfig(
            options.xfix, env, blocks, navs, options.ils_noise, options.limits, tuple(channels), n_sines, options.stops
        )
        compiled = options.compiled if options.compiled is not None else method == "rk4" and find_compiler() is not None
        sim = simulator(model, cfg, compiled)
        loop = sim.loop
        # instants: noise samples, discrete samples, breakpoints, gust starts
        owner = {b.dt: f"controller {b.name!r}: dt" for b in loop.discrete if b.dt is not None}
        periods = {**{src.sample_time: f"{src.name} noise sample_time" for src in loop.noise_sources}, **owner}
        for period, name in periods.items():
            _require_resolvable(period, t_final, name)
        _require_slots(t_final, dt, max_step, [s.sample_time for s in loop.noise_sources] + list(loop.rates))
        noise_times = [_sample_times(src.sample_time, t_final) for src in loop.noise_sources]
        rate_times = [_sample_times(rate, t_final) for rate in loop.rates]
        other = np.array(
            [b for sigs in signals_list for s in sigs.values() for b in s.breakpoints() if 0.0 < b < t_final]
            + [w.start for w in env.winds if isinstance(w, Gust) and 0.0 < w.start < t_final]
        )
        T, out, positions = _grid(t_final, dt, max_step, [*noise_times, *rate_times, other])
        n = T.size
        flags = []
        for pos in positions[len(noise_times) : len(noise_times) + len(rate_times)]:
            row = np.zeros(n)
            row[pos] = 1.0
            flags.append(row)
        held = [_held(pos, n) for pos in positions[: len(noise_times)]]
        p = loop.run_parameters(x0, u0)
        V0 = float(x0[X.index("V")])
        W_list, zd0 = [], []
        for sigs, seed in zip(signals_list, seeds):
            rng = np.random.default_rng(seed)
            turbulence = None
            if env.turbulence is not None:  # the filters start in their stationary distribution
                factor = _turbulence_factor(env.turbulence, V0)
                turbulence = factor @ rng.standard_normal(factor.shape[0])
            ils = [factor @ rng.standard_normal(factor.shape[0]) for factor in _noise_factors(loop.cfg.ils_noise)]
            noise_rows = []
            for src, times, index in zip(loop.noise_sources, noise_times, held):
                samples = rng.standard_normal((times.size, src.count)) / math.sqrt(src.sample_time)
                noise_rows.append(samples[index].T)
            coefficients = {ch: _coefficients(T, sig, n_sines) for ch, sig in sigs.items()}
            W_list.append(loop.slot_inputs(T, flags, noise_rows, coefficients))
            zd0.append(loop.initial_state(x0, turbulence, np.concatenate(ils) if ils else None))
        P = np.tile(p, (len(W_list), 1))
        step = _choose_step(
            sim, zd0[0], W_list[0], P[0], float(np.max(np.diff(T))), method, _fastest_sine(signals_list)
        )
        return cls(sim, T, out, W_list, P, np.array(zd0), options, step)

    def integration(self) -> Integration:
        """How the runs of this plan are integrated."""
        h = float(np.max(np.diff(self.T))) if self.T.size > 1 else 0.0
        st = self.step
        substeps = st.substeps if self.options.method == "rk4" else 1
        return Integration(self.options.method, h / substeps, substeps, st.fastest, st.fastest_in, st.stiff)

    def run(
        self, runs: Sequence[int], signals: bool = False, own: bool = False, into: np.ndarray | None = None
    ) -> list[SimResult]:
        """Integrate ``runs`` (indices into the plan) side by side and cut each where it stops (`_checked_end`).

        ``signals``: every signal of the runs is computed as they are integrated (the outputs of the same compiled
        RK4 chunks, sharing the first stage's evaluation of the model) when at least `FUSED_SHARE` of the grid
        points are output times; else, and for CVODES, on first use. Such signals are views of one buffer of all
        the runs of the call (for a caller that copies them out, as a batch does) unless ``own``: each run's in
        arrays of its own, so that a run kept alone does not keep the others'. ``into``: where the signals are
        written (runs, `signal_width`, Σ `Simulator.signal_sizes`), C-contiguous, for a caller that assembles runs
        in place; the runs' signals are then views of it (a ``RuntimeError`` if they are not computed with the
        integration)."""
        return _run(self, runs, signals, own, into)

    def signal_width(self) -> int:
        """Columns per run of the signals computed with the integration: the slots and the end point, padded to
        whole chunks."""
        return math.ceil(self.T.size / SLOTS_PER_CALL) * SLOTS_PER_CALL


def _require_resolvable(period: float, t_final: float, owner: str) -> None:
    """A `ParameterError` naming ``owner`` if the run's time grid cannot tell samples ``period`` apart."""
    tol = TIME_RESOLUTION * max(1.0, t_final)
    if period <= 2 * tol:
        raise ParameterError(
            owner,
            period,
            f"{owner} = {period!r} s is shorter than the time resolution of this "
            f"{t_final:g} s run ({2 * tol:.3g} s): samples could not be told apart",
        )


def _sample_times(period: float, t_final: float) -> np.ndarray:
    """The instants k·period in [0, t_final]."""
    return np.arange(int(math.floor(t_final / period * (1 + 1e-12))) + 1) * period


def _held(positions: np.ndarray, n: int) -> np.ndarray:
    """For each of n grid points, the index of the sample held there (the last one at or before it)."""
    return np.maximum(np.searchsorted(positions, np.arange(n), side="right") - 1, 0)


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
    from scipy.linalg import cholesky, solve_continuous_lyapunov

    P = solve_continuous_lyapunov(A, -B @ B.T)
    return cholesky(P + 1e-12 * np.eye(P.shape[0]), lower=True)


@functools.lru_cache(maxsize=64)
def _turbulence_factor(turbulence: Dryden, V: float) -> np.ndarray:
    A, B, _, _ = turbulence.filter_matrices(V)
    return _stationary(A, B)


@functools.lru_cache(maxsize=4)
def _noise_factors(kind: str | None) -> list[np.ndarray]:
    return [_stationary(np.asarray(f.A), np.asarray(f.B)) for f in (noise_filters(kind) if kind else ())]


@dataclasses.dataclass(frozen=True)
class RunOptions:
    """How the runs of a `Plan` are made: every setting of `beaver_cas.simulate.simulate` but the operating
    point, the horizon, the input signals and the seed, checked and normalised (`RunOptions.of`), picklable.

    Attributes
    ----------
    dt, max_step : float
        Output spacing and longest slot [s].
    env : Environment
        Winds and turbulence. xfix : FIXSTATE mask (12). controllers : the blocks. navs : the navaids.
    ils_noise : str or None
        ILS noise model (``'nasa'``, ``'agard'``) or None.
    limits : bool
        Controls held within the aircraft's limits.
    method : str
        ``'rk4'`` or ``'cvodes'``.
    rtol, atol : float
        CVODES's relative and absolute tolerances.
    compiled : bool or None
        Whether the RK4 method runs generated C (None: if a C compiler is there).
    stops, stop_reasons : the ``stop_when`` conditions (signal, op, value) and their reasons.
    """

    dt: float = 0.01
    max_step: float = 0.01
    env: Environment = Environment()
    xfix: tuple[float, ...] = (0.0,) * N_X
    controllers: tuple[Controller, ...] = ()
    navs: tuple[Navaid, ...] = ()
    ils_noise: str | None = None
    limits: bool = True
    method: str = "rk4"
    rtol: float = 1e-8
    atol: float = 1e-8
    compiled: bool | None = None
    stops: tuple[tuple[str, str, float], ...] = ()
    stop_reasons: tuple[str | None, ...] = ()

    @classmethod
    def of(
        cls,
        *,
        dt: float = 0.01,
        max_step: float = 0.01,
        wind: Any = None,
        turbulence: Any = None,
        xfix: Any = None,
        controllers: Any = None,
        nav: Any = None,
        ils_noise: bool | str = False,
        limits: bool = True,
        method: str = "rk4",
        rtol: float = 1e-8,
        atol: float = 1e-8,
        compiled: bool | None = None,
        stop_when: Any = None,
    ) -> RunOptions:
        """The options of `beaver_cas.simulate.simulate`'s keywords, each checked (a typed error naming it).

        Parameters
        ----------
        dt, max_step, wind, turbulence, xfix, controllers, nav : as for `beaver_cas.simulate.simulate`.
        ils_noise, limits, method, rtol, atol, compiled, stop_when : as for `beaver_cas.simulate.simulate`.
        """
        dt, max_step = (require_finite(n, v, positive=True) for n, v in (("dt", dt), ("max_step", max_step)))
        for name, tol in (("rtol", rtol), ("atol", atol)):
            tol = require_finite(name, tol, positive=True)
            if tol > 1e-3:
                raise ParameterError(name, tol, f"{name} = {tol!r} is outside the valid range (0, 1e-3]")
        if method not in INTEGRATORS:
            raise ParameterError("method", method, f"method = {method!r}; valid: {', '.join(INTEGRATORS)}")
        stops, reasons = _stop_conditions(stop_when)
        return cls(
            dt,
            max_step,
            Environment.of(wind, turbulence),
            tuple(xfix_vector(xfix)),
            as_controllers(controllers),
            navaids(nav),
            ils_noise_model(ils_noise),
            require_bool("limits", limits),
            method,
            float(rtol),
            float(atol),
            None if compiled is None else require_bool("compiled", compiled),
            stops,
            reasons,
        )


STOP_OPERATORS = ("<=", ">=")
"""Comparisons of a stop condition."""


def _stop_conditions(stop_when: Any) -> tuple[tuple[tuple[str, str, float], ...], tuple[str | None, ...]]:
    """``stop_when`` (None, one condition or a sequence) as (signal, op, value) triples and their reasons."""
    if stop_when is None:
        return (), ()
    items = [stop_when] if isinstance(stop_when, tuple) and stop_when and isinstance(stop_when[0], str) else stop_when
    if isinstance(items, (str, bytes)) or not isinstance(items, Sequence):
        raise ParameterTypeError(
            "stop_when",
            stop_when,
            f"stop_when = {stop_when!r} must be a condition (signal, "
            "'<=' or '>=', value[, reason]) or a sequence of them",
        )
    stops, reasons = [], []
    for item in items:
        if (
            not isinstance(item, tuple)
            or len(item) not in (3, 4)
            or not isinstance(item[0], str)
            or (item[1] not in STOP_OPERATORS)
            or (len(item) == 4 and not isinstance(item[3], str))
        ):
            raise ParameterError(
                "stop_when",
                item,
                f"stop_when: {item!r} must be (signal, '<=' or '>=', value) or (signal, op, value, reason)",
            )
        stops.append((item[0], item[1], require_finite(f"stop_when[{item[0]!r}]", item[2])))
        reasons.append(item[3] if len(item) == 4 else None)
    return tuple(stops), tuple(reasons)


def _fastest_sine(signals_list: Sequence[Mapping[str, Signal]]) -> tuple[float, str]:
    """The largest angular frequency [rad/s] of a sine in any input signal, and the signal's name."""
    best = (0.0, "")
    for sigs in signals_list:
        for name, sig in sigs.items():
            for b in (0.0, *sig.breakpoints()):
                if math.isfinite(b):
                    for amplitude, omega, _ in sig.piece(float(b)).sines:
                        if amplitude != 0.0 and abs(omega) > best[0]:
                            best = (abs(omega), f"inputs[{name!r}]")
    return best


def _state_owners(loop: Loop) -> list[str]:
    """What each row of the continuous state z belongs to: the aircraft, the environment or a block."""
    names = {"x": "aircraft", "turbulence": "turbulence", "ils_noise": "ILS noise"}
    return [names.get(key, key.removeprefix("block:")) for key, size in loop.z_parts.sizes.items() for _ in range(size)]


def _fastest_mode(loop: Loop, zd0: np.ndarray, w0: np.ndarray, p0: np.ndarray) -> tuple[float, str]:
    """|λ| of the fastest eigenvalue of the loop's exact Jacobian ∂ż/∂z at the start, and where it lives
    (the owner with the largest modal participation |lᵢ rᵢ|); (0, '') if the Jacobian is not finite."""
    z0, d0, _ = loop.split(zd0)
    d1 = np.asarray(loop.instant(z0, d0, w0, p0)).ravel()
    J = np.asarray(loop.flow_jacobian()(z0, d1, loop.slot_start(w0), w0, p0))
    if not np.all(np.isfinite(J)):
        return 0.0, ""
    owners = _state_owners(loop)
    if J.shape[0] > 1000:  # the row-sum norm bounds the spectral radius; eig would take too long
        rows = np.abs(J).sum(axis=1)
        return float(rows.max()), owners[int(np.argmax(rows))]
    lam, V = np.linalg.eig(J)
    i = int(np.argmax(np.abs(lam)))
    try:
        weight = np.abs(V[:, i] * np.linalg.inv(V)[i])
    except np.linalg.LinAlgError:
        weight = np.abs(V[:, i])
    totals: dict[str, float] = {}
    for who, wt in zip(owners, weight):
        totals[who] = totals.get(who, 0.0) + float(wt)
    return float(abs(lam[i])), max(totals, key=totals.__getitem__)


def _choose_step(
    sim: Simulator, zd0: np.ndarray, W: np.ndarray, p: np.ndarray, h: float, method: str, sine: tuple[float, str]
) -> _Step:
    """RK4 substeps per slot (a power of two) that keep |λ|·h and ω·h within `RK4_ACCURACY`, or a refusal."""
    rate, where = sim.fastest_mode(zd0, W[:, 0], p)
    if sine[0] > rate:
        rate, where = sine
    need = rate * h / RK4_ACCURACY
    substeps = 1 if need <= 1.0 else 2 ** math.ceil(math.log2(need))
    if method == "rk4" and substeps > MAX_SUBSTEPS:
        parameter = (
            "max_step"
            if where in ("aircraft", "turbulence", "ILS noise")
            else (where if where.startswith("inputs[") else "controllers")
        )
        what = f"block {where!r}" if parameter == "controllers" else where
        raise ParameterError(
            parameter,
            where,
            f"{parameter}: the loop's fastest dynamics ({rate:.4g} 1/s, in {what}) "
            f"need RK4 steps of at most {RK4_ACCURACY / rate:.3g} s, {math.ceil(need)} per "
            f"{h:.3g} s slot (more than {MAX_SUBSTEPS}); use method='cvodes' (BDF for such stiff "
            "loops), a slower block or a shorter max_step",
        )
    return _Step(substeps, need > 1.0, rate, where)


def _run(
    plan: Plan, runs: Sequence[int], signals: bool = False, own: bool = False, into: np.ndarray | None = None
) -> list[SimResult]:
    """`Plan.run`."""
    loop = plan.sim.loop
    n_slots = plan.T.size - 1
    fused = bool(signals and plan.options.method == "rk4" and np.count_nonzero(plan.out) >= FUSED_SHARE * plan.T.size)
    shape = (len(runs), plan.signal_width(), sum(plan.sim.signal_sizes()))
    if into is not None and (not fused or into.shape != shape or not into.flags.c_contiguous):
        raise RuntimeError(f"into: {into.shape} for runs whose signals are {'' if fused else 'not '}fused, {shape}")
    if plan.options.method == "rk4":  # fused: a slot more, whose start is the end point (its signals)
        width = math.ceil((n_slots + int(fused)) / SLOTS_PER_CALL) * SLOTS_PER_CALL
        pad = lambda W: np.hstack([W[:, :n_slots], np.repeat(W[:, -1:], width - n_slots, axis=1)])  # noqa: E731
    else:
        width = n_slots
        pad = lambda W: W[:, :n_slots]  # noqa: E731
    fn = plan.sim.runner(plan, n_slots + int(fused), len(runs), fused)
    W = np.hstack([pad(plan.W[r]) for r in runs])
    valid = [n_slots] * len(runs)
    stopped: list[str | None] = [None] * len(runs)
    at_starts: list[np.ndarray] = []
    try:
        with _captured_stderr() if plan.options.method == "cvodes" else contextlib.nullcontext():
            args = (plan.zd0[list(runs)].T, W, plan.p[list(runs)].T)
            if into is None:
                traj, *at_starts = fn(*args)
            else:  # straight into the caller's block: (runs, width, signals) is the result's column-major layout
                columns = np.empty((width * len(runs), loop.n_traj))
                fn.into([columns, into.reshape(width * len(runs), shape[2])], *args)
                traj, at_starts = columns.T, [into.reshape(width * len(runs), shape[2]).T]
    except RuntimeError:  # CVODES failed: keep what integrates, run by run and slot by slot
        if plan.options.method != "cvodes":
            raise
        traj = np.full((loop.n_traj, width * len(runs)), np.nan)
        for k, r in enumerate(runs):
            block, valid[k], stopped[k] = _slot_by_slot(plan, r)
            traj[:, k * width : k * width + valid[k]] = block
    integration = plan.integration()
    results = []
    for k, r in enumerate(runs):
        block = traj[:, k * width : k * width + valid[k]]  # the trajectory column after each slot
        end, why, requested = _checked_end(plan, r, block, stopped[k])
        keep = np.flatnonzero(plan.out[:end])  # output points; point j follows slot j - 1
        cols = np.empty((loop.n_traj, keep.size))
        later = keep > 0
        cols[:, later] = block[:, keep[later] - 1]
        cols[:, ~later] = plan.zd0[r][:, None]
        z, d_prev, _ = loop.split(cols)
        values = _groups(plan.sim, at_starts[0], k * width + keep, own and len(runs) > 1) if fused else None
        derived = Derived(plan.sim, z, d_prev, plan.W[r][:, keep], plan.p[r], integration, requested, values)
        results.append(SimResult(plan.T[keep], z[:N_X].T.copy(), why, derived))
    return results


def _groups(sim: Simulator, stacked: np.ndarray, columns: np.ndarray, own: bool) -> dict[str, np.ndarray]:
    """The signal groups (`beaver_cas.closedloop.SIGNALS`) of a run from the fused integration's ``stacked`` rows
    (every group at every slot's start, column j the grid point j): its ``columns`` (a view when consecutive, unless
    ``own``)."""
    if columns.size and columns[-1] - columns[0] == columns.size - 1 and not own:
        picked = stacked[:, columns[0] : columns[-1] + 1]
    else:
        picked = stacked[:, columns]
    bounds = np.cumsum([0, *sim.signal_sizes()])
    return {key: picked[a:b] for key, a, b in zip(SIGNALS, bounds[:-1], bounds[1:])}


def _checked_end(plan: Plan, run: int, block: np.ndarray, failed: str | None) -> tuple[int, str | None, bool]:
    """How many grid points of a run hold, why it stopped, if it did, and whether that was a stop condition the
    user asked for (``stop_when``); ``block`` holds the trajectory column after each slot (point j + 1 is column j).

    A run stops at the first of: a stop condition that holds (the point included), a state that
    becomes non-finite (the block signal that did it named), an aircraft state or a model input
    outside `beaver_cas.model.DOMAIN` (a wind, or a control command with ``limits=False``) — both
    found by the loop's monitor in the graph —, the integrator's failure (``failed``).
    """
    loop = plan.sim.loop
    T = plan.T
    n = block.shape[1] + 1

    def column(j: int) -> np.ndarray:
        return plan.zd0[run] if j == 0 else block[:, j - 1]

    stops: list[tuple[int, str, bool]] = []
    if failed is not None:
        stops.append((n, failed, False))
    states = block[: loop.nz + loop.nd]
    if not math.isfinite(float(np.sum(states))):  # one pass; the column only when something is not finite
        bad = int(np.argmin(np.isfinite(states).all(axis=0))) + 1
        stops.append((bad, _non_finite(plan, run, column(bad - 1), bad - 1), False))
    monitor = loop.split(block)[2]  # column j: the slot that starts at point j
    requested = np.flatnonzero(monitor[1] > 0.0)
    if requested.size:
        j = int(requested[0])
        stops.append((j + 1, _stop_reason(plan, run, column(j), j), True))
    outside = np.flatnonzero(monitor[0] > 0.0)
    last = column(n - 1)[:N_X]
    if outside.size or domain_violation(_grounded(last)[None, :]) is not None:
        j = int(outside[0]) if outside.size else n - 1
        hit = domain_violation(_grounded(column(j)[:N_X])[None, :])
        if hit is not None:
            stops.append((j, f"{hit[1]} at t = {T[j]:.4g} s", False))
        else:
            u = _signals_at(plan, run, column(j), j, "u")
            hit = domain_violation(u[None, :], INPUTS)
            reason = hit[1] if hit is not None else "a model input is outside the model's domain"
            controls = U.names[U.slice("controls")]
            suffix = (
                " (limits=False)" if not loop.cfg.limits and hit is not None and hit[1].split()[0] in controls else ""
            )
            stops.append((max(j, 1), f"{reason} at t = {T[j]:.4g} s{suffix}", False))
    if not stops:
        return n, None, False
    return min(stops, key=lambda s: s[0])


def _grounded(x: np.ndarray) -> np.ndarray:
    """The state x with H's round-off below the ground (`GROUND_TOLERANCE`) read as the ground."""
    h = X.index("H")
    if -GROUND_TOLERANCE <= x[h] < 0.0:
        x = x.copy()
        x[h] = 0.0
    return x


def _stop_reason(plan: Plan, run: int, col: np.ndarray, j: int) -> str:
    """The reason of the first stop condition that holds at grid point ``j`` (its own, or the condition)."""
    loop = plan.sim.loop
    groups = {"y": loop.model.output_names, "nav": loop.nav_names, "labels": loop.labels}

    def value_of(name: str) -> float:
        if name in loop.model.state_names:
            return float(col[loop.model.state_names.index(name)])
        key = next(k for k, names in groups.items() if name in names)
        return float(_signals_at(plan, run, col, j, key)[list(groups[key]).index(name)])

    for (name, op, value), reason in zip(loop.cfg.stops, plan.options.stop_reasons):
        if (value_of(name) <= value) if op == "<=" else (value_of(name) >= value):
            return reason or f"{name} {op} {value:g} at t = {plan.T[j]:.4g} s"
    return f"a stop condition holds at t = {plan.T[j]:.4g} s"


def _signals_at(plan: Plan, run: int, col: np.ndarray, j: int, key: str) -> np.ndarray:
    """The signal group ``key`` at grid point ``j`` of a run, from its trajectory column there."""
    z, d, _ = plan.sim.loop.split(col)
    return plan.sim.evaluate_one(key, z, d, plan.W[run][:, j], plan.p[run])


def _non_finite(plan: Plan, run: int, col: np.ndarray, j: int) -> str:
    """Why the state became non-finite in the slot after grid point ``j``: the block signal that was
    NaN or inf there, or the step."""
    loop = plan.sim.loop
    t = plan.T[j]
    writers = {lab: [b.name for b in loop.cfg.blocks if lab in b.outputs] for lab in loop.labels}
    labels = _signals_at(plan, run, col, j, "labels")
    for i, lab in enumerate(loop.labels):
        if not math.isfinite(labels[i]):
            return (
                f"the signal {lab!r} written by block {' + '.join(map(repr, writers[lab]))} is {labels[i]} at "
                f"t = {t:.4g} s"
            )
    cmd = _signals_at(plan, run, col, j, "cmd")
    for i, name in enumerate(U.names[U.slice("controls")]):
        if not math.isfinite(cmd[i]):
            return f"the command of {name!r} is {cmd[i]} at t = {t:.4g} s"
    step = plan.integration()
    return (
        f"the states became non-finite between t = {t:.4g} s and {plan.T[j + 1]:.4g} s "
        f"({step.method}, step {step.step:.3g} s): the integration is unstable there; try method='cvodes'"
    )


def _slot_by_slot(plan: Plan, run: int) -> tuple[np.ndarray, int, str]:
    """The states after each slot up to the one where the integrator fails, their count, and why."""
    fn = plan.sim.runner(plan, 1, 1)
    zd, W = plan.zd0[run], plan.W[run]
    out: list[np.ndarray] = []
    for j in range(plan.T.size - 1):
        failure: RuntimeError | None = None
        with _captured_stderr() as err:
            try:
                (zd,) = fn(zd, W[:, j], plan.p[run])
            except RuntimeError as exc:
                failure = exc
        if failure is not None:
            lines = [*err.lines(), *str(failure).strip().splitlines()]
            summary = lines[-1][:160] if lines else "no message"
            why = f"integrator failed after t = {plan.T[j]:.4g} s ({summary}; {len(lines)} lines of solver output)"
            return (np.array(out).T if out else np.zeros((zd.size, 0))), len(out), why
        zd = zd.ravel()
        out.append(zd)
    return np.array(out).T, len(out), "integrator failed (the whole horizon failed, each slot alone did not)"


class _Stderr:
    """What C code wrote to standard error inside `_captured_stderr` (read when the block ends)."""

    def __init__(self) -> None:
        self.file = tempfile.TemporaryFile(mode="w+b")  # noqa: SIM115 - fd 2 points here until close()
        self._text = ""

    def close(self) -> None:
        self.file.seek(0)
        self._text = self.file.read().decode(errors="replace")
        self.file.close()

    def lines(self) -> list[str]:
        return [ln for ln in self._text.splitlines() if ln.strip()]


_STDERR_LOCK = threading.Lock()


@contextlib.contextmanager
def _captured_stderr() -> Iterator[_Stderr]:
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
            err.close()
