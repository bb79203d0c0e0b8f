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

`solve` always starts from the same initial guess (a simulation of the start with its own
controls), so solving a problem twice gives the same trajectory to the bit; a warm start from an
earlier solution is explicit: ``solve(warm_start=trajectory)``. One problem may be solved from
several threads: its IPOPT instance is not re-entrant, so the solves (and changes to the problem)
take turns; for solves in parallel give each thread its own problem.

`heading_change`, `climb` and `glide_path_capture` are the three shipped examples (they back the
command line's ``beaver-cas optimize``); their arguments have documented ranges (`TURN_MAX`,
`BANK_MAX`, ...) and are refused outside them with a `ParameterError` naming the argument.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, ClassVar

import casadi as ca
import numpy as np

from ._checks import require_bool, require_finite, require_int, require_range
from ._rk4 import rk4_step
from .atmosphere import G0, H_MAX
from .environment import Environment
from .errors import OptimizationError, ParameterError, ParameterTypeError
from .model import BeaverModel, resolve_model
from .results import SimResult
from .signals import Piecewise
from .simulate import simulate
from .timeresponse import MOTION, TimeResponse
from .trim import TrimPoint, operating_point
from .variables import N_U, N_X, U, X
from .wind import BoundaryLayerWind, ConstantWind, Wind

if TYPE_CHECKING:
    from matplotlib.figure import Figure

TRANSCRIPTIONS = ("collocation", "multiple_shooting")
"""Transcriptions of `TrajectoryProblem`."""
DEGREE = 3
"""Collocation points per interval (Legendre–Radau)."""
SUBSTEPS = 4
"""Fewest RK4 steps per interval of multiple shooting."""
RK4_MAX_STEP = 0.1
"""Largest RK4 step [s] of multiple shooting at the guessed duration: the Beaver's fastest mode (roll
subsidence, about −10 1/s) needs |λ h| well inside RK4's stability limit 2.8."""
MAX_SUBSTEPS = 50
"""Most RK4 steps per interval of multiple shooting (intervals of up to 5 s at `RK4_MAX_STEP`): the
NLP's derivatives nest every step, and their cost grows with the steps per interval (50 steps:
about 7 s to build and take 5 IPOPT iterations, 1500 steps: 4.5 min); longer intervals are refused
with the number of intervals needed."""
T_RANGE = (0.5, 600.0)
"""Range [s] of the final time, fixed (``t_final``) or free, and of ``t_guess``."""
DEFAULT_CONTROLS = ("de", "da", "dr", "pz")
"""Controls free by default; δf and n are held at the start's values unless listed in ``controls``."""
MAX_INTERVALS = 2000
"""Largest number of intervals of one problem."""
VIOLATION_TOL = 1e-6
"""Largest constraint violation accepted at a solution (scaled units: rad, m/s, per 1000 m, ...)."""
TURN_MAX = 2 * math.pi
"""Largest |turn| [rad] of `heading_change`: one full circle (360°). The heading is not wrapped, so a
turn of k circles would be a valid problem, but its open-loop optimum is not flyable: 360° with 30
intervals replays within 0.04°, 720° ends 34° off and 3600° leaves the model's domain."""
BANK_MAX = math.pi / 2
"""Bound (exclusive) of `heading_change`'s ``bank_max`` [rad]: 0 < bank_max < 90°."""

_CONTROLS = U.names[U.slice("controls")]
_STATE_SCALE = {
    "V": 10.0,
    "alpha": 0.1,
    "beta": 0.1,
    "p": 0.5,
    "q": 0.2,
    "r": 0.2,
    "psi": 1.0,
    "theta": 0.1,
    "phi": 0.5,
    "xe": 1000.0,
    "ye": 1000.0,
    "H": 100.0,
}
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
class Trajectory(TimeResponse):
    """An optimal trajectory on the grid of its problem (a `beaver_cas.timeresponse.TimeResponse`).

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

    A trajectory is also a warm start of its problem: ``problem.solve(warm_start=trajectory)``.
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
    _w: np.ndarray = dataclasses.field(repr=False)
    _what: ClassVar[str] = "a state, input or output of the model"

    def __repr__(self) -> str:
        return (
            f"Trajectory(t = 0 … {self.t_final:.4g} s, {self.t.size} points, {self.method}, status={self.status!r}, "
            f"cost={self.cost:.6g})"
        )

    @property
    def t_final(self) -> float:
        """Duration of the trajectory [s]."""
        return float(self.t[-1])

    def units(self) -> dict[str, str]:
        """Unit of every state, input and output, in the order of `to_frame`'s columns."""
        model = self._problem.model
        return {n: model.signal(n).unit for n in (*model.state_names, *model.input_names, *model.output_names)}

    def _signal(self, name: str) -> np.ndarray | None:
        model = self._problem.model
        if name in model.state_names:
            return self.x[:, model.state_names.index(name)]
        if name in model.input_names:
            return self.u[:, model.input_names.index(name)]
        return self.y.get(name)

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
            inputs[name] = Piecewise(
                (-math.inf, *map(float, self.t[1:-1])), tuple(map(float, levels)), (0.0,) * levels.size
            )
        return simulate(
            prob.start,
            self.t_final,
            inputs,
            dt=dt,
            wind=prob.wind,
            model=prob.model,
            rtol=rtol,
            atol=atol,
            method="cvodes",
        )

    def plot(self, path: str | None = None, signals: Sequence[str] = ()) -> Figure:
        """Panels of V, α, β, p, q, r, ψ, θ, φ, H, the free controls, then ``signals``.

        Angles in degrees, controls as steps. Saves a PNG when ``path`` is given; returns the
        matplotlib Figure.
        """
        controls = self._problem.controls
        return self._panels(
            [*MOTION, *controls, *signals],
            path,
            steps=controls,
            markers=True,
            title=f"{self.method}: cost {self.cost:.4g}, {self.iterations} IPOPT iterations",
        )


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
    cost_gradient: ca.Function  # the solver's own (w, p) -> (f, ∇f)
    guess: np.ndarray  # the initial guess of every solve without a warm start


class TrajectoryProblem:
    """An optimal-control problem of the Beaver from a trimmed start, with named signals.

    Parameters
    ----------
    start : TrimPoint
        The initial state; its controls are the reference of ``'effort'`` and the held value of
        every control not in ``controls``.
    t_final : float or None
        Duration [s] within `T_RANGE`; None for a free final time within `T_RANGE`.
    n_intervals : int
        Intervals of the grid, 2 … `MAX_INTERVALS`; the controls are constant on each. Multiple
        shooting needs intervals of at most `MAX_SUBSTEPS` RK4 steps (5 s of the guessed duration).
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
        Duration [s] within `T_RANGE` of the simulation of the start that is the initial guess, and
        the guessed final time of a free-time problem; ``t_final`` or 20 s by default.
    smoothing : float
        Weight (≥ 0) of Σ ((c_{k+1} − c_k) / span)² over the interval controls, added to the
        objective to make a bang-bang optimum unique (span: the control's range of limits).
    max_iter : int
        Largest number of IPOPT iterations, 1 … 100000.

    Every argument is checked here: a bad one raises `ParameterError` (or `ParameterTypeError`)
    naming it, its value and the valid range.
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
        self.start = _trim_point("start", start)
        operating_point(start, self.model)
        self.t_final = None if t_final is None else require_range("t_final", t_final, *T_RANGE, "s")
        self.n_intervals = require_int("n_intervals", n_intervals, 2, MAX_INTERVALS)
        if not isinstance(method, str) or method not in TRANSCRIPTIONS:
            raise ParameterError(
                "method", method, f"method = {method!r} is not a transcription; valid: {', '.join(TRANSCRIPTIONS)}"
            )
        self.method = method
        if isinstance(controls, str) or not isinstance(controls, Sequence):
            raise ParameterTypeError(
                "controls",
                controls,
                f"controls = {controls!r} must be a sequence of control names ({', '.join(_CONTROLS)})",
            )
        for name in controls:
            if not isinstance(name, str) or name not in _CONTROLS:
                raise ParameterError(
                    "controls", name, f"controls: {name!r} is not a control; valid: {', '.join(_CONTROLS)}"
                )
        if not controls or len(set(controls)) != len(controls):
            raise ParameterError(
                "controls", controls, f"controls = {tuple(controls)!r} must name at least one control, each once"
            )
        self.controls = tuple(c for c in _CONTROLS if c in controls)
        if wind is not None and not isinstance(wind, (ConstantWind, BoundaryLayerWind)):
            raise ParameterTypeError(
                "wind", wind, f"wind = {wind!r} must be a ConstantWind, a BoundaryLayerWind or None (a steady field)"
            )
        self.wind = wind
        self.t_guess = require_range(
            "t_guess", t_guess if t_guess is not None else (self.t_final or 20.0), *T_RANGE, "s"
        )
        self.smoothing = require_finite("smoothing", smoothing)
        if self.smoothing < 0.0:
            raise ParameterError("smoothing", smoothing, f"smoothing = {smoothing!r} must be >= 0")
        self.max_iter = require_int("max_iter", max_iter, 1, 100_000)
        self._substeps = self._rk4_substeps()

        ac = self.model.aircraft
        alpha_range = ac.alpha_range
        beta_max = ac.beta_max
        self._limits = {k: v for k, v in ac.limits.input_bounds().items() if k in self.controls}
        self._bounds: dict[str, tuple[float, float]] = {
            "V": (ac.V_min, ac.V_max),
            "alpha": alpha_range,
            "beta": (-beta_max, beta_max),
            **self._limits,
        }
        self._final: dict[str, tuple[float, float]] = {}
        self._steady: float | None = None
        self._objective: tuple[str, Callable[[Mapping[str, ca.SX]], Any] | None] = (
            ("time", None) if self.t_final is None else ("effort", None)
        )
        self._nlp: _Nlp | None = None
        self._lock = threading.RLock()  # the IPOPT instance is not re-entrant: solves and changes take turns
        self._symbols = _Symbols(self.model, self.start, self.controls, self.wind)

    def _rk4_substeps(self) -> int:
        """RK4 steps per interval of multiple shooting (0 for collocation), refused beyond `MAX_SUBSTEPS`."""
        if self.method != "multiple_shooting":
            return 0
        duration = self.t_guess if self.t_final is None else self.t_final
        substeps = max(SUBSTEPS, math.ceil(duration / self.n_intervals / RK4_MAX_STEP))
        if substeps > MAX_SUBSTEPS:
            needed = math.ceil(duration / (MAX_SUBSTEPS * RK4_MAX_STEP))
            what = "the guessed duration t_guess" if self.t_final is None else "t_final"
            raise ParameterError(
                "n_intervals",
                self.n_intervals,
                f"n_intervals = {self.n_intervals} gives {substeps} RK4 substeps per interval of "
                f"multiple shooting ({what} = {duration:g} s, steps of at most {RK4_MAX_STEP:g} s), "
                f"more than MAX_SUBSTEPS = {MAX_SUBSTEPS} (the NLP would take minutes to build); "
                f"use n_intervals >= {needed} or method='collocation'",
            )
        return substeps

    # -- stating the problem ------------------------------------------------------------------------
    def final(self, **targets: float | tuple[float, float]) -> TrajectoryProblem:
        """Terminal conditions, ``**targets``: ``name=value`` or ``name=(lo, hi)`` for states, outputs or free
        controls, in the signal's unit (SI, radians).

        An output (and a free control) at the end is taken with the last interval's control.
        Returns the problem, for chaining.
        """
        with self._lock:
            for name, target in targets.items():
                self._check_name(name, "final")
                if isinstance(target, tuple):
                    if len(target) != 2:
                        raise ParameterError(
                            f"final {name}", target, f"final {name} = {target!r} must be a number or a (lo, hi) pair"
                        )
                    lo, hi = _interval(f"final {name}", *target)
                else:
                    lo = hi = require_finite(f"final {name}", target)
                self._final[name] = (lo, hi)
            self._nlp = None
        return self

    def bound(self, name: str, lo: float, hi: float) -> TrajectoryProblem:
        """Bound the state, output or free control ``name`` over the whole path: ``lo`` ≤ name ≤ ``hi``, in
        the signal's unit (±inf for one side).

        States are bounded at every grid and collocation point, outputs at every grid time on both
        sides of a control jump. A bound on V, α or β replaces the default validity range; a bound
        on a control must lie within the aircraft's limits. Returns the problem, for chaining.
        """
        with self._lock:
            self._check_name(name, "name")
            lo, hi = _interval(f"bound {name}", lo, hi)
            if name in self._limits:
                lim_lo, lim_hi = self._limits[name]
                if lo < lim_lo or hi > lim_hi:
                    raise ParameterError(
                        f"bound {name}",
                        (lo, hi),
                        f"bound {name} = ({lo!r}, {hi!r}) reaches outside "
                        f"the aircraft's limits [{lim_lo:g}, {lim_hi:g}] {self.model.signal(name).unit}; "
                        "the simulator would saturate the control",
                    )
            self._bounds[name] = (lo, hi)
            self._nlp = None
        return self

    def steady_end(self, tol: float = 1e-6) -> TrajectoryProblem:
        """Require a steady end: |ẋ| of V, α, β, p, q, r, θ, φ at the end ≤ ``tol`` (SI units per second).

        That is a trim of straight or turning flight (ψ̇ stays free), and the end's ẋ is taken with
        the last interval's control, so that control trims the end state. Returns the problem, for
        chaining.
        """
        tol = require_finite("tol", tol, positive=True)
        with self._lock:
            self._steady = tol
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
            a scalar CasADi expression of those symbols only: integrated over time, or taken at the
            end with ``at_end``. It must be finite, with a finite gradient, at the initial guess
            (`solve` checks before IPOPT runs).
        at_end : bool
            Use the callable's value at the end (a terminal cost) instead of its time integral.

        Returns the problem, for chaining.
        """
        at_end = require_bool("at_end", at_end)
        with self._lock:
            if isinstance(objective, str):
                if objective not in _OBJECTIVES:
                    raise ParameterError(
                        "objective", objective, f"objective = {objective!r}; valid: 'time', 'effort' or a callable"
                    )
                if objective == "time" and self.t_final is not None:
                    raise ParameterError(
                        "objective",
                        objective,
                        f"objective = 'time' needs a free final time, but t_final = {self.t_final!r} s",
                    )
                self._objective = (objective, None)
            elif callable(objective):
                self._symbols.scalar(objective, "objective")
                self._objective = ("end" if at_end else "integral", objective)
            else:
                raise ParameterTypeError(
                    "objective", objective, f"objective = {objective!r} must be 'time', 'effort' or a callable"
                )
            self._nlp = None
        return self

    def _check_name(self, name: str, parameter: str) -> None:
        model = self.model
        if isinstance(name, str) and (name in model.state_names or name in model.output_names or name in self.controls):
            return
        if name in model.input_names:
            raise ParameterError(
                parameter,
                name,
                f"{parameter} = {name!r} is an input held at the start's value; free "
                f"it with controls=(..., {name!r}) (free: {', '.join(self.controls)})",
            )
        raise ParameterError(
            parameter,
            name,
            f"{parameter} = {name!r} is not a state, output or control of the model; "
            "see BeaverModel.state_names, output_names and input_names",
        )

    # -- solving ------------------------------------------------------------------------------------
    def solve(self, warm_start: Trajectory | None = None) -> Trajectory:
        """Solve the problem by IPOPT (the NLP is built on the first call and reused until the problem changes).

        Parameters
        ----------
        warm_start : Trajectory, optional
            An earlier solution of this problem (possibly before a bound or final condition was
            changed) to start IPOPT from. By default every solve starts from the same initial guess,
            the start flown with its own controls for ``t_guess`` seconds, so that solving a problem
            twice gives the same trajectory to the bit.

        Several threads may call this on one problem: the solves take turns (the IPOPT instance is
        not re-entrant), and a change to the problem waits for a running solve.

        Raises
        ------
        OptimizationError
            IPOPT did not converge, or the returned point violates a constraint; the message
            names IPOPT's status and each violated constraint.
        ParameterError
            The start lies outside a path bound, the objective or its gradient is not finite at the
            starting point (checked before IPOPT runs), or ``warm_start`` is of another problem.
        """
        if warm_start is not None:
            if not isinstance(warm_start, Trajectory):
                raise ParameterTypeError(
                    "warm_start",
                    warm_start,
                    f"warm_start = {warm_start!r} must be None or a Trajectory returned by this problem's solve()",
                )
            if warm_start._problem is not self:
                raise ParameterError(
                    "warm_start",
                    warm_start,
                    "warm_start is a Trajectory of another problem; only a solution of this problem can start it",
                )
        with self._lock:
            if self._nlp is None:
                self._check_start()
                self._nlp = self._build()
            nlp = self._nlp
            if warm_start is None:
                w0, where = (
                    nlp.guess,
                    f"the initial guess (the start flown with its own controls for {self.t_guess:g} s)",
                )
            else:
                w0, where = warm_start._w, "the warm start"
            self._check_cost(nlp, w0, where)
            tic = time.perf_counter()
            sol = nlp.solver(x0=w0, lbx=nlp.lbx, ubx=nlp.ubx, lbg=nlp.lbg, ubg=nlp.ubg)
            solve_time = time.perf_counter() - tic
            stats = nlp.solver.stats()
            status, iterations = str(stats["return_status"]), int(stats["iter_count"])
            w = np.asarray(sol["x"]).ravel()
            violations = self._violations(nlp, w, np.asarray(sol["g"]).ravel())
            if not stats["success"] or violations:
                raise OptimizationError(status, iterations, violations)
            X, _XC, C, T = (np.asarray(v) for v in nlp.unpack(w))
            t = np.linspace(0.0, T.item(), self.n_intervals + 1)
            C_nodes = np.hstack([C, C[:, -1:]])
            u = np.asarray(self._symbols.inputs(X, C_nodes)).T
            y_all = np.asarray(self.model.outputs(X, u.T))
            y = {name: y_all[i] for i, name in enumerate(self.model.output_names)}
            return Trajectory(
                t, X.T.copy(), u, y, float(sol["f"]), status, iterations, solve_time, self.method, self, w
            )

    def _check_cost(self, nlp: _Nlp, w0: np.ndarray, where: str) -> None:
        """A `ParameterError` naming the objective if it or its gradient is not finite at ``w0``."""
        f, grad = (np.asarray(v).ravel() for v in nlp.cost_gradient(w0, []))
        bad = int(np.count_nonzero(~np.isfinite(grad)))
        if np.isfinite(f).all() and not bad:
            return
        kind, fn = self._objective
        cost = f"objective = {kind!r}" if fn is None else "objective: the callable's cost"
        if kind in ("end", "integral"):
            cost += " at the end" if kind == "end" else " (integrated over time)"
        what = f"is {f.item()!r}" if not np.isfinite(f).all() else f"has {bad} non-finite gradient components"
        raise ParameterError(
            "objective", kind if fn is None else fn, f"{cost} {what} at {where}; IPOPT needs a finite cost and gradient"
        )

    def _check_start(self) -> None:
        x0 = self.start.x
        values = self._symbols.values(x0, self._symbols.c_ref)
        for name, (lo, hi) in self._bounds.items():
            if name in self._limits:
                continue
            value = values[name]
            if not lo <= value <= hi:
                raise ParameterError(
                    f"bound {name}",
                    (lo, hi),
                    f"start: {name} = {value:.6g} "
                    f"{self.model.signal(name).unit} is outside the bound [{lo:.6g}, {hi:.6g}]; the "
                    "problem cannot be feasible",
                )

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
                out.append(
                    f"dynamics ({self.method} defects) off by up to {amount:.3g} {grp.unit} in {grp.name} "
                    f"at t = {grp.times[k]:.3g} s"
                )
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
        duration = self.t_guess if self.t_final is None else self.t_final
        T = duration * tau
        X = ca.repmat(ca.DM(x_ref), 1, N + 1) + ca.repmat(ca.DM(S), 1, N + 1) * Z
        C = ca.repmat(ca.DM(c_ref), 1, N) + ca.repmat(ca.DM(Sc), 1, N) * W
        h = T / N
        running = self._running()
        groups: list[_Group] = []
        g_parts: list[ca.MX] = []
        lbg: list[np.ndarray] = []
        ubg: list[np.ndarray] = []
        t_nodes = np.linspace(0.0, duration, N + 1)
        row = 0

        def add(
            kind: str,
            name: str,
            expr: ca.MX,
            lo: np.ndarray,
            hi: np.ndarray,
            scale: np.ndarray,
            unit: str,
            times: np.ndarray,
        ) -> None:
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
            step = sym.rk4(running, self._substeps).map(N)
            x_end, quad = step(X[:, :N], C, ca.repmat(h, 1, N))
            defects = ca.MX(N_X, 0)
        continuity = (X[:, 1:] - x_end) / ca.repmat(ca.DM(S), 1, N)
        all_defects = ca.horzcat(defects, continuity)
        n_def = all_defects.shape[1]
        defect_times = np.r_[np.repeat(t_nodes[:-1], defects.shape[1] // N), t_nodes[1:]]
        for i, name in enumerate(model.state_names):
            zeros = np.zeros(n_def)
            add(
                "dynamics",
                name,
                all_defects[i, :],
                zeros,
                zeros,
                np.full(n_def, S[i]),
                model.signal(name).unit,
                defect_times,
            )

        x_last, c_last = X[:, N], C[:, N - 1]
        for name, (lo, hi) in self._final.items():
            value = sym.select([name])(x_last, c_last)
            scale = S[model.state_names.index(name)] if name in model.state_names else 1.0
            add(
                "final",
                name,
                value / scale,
                np.array([lo / scale]),
                np.array([hi / scale]),
                np.array([scale]),
                model.signal(name).unit,
                t_nodes[-1:],
            )
        if self._steady is not None:
            xdot = sym.xdot(x_last, c_last)
            for name in _STEADY_STATES:
                i = model.state_names.index(name)
                tol = np.array([self._steady])
                add("steady", name, xdot[i], -tol, tol, np.ones(1), model.signal(name).unit, t_nodes[-1:])

        path_outputs = [n for n in self._bounds if n in model.output_names]
        if path_outputs:
            select = sym.select(path_outputs)
            right = select.map(N)(X[:, :N], C)
            left = select.map(N)(X[:, 1:], C)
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
        return _Nlp(
            solver,
            lbx,
            ubx,
            np.concatenate(lbg),
            np.concatenate(ubg),
            groups,
            unpack,
            solver.get_function("nlp_grad_f"),
            self._guess(n_xc, free_time),
        )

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


class _Signals(dict[str, ca.SX]):
    """The named symbols given to an objective callable; an unknown name is a `ParameterError` naming ``parameter``."""

    def __init__(self, parameter: str, named: Mapping[str, ca.SX]) -> None:
        super().__init__(named)
        self.parameter = parameter

    def __missing__(self, name: object) -> ca.SX:
        raise ParameterError(
            self.parameter,
            name,
            f"{self.parameter}: the callable asked for {name!r}, which is not a "
            "state, input or output of the model; see BeaverModel.state_names, input_names and "
            "output_names",
        )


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
            u, _ = Environment((wind,), None).model_inputs(
                model, self.x, held, wind_body, t, ca.SX(0, 1), ca.SX(0, 1), ca.DM.ones(N_X), self.x[X.index("V")]
            )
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
        """(x, c) → the scalar that ``fn`` makes of the named symbols; a typed error naming ``parameter`` otherwise."""
        value = fn(_Signals(parameter, self.named))
        if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_)):
            value = ca.SX(float(value))
        elif isinstance(value, ca.DM) and value.numel() == 1:
            value = ca.SX(value)
        if not isinstance(value, ca.SX) or value.numel() != 1:
            raise ParameterTypeError(
                parameter,
                fn,
                f"{parameter}: the callable returned {value!r}; it must return a "
                "scalar CasADi SX expression of the symbols it is given",
            )
        function = ca.Function("L", [self.x, self.c], [value], {"allow_free": True})
        if function.has_free():
            free = ", ".join(str(v) for v in function.free_sx())
            raise ParameterError(
                parameter,
                fn,
                f"{parameter}: the callable's expression depends on the symbols {free}, "
                "which are not signals of the problem; use only the symbols it is given (states, "
                "inputs and outputs by name)",
            )
        return function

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

        def rate(z: ca.SX, _s: ca.SX | float) -> ca.SX:
            return ca.vertcat(self.xdot(z[:N_X], self.c), running(z[:N_X], self.c))

        z = ca.vertcat(x0, 0.0)
        for _ in range(substeps):
            z = rk4_step(rate, z, dt)
        return ca.Function("rk4", [x0, self.c, h], [z[:N_X], z[N_X]])


def _trim_point(name: str, value: object) -> TrimPoint:
    """``value`` if it is a `TrimPoint`, else a `ParameterTypeError` naming ``name``."""
    if not isinstance(value, TrimPoint):
        shown = f"a {type(value).__name__}" if isinstance(value, (tuple, list, np.ndarray, dict)) else repr(value)
        raise ParameterTypeError(name, value, f"{name} = {shown} must be a TrimPoint (from beaver_cas.trim)")
    return value


def _interval(name: str, lo: object, hi: object) -> tuple[float, float]:
    values = []
    for side, v in (("lo", lo), ("hi", hi)):
        number = None
        if isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, (bool, np.bool_)):
            try:
                number = float(v)
            except OverflowError:  # an int beyond the float range: no bound on that side
                number = math.copysign(math.inf, v)
        if number is None or math.isnan(number):
            raise ParameterError(name, v, f"{name}: {side} = {v!r} must be a number (+-inf for no bound)")
        values.append(number)
    if values[0] > values[1]:
        raise ParameterError(name, (lo, hi), f"{name}: lo = {values[0]!r} must not exceed hi = {values[1]!r}")
    if values[0] == math.inf or values[1] == -math.inf:
        raise ParameterError(name, (lo, hi), f"{name}: ({values[0]!r}, {values[1]!r}) admits no value")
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
        Heading change [rad], positive to the right: 0 < |turn| ≤ `TURN_MAX` (360°).
    bank_max : float
        Largest |φ| on the way [rad]: 0 < bank_max < `BANK_MAX` (90°), and steep enough that a
        steady level turn at it (or at the bank ``nz_max`` allows, arccos(1/nz_max), if smaller)
        completes ``turn`` within the largest final time, ``T_RANGE[1]``.
    dH_max : float
        Largest |H − H₀| on the way [m], > 0 (and never below H = 0); the end is at H₀.
    nz_max : float
        Largest load factor n_z [g], > 1 (a level turn needs n_z = 1/cos φ).
    n_intervals, method, wind, model
        As for `TrajectoryProblem`.

    Raises
    ------
    ParameterError, ParameterTypeError
        An argument outside its range, naming it, its value and the range.
    OptimizationError
        As for `TrajectoryProblem.solve`.
    """
    point = _trim_point("point", point)
    turn = require_finite("turn", turn)
    if not 0.0 < abs(turn) <= TURN_MAX:
        raise ParameterError(
            "turn",
            turn,
            f"turn = {turn!r} rad ({math.degrees(turn):.6g} deg) is outside the valid range "
            f"0 < |turn| <= {TURN_MAX:.6g} rad ({math.degrees(TURN_MAX):g} deg)",
        )
    bank_max = require_finite("bank_max", bank_max)
    if not 0.0 < bank_max < BANK_MAX:
        raise ParameterError(
            "bank_max",
            bank_max,
            f"bank_max = {bank_max!r} rad ({math.degrees(bank_max):.6g} deg) is outside the valid range "
            f"(0, {BANK_MAX:.6g}) rad (0 to {math.degrees(BANK_MAX):g} deg)",
        )
    dH_max = require_finite("dH_max", dH_max, positive=True)
    nz_max = require_finite("nz_max", nz_max)
    if not nz_max > 1.0:
        raise ParameterError(
            "nz_max",
            nz_max,
            f"nz_max = {nz_max!r} g is outside the valid range (1, inf) g: a level turn needs nz = 1/cos(phi) > 1",
        )
    start = point.values()
    psi0, H0, V0 = start["psi"], start["H"], start["V"]
    bank = min(bank_max, math.acos(1.0 / nz_max))  # the steepest level turn both bounds allow
    steady = abs(turn) * V0 / (G0 * math.tan(bank))
    if steady > T_RANGE[1]:
        least = math.atan(abs(turn) * V0 / (G0 * T_RANGE[1]))
        if bank == bank_max:
            name, value = "bank_max", bank_max
            shown = f"{bank_max!r} rad ({math.degrees(bank_max):.6g} deg)"
            need = f"bank_max >= {least:.4g} rad ({math.degrees(least):.3g} deg)"
        else:
            name, value = "nz_max", nz_max
            shown, need = f"{nz_max!r} g", f"nz_max >= {1.0 / math.cos(least):.6g} g"
        raise ParameterError(
            name,
            value,
            f"{name} = {shown} is too small for turn = {turn!r} rad at {V0:g} m/s: a steady level turn at "
            f"{math.degrees(bank):.3g} deg bank takes {steady:.4g} s, more than the largest final time "
            f"{T_RANGE[1]:g} s; valid: {need}",
        )
    rate = G0 * math.tan(bank_max) / V0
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
        Height to gain [m]: 0 < dH ≤ ``atmosphere.H_MAX`` − H₀ (the end stays in the model's domain).
    bank_max, sideslip_max : float
        Largest |φ| and |β| on the way [rad]: 0 < bank_max < `BANK_MAX` (90°), 0 < sideslip_max ≤
        the aircraft's ``beta_max`` (its validity range). Without them the optimiser rolls and
        sideslips to the validity limits for about 1.5 % less time (from the β² terms of the
        polynomials), on a path whose open-loop replay diverges.
    n_intervals, method, wind, model
        As for `TrajectoryProblem`.
    """
    point = _trim_point("point", point)
    psi0, H0 = (point.values()[name] for name in ("psi", "H"))
    dH = require_range("dH", dH, 0.0, H_MAX - H0, "m", open_lo=True)
    bank_max = require_range("bank_max", bank_max, 0.0, BANK_MAX, "rad", open_lo=True, open_hi=True)
    sideslip_max = require_range(
        "sideslip_max", sideslip_max, 0.0, resolve_model(model).aircraft.beta_max, "rad", open_lo=True
    )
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
    the start's heading and airspeed: the trim of that descent. ``gamma`` within ±30° (±π/6),
    ``t_final`` within `T_RANGE`; ``n_intervals``, ``method``, ``wind``, ``model`` as for
    `TrajectoryProblem`.

    Parameters
    ----------
    point : TrimPoint
        The start: a trimmed flight condition.
    """
    point = _trim_point("point", point)
    gamma = require_range("gamma", gamma, -math.pi / 6, math.pi / 6, "rad")
    prob = TrajectoryProblem(point, t_final, n_intervals, method=method, wind=wind, model=model)
    start = point.values()
    prob.final(gamma=gamma, V=start["V"], psi=start["psi"], phi=0.0, r=0.0).steady_end()
    return prob.minimize("effort").solve()
