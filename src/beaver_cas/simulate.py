"""Simulation with CVODES on the model graph: signals, state fixing, wind, shear, turbulence.

The output grid is the union of the output times, the signals' breakpoints and the turbulence
noise samples. It is cut into segments where a control may change (a breakpoint, a noise sample)
or the spacing changes. On a segment the controls — the exact local form of the input signals,
c0 + c1·t + Σ a sin(ωt + φ), and the held noise — are constant parameters of a fresh CVODES run,
so breakpoints are honoured exactly (CasADi's piecewise-constant integrator controls do not
restart CVODES, which then fails at jumps). Consecutive segments of equal length are chained by
``mapaccum`` into one call; a calm run is one or a few calls. The integrator's time runs over
the interval index τ, with t = a + h τ on a segment. Integrators are built once per
configuration (model, held states, wind, turbulence, number of sine terms, segment length) and
cached.

The cached integrators are called through preallocated buffers: one simulation at a time per
process (use processes, or `simulate_batch`, for parallel runs).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import weakref
from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np
import pandas as pd
from rich.progress import Progress
from scipy.linalg import cholesky, solve_continuous_lyapunov

from . import kinematics
from ._checks import require_finite
from ._fastcall import FastFunction
from .codegen import build_library
from .model import BeaverModel, default_model, xfix_vector
from .nav import Navaid, nav_function, navaids
from .signals import Piece, Signal
from .trim import TrimPoint, operating_point
from .variables import DISPLAY_DEGREES, DISPLAY_DEGREES_PER_S
from .wind import Dryden, Wind

_CVODES_METHOD = {"linear_multistep_method": "adams", "nonlinear_solver_iteration": "functional"}
"""Adams with functional iteration: the Beaver is not stiff (fastest eigenvalue about −6 /s),
and without Jacobians every restart (each breakpoint, each noise sample) is cheap."""
MAX_INTERVALS = 2_000_000
"""Largest number of integration intervals in one run."""


@dataclasses.dataclass(frozen=True)
class _Config:
    xfix: tuple[float, ...]
    winds: tuple[Wind, ...]
    turbulence: Dryden | None
    n_sines: int
    compiled: bool


def _compiled_dae(dae: dict[str, ca.SX]) -> ca.Function:
    """The DAE (and its Jacobian, which CVODES's setup asks for) as compiled C, loaded back."""
    none = ca.SX(0, 1)
    fn = ca.Function("sim_dae", [dae["t"], dae["x"], ca.SX.sym("z", 0), dae["p"], ca.SX.sym("u", 0)],
                     [dae["ode"], none, none, none], ca.dyn_in(), ca.dyn_out())  # fmt: skip
    return ca.external("sim_dae", str(build_library([fn, fn.jacobian()], "beaver_sim")))


class _Simulator:
    """The DAE and output Functions of one configuration, and its segment integrators.

    A segment is a stretch of the grid with constant controls and uniform spacing; its
    integrator takes the controls and the trim input as parameters, so each segment is a
    fresh CVODES start.
    """

    def __init__(self, model: BeaverModel, cfg: _Config) -> None:
        self.cfg = cfg
        n_turb = Dryden.n_states if cfg.turbulence else 0
        self.nz = 12 + n_turb
        J = cfg.n_sines
        # controls: a, h | c0 (12) | c1 (12) | amplitudes, omegas, phases (12 J each) | noise (3)
        self.nc = 2 + 24 + 36 * J + (3 if cfg.turbulence else 0)
        z, c, p, tau = ca.SX.sym("z", self.nz), ca.SX.sym("c", self.nc), ca.SX.sym("p", 12), ca.SX.sym("tau")
        u, zt_dot = self._inputs(z, tau, c, p)
        xfix = ca.DM(cfg.xfix)
        xdot = model.f_fixed(z[:12], u, xfix)
        self.dae: dict[str, ca.SX] | ca.Function = {"x": z, "p": ca.vertcat(c, p), "t": tau,
                                                     "ode": c[1] * ca.vertcat(xdot, zt_dot)}  # fmt: skip
        if cfg.compiled:
            self.dae = _compiled_dae(self.dae)
        y = model.outputs_fixed(z[:12], u, xfix)
        self.u_fn = ca.Function("sim_inputs", [z, tau, c, p], [u], ["z", "tau", "c", "p"], ["u"])
        self.y_fn = ca.Function("sim_outputs", [z, tau, c, p], [y], ["z", "tau", "c", "p"], ["y"])
        self._functions: dict[tuple[Any, ...], Any] = {}

    def _inputs(self, z: ca.SX, tau: ca.SX, c: ca.SX, p: ca.SX) -> tuple[ca.SX, ca.SX]:
        """Model input (12) and turbulence-state derivative as expressions of the augmented state.

        The mean wind's body-axis rate is the time derivative of C_bn(ψ, θ, φ)·V_w,n(t, H) along
        the Euler-angle rates and Ḣ, by AD (decision D8); its wind force is then −m C_bn dV_w,n/dt.
        """
        J, cfg = self.cfg.n_sines, self.cfg
        x = z[:12]
        t = c[0] + c[1] * tau
        u = p + c[2:14] + c[14:26] * t
        for j in range(J):
            a, w, ph = (c[26 + 12 * (3 * j + k) : 38 + 12 * (3 * j + k)] for k in range(3))
            u += a * ca.sin(w * t + ph)
        if not cfg.winds and cfg.turbulence is None:
            return u, ca.SX(0, 1)
        V, alpha, beta, p_, q, r, psi, theta, phi = ca.vertsplit(x[:9])
        wind_b, wind_b_dot, zt_dot = ca.SX.zeros(3), ca.SX.zeros(3), ca.SX(0, 1)
        if cfg.turbulence is not None:
            zt_dot, wind_b, wind_b_dot = cfg.turbulence.dynamics(z[12:], c[self.nc - 3 :], V)
        if cfg.winds:
            v_ned = sum((ca.vertcat(*w.velocity_ned(t, x[11])) for w in cfg.winds), ca.SX.zeros(3))
            mean_b = ca.vertcat(*kinematics.earth_to_body(*ca.vertsplit(v_ned), psi, theta, phi))
            air = kinematics.body_velocity(V, alpha, beta)
            ground = kinematics.BodyVelocity(*(air[i] + mean_b[i] + wind_b[i] + u[6 + i] for i in range(3)))
            h_dot = kinematics.ground_velocity(ground, psi, theta, phi).H_dot
            along = ca.vertcat(ca.SX.zeros(6), *kinematics.euler_rates(p_, q, r, theta, phi), 0.0, 0.0, h_dot)
            mean_b_dot = ca.jtimes(mean_b, x, along) + ca.jtimes(mean_b, tau, 1.0 / c[1])
            wind_b = wind_b + mean_b
            wind_b_dot = wind_b_dot + mean_b_dot
        u = ca.vertcat(u[:6], u[6:9] + wind_b, u[9:12] + wind_b_dot)
        return u, zt_dot

    def _cached(self, key: tuple[Any, ...], build):  # type: ignore[no-untyped-def]
        if key not in self._functions:
            self._functions[key] = build()
        return self._functions[key]

    def segments(self, K: int, M: int, runs: int, rtol: float, atol: float) -> FastFunction:
        """M consecutive segments of K intervals each, for ``runs`` runs side by side.

        (z0 (nz, runs), params (nc + 12, M·runs)) → states at the K·M grid points of each run.
        """

        def build() -> FastFunction:
            opts = {"reltol": rtol, "abstol": atol, "max_num_steps": 100000, "disable_internal_warnings": True,
                    **_CVODES_METHOD}  # fmt: skip
            F = self._cached(("integrator", K, rtol, atol),
                             lambda: ca.integrator("segment", "cvodes", self.dae, 0.0, np.arange(1.0, K + 1.0), opts))  # fmt: skip
            z0, par = ca.MX.sym("z0", self.nz), ca.MX.sym("par", self.nc + 12)
            xf = F(x0=z0, p=par)["xf"]
            step = ca.Function("segment_step", [z0, par], [xf[:, -1], xf])
            chain = step.mapaccum("segments", M) if M > 1 else step
            zs, ps = ca.MX.sym("z0", self.nz, 1), ca.MX.sym("par", self.nc + 12, M)
            whole = ca.Function("run", [zs, ps], [chain(zs, ps)[1]])
            return FastFunction(whole.map(runs, "thread", 2) if runs > 1 else whole)

        return self._cached(("segments", K, M, runs, rtol, atol), build)

    def evaluator(self, which: str, n: int) -> FastFunction:
        """The input (``'u'``) or output (``'y'``) Function mapped over n grid points."""
        fn = self.u_fn if which == "u" else self.y_fn
        return self._cached((which, n), lambda: FastFunction(fn.map(n)))


_CACHE: weakref.WeakKeyDictionary[BeaverModel, dict[_Config, _Simulator]] = weakref.WeakKeyDictionary()


def _simulator(model: BeaverModel, cfg: _Config) -> _Simulator:
    cache = _CACHE.setdefault(model, {})
    if cfg not in cache:
        cache[cfg] = _Simulator(model, cfg)
    return cache[cfg]


@dataclasses.dataclass(frozen=True, eq=False)
class SimResult:
    """A simulation run.

    Attributes
    ----------
    t : numpy.ndarray
        Output times (N,) [s].
    x : numpy.ndarray
        States (N, 12), SI units and radians.
    u : numpy.ndarray
        Inputs the model saw (N, 12), wind and turbulence included (evaluated on first use).
    y : dict[str, numpy.ndarray]
        Every model output by name, (N,) each (evaluated on first use, in one mapped call).
    stopped : str or None
        Why the run ended before ``t_final`` (H < 0, leaving the model's range, integrator
        failure); None for a complete run.
    """

    t: np.ndarray
    x: np.ndarray
    stopped: str | None
    _derived: _Derived = dataclasses.field(repr=False)
    nav: dict[str, np.ndarray] = dataclasses.field(default_factory=dict, repr=False)
    """Signals of the navaids given to `simulate` (e.g. ``'eps_gs'``), (N,) each."""

    _nav_units: dict[str, str] = dataclasses.field(default_factory=dict, repr=False)

    @property
    def u(self) -> np.ndarray:
        return self._derived.u

    @property
    def y(self) -> dict[str, np.ndarray]:
        return self._derived.y

    def __getitem__(self, name: str) -> np.ndarray:
        """A state, input or output time history by name."""
        if name in BeaverModel.state_names:
            return self.x[:, BeaverModel.state_names.index(name)]
        if name in BeaverModel.input_names:
            return self.u[:, BeaverModel.input_names.index(name)]
        if name in self.nav:
            return self.nav[name]
        if name in self.y:
            return self.y[name]
        raise KeyError(f"{name!r} is not a state, input or output")

    def to_frame(self, units: bool = True) -> pd.DataFrame:
        """Time histories as a DataFrame indexed by time; columns ``'V [m/s]'`` (or ``'V'``)."""
        model = BeaverModel
        unit = {n: model.signal(n).unit for n in (*model.state_names, *model.input_names, *self.y)}
        unit.update(self._nav_units)
        data = {(f"{n} [{unit[n]}]" if units else n): self[n] for n in unit}
        frame = pd.DataFrame(data, index=pd.Index(self.t, name="t [s]" if units else "t"))
        frame.attrs["units"] = unit
        return frame

    def plot(self, path: str | None = None, inputs: Sequence[str] = ("de", "da", "dr", "pz")):  # type: ignore[no-untyped-def]
        """FDC RESULTS-style panels (V, α, β, p, q, r, ψ, θ, φ, H and inputs; degrees for angles).

        Saves a PNG when ``path`` is given; returns the matplotlib Figure.
        """
        import matplotlib

        if path is not None:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        names = ["V", "alpha", "beta", "p", "q", "r", "psi", "theta", "phi", "H", *inputs]
        cols = 4
        rows = math.ceil(len(names) / cols)
        fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.4 * rows), sharex=True, squeeze=False)
        for ax, name in zip(axes.flat, names):
            values, unit = self[name], BeaverModel.signal(name).unit
            if name in DISPLAY_DEGREES:
                values, unit = np.degrees(values), "deg"
            elif name in DISPLAY_DEGREES_PER_S:
                values, unit = np.degrees(values), "deg/s"
            ax.plot(self.t, values, lw=1.2)
            ax.set_title(f"{name} [{unit}]", fontsize=10)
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


def _grid(t_final: float, dt: float, changes: np.ndarray) -> np.ndarray:
    """Output times every ``dt`` up to ``t_final``, with the control-change times inserted."""
    n_out = int(math.floor(t_final / dt * (1 + 1e-12)))
    T = np.unique(np.concatenate([np.arange(n_out + 1) * dt, [t_final], changes]))
    keep = np.r_[True, np.diff(T) > 1e-9 * max(1.0, t_final)]
    T = T[keep]
    T[-1] = t_final
    if T.size - 1 > MAX_INTERVALS:
        raise ValueError(f"t_final / dt = {T.size - 1} intervals exceeds {MAX_INTERVALS}; use a larger dt")
    return T


def _segments(T: np.ndarray, changes: Sequence[float]) -> list[tuple[int, int]]:
    """(first interval, number of intervals) of the stretches between control changes.

    A segment ends where a control may change (a signal breakpoint or a noise sample, all of
    which are grid points) or where the grid spacing changes, so that inside a segment the
    controls are constant and t = a + h τ holds with one (a, h).
    """
    h = np.diff(T)
    tol = 1e-9 * max(1.0, T[-1])
    at_change = np.searchsorted(T, np.asarray(changes, dtype=float) - tol)
    spacing = np.flatnonzero(np.abs(np.diff(h)) > 1e-9 * h[1:]) + 1
    starts = np.unique(np.r_[0, at_change, spacing])
    starts = starts[starts < h.size]
    return list(zip(starts.tolist(), np.diff(np.r_[starts, h.size]).tolist()))


def _segment_controls(
    T: np.ndarray, starts: np.ndarray, signals: Mapping[int, Signal], n_sines: int,
    noise: np.ndarray | None, sample_time: float | None,
) -> np.ndarray:  # fmt: skip
    """Controls without the time map, (nc − 2, segments): signal coefficients and noise."""
    t0 = T[starts]
    n = t0.size
    c0, c1 = np.zeros((n, 12)), np.zeros((n, 12))
    sines = np.zeros((n, 3, n_sines, 12))
    for channel, sig in signals.items():
        seg = np.array(sorted({0.0, *[b for b in sig.breakpoints() if 0.0 < b < T[-1]]}))
        pieces: list[Piece] = [sig.piece(float(s)) for s in seg]
        which = np.searchsorted(seg, t0 + 1e-9 * max(1.0, T[-1]), side="right") - 1
        c0[:, channel] = np.array([pc.c0 for pc in pieces])[which]
        c1[:, channel] = np.array([pc.c1 for pc in pieces])[which]
        for j in range(n_sines):
            for k in range(3):
                vals = np.array([pc.sines[j][k] if j < len(pc.sines) else 0.0 for pc in pieces])
                sines[:, k, j, channel] = vals[which]
    blocks = [c0, c1, sines.reshape(n, -1)]
    if noise is not None and sample_time is not None:
        blocks.append(noise[np.floor(t0 / sample_time + 1e-9).astype(int)])
    return np.hstack(blocks).T


def _out_of_range(x: np.ndarray) -> tuple[int, str] | None:
    """First row index where the state leaves the model's domain, with the reason."""
    checks = (
        (~np.all(np.isfinite(x), axis=1), "non-finite state"),
        (x[:, 11] < 0.0, "H < 0 (ground)"),
        (x[:, 11] > 11000.0, "H > 11000 m"),
        (x[:, 0] <= 0.0, "V <= 0"),
        (np.abs(x[:, 7]) >= 0.5 * math.pi, "|theta| >= 90 deg"),
        (np.abs(x[:, 2]) >= 0.5 * math.pi, "|beta| >= 90 deg"),
    )
    hits = [(int(np.argmax(bad)), reason) for bad, reason in checks if bad.any()]
    return min(hits) if hits else None


def _prepare(
    point: TrimPoint | tuple[np.ndarray, np.ndarray],
    inputs: Mapping[str, Signal] | None,
    model: BeaverModel,
) -> tuple[np.ndarray, np.ndarray, dict[int, Signal]]:
    x0, u0 = operating_point(point, model)
    signals: dict[int, Signal] = {}
    for name, sig in (inputs or {}).items():
        if name not in model.input_names:
            raise ValueError(f"inputs: unknown input {name!r}; valid: {', '.join(model.input_names)}")
        if not isinstance(sig, Signal):
            raise TypeError(f"inputs[{name!r}] = {sig!r} is not a signal (see beaver_cas.signals)")
        signals[model.input_names.index(name)] = sig
    return x0, u0, signals


def _winds(wind: Wind | Sequence[Wind] | None) -> tuple[Wind, ...]:
    winds = () if wind is None else ((wind,) if isinstance(wind, Wind) else tuple(wind))
    for w in winds:
        if not isinstance(w, Wind):
            raise TypeError(f"wind = {w!r} is not a wind model (ConstantWind, BoundaryLayerWind)")
    return winds


def _turbulence_start(turb: Dryden, V: float, rng: np.random.Generator) -> np.ndarray:
    """Filter state drawn from the stationary distribution at airspeed V, so turbulence is stationary from t = 0."""
    sys = turb.filter_system(V)
    P = solve_continuous_lyapunov(sys.A, -sys.B @ sys.B.T)
    return cholesky(P + 1e-12 * np.eye(P.shape[0]), lower=True) @ rng.standard_normal(P.shape[0])


@dataclasses.dataclass
class _Plan:
    """Everything a set of runs needs: simulator, grid, segments and per-run data."""

    sim: _Simulator
    T: np.ndarray
    segments: list[tuple[int, int]]
    z0: np.ndarray  # (runs, nz)
    controls: np.ndarray  # (runs, nc - 2, segments)
    u0: np.ndarray  # (12,)
    rtol: float
    atol: float

    def params(self, run: int, first: int, count: int) -> np.ndarray:
        """Integrator parameters (nc + 12, count) of ``count`` segments from segment ``first``."""
        cols = []
        for j in range(first, first + count):
            start, K = self.segments[j]
            a, h = self.T[start], (self.T[start + K] - self.T[start]) / K
            cols.append(np.r_[a, h, self.controls[run, :, j], self.u0])
        return np.array(cols).T

    def groups(self) -> list[tuple[int, int, int]]:
        """(first segment, number of segments, K) of consecutive segments of equal length K."""
        out: list[tuple[int, int, int]] = []
        for i, (_, K) in enumerate(self.segments):
            if out and out[-1][2] == K:
                out[-1] = (out[-1][0], out[-1][1] + 1, K)
            else:
                out.append((i, 1, K))
        return out

    def integrate(self, runs: Sequence[int]) -> list[tuple[np.ndarray, str | None]]:
        """States at every grid point for each run, stopping where a run leaves the domain."""
        z = [[self.z0[r][None, :]] for r in runs]
        stopped: list[str | None] = [None] * len(runs)
        for first, count, K in self.groups():
            active = [i for i, s in enumerate(stopped) if s is None]
            if not active:
                break
            fn = self.sim.segments(K, count, len(active), self.rtol, self.atol)
            z0 = np.array([z[i][-1][-1] for i in active]).T
            par = np.hstack([self.params(runs[i], first, count) for i in active])
            try:
                (states,) = fn(z0, par)
            except RuntimeError:  # keep what integrates, run by run and segment by segment
                for i in active:
                    sub, stopped[i] = self.integrate_from(runs[i], z[i][-1][-1], first, count, K)
                    z[i].append(sub)
                continue
            per_run = K * count
            for k, i in enumerate(active):
                block = states[:, k * per_run : (k + 1) * per_run].T
                z[i].append(block)
                if _out_of_range(block[:, :12]) is not None:
                    stopped[i] = "left the model's domain"  # the reason is found by _result
        return [(np.vstack(zi), s) for zi, s in zip(z, stopped)]

    def integrate_from(self, run: int, z0: np.ndarray, first: int, count: int, K: int
                       ) -> tuple[np.ndarray, str | None]:  # fmt: skip
        """Segment by segment, to keep what integrates before a CVODES failure."""
        fn = self.sim.segments(K, 1, 1, self.rtol, self.atol)
        out = [z0[None, :]]
        for j in range(first, first + count):
            try:
                (states,) = fn(out[-1][-1], self.params(run, j, 1))
            except RuntimeError as exc:
                start = self.segments[j][0]
                why = f"integrator failed after t = {self.T[start]:.4g} s ({str(exc).splitlines()[-1][:100]})"
                return np.vstack(out[1:]) if len(out) > 1 else np.zeros((0, z0.size)), why
            out.append(states.T)
        return np.vstack(out[1:]), None


def _plan(
    model: BeaverModel,
    point: TrimPoint | tuple[np.ndarray, np.ndarray],
    t_final: float,
    inputs_list: Sequence[Mapping[str, Signal] | None],
    seeds: Sequence[int | None],
    dt: float,
    wind: Wind | Sequence[Wind] | None,
    turbulence: Dryden | None,
    xfix: Any,
    rtol: float,
    atol: float,
    compiled: bool = False,
) -> _Plan:
    t_final, dt, rtol, atol = (require_finite(name, value, positive=True)
                               for name, value in (("t_final", t_final), ("dt", dt), ("rtol", rtol), ("atol", atol)))
    if turbulence is not None and not isinstance(turbulence, Dryden):
        raise TypeError(f"turbulence = {turbulence!r} is not a Dryden model")
    prepared = [_prepare(point, inp, model) for inp in inputs_list]
    x0, u0 = prepared[0][0], prepared[0][1]
    n_sines = max((len(s.piece(float(b)).sines) for _, _, sig in prepared for s in sig.values()
                   for b in (0.0, *s.breakpoints(), t_final)), default=0)  # fmt: skip
    cfg = _Config(tuple(xfix_vector(xfix)), _winds(wind), turbulence, n_sines, bool(compiled))
    sim = _simulator(model, cfg)
    ts = turbulence.sample_time if turbulence else None
    breaks = sorted({b for _, _, sig in prepared for s in sig.values() for b in s.breakpoints() if 0 < b < t_final})
    samples = np.arange(1, int(math.ceil(t_final / ts))) * ts if ts else np.zeros(0)
    changes = np.r_[breaks, samples]
    T = _grid(t_final, dt, changes)
    segments = _segments(T, changes)
    starts = np.array([s for s, _ in segments])
    z0s, controls = [], []
    for (_, _, signals), seed in zip(prepared, seeds):
        rng = np.random.default_rng(seed)
        noise = turbulence.noise(int(math.ceil(t_final / ts)) + 1, rng) if turbulence and ts else None
        z0s.append(np.r_[x0, _turbulence_start(turbulence, x0[0], rng)] if turbulence else x0)
        controls.append(_segment_controls(T, starts, signals, n_sines, noise, ts))
    return _Plan(sim, T, segments, np.array(z0s), np.array(controls), u0, rtol, atol)


def _result(plan: _Plan, run: int, z: np.ndarray, stopped: str | None, model: BeaverModel,
            navs: tuple[Navaid, ...] = ()) -> SimResult:  # fmt: skip
    """The run's result at its grid points, truncated where it left the model's domain."""
    T = plan.T[: len(z)]
    cut = _out_of_range(z[:, :12])
    if cut is not None:
        index, reason = cut
        stopped = f"{reason} at t = {T[index]:.4g} s"
        z, T = z[:index], T[:index]
    n = T.size
    # Right-continuous controls at each grid point: those of the interval that starts there.
    seg_of = np.searchsorted([s for s, _ in plan.segments], np.minimum(np.arange(n), plan.T.size - 2), side="right") - 1
    par = plan.params(run, 0, len(plan.segments))[:, seg_of] if n else np.zeros((plan.sim.nc + 12, 0))
    a, h = par[0], par[1]
    tau = (T - a) / h
    args = (z.T, tau[None, :], par[: plan.sim.nc], par[plan.sim.nc :])
    nav_signals, nav_units = {}, {}
    if navs and n:
        fn, names = nav_function(navs)
        values = np.asarray(fn(z[:, :12].T)[0]).reshape(len(names), n)
        nav_signals = dict(zip(names, values))
        nav_units = {k: unit for item in navs for k, unit in item.units.items()}
    return SimResult(T, z[:, :12], stopped, _Derived(plan.sim, args, model.output_names), nav_signals, nav_units)


class _Derived:
    """Inputs and outputs of a run at its grid points, each evaluated in one mapped call on first use."""

    def __init__(self, sim: _Simulator, args: tuple[np.ndarray, ...], names: tuple[str, ...]) -> None:
        self._sim, self._args, self._names = sim, args, names
        self._n = args[0].shape[1]

    @functools.cached_property
    def u(self) -> np.ndarray:
        (u,) = self._sim.evaluator("u", self._n)(*self._args)
        return u.T

    @functools.cached_property
    def y(self) -> dict[str, np.ndarray]:
        (y,) = self._sim.evaluator("y", self._n)(*self._args)
        return {name: y[i] for i, name in enumerate(self._names)}


def simulate(
    point: TrimPoint | tuple[np.ndarray, np.ndarray],
    t_final: float,
    inputs: Mapping[str, Signal] | None = None,
    dt: float = 0.01,
    wind: Wind | Sequence[Wind] | None = None,
    turbulence: Dryden | None = None,
    xfix: str | Sequence[str] | np.ndarray | None = None,
    seed: int | None = None,
    rtol: float = 1e-8,
    atol: float = 1e-8,
    model: BeaverModel | None = None,
    nav: Navaid | Sequence[Navaid] | None = None,
    compiled: bool = False,
) -> SimResult:
    """Simulate the nonlinear model from an operating point with CVODES.

    Parameters
    ----------
    point : TrimPoint or (x, u)
        Initial state and the constant part of the input.
    t_final : float
        End time [s].
    inputs : dict of input name → Signal, optional
        Deviations added to the point's input (as in FDC), e.g. ``{'de': doublet(...)}``.
    dt : float
        Output spacing [s]; the integrator chooses its own steps. Breakpoints and noise samples
        that fall between output times are added to the output grid.
    wind : Wind or list of Wind, optional
        Deterministic wind fields (Earth frame), summed.
    turbulence : Dryden, optional
        Body-axis turbulence, driven by seeded band-limited white noise.
    xfix : FIXSTATE spec, optional
        States held at their initial values (`xfix_vector`).
    seed : int, optional
        Seed of the turbulence noise (same seed, same run).
    rtol, atol : float
        CVODES tolerances.
    model : BeaverModel, optional
        The bundled Beaver by default.
    nav : ILS, VOR or a sequence of them, optional
        Navaids whose signals become columns of the result (``result.nav``, ``result['eps_gs']``).
    compiled : bool
        Integrate generated C code of the same graph (needs gcc; compiled once per configuration
        into the cache folder of `beaver_cas.codegen.cache_dir`). See ``bench/bench_simulate.py``
        for the measured gain.

    Returns
    -------
    SimResult
        Truncated, with ``stopped`` set, if the run left the model's domain (H < 0, V ≤ 0,
        |θ| or |β| ≥ 90°, H > 11 000 m) or the integrator failed.
    """
    model = model or default_model()
    navs = navaids(nav)
    plan = _plan(model, point, t_final, [inputs], [seed], dt, wind, turbulence, xfix, rtol, atol, compiled)
    ((z, stopped),) = plan.integrate([0])
    return _result(plan, 0, z, stopped, model, navs)


def simulate_batch(
    point: TrimPoint | tuple[np.ndarray, np.ndarray],
    t_final: float,
    inputs: Sequence[Mapping[str, Signal] | None] | None = None,
    seeds: Sequence[int | None] | None = None,
    dt: float = 0.01,
    wind: Wind | Sequence[Wind] | None = None,
    turbulence: Dryden | None = None,
    xfix: str | Sequence[str] | np.ndarray | None = None,
    rtol: float = 1e-8,
    atol: float = 1e-8,
    model: BeaverModel | None = None,
    progress: bool | None = None,
    chunk: int = 16,
    nav: Navaid | Sequence[Navaid] | None = None,
    compiled: bool = False,
) -> list[SimResult]:
    """Many runs (Monte Carlo over seeds and/or input sets) through mapped integrators.

    Give ``seeds`` (one run each), ``inputs`` (a list of input dicts, one run each), or both of
    equal length. All runs share one grid; ``chunk`` runs at a time go through CasADi ``map``
    on two threads, with a progress bar for more than one chunk unless ``progress`` is False.
    Other parameters as for `simulate`.
    """
    model = model or default_model()
    navs = navaids(nav)
    lengths = {len(v) for v in (inputs, seeds) if v is not None}
    if not lengths:
        raise ValueError("simulate_batch needs seeds or inputs (one run per element)")
    if len(lengths) > 1:
        raise ValueError(f"inputs and seeds must have equal lengths, got {len(inputs or [])} and {len(seeds or [])}")
    n_runs = lengths.pop()
    if n_runs < 1:
        raise ValueError("simulate_batch needs at least one run")
    inputs_list = list(inputs) if inputs is not None else [None] * n_runs
    seed_list = list(seeds) if seeds is not None else [None] * n_runs
    plan = _plan(model, point, t_final, inputs_list, seed_list, dt, wind, turbulence, xfix, rtol, atol, compiled)
    chunk = max(1, min(int(chunk), n_runs))
    results: list[SimResult] = []
    show = n_runs > chunk if progress is None else progress
    with Progress(transient=True, disable=not show) as bar:
        task = bar.add_task("simulating", total=n_runs)
        for start in range(0, n_runs, chunk):
            runs = list(range(start, min(start + chunk, n_runs)))
            for run, (z, stopped) in zip(runs, plan.integrate(runs)):
                results.append(_result(plan, run, z, stopped, model, navs))
            bar.advance(task, len(runs))
    return results
