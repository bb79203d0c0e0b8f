"""Trim (FDC's ACTRIM) on the model graph: Newton's method on the square system, IPOPT as fallback.

For each kind of condition (each `Condition.trim_key`) one problem is built per model and
reused: the unknowns are α, β (or φ for a steady sideslip), δe, δa, δr and p_z (or γ); the
condition's numbers are parameters; the equations are ẋ₁…₆ = 0, with φ, θ, p, q, r given inside
the graph by the condition's `Condition.motion` (the flight-path kinematics of Stevens & Lewis:
rate-of-climb and turn-coordination constraints, `beaver_cas.kinematics`).

A trim first runs Newton's method (CasADi's ``rootfinder`` with line search, exact Jacobian) on
those six equations in six unknowns, from the default guess; a sweep solves all conditions of a
kind in one mapped call. Its root is accepted when max |ẋ₁…₆| ≤ `RESIDUAL_TOL` and every unknown
is within its bounds (`trim_bounds`); a root that lies clearly outside the bounds means the
condition needs more than the aircraft's limits allow, and the condition is refused with status
``'Root_Outside_Bounds'`` (the residuals and active bounds are those of the root moved onto the
bounds; on the 500-point envelope of ``bench/bench_trim.py`` these are exactly the conditions
IPOPT alone refuses, and the accepted roots equal IPOPT's solutions to 1e-10). When Newton does
not converge, or its root lies on a bound, the same equations are solved as an IPOPT NLP with the
bounds. A solve that does not reach max |ẋ₁…₆| ≤ 1e-10 raises `TrimError`; nothing
half-trimmed is returned.

Every function here may be called from several threads at once: each concurrent IPOPT solve gets
its own IPOPT instance, Newton runs through per-thread buffers, and the results are those of
serial calls.

Departures from FDC: γ is always in radians; a coordinated turn uses the local g(H) in
G = ψ̇V/g, so that the lateral load factor is exactly zero (FDC uses g₀); a turn radius is that of
the horizontal projection, ψ̇ = V cos γ / R (FDC: V / R).
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any, Literal

import casadi as ca
import numpy as np

from ._fastcall import FastFunction
from ._types import Scalar
from .conditions import COMMON_PARAMETERS, Condition, WingsLevel
from .errors import AircraftMismatchError, ParameterError, ParameterTypeError, TrimError
from .model import BeaverModel
from .trimpoint import (
    ALPHA_RANGE,
    BETA_MAX,
    GAMMA_MAX,
    PHI_MAX,
    RESIDUAL_TOL,
    SCHEMA,
    SCHEMA_VERSION,
    TRIM_EQUATIONS,
    VALUE_NAMES,
    TrimPoint,
    operating_point,
    resolve_model,
    shown_bound,
    trim_bounds,
    trim_residual,
)
from .variables import X

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "ALPHA_RANGE",
    "BETA_MAX",
    "GAMMA_MAX",
    "PHI_MAX",
    "RESIDUAL_TOL",
    "SCHEMA",
    "SCHEMA_VERSION",
    "AircraftMismatchError",
    "TrimError",
    "TrimPoint",
    "best_climb",
    "min_power_speed",
    "operating_point",
    "trim",
    "trim_many",
]

NEWTON = "Newton_Converged"
"""Status of a trim whose root was found by Newton's method."""
OUTSIDE = "Root_Outside_Bounds"
"""Status of a refused trim whose (converged) Newton root lies outside the trim bounds."""
Method = Literal["auto", "newton", "ipopt"]

_IPOPT_OPTIONS: dict[str, Any] = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.tol": 1e-12,
    "ipopt.constr_viol_tol": 1e-12,
    "ipopt.max_iter": 100,
    "ipopt.bound_relax_factor": 0.0,
    "error_on_fail": False,
}
_NEWTON_OPTIONS: dict[str, Any] = {"abstol": 1e-12, "max_iter": 50, "error_on_fail": False, "show_eval_warnings": False}
_BOUND_TOL = 1e-7
"""Distance to a bound, relative to 1 + |value|, at which an unknown counts as on the bound."""
_GUESS = {"V": 45.0, "alpha": 0.1, "beta": 0.0, "phi": 0.0, "de": -0.03, "da": 0.0, "dr": 0.0, "pz": 20.0, "gamma": 0.0}
_MAP_SIZES = (512, 64, 8, 1)
"""Sizes of the mapped Newton calls a sweep is split into (the largest that fits first)."""


class _Problem:
    """The trim equations (or a performance NLP) of one model and one kind of condition, built once.

    The IPOPT instances solving it are kept in a pool: a solve takes an idle one (or makes one
    when every instance is busy in another thread) and returns it afterwards, so concurrent
    solves never share an instance and a single thread always reuses the same one. Newton's
    method runs through `FastFunction` buffers, which are per thread.
    """

    def __init__(self, model: BeaverModel, cond: Condition, objective: str | None = None) -> None:
        self.model = model
        self.free_speed = objective is not None
        self.names = (("V",) if self.free_speed else ()) + cond.unknowns()
        P = ca.SX.sym("P", len(COMMON_PARAMETERS) + len(cond.trim_parameters))
        w = ca.SX.sym("w", len(self.names))
        x, u = cond.flight_state(w[0] if self.free_speed else P[0], P, w[1:] if self.free_speed else w)
        xdot = model.f(x, u)
        y = model.outputs(x, u)
        index = model.output_names.index
        costs: dict[str | None, Scalar] = {
            None: 0.0,
            "power": y[index("P_kW")],
            "climb_rate": -y[index("Hdot")],
            "climb_angle": -y[index("gamma")],
        }
        self._nlp = {"x": w, "p": P, "f": costs[objective], "g": xdot[TRIM_EQUATIONS]}
        self._idle = [ca.nlpsol("trim", "ipopt", self._nlp, _IPOPT_OPTIONS)]
        self._idle_lock = threading.Lock()
        bounds = trim_bounds(model.aircraft)
        self.lbx = np.array([bounds[k][0] for k in self.names])
        self.ubx = np.array([bounds[k][1] for k in self.names])
        self.guess = np.array([_GUESS[k] for k in self.names])
        evaluate = ca.Function("trim_evaluate", [w, P], [x, u, xdot])
        self.evaluate = FastFunction(evaluate)
        self._mapped: dict[int, FastFunction] = {}
        self._mapped_lock = threading.Lock()
        if not self.free_speed:
            root = ca.rootfinder("trim_newton", "newton", {"x": w, "p": P, "g": xdot[TRIM_EQUATIONS]}, _NEWTON_OPTIONS)
            w0, par = ca.MX.sym("w0", w.numel()), ca.MX.sym("P", P.numel())
            w_root = root(w0, par)
            x_root, u_root, xdot_root = evaluate(w_root, par)
            self._newton = ca.Function("trim_newton", [w0, par], [w_root, x_root, u_root, xdot_root])
            self.newton = FastFunction(self._newton)

    def newton_many(self, P: np.ndarray, w0: np.ndarray) -> tuple[np.ndarray, ...]:
        """Newton from ``w0`` for every column of ``P`` (mapped calls): w, x, u, ẋ as columns."""
        n = P.shape[1]
        parts = []
        start = 0
        while start < n:
            size = next(s for s in _MAP_SIZES if s <= n - start)
            with self._mapped_lock:
                if size not in self._mapped:
                    self._mapped[size] = FastFunction(self._newton.map(size))
                mapped = self._mapped[size]
            parts.append(mapped(np.tile(w0[:, None], (1, size)), P[:, start : start + size]))
            start += size
        return tuple(np.hstack([p[k] for p in parts]) for k in range(4))

    def ipopt(
        self, P: np.ndarray, w0: np.ndarray, V_range: tuple[float, float] | None = None
    ) -> tuple[np.ndarray, dict[str, Any], float]:
        lbx, ubx = self._bounds(V_range)
        with self._idle_lock:
            solver = self._idle.pop() if self._idle else None
        if solver is None:
            solver = ca.nlpsol("trim", "ipopt", self._nlp, _IPOPT_OPTIONS)
        try:
            start = time.perf_counter()
            sol = solver(x0=np.clip(w0, lbx, ubx), p=P, lbx=lbx, ubx=ubx, lbg=0.0, ubg=0.0)
            elapsed = time.perf_counter() - start
            stats = solver.stats()
        finally:
            with self._idle_lock:
                self._idle.append(solver)
        return np.asarray(sol["x"]).ravel(), stats, elapsed

    def _bounds(self, V_range: tuple[float, float] | None) -> tuple[np.ndarray, np.ndarray]:
        if V_range is None:
            return self.lbx, self.ubx
        lbx, ubx = self.lbx.copy(), self.ubx.copy()
        i = self.names.index("V")
        lbx[i], ubx[i] = V_range
        return lbx, ubx

    def active_bounds(self, w: np.ndarray, V_range: tuple[float, float] | None = None) -> tuple[str, ...]:
        out = []
        lbx, ubx = self._bounds(V_range)
        for name, value, lo, hi in zip(self.names, w, lbx, ubx):
            tol = _BOUND_TOL * (1.0 + abs(value))
            for bound, sign in ((lo, ">="), (hi, "<=")):
                if abs(value - bound) <= tol:
                    out.append(f"{name} {sign} {shown_bound(name, bound)}")
        return tuple(out)

    def flight(self, w: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """State, input and ẋ at the unknowns ``w``."""
        x, u, xdot = self.evaluate(w, P)
        return x.ravel(), u.ravel(), xdot.ravel()


def _problem(model: BeaverModel, cond: Condition, objective: str | None = None) -> _Problem:
    """The cached problem of ``model`` and the kind of ``cond``; threads asking at once build it once."""
    return model.cached(("trim", cond.trim_key(), objective), lambda: _Problem(model, cond, objective))


def _check_settings(cond: Condition, model: BeaverModel) -> None:
    lim = model.aircraft.limits
    for name, lo, hi, unit in (
        ("df", lim.df_min, lim.df_max, "rad"),
        ("n", lim.n_min, lim.n_max, "RPM"),
        ("pz", lim.pz_min, lim.pz_max, '"Hg'),
    ):
        value = getattr(cond, name)
        if value is not None and not lo <= value <= hi:
            where = f"{type(cond).__name__}.{name}"
            raise ParameterError(
                where, value, f"{where} = {value!r} is outside the aircraft's limits [{lo:g}, {hi:g}] {unit}"
            )


def _failure(cond: Condition, status: str, xdot: np.ndarray, active: tuple[str, ...]) -> TrimError:
    """The TrimError of a solve: its status, the residual of each trim equation, the active bounds."""
    residuals = dict(zip(X.names[TRIM_EQUATIONS], map(float, xdot[TRIM_EQUATIONS]), strict=True))
    return TrimError(cond, status, residuals, active)


def _point(
    cond: Condition,
    model: BeaverModel,
    x: np.ndarray,
    u: np.ndarray,
    xdot: np.ndarray,
    iterations: int,
    elapsed: float,
    status: str,
    active: tuple[str, ...],
) -> TrimPoint:
    """The `TrimPoint`; (x, u) checked against the model's domain (and its validity range, which warns)."""
    model.check(x, u)
    return TrimPoint(
        cond, x, u, xdot, trim_residual(xdot), iterations, elapsed, status, model.aircraft.fingerprint, active
    )


def _judge_newton(
    cond: Condition,
    problem: _Problem,
    P: np.ndarray,
    w: np.ndarray,
    x: np.ndarray,
    u: np.ndarray,
    xdot: np.ndarray,
    elapsed: float,
) -> TrimPoint | TrimError | None:
    """The trim of a Newton result, the refusal of a root outside the bounds, or None (ask IPOPT)."""
    if not (np.all(np.isfinite(xdot)) and trim_residual(xdot) <= RESIDUAL_TOL):
        return None
    if np.all(w >= problem.lbx) and np.all(w <= problem.ubx):
        return _point(cond, problem.model, x, u, xdot, 0, elapsed, NEWTON, ())
    margin = _BOUND_TOL * (1.0 + np.abs(w))
    if np.all(w >= problem.lbx - margin) and np.all(w <= problem.ubx + margin):
        return None  # on a bound to within rounding: IPOPT decides
    onto = np.clip(w, problem.lbx, problem.ubx)
    return _failure(cond, OUTSIDE, problem.flight(onto, P)[2], problem.active_bounds(onto))


def _ipopt(cond: Condition, problem: _Problem, P: np.ndarray, w0: np.ndarray) -> tuple[TrimPoint, np.ndarray]:
    w, stats, elapsed = problem.ipopt(P, w0)
    x, u, xdot = problem.flight(w, P)
    active = problem.active_bounds(w)
    status = str(stats.get("return_status", "unknown"))
    converged = trim_residual(xdot) <= RESIDUAL_TOL and np.all(np.isfinite(xdot))
    if not (stats.get("success", False) and converged):
        raise _failure(cond, status, xdot, active)
    return _point(cond, problem.model, x, u, xdot, int(stats.get("iter_count", -1)), elapsed, status, active), w


def _solve(
    cond: Condition, problem: _Problem, P: np.ndarray, w0: np.ndarray, method: Method
) -> tuple[TrimPoint, np.ndarray]:
    """Trim ``cond`` from ``w0`` by ``method``; the point and its unknowns, or `TrimError`."""
    if method != "ipopt":
        start = time.perf_counter()
        w, x, u, xdot = (a.ravel() for a in problem.newton(w0, P))
        outcome = _judge_newton(cond, problem, P, w, x, u, xdot, time.perf_counter() - start)
        if isinstance(outcome, TrimPoint):
            return outcome, w
        if isinstance(outcome, TrimError):
            raise outcome
        if method == "newton":
            raise _failure(cond, "Newton_Failed", xdot, ())
    return _ipopt(cond, problem, P, w0)


def _require_condition(cond: object) -> Condition:
    if not isinstance(cond, Condition):
        raise ParameterTypeError(
            "condition", cond, f"condition = {cond!r} is not a flight condition (WingsLevel, SteadyTurn, ...)"
        )
    return cond


def _require_method(method: object) -> Method:
    if method not in ("auto", "newton", "ipopt"):
        raise ParameterError("method", method, f"method = {method!r} must be 'auto', 'newton' or 'ipopt'")
    return method


def _trim(cond: Condition, model: BeaverModel, w0: np.ndarray | None, method: Method) -> tuple[TrimPoint, np.ndarray]:
    _check_settings(_require_condition(cond), model)
    problem = _problem(model, cond)
    P = np.array(cond.parameter_values())
    return _solve(cond, problem, P, problem.guess if w0 is None else w0, method)


def trim(condition: Condition, model: BeaverModel | None = None, method: Method = "auto") -> TrimPoint:
    """Trim the model for a flight condition.

    Parameters
    ----------
    condition : WingsLevel, SteadyTurn, PullUp, SteadyRoll or SteadySideslip
        The flight condition (SI units, radians).
    model : BeaverModel, optional
        The model; the bundled Beaver by default.
    method : ``'auto'``, ``'newton'`` or ``'ipopt'``
        ``'auto'`` (default): Newton's method, IPOPT when Newton does not converge (see the module
        notes); ``'newton'``: Newton only; ``'ipopt'``: IPOPT only.

    Returns
    -------
    TrimPoint
        The trimmed state and input, with max |ẋ₁…₆| ≤ 1e-10.

    Raises
    ------
    TrimError
        The condition cannot be flown (engine or control limits, an impossible turn) or the solve
        did not converge; the message gives the status, each residual and the active bounds.
    ValueError
        A setting (δf, n, p_z) outside the aircraft's limits, or an unknown ``method``.
    TypeError
        ``condition`` is not a flight condition or ``model`` not a `BeaverModel`.
    """
    return _trim(condition, resolve_model(model), None, _require_method(method))[0]


def _asked(cond: object) -> dict[str, Any]:
    """The columns a sweep row keeps when its trim fails: kind, V, H, γ [rad] and ψ̇ [rad/s] as asked for."""
    if not isinstance(cond, Condition):
        return {"kind": None, "V": np.nan, "H": np.nan, "gamma": np.nan, "turn_rate": np.nan}
    gamma = (cond.gamma or 0.0) if cond.power_given == "gamma" else np.nan
    return {"kind": cond.kind, "V": cond.V, "H": cond.H, "gamma": gamma, "turn_rate": cond.turn_rate_at(gamma)}


def _sweep_outcomes(conditions: list[Any], model: BeaverModel, show: bool) -> list[TrimPoint | Exception]:
    """The trim or the error of every element: mapped Newton per kind, then `_solve` where Newton did not settle."""
    outcomes: list[TrimPoint | Exception | None] = [None] * len(conditions)
    groups: dict[tuple[Any, ...], list[int]] = {}
    for i, cond in enumerate(conditions):
        try:
            _check_settings(_require_condition(cond), model)
        except (TypeError, ValueError) as exc:
            outcomes[i] = exc
            continue
        groups.setdefault(cond.trim_key(), []).append(i)
    solved: list[tuple[int, _Problem, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]] = []
    for idx in groups.values():
        problem = _problem(model, conditions[idx[0]])
        P = np.array([conditions[i].parameter_values() for i in idx]).T
        start = time.perf_counter()
        W, XS, US, XD = problem.newton_many(P, problem.guess)
        each = (time.perf_counter() - start) / len(idx)
        solved.extend((i, problem, P[:, j], W[:, j], XS[:, j], US[:, j], XD[:, j], each) for j, i in enumerate(idx))
    warm: dict[int, np.ndarray] = {}
    rows: Iterable[tuple[int, _Problem, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]] = solved
    if show:
        from rich.progress import track

        rows = track(solved, description="trimming", transient=True)
    for i, problem, P, w, x, u, xdot, each in rows:
        cond = conditions[i]
        outcome = _judge_newton(cond, problem, P, w, x, u, xdot, each)
        if outcome is None:
            start_w = warm.get(id(problem))
            try:
                try:
                    outcome, w = _solve(cond, problem, P, problem.guess if start_w is None else start_w, "auto")
                except TrimError:
                    if start_w is None:
                        raise
                    outcome, w = _solve(cond, problem, P, problem.guess, "auto")
            except TrimError as exc:
                outcome = exc
        if isinstance(outcome, TrimPoint):
            warm[id(problem)] = w
        outcomes[i] = outcome
    return outcomes  # type: ignore[return-value]


def trim_many(
    conditions: Iterable[Condition], model: BeaverModel | None = None, progress: bool | None = None
) -> pd.DataFrame:
    """Trim many conditions in this process; failures are rows, not exceptions (the work of one chunk of
    `beaver_cas.batch.trim_sweep`, the public sweep, which spreads chunks over a Dask cluster when asked).

    The conditions of each kind (`Condition.trim_key`) are solved by Newton's method in one mapped
    call, from the default guess; each that Newton does not settle (see the module notes) is then
    solved as by `trim`, starting from the solution of the nearest preceding condition of the
    same kind (continuation) and, if that fails, once more from the default guess. An element
    that is not a flight condition, or whose settings are outside the aircraft's limits, is a
    failed row too.

    Parameters
    ----------
    conditions : iterable of Condition
        The flight conditions (SI units, radians).
    model : BeaverModel, optional
        The model; the bundled Beaver by default.
    progress : bool, optional
        Whether to show a progress bar; by default one is shown for sweeps of 50 or more conditions.

    Returns
    -------
    pandas.DataFrame
        One row per condition: ``condition`` (the object), ``kind``, ``success``, ``message``,
        ``outside_validity`` (V outside the aircraft's validity range of airspeed,
        `Aircraft.V_min`–`Aircraft.V_max`), ``residual``, ``iterations``, ``solve_time`` [s], the
        12 states, ``de da dr df n pz``, the flight-path angle ``gamma`` [rad] and the turn rate
        ``turn_rate`` (ψ̇) [rad/s]. A failed row keeps the kind, V, H, γ (NaN if p_z was given
        instead) and ψ̇ that were asked for (NaN for an element that is not a condition); its
        other numbers are NaN.
    """
    model = resolve_model(model)
    conditions = list(conditions)
    show = len(conditions) >= 50 if progress is None else progress
    outcomes = _sweep_outcomes(conditions, model, show)
    trimmed = [o for o in outcomes if isinstance(o, TrimPoint)]
    gammas = iter(())
    if trimmed:
        xs, us = np.array([p.x for p in trimmed]).T, np.array([p.u for p in trimmed]).T
        gammas = iter(np.asarray(model.outputs(xs, us))[model.output_names.index("gamma")].tolist())
    V_min, V_max = model.aircraft.V_min, model.aircraft.V_max
    rows = []
    for cond, outcome in zip(conditions, outcomes):
        asked = _asked(cond)
        outside = isinstance(cond, Condition) and not V_min <= cond.V <= V_max
        row: dict[str, Any] = {"condition": cond, "kind": asked["kind"], "outside_validity": outside}
        if isinstance(outcome, TrimPoint):
            row.update(
                success=True,
                message="",
                residual=outcome.residual,
                iterations=outcome.iterations,
                solve_time=outcome.solve_time,
                **outcome.values(),
                gamma=next(gammas),
                turn_rate=float(outcome.xdot[X.index("psi")]),
            )
        else:
            values = dict.fromkeys(VALUE_NAMES, np.nan)
            values.update(V=asked["V"], H=asked["H"])
            row.update(
                success=False,
                message=str(outcome),
                residual=np.nan,
                iterations=0,
                solve_time=np.nan,
                **values,
                gamma=asked["gamma"],
                turn_rate=asked["turn_rate"],
            )
        rows.append(row)
    import pandas as pd

    return pd.DataFrame(rows)


def _performance(
    objective: str, cond: WingsLevel, model: BeaverModel, V_range: tuple[float, float] | None
) -> TrimPoint:
    _check_settings(cond, model)
    if V_range is not None:
        lo, hi = (float(v) for v in V_range)
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
            raise ParameterError(
                "V_range", V_range, f"V_range = {V_range!r} must be two finite speeds 0 < low < high [m/s]"
            )
        V_range = (lo, hi)
    problem = _problem(model, cond, objective)
    P = np.array(cond.parameter_values())
    w, stats, elapsed = problem.ipopt(P, problem.guess, V_range)
    active = problem.active_bounds(w, V_range)
    if not stats.get("success", False):
        raise _failure(cond, str(stats.get("return_status", "unknown")), problem.flight(w, P)[2], active)
    point, _ = _trim(dataclasses.replace(cond, V=float(w[0])), model, w[1:], "auto")
    return dataclasses.replace(point, active_bounds=active, solve_time=elapsed + point.solve_time)


def min_power_speed(
    H: float,
    n: float = 1800.0,
    df: float = 0.0,
    V_range: tuple[float, float] | None = None,
    model: BeaverModel | None = None,
) -> TrimPoint:
    """Level flight at the airspeed of minimum engine power at altitude ``H`` [m].

    Parameters
    ----------
    H : altitude [m]. n : engine speed [RPM]. df : flaps [rad].
    V_range : (low, high) airspeeds to search [m/s]; the aircraft's validity range (35–55 m/s
        for the Beaver) by default. Outside it the result warns with `ValidityWarning`.
    model : BeaverModel, optional
        The model; the bundled Beaver by default.

    If the optimum lies on the edge of ``V_range``, ``active_bounds`` of the result says so
    (e.g. ``'V >= 35'``): the true optimum is beyond it.
    """
    return _performance("power", WingsLevel(45.0, H, gamma=0.0, n=n, df=df), resolve_model(model), V_range)


def best_climb(
    H: float,
    pz: float,
    n: float = 1800.0,
    df: float = 0.0,
    objective: Literal["rate", "angle"] = "rate",
    V_range: tuple[float, float] | None = None,
    model: BeaverModel | None = None,
) -> TrimPoint:
    """Wings-level climb at the airspeed of best climb rate (or angle) for a power setting.

    Parameters
    ----------
    H : altitude [m]. pz : manifold pressure ["Hg]. n : engine speed [RPM]. df : flaps [rad].
    objective : ``'rate'`` (maximum Ḣ, Vy) or ``'angle'`` (maximum γ, Vx).
    V_range : airspeeds to search [m/s], as for `min_power_speed`.
    model : BeaverModel, optional
        The model; the bundled Beaver by default.
    """
    if objective not in ("rate", "angle"):
        raise ParameterError("objective", objective, f"objective = {objective!r} must be 'rate' or 'angle'")
    cond = WingsLevel(45.0, H, pz=pz, n=n, df=df)
    return _performance("climb_" + objective, cond, resolve_model(model), V_range)
