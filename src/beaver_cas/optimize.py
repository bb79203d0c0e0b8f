"""Trajectory optimisation: optimal control of the nonlinear Beaver by IPOPT on the model graph.

`TrajectoryProblem` states an optimal-control problem with named signals, in the spirit of
CasADi's ``Opti``: a start (a `TrimPoint`), terminal conditions and whole-path bounds on any
state, output or free control, and an objective (minimum time, minimum control effort, or a
CasADi expression of named signals). The dynamics are the model's own ``f`` (the graph that trims,
linearises and simulates), so IPOPT gets exact first and second derivatives. Two transcriptions:

- ``'collocation'`` (default): direct collocation, Legendre–Radau of degree `DEGREE` per
  interval (the interval's end is its last collocation point);
- ``'multiple_shooting'``: classic RK4 steps per interval, at least `SUBSTEPS` and at most
  `RK4_MAX_STEP` long at the guessed duration.

The controls are piecewise constant per interval, so that `Trajectory.replay` flies exactly the
optimal inputs through `beaver_cas.simulate` (CVODES). By default every trajectory stays inside
the model's validity: V within the aircraft's envelope (``V_min``–``V_max``), α and β within the
aircraft's validity range (`Aircraft.alpha_range`, `Aircraft.beta_max`: section ``[validity]`` of
its data file; for the Beaver, without a better source, α −5…+20° and |β| ≤ 15°, see
`beaver_cas.aircraft.DEFAULT_VALIDITY`). An unconstrained optimiser otherwise "turns" 90° in under 3 s at
α ≈ 50°, β ≈ −42°.

`heading_change`, `climb` and `glide_path_capture` are the three shipped examples (they back the
command line's ``beaver-cas optimize``).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np
import pandas as pd

from ._checks import require_finite
from ._rk4 import rk4_step
from .environment import Environment
from .errors import OptimizationError
from .model import BeaverModel
from .signals import Piecewise
from .simulate import SimResult, simulate
from .trim import TrimPoint, operating_point
from .trimpoint import resolve_model
from .variables import DISPLAY_DEGREES, DISPLAY_DEGREES_PER_S, N_U, N_X, U, X
from .wind import BoundaryLayerWind, ConstantWind, Wind

METHODS = ("collocation", "multiple_shooting")
"""Transcriptions of `TrajectoryProblem`."""
DEGREE = 3
"""Collocation points per interval (Legendre–Radau)."""
SUBSTEPS = 4
"""Fewest RK4 steps per interval of multiple shooting."""
RK4_MAX_STEP = 0.1
"""Largest RK4 step [s] of multiple shooting at the guessed duration: the Beaver's fastest mode (roll
subsidence, about −10 1/s) needs |λ h| well inside RK4's stability limit 2.8."""
T_RANGE = (0.5, 600.0)
"""Range [s] of a free final time."""
DEFAULT_CONTROLS = ("de", "da", "dr", "pz")
"""Controls free by default; δf and n are held at the start's values unless listed in ``controls``."""
MAX_INTERVALS = 2000
"""Largest number of intervals of one problem."""
VIOLATION_TOL = 1e-6
"""Largest constraint violation accepted at a solution (scaled units: rad, m/s, per 1000 m, ...)."""

_CONTROLS = U.names[U.slice("controls")]
_STATE_SCALE = {"V": 10.0, "alpha": 0.1, "beta": 0.1, "p": 0.5, "q": 0.2, "r": 0.2, "psi": 1.0, "theta": 0.1,
                "phi": 0.5, "xe": 1000.0, "ye": 1000.0, "H": 100.0}  # fmt: skip
_STEADY_STATES = ("V", "alpha", "beta", "p", "q", "r", "theta", "phi")
_OBJECTIVES = ("time", "effort")
_IPOPT_OPTIONS: dict[str, Any] = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.honor_original_bounds": "yes",
    "error_on_fail": False,
}


@dataclasses.dataclass(frozen=True, eq=False)
class Trajectory:
    """An optimal trajectory on the grid of its problem.

    Attributes
    ----------
    t : numpy.ndarray
        Grid times (N + 1,) [s], the interval boundaries.
    x : numpy.ndarray
        States at the grid times (N + 1, 12), SI units and radians.
    u : numpy.ndarray
        Model inputs (N + 1, 12): at row k the control of the interval that starts at ``t[k]``
        (the last row repeats the last interval's), and the wind components.
    y : dict[str, numpy.ndarray]
        Every model output by name at (x, u) of each row, (N + 1,) each.
    cost : float
        The objective's value (e.g. the final time [s] of a minimum-time problem, with the
        control-smoothing term).
    status : str
        IPOPT's return status.
    iterations : int
        IPOPT iterations.
    solve_time : float
        Wall-clock time of the IPOPT solve [s].
    method : str
        The transcription (``'collocation'`` or ``'multiple_shooting'``).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    y: dict[str, np.ndarray]
    cost: float
    status: str
    iterations: int
    solve_time: float
    method: str
    _problem: TrajectoryProblem = dataclasses.field(repr=False)

    @property
    def t_final(self) -> float:
        """Duration of the trajectory [s]."""
        return float(self.t[-1])

    def __getitem__(self, name: str) -> np.ndarray:
        """A state, input or output at the grid times by name."""
        model = self._problem.model
        if name in model.state_names:
            return self.x[:, model.state_names.index(name)]
        if name in model.input_names:
            return self.u[:, model.input_names.index(name)]
        if name in self.y:
            return self.y[name]
        raise KeyError(f"{name!r} is not a state, input or output of the model")

    def to_frame(self, units: bool = True) -> pd.DataFrame:
        """States, inputs and outputs as a DataFrame indexed by time; columns ``'V [m/s]'`` (or ``'V'``)."""
        model = self._problem.model
        names = (*model.state_names, *model.input_names, *model.output_names)
        data = {}
        for name in names:
            unit = model.signal(name).unit
            data[f"{name} [{unit}]" if units and unit else name] = self[name]
        return pd.DataFrame(data, index=pd.Index(self.t, name="t [s]" if units else "t"))

    def replay(self, dt: float = 0.05, rtol: float = 1e-8, atol: float = 1e-8) -> SimResult:
        """Fly the optimal controls open loop through `beaver_cas.simulate` with CVODES.

        Parameters
        ----------
        dt : float
            Output spacing [s] (the grid times are breakpoints of the inputs and always integrated to).
        rtol, atol : float
            CVODES tolerances.

        Returns
        -------
        SimResult
            The simulated run from the problem's start, with its wind, for ``t_final`` seconds.
        """
        prob = self._problem
        u0 = prob.start.u
        inputs = {}
        for name in prob.controls:
            j = prob.model.input_names.index(name)
            levels = self.u[:-1, j] - u0[j]
            inputs[name] = Piecewise((-math.inf, *map(float, self.t[1:-1])), tuple(map(float, levels)),
                                     (0.0,) * levels.size)  # fmt: skip
        return simulate(prob.start, self.t_final, inputs, dt=dt, wind=prob.wind, model=prob.model, rtol=rtol,
                        atol=atol, method="cvodes")  # fmt: skip

    def plot(self, path: str | None = None, signals: Sequence[str] = ()):  # type: ignore[no-untyped-def]
        """Panels of V, α, β, p, q, r, ψ, θ, φ, H, the free controls, then ``signals``.

        Angles in degrees, controls as steps. Saves a PNG when ``path`` is given; returns the
        matplotlib Figure.
        """
        import matplotlib

        if path is not None:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        model = self._problem.model
        names = ["V", "alpha", "beta", "p", "q", "r", "psi", "theta", "phi", "H", *self._problem.controls, *signals]
        cols = 4
        rows = math.ceil(len(names) / cols)
        fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.4 * rows), sharex=True, squeeze=False)
        for ax, name in zip(axes.flat, names):
            values, unit = self[name], model.signal(name).unit
            if name in DISPLAY_DEGREES or unit == "rad":
                values, unit = np.degrees(values), "deg"
            elif name in DISPLAY_DEGREES_PER_S or unit == "rad/s":
                values, unit = np.degrees(values), "deg/s"
            if name in self._problem.controls:
                ax.step(self.t, values, where="post", lw=1.2)
            else:
                ax.plot(self.t, values, lw=1.2, marker=".", ms=3)
            ax.set_title(f"{name} [{unit}]" if unit and unit != "-" else name, fontsize=10)
            ax.grid(True, alpha=0.3)
        for ax in axes.flat[len(names) :]:
            ax.set_visible(False)
        for ax in axes[-1]:
            ax.set_xlabel("t [s]")
        fig.suptitle(f"{self.method}: cost {self.cost:.4g}, {self.iterations} IPOPT iterations")
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=110)
        return fig


@dataclasses.dataclass(frozen=True)
class _Group:
    """A named block of NLP constraints g (scaled: physical = ``scale`` · g) for the failure report."""

    kind: str  # 'dynamics', 'final', 'bound', 'steady'
    name: str
    rows: slice
    lo: float
    hi: float
    scale: np.ndarray
    unit: str
    times: np.ndarray


@dataclasses.dataclass
class _Nlp:
    """The transcribed problem: IPOPT solver, bounds, layout of the decision vector."""

    solver: ca.Function
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    groups: list[_Group]
    unpack: ca.Function  # w -> (X nodes (12, N+1), XC (12, d N) or empty, C (nc, N), T)
    x_guess: Callable[[], np.ndarray]


class TrajectoryProblem:
    """An optimal-control problem of the Beaver from a trimmed start, with named signals.

    Parameters
    ----------
    start : TrimPoint
        The initial state; its controls are the reference of ``'effort'`` and the held value of
        every control not in ``controls``.
    t_final : float or None
        Duration [s]; None for a free final time within `T_RANGE`.
    n_intervals : int
        Intervals of the grid (≥ 2); the controls are constant on each.
    method : ``'collocation'`` or ``'multiple_shooting'``
        Transcription (see the module docstring).
    controls : sequence of str
        The free controls, names of δe, δa, δr, δf, n, p_z (default `DEFAULT_CONTROLS`), bounded by
        the aircraft's limits.
    wind : ConstantWind or BoundaryLayerWind, optional
        A steady wind field (Earth axes, rotated with the attitude; its rate along the motion
        enters the wind force exactly, as in `beaver_cas.simulate`).
    model : BeaverModel, optional
        The model; the bundled Beaver by default. It must be the one ``start`` was trimmed for.
    t_guess : float, optional
        Duration [s] of the simulation of the start that is the initial guess, and the guessed
        final time of a free-time problem; ``t_final`` or 20 s by default.
    smoothing : float
        Weight (≥ 0) of Σ ((c_{k+1} − c_k) / span)² over the interval controls, added to the
        objective to make a bang-bang optimum unique (span: the control's range of limits).
    max_iter : int
        Largest number of IPOPT iterations.
    """

    def __init__(
        self,
        start: TrimPoint,
        t_final: float | None = None,
        n_intervals: int = 60,
        *,
        method: str = "collocation",
        controls: Sequence[str] = DEFAULT_CONTROLS,
        wind: Wind | None = None,
        model: BeaverModel | None = None,
        t_guess: float | None = None,
        smoothing: float = 1e-3,
        max_iter: int = 1000,
    ) -> None:
        self.model = resolve_model(model)
        if not isinstance(start, TrimPoint):
            raise TypeError(f"start = {start!r} must be a TrimPoint (from beaver_cas.trim)")
        operating_point(start, self.model)
        self.start = start
        self.t_final = None if t_final is None else _duration("t_final", t_final)
        self.n_intervals = _count("n_intervals", n_intervals, 2, MAX_INTERVALS)
        if method not in METHODS:
            raise ValueError(f"method = {method!r} is not a transcription; valid: {', '.join(METHODS)}")
        self.method = method
        if isinstance(controls, str) or not isinstance(controls, Sequence):
            raise TypeError(f"controls = {controls!r} must be a sequence of control names ({', '.join(_CONTROLS)})")
        for name in controls:
            if name not in _CONTROLS:
                raise ValueError(f"controls: {name!r} is not a control; valid: {', '.join(_CONTROLS)}")
        if not controls or len(set(controls)) != len(controls):
            raise ValueError(f"controls = {tuple(controls)!r} must name at least one control, each once")
        self.controls = tuple(c for c in _CONTROLS if c in controls)
        if wind is not None and not isinstance(wind, (ConstantWind, BoundaryLayerWind)):
            raise TypeError(f"wind = {wind!r} must be a ConstantWind, a BoundaryLayerWind or None (a steady field)")
        self.wind = wind
        self.t_guess = _duration("t_guess", t_guess if t_guess is not None else (self.t_final or 20.0))
        if self.t_final is None and not T_RANGE[0] <= self.t_guess <= T_RANGE[1]:
            raise ValueError(f"t_guess = {self.t_guess!r} s is outside the free final time's range {T_RANGE} s")
        self.smoothing = require_finite("smoothing", smoothing)
        if self.smoothing < 0.0:
            raise ValueError(f"smoothing = {smoothing!r} must be >= 0")
        self.max_iter = _count("max_iter", max_iter, 1, 100_000)

        ac = self.model.aircraft
        alpha_range = ac.alpha_range
        beta_max = ac.beta_max
        self._limits = {k: v for k, v in ac.limits.input_bounds().items() if k in self.controls}
        self._bounds: dict[str, tuple[float, float]] = {
            "V": (ac.V_min, ac.V_max), "alpha": alpha_range, "beta": (-beta_max, beta_max), **self._limits,
        }  # fmt: skip
        self._final: dict[str, tuple[float, float]] = {}
        self._steady: float | None = None
        self._objective: tuple[str, Callable[[Mapping[str, ca.SX]], Any] | None] = (
            ("time", None) if self.t_final is None else ("effort", None)
        )
        self._nlp: _Nlp | None = None
        self._warm: np.ndarray | None = None
        self._symbols = _Symbols(self.model, self.start, self.controls, self.wind)

    # -- stating the problem ------------------------------------------------------------------------
    def final(self, **targets: float | tuple[float, float]) -> TrajectoryProblem:
        """Terminal conditions: ``name=value`` or ``name=(lo, hi)`` for states, outputs or free controls.

        An output (and a free control) at the end is taken with the last interval's control.
        Returns the problem, for chaining.
        """
        for name, target in targets.items():
            self._check_name(name, "final")
            if isinstance(target, tuple):
                if len(target) != 2:
                    raise ValueError(f"final {name} = {target!r} must be a number or a (lo, hi) pair")
                lo, hi = _interval(f"final {name}", *target)
            else:
                lo = hi = require_finite(f"final {name}", target)
            self._final[name] = (lo, hi)
        self._nlp = None
        return self

    def bound(self, name: str, lo: float, hi: float) -> TrajectoryProblem:
        """Bound a state, output or free control over the whole path: lo ≤ name ≤ hi (±inf for one side).

        States are bounded at every grid and collocation point, outputs at every grid time on both
        sides of a control jump. A bound on V, α or β replaces the default validity range; a bound
        on a control must lie within the aircraft's limits. Returns the problem, for chaining.
        """
        self._check_name(name, "name")
        lo, hi = _interval(f"bound {name}", lo, hi)
        if name in self._limits:
            lim_lo, lim_hi = self._limits[name]
            if lo < lim_lo or hi > lim_hi:
                raise ValueError(f"bound {name} = ({lo!r}, {hi!r}) reaches outside the aircraft's limits "
                                 f"[{lim_lo:g}, {lim_hi:g}] {self.model.signal(name).unit}; the simulator would "
                                 "saturate the control")  # fmt: skip
        self._bounds[name] = (lo, hi)
        self._nlp = None
        return self

    def steady_end(self, tol: float = 1e-6) -> TrajectoryProblem:
        """Require a steady end: |ẋ| of V, α, β, p, q, r, θ, φ at the end ≤ ``tol`` (SI units per second).

        That is a trim of straight or turning flight (ψ̇ stays free), and the end's ẋ is taken with
        the last interval's control, so that control trims the end state. Returns the problem, for
        chaining.
        """
        self._steady = require_finite("tol", tol, positive=True)
        self._nlp = None
        return self

    def minimize(
        self, objective: str | Callable[[Mapping[str, ca.SX]], Any], *, at_end: bool = False
    ) -> TrajectoryProblem:
        """Set the objective.

        Parameters
        ----------
        objective : ``'time'``, ``'effort'`` or callable
            ``'time'``: the final time (needs ``t_final=None``). ``'effort'``: ∫ Σ ((c − c₀)/span)² dt
            over the free controls c (c₀ the start's, span the range of limits) [s]. A callable
            gets a mapping of every state, input and output name to its CasADi symbol and returns
            a scalar CasADi expression: integrated over time, or taken at the end with ``at_end``.
        at_end : bool
            Use the callable's value at the end (a terminal cost) instead of its time integral.

        Returns the problem, for chaining.
        """
        if isinstance(objective, str):
            if objective not in _OBJECTIVES:
                raise ValueError(f"objective = {objective!r}; valid: 'time', 'effort' or a callable")
            if objective == "time" and self.t_final is not None:
                raise ValueError(f"objective = 'time' needs a free final time, but t_final = {self.t_final!r} s")
            self._objective = (objective, None)
        elif callable(objective):
            self._symbols.scalar(objective, "objective")
            self._objective = ("end" if at_end else "integral", objective)
        else:
            raise TypeError(f"objective = {objective!r} must be 'time', 'effort' or a callable")
        self._nlp = None
        return self

    def _check_name(self, name: str, parameter: str) -> None:
        model = self.model
        if name in model.state_names or name in model.output_names or name in self.controls:
            return
        if name in model.input_names:
            raise ValueError(f"{parameter} = {name!r} is an input held at the start's value; free it with "
                             f"controls=(..., {name!r}) (free: {', '.join(self.controls)})")  # fmt: skip
        raise ValueError(f"{parameter} = {name!r} is not a state, output or control of the model; see "
                         "BeaverModel.state_names, output_names and input_names")  # fmt: skip

    # -- solving ------------------------------------------------------------------------------------
    def solve(self) -> Trajectory:
        """Solve the problem by IPOPT (the NLP is built on the first call and reused).

        A second call starts from the previous solution.

        Raises
        ------
        OptimizationError
            IPOPT did not converge, or the returned point violates a constraint; the message
            names IPOPT's status and each violated constraint.
        ValueError
            The start lies outside a path bound.
        """
        if self._nlp is None:
            self._check_start()
            self._nlp = self._build()
            self._warm = None
        nlp = self._nlp
        w0 = self._warm if self._warm is not None else nlp.x_guess()
        tic = time.perf_counter()
        sol = nlp.solver(x0=w0, lbx=nlp.lbx, ubx=nlp.ubx, lbg=nlp.lbg, ubg=nlp.ubg)
        solve_time = time.perf_counter() - tic
        stats = nlp.solver.stats()
        status, iterations = str(stats["return_status"]), int(stats["iter_count"])
        w = np.asarray(sol["x"]).ravel()
        violations = self._violations(nlp, w, np.asarray(sol["g"]).ravel())
        if not stats["success"] or violations:
            raise OptimizationError(status, iterations, violations)
        self._warm = w
        X, _XC, C, T = (np.asarray(v) for v in nlp.unpack(w))
        t = np.linspace(0.0, T.item(), self.n_intervals + 1)
        C_nodes = np.hstack([C, C[:, -1:]])
        u = np.asarray(self._symbols.inputs(X, C_nodes)).T
        y_all = np.asarray(self.model.outputs(X, u.T))
        y = {name: y_all[i] for i, name in enumerate(self.model.output_names)}
        return Trajectory(t, X.T.copy(), u, y, float(sol["f"]), status, iterations, solve_time, self.method, self)

    def _check_start(self) -> None:
        x0 = self.start.x
        values = self._symbols.values(x0, self._symbols.c_ref)
        for name, (lo, hi) in self._bounds.items():
            if name in self._limits:
                continue
            value = values[name]
            if not lo <= value <= hi:
                raise ValueError(f"start: {name} = {value:.6g} {self.model.signal(name).unit} is outside the bound "
                                 f"[{lo:.6g}, {hi:.6g}]; the problem cannot be feasible")  # fmt: skip

    def _violations(self, nlp: _Nlp, w: np.ndarray, g: np.ndarray) -> tuple[str, ...]:
        out = []
        for grp in nlp.groups:
            vals = g[grp.rows]
            over = np.maximum(nlp.lbg[grp.rows] - vals, vals - nlp.ubg[grp.rows])
            if not over.size or over.max() <= VIOLATION_TOL:
                continue
            k = int(np.argmax(over))
            amount = float(over[k] * grp.scale[k])
            value = float(vals[k] * grp.scale[k])
            if grp.kind == "dynamics":
                out.append(f"dynamics ({self.method} defects) off by up to {amount:.3g} {grp.unit} in {grp.name} "
                           f"at t = {grp.times[k]:.3g} s")  # fmt: skip
            elif grp.kind == "final" and grp.lo == grp.hi:
                out.append(f"final {grp.name} off by {value - grp.lo:+.3g} {grp.unit} (target {grp.lo:.6g})")
            elif grp.kind == "steady":
                out.append(f"steady end {grp.name}_dot = {value:.3g} {grp.unit}/s outside +-{grp.hi:.3g}")
            else:
                side = f">= {grp.lo:.6g}" if value < grp.lo else f"<= {grp.hi:.6g}"
                where = f" at t = {grp.times[k]:.3g} s" if grp.kind == "bound" else ""
                out.append(f"{grp.kind} {grp.name} {side} violated by {amount:.3g} {grp.unit}{where}")
        return tuple(out)

    def _build(self) -> _Nlp:
        """Transcribe the problem into an IPOPT NLP (scaled decision variables, named constraint groups)."""
        sym = self._symbols
        model, N, nc = self.model, self.n_intervals, len(self.controls)
        free_time = self.t_final is None
        x_ref, S = sym.x_ref, sym.x_scale
        c_ref, Sc = sym.c_ref, sym.c_scale

        Z = ca.MX.sym("Z", N_X, N + 1)
        W = ca.MX.sym("W", nc, N)
        tau = ca.MX.sym("tau") if free_time else ca.MX(1.0)
        T = (self.t_guess if free_time else self.t_final) * tau
        X = ca.repmat(ca.DM(x_ref), 1, N + 1) + ca.repmat(ca.DM(S), 1, N + 1) * Z
        C = ca.repmat(ca.DM(c_ref), 1, N) + ca.repmat(ca.DM(Sc), 1, N) * W
        h = T / N
        running = self._running()
        groups: list[_Group] = []
        g_parts: list[ca.MX] = []
        lbg: list[np.ndarray] = []
        ubg: list[np.ndarray] = []
        t_nodes = np.linspace(0.0, self.t_guess if free_time else self.t_final, N + 1)
        row = 0

        def add(kind: str, name: str, expr: ca.MX, lo: np.ndarray, hi: np.ndarray, scale: np.ndarray, unit: str,
                times: np.ndarray) -> None:  # fmt: skip
            nonlocal row
            n = expr.numel()
            groups.append(_Group(kind, name, slice(row, row + n), float(lo[0]), float(hi[0]), scale, unit, times))
            g_parts.append(ca.vec(expr))
            lbg.append(lo)
            ubg.append(hi)
            row += n

        if self.method == "collocation":
            ZC = ca.MX.sym("ZC", N_X, DEGREE * N)
            XC = ca.repmat(ca.DM(x_ref), 1, DEGREE * N) + ca.repmat(ca.DM(S), 1, DEGREE * N) * ZC
            step = sym.collocation(running).map(N)
            defects, x_end, quad = step(X[:, :N], XC, C, ca.repmat(h, 1, N))
            XC_var: ca.MX = ZC
        else:
            XC_var = ca.MX(N_X, 0)
            substeps = max(SUBSTEPS, math.ceil(t_nodes[-1] / N / RK4_MAX_STEP))
            step = sym.rk4(running, substeps).map(N)
            x_end, quad = step(X[:, :N], C, ca.repmat(h, 1, N))
            defects = ca.MX(N_X, 0)
        continuity = (X[:, 1:] - x_end) / ca.repmat(ca.DM(S), 1, N)
        all_defects = ca.horzcat(defects, continuity)
        n_def = all_defects.shape[1]
        defect_times = np.r_[np.repeat(t_nodes[:-1], defects.shape[1] // N), t_nodes[1:]]
        for i, name in enumerate(model.state_names):
            zeros = np.zeros(n_def)
            add("dynamics", name, all_defects[i, :], zeros, zeros, np.full(n_def, S[i]), model.signal(name).unit,
                defect_times)  # fmt: skip

        x_last, c_last = X[:, N], C[:, N - 1]
        for name, (lo, hi) in self._final.items():
            value = sym.select([name])(x_last, c_last)
            scale = S[model.state_names.index(name)] if name in model.state_names else 1.0
            add("final", name, value / scale, np.array([lo / scale]), np.array([hi / scale]), np.array([scale]),
                model.signal(name).unit, t_nodes[-1:])  # fmt: skip
        if self._steady is not None:
            xdot = sym.xdot(x_last, c_last)
            for name in _STEADY_STATES:
                i = model.state_names.index(name)
                tol = np.array([self._steady])
                add("steady", name, xdot[i], -tol, tol, np.ones(1), model.signal(name).unit, t_nodes[-1:])

        path_outputs = [n for n in self._bounds if n in model.output_names]
        if path_outputs:
            fn = sym.select(path_outputs)
            right = fn.map(N)(X[:, :N], C)
            left = fn.map(N)(X[:, 1:], C)
            needs_c0 = [bool(ca.depends_on(sym.expression(n), sym.c)) for n in path_outputs]
            for i, name in enumerate(path_outputs):
                lo, hi = self._bounds[name]
                first = 0 if needs_c0[i] else 1
                values = ca.horzcat(right[i, first:], left[i, :])
                times = np.r_[t_nodes[first:-1], t_nodes[1:]]
                n = values.numel()
                add("bound", name, values, np.full(n, lo), np.full(n, hi), np.ones(n), model.signal(name).unit, times)

        # variable bounds (scaled): states at nodes 1..N and collocation points, controls, time
        x_lo = np.full(N_X, -np.inf)
        x_hi = np.full(N_X, np.inf)
        for name, (lo, hi) in self._bounds.items():
            if name in model.state_names:
                i = model.state_names.index(name)
                x_lo[i], x_hi[i] = (lo - x_ref[i]) / S[i], (hi - x_ref[i]) / S[i]
        n_xc = XC_var.shape[1]
        z_lo = np.column_stack([np.zeros(N_X), np.tile(x_lo[:, None], (1, N))])
        z_hi = np.column_stack([np.zeros(N_X), np.tile(x_hi[:, None], (1, N))])
        c_lo = np.array([(self._bounds[c][0] - c_ref[i]) / Sc[i] for i, c in enumerate(self.controls)])
        c_hi = np.array([(self._bounds[c][1] - c_ref[i]) / Sc[i] for i, c in enumerate(self.controls)])
        t_lo = [T_RANGE[0] / self.t_guess] if free_time else []
        t_hi = [T_RANGE[1] / self.t_guess] if free_time else []
        lbx = np.concatenate([z_lo.ravel("F"), np.tile(x_lo, n_xc), np.tile(c_lo, N), t_lo])
        ubx = np.concatenate([z_hi.ravel("F"), np.tile(x_hi, n_xc), np.tile(c_hi, N), t_hi])
        w = ca.vertcat(ca.vec(Z), ca.vec(XC_var), ca.vec(W), *([tau] if free_time else []))

        objective, fn = self._objective
        dC = W[:, 1:] - W[:, :-1]
        J = self.smoothing * ca.sumsqr(dC) / 4.0  # W is scaled by the half span
        if objective == "time":
            J = J + T
        elif objective == "end":
            J = J + sym.scalar(fn, "objective")(x_last, c_last)  # type: ignore[arg-type]
        else:
            J = J + ca.sum2(quad)
        # Collocation evaluates each f once per point: expanded to one SX graph it solves about three
        # times faster; the nested RK4 steps of multiple shooting would take seconds to expand.
        options = {**_IPOPT_OPTIONS, "ipopt.max_iter": self.max_iter, "expand": self.method == "collocation"}
        solver = ca.nlpsol("trajectory", "ipopt", {"x": w, "f": J, "g": ca.vertcat(*g_parts)}, options)
        XC_phys = ca.repmat(ca.DM(x_ref), 1, n_xc) + ca.repmat(ca.DM(S), 1, n_xc) * XC_var if n_xc else XC_var
        unpack = ca.Function("unpack", [w], [X, XC_phys, C, T])
        return _Nlp(solver, lbx, ubx, np.concatenate(lbg), np.concatenate(ubg), groups, unpack,
                    lambda: self._guess(n_xc, free_time))  # fmt: skip

    def _running(self) -> ca.Function:
        """The running cost L(x, c) integrated over time (zero for minimum time or a terminal cost)."""
        objective, fn = self._objective
        sym = self._symbols
        if objective == "effort":
            span = np.array([hi - lo for lo, hi in self._limits.values()])
            expr = ca.sumsqr((sym.c - sym.c_ref) / span)
            return ca.Function("L", [sym.x, sym.c], [expr])
        if objective == "integral":
            return sym.scalar(fn, "objective")  # type: ignore[arg-type]
        return ca.Function("L", [sym.x, sym.c], [ca.SX(0.0)])

    def _guess(self, n_xc: int, free_time: bool) -> np.ndarray:
        """Initial guess: a simulation of the start with its own controls, sampled on the grid."""
        sym, N = self._symbols, self.n_intervals
        T = self.t_guess
        run = simulate(self.start, T, dt=min(0.05, T / (4 * N)), model=self.model, wind=self.wind, compiled=False)
        t_nodes = np.linspace(0.0, T, N + 1)
        tau = np.asarray(ca.collocation_points(DEGREE, "radau"))
        t_coll = (t_nodes[:-1, None] + tau[None, :] * (T / N)).ravel()[:n_xc]
        end = run.t[-1]

        def sample(times: np.ndarray) -> np.ndarray:
            x = np.column_stack([np.interp(np.minimum(times, end), run.t, run.x[:, i]) for i in range(N_X)])
            return ((x - sym.x_ref) / sym.x_scale).T

        Z = sample(t_nodes)
        Z[:, 0] = 0.0
        parts = [Z.ravel("F"), sample(t_coll).ravel("F") if n_xc else np.zeros(0), np.zeros(len(self.controls) * N)]
        return np.concatenate([*parts, [1.0] if free_time else []])


class _Symbols:
    """The model graph in the problem's variables: x (12) and the free controls c, with the wind."""

    def __init__(self, model: BeaverModel, start: TrimPoint, controls: tuple[str, ...], wind: Wind | None) -> None:
        self.model = model
        self.x = ca.SX.sym("x", N_X)
        self.c = ca.SX.sym("c", len(controls))
        held = ca.SX(start.u[U.slice("controls")])  # δe … p_z: the start's, but for the free controls
        for k, name in enumerate(controls):
            held[_CONTROLS.index(name)] = self.c[k]
        if wind is None:
            u = ca.vertcat(held, ca.SX.zeros(N_U - held.numel()))
        else:
            t = ca.SX.sym("t")
            wind_body = ca.SX.zeros(len(U.names[U.slice("wind")]))
            u, _ = Environment((wind,), None).model_inputs(model, self.x, held, wind_body, t, ca.SX(0, 1), ca.SX(0, 1),
                                                          ca.DM.ones(N_X), self.x[X.index("V")])  # fmt: skip
        self.u = u
        self.xdot_expr = model.f(self.x, u)
        y = model.outputs(self.x, u)
        names = (*model.state_names, *model.input_names, *model.output_names)
        values = [*ca.vertsplit(self.x), *ca.vertsplit(u), *ca.vertsplit(y)]
        self.named: dict[str, ca.SX] = dict(zip(names, values))
        self.inputs = ca.Function("u", [self.x, self.c], [u])
        self.xdot = ca.Function("xdot", [self.x, self.c], [self.xdot_expr])
        self._all = ca.Function("signals", [self.x, self.c], [ca.vertcat(*values)])
        self._names = names
        self.x_ref = np.asarray(start.x, dtype=float)
        self.x_scale = np.array([_STATE_SCALE[n] for n in model.state_names])
        limits = model.aircraft.limits.input_bounds()
        self.c_ref = np.asarray(start.u, dtype=float)[[U.index(c) for c in controls]]
        self.c_scale = np.array([(limits[c][1] - limits[c][0]) / 2.0 for c in controls])

    def expression(self, name: str) -> ca.SX:
        """The CasADi expression of a named signal."""
        return self.named[name]

    def select(self, names: Sequence[str]) -> ca.Function:
        """(x, c) → the named signals."""
        return ca.Function("select", [self.x, self.c], [ca.vertcat(*(self.named[n] for n in names))])

    def values(self, x: np.ndarray, c: np.ndarray) -> dict[str, float]:
        """Every named signal at one point (x, c)."""
        return dict(zip(self._names, np.asarray(self._all(x, c)).ravel().tolist()))

    def scalar(self, fn: Callable[[Mapping[str, ca.SX]], Any], parameter: str) -> ca.Function:
        """(x, c) → the scalar that ``fn`` makes of the named symbols."""
        value = fn(dict(self.named))
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            value = ca.SX(float(value))
        if not isinstance(value, ca.SX) or value.numel() != 1:
            raise TypeError(f"{parameter}: the callable returned {value!r}; it must return a scalar CasADi expression "
                            "of the symbols it is given")  # fmt: skip
        return ca.Function("L", [self.x, self.c], [value])

    def collocation(self, running: ca.Function) -> ca.Function:
        """One Radau interval: (x0, XC (12, d), c, h) → scaled defects (12, d), x at the end, ∫L dt."""
        tau = np.r_[0.0, np.asarray(ca.collocation_points(DEGREE, "radau"))]
        d = DEGREE
        Cm = np.zeros((d + 1, d + 1))
        B = np.zeros(d + 1)
        for j in range(d + 1):
            basis = np.poly1d([1.0])
            for r in range(d + 1):
                if r != j:
                    basis *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
            Cm[j] = np.polyder(basis)(tau)
            B[j] = np.polyint(basis)(1.0)
        x0 = ca.SX.sym("x0", N_X)
        XC = ca.SX.sym("XC", N_X, d)
        h = ca.SX.sym("h")
        pts = ca.horzcat(x0, XC)
        scale = ca.DM(self.x_scale)
        defects, quad = [], 0
        for r in range(1, d + 1):
            slope = pts @ ca.DM(Cm[:, r])
            defects.append((h * self.xdot(XC[:, r - 1], self.c) - slope) / scale)
            quad += B[r] * h * running(XC[:, r - 1], self.c)
        return ca.Function("radau", [x0, XC, self.c, h], [ca.horzcat(*defects), XC[:, d - 1], quad])

    def rk4(self, running: ca.Function, substeps: int) -> ca.Function:
        """One interval of ``substeps`` RK4 steps: (x0, c, h) → x at the end, ∫L dt."""
        x0 = ca.SX.sym("x0", N_X)
        h = ca.SX.sym("h")
        dt = h / substeps

        def rate(z: ca.SX, _s: ca.SX) -> ca.SX:
            return ca.vertcat(self.xdot(z[:N_X], self.c), running(z[:N_X], self.c))

        z = ca.vertcat(x0, 0.0)
        for _ in range(substeps):
            z = rk4_step(rate, z, dt)
        return ca.Function("rk4", [x0, self.c, h], [z[:N_X], z[N_X]])


def _duration(name: str, value: object) -> float:
    return require_finite(name, value, positive=True)


def _count(name: str, value: object, lo: int, hi: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} = {value!r} must be an int in [{lo}, {hi}]")
    if not lo <= value <= hi:
        raise ValueError(f"{name} = {value!r} is outside the valid range [{lo}, {hi}]")
    return int(value)


def _interval(name: str, lo: object, hi: object) -> tuple[float, float]:
    values = []
    for side, v in (("lo", lo), ("hi", hi)):
        number = float(v) if isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool) else None
        if number is None or math.isnan(number):
            raise ValueError(f"{name}: {side} = {v!r} must be a number (+-inf for no bound)")
        values.append(number)
    if values[0] > values[1]:
        raise ValueError(f"{name}: lo = {values[0]!r} must not exceed hi = {values[1]!r}")
    if values[0] == math.inf or values[1] == -math.inf:
        raise ValueError(f"{name}: ({values[0]!r}, {values[1]!r}) admits no value")
    return values[0], values[1]


# -- the shipped examples --------------------------------------------------------------------------
def heading_change(
    point: TrimPoint,
    turn: float,
    bank_max: float,
    *,
    dH_max: float = 10.0,
    nz_max: float = 2.0,
    n_intervals: int = 30,
    method: str = "collocation",
    wind: Wind | None = None,
    model: BeaverModel | None = None,
) -> Trajectory:
    """Minimum-time heading change at constant altitude.

    Parameters
    ----------
    point : TrimPoint
        The start.
    turn : float
        Heading change [rad], positive to the right.
    bank_max : float
        Largest |φ| on the way [rad], in (0, 90°).
    dH_max : float
        Largest |H − H₀| on the way [m]; the end is at H₀.
    nz_max : float
        Largest load factor n_z [g].
    n_intervals, method, wind, model
        As for `TrajectoryProblem`.
    """
    turn = require_finite("turn", turn)
    if turn == 0.0:
        raise ValueError("turn = 0.0 rad: nothing to optimise; give a heading change")
    bank_max = require_finite("bank_max", bank_max, positive=True)
    if bank_max >= math.pi / 2:
        raise ValueError(f"bank_max = {bank_max!r} rad is outside the valid range (0, pi/2)")
    dH_max = require_finite("dH_max", dH_max, positive=True)
    nz_max = require_finite("nz_max", nz_max, positive=True)
    start = point.values()
    psi0, H0, V0 = start["psi"], start["H"], start["V"]
    rate = 9.80665 * math.tan(bank_max) / V0
    guess = min(max(1.5 * abs(turn) / rate, 2 * T_RANGE[0]), T_RANGE[1])
    prob = TrajectoryProblem(point, None, n_intervals, method=method, wind=wind, model=model, t_guess=guess)
    prob.final(psi=psi0 + turn, H=H0)
    prob.bound("phi", -bank_max, bank_max).bound("H", max(H0 - dH_max, 0.0), H0 + dH_max).bound("nz", -math.inf, nz_max)
    return prob.minimize("time").solve()


def climb(
    point: TrimPoint,
    dH: float,
    *,
    bank_max: float = math.radians(10.0),
    sideslip_max: float = math.radians(2.0),
    n_intervals: int = 40,
    method: str = "collocation",
    wind: Wind | None = None,
    model: BeaverModel | None = None,
) -> Trajectory:
    """Minimum-time climb by ``dH`` [m] (> 0), wings level and coordinated, back on the start's heading.

    Parameters
    ----------
    point : TrimPoint
        The start.
    dH : float
        Height to gain [m].
    bank_max, sideslip_max : float
        Largest |φ| and |β| on the way [rad]. Without them the optimiser rolls and sideslips to the
        validity limits for about 1.5 % less time (from the β² terms of the polynomials), on a
        path whose open-loop replay diverges.
    n_intervals, method, wind, model
        As for `TrajectoryProblem`.
    """
    dH = require_finite("dH", dH, positive=True)
    bank_max = require_finite("bank_max", bank_max, positive=True)
    sideslip_max = require_finite("sideslip_max", sideslip_max, positive=True)
    psi0, H0 = (point.values()[name] for name in ("psi", "H"))
    guess = min(max(dH / 5.0, 2 * T_RANGE[0]), T_RANGE[1])
    prob = TrajectoryProblem(point, None, n_intervals, method=method, wind=wind, model=model, t_guess=guess)
    prob.final(H=H0 + dH, psi=psi0, phi=0.0)
    prob.bound("phi", -bank_max, bank_max).bound("beta", -sideslip_max, sideslip_max)
    return prob.minimize("time").solve()


def glide_path_capture(
    point: TrimPoint,
    gamma: float = math.radians(-3.0),
    t_final: float = 30.0,
    *,
    n_intervals: int = 30,
    method: str = "collocation",
    wind: Wind | None = None,
    model: BeaverModel | None = None,
) -> Trajectory:
    """Minimum-effort capture of a glide path: flight-path angle ``gamma`` [rad] and a steady end after ``t_final`` [s].

    The end is steady (`TrajectoryProblem.steady_end`), straight and wings level (φ = r = 0), at
    the start's heading and airspeed: the trim of that descent. ``n_intervals``, ``method``,
    ``wind``, ``model`` as for `TrajectoryProblem`.
    """
    gamma = require_finite("gamma", gamma)
    if not -math.pi / 6 <= gamma <= math.pi / 6:
        raise ValueError(f"gamma = {gamma!r} rad is outside the valid range [-pi/6, pi/6]")
    prob = TrajectoryProblem(point, t_final, n_intervals, method=method, wind=wind, model=model)
    start = point.values()
    prob.final(gamma=gamma, V=start["V"], psi=start["psi"], phi=0.0, r=0.0).steady_end()
    return prob.minimize("effort").solve()
