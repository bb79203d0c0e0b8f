"""Trim (FDC's ACTRIM) as an IPOPT NLP on the model graph, with exact derivatives.

For each kind of condition one NLP is built (per model) and reused: the unknowns are
α, β (or φ for a steady sideslip), δe, δa, δr and p_z (or γ); the condition's numbers are NLP
parameters; the equality constraints are ẋ₁…₆ = 0, with φ, θ, p, q, r given by the flight-path
kinematics of Stevens & Lewis (coordinated-turn and rate-of-climb constraints) inside the graph.
A solve that does not reach max |ẋ₁…₆| ≤ 1e-10 raises `TrimError`; nothing half-trimmed is
returned. Every function here may be called from several threads at once: each concurrent solve
gets its own IPOPT instance (one instance cannot run two solves), and the results are those of
serial calls.

Departures from FDC: γ is always in radians; a coordinated turn uses the local
g(H) in G = ψ̇V/g, so that the lateral load factor is exactly zero (FDC uses g₀); a turn radius
is that of the horizontal projection, ψ̇ = V cos γ / R (FDC: V / R).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import threading
import time
import weakref
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, Literal

import casadi as ca
import numpy as np
import pandas as pd
from rich.progress import track

from ._build import write_atomically
from ._types import Scalar
from .atmosphere import atmosphere
from .conditions import CONDITION_TYPES, Condition, PullUp, SteadyRoll, SteadySideslip, SteadyTurn, WingsLevel
from .errors import AircraftMismatchError, TrimError, TrimFileError
from .model import BeaverModel, default_model

SCHEMA = "beaver_cas.trim"
SCHEMA_VERSION = 1
RESIDUAL_TOL = 1e-10
"""Largest |ẋ₁…₆| accepted as trimmed (SI units per second)."""
ALPHA_RANGE = (math.radians(-10.0), math.radians(30.0))
"""Angle-of-attack bounds of the trim unknowns [rad]."""
BETA_MAX = math.radians(30.0)
"""Sideslip bound of the trim unknowns [rad]."""
PHI_MAX = math.radians(80.0)
"""Roll-angle bound when φ is an unknown (steady sideslip) [rad]."""
GAMMA_MAX = math.radians(30.0)
"""Flight-path-angle bound when γ is an unknown [rad]."""


_PARAMETERS = ("V", "H", "psi", "power", "turn_rate", "radius_inv", "theta_dot", "phi_dot", "df", "n", "phi", "beta")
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


def coordinated_bank(alpha: Scalar, beta: Scalar, G: Scalar, gamma: Scalar) -> Scalar:
    """Roll angle [rad] of a coordinated turn (Stevens & Lewis), G = ψ̇V/g [-]."""
    a = 1.0 - G * ca.tan(alpha) * ca.sin(beta)
    b = ca.sin(gamma) / ca.cos(beta)
    c = 1.0 + G**2 * ca.cos(beta) ** 2
    num = G * ca.cos(beta) * ((a - b**2) + b * ca.tan(alpha) * ca.sqrt(c * (1.0 - b**2) + G**2 * ca.sin(beta) ** 2))
    den = ca.cos(alpha) * (a**2 - b**2 * (1.0 + c * ca.tan(alpha) ** 2))
    return ca.atan(num / den)


def pitch_for_climb(alpha: Scalar, beta: Scalar, phi: Scalar, gamma: Scalar) -> Scalar:
    """Pitch angle [rad] that gives flight-path angle ``gamma`` (rate-of-climb constraint)."""
    a = ca.cos(alpha) * ca.cos(beta)
    b = ca.sin(phi) * ca.sin(beta) + ca.cos(phi) * ca.sin(alpha) * ca.cos(beta)
    sg = ca.sin(gamma)
    return ca.atan((a * b + sg * ca.sqrt(a**2 - sg**2 + b**2)) / (a**2 - sg**2))


@dataclasses.dataclass(frozen=True)
class _Structure:
    """What shapes the NLP: which of γ/p_z is given, how φ is found, the roll axis."""

    power: Literal["gamma", "pz"]
    bank: Literal["coordinated", "given", "free"]
    axis: Literal["stability", "body"]

    @property
    def unknowns(self) -> tuple[str, ...]:
        return ("alpha", "phi" if self.bank == "free" else "beta", "de", "da", "dr",
                "pz" if self.power == "gamma" else "gamma")  # fmt: skip


def _structure(cond: Condition) -> _Structure:
    bank: Literal["coordinated", "given", "free"] = "coordinated"
    if isinstance(cond, SteadyTurn) and not cond.coordinated:
        bank = "given"
    elif isinstance(cond, SteadySideslip):
        bank = "free"
    axis: Literal["stability", "body"] = cond.axis if isinstance(cond, SteadyRoll) else "stability"
    return _Structure(cond.power_given, bank, axis)


def _parameters(cond: Condition) -> np.ndarray:
    values = dict.fromkeys(_PARAMETERS, 0.0)
    values.update(V=cond.V, H=cond.H, psi=cond.psi, df=cond.df, n=cond.n)
    values["power"] = cond.pz if cond.pz is not None else (cond.gamma or 0.0)
    if isinstance(cond, SteadyTurn):
        values["turn_rate"] = cond.turn_rate or 0.0
        values["radius_inv"] = 0.0 if cond.radius is None else 1.0 / cond.radius
        values["phi"] = cond.phi or 0.0
    elif isinstance(cond, PullUp):
        values["theta_dot"] = cond.pitch_rate
    elif isinstance(cond, SteadyRoll):
        values["phi_dot"] = cond.roll_rate
    elif isinstance(cond, SteadySideslip):
        values["beta"] = cond.beta
    return np.array([values[k] for k in _PARAMETERS])


def _flight_state(s: _Structure, V: ca.SX, P: ca.SX, w: ca.SX) -> tuple[ca.SX, ca.SX]:
    """State and input of the flight condition as expressions of the unknowns ``w``."""
    par = dict(zip(_PARAMETERS, ca.vertsplit(P)))
    H = par["H"]
    alpha, second, de, da, dr, last = ca.vertsplit(w)
    beta, phi = (par["beta"], second) if s.bank == "free" else (second, par["phi"])
    gamma, pz = (par["power"], last) if s.power == "gamma" else (last, par["power"])
    psi_dot = par["turn_rate"] + V * ca.cos(gamma) * par["radius_inv"]
    if s.bank == "coordinated":
        phi = coordinated_bank(alpha, beta, psi_dot * V / atmosphere(H).g, gamma)
    theta = pitch_for_climb(alpha, beta, phi, gamma)
    sa, ca_ = (ca.sin(alpha), ca.cos(alpha)) if s.axis == "stability" else (0.0, 1.0)
    theta_dot, phi_dot = par["theta_dot"], par["phi_dot"]
    p = phi_dot * ca_ - psi_dot * ca.sin(theta)
    q = theta_dot * ca.cos(phi) + psi_dot * ca.sin(phi) * ca.cos(theta)
    r = -theta_dot * ca.sin(phi) + psi_dot * ca.cos(phi) * ca.cos(theta) + phi_dot * sa
    x = ca.vertcat(V, alpha, beta, p, q, r, par["psi"], theta, phi, 0.0, 0.0, H)
    u = ca.vertcat(de, da, dr, par["df"], par["n"], pz, ca.DM.zeros(6))
    return x, u


class _Problem:
    """One NLP (trim or performance) for one model and structure, built once.

    The IPOPT instances solving it are kept in a pool: a solve takes an idle one (or makes one
    when every instance is busy in another thread) and returns it afterwards, so concurrent
    solves never share an instance and a single thread always reuses the same one.
    """

    def __init__(self, model: BeaverModel, s: _Structure, objective: str | None = None) -> None:
        self.structure = s
        self.free_speed = objective is not None
        self.names = (("V",) if self.free_speed else ()) + s.unknowns
        P = ca.SX.sym("P", len(_PARAMETERS))
        w = ca.SX.sym("w", len(self.names))
        V = w[0] if self.free_speed else P[0]
        x, u = _flight_state(s, V, P, w[1:] if self.free_speed else w)
        self.point = ca.Function("trim_point", [w, P], [x, u])
        xdot = model.f(x, u)
        y = model.outputs(x, u)
        index = model.output_names.index
        cost = {None: 0.0, "power": y[index("P_kW")], "climb_rate": -y[index("Hdot")],
                "climb_angle": -y[index("gamma")]}[objective]  # fmt: skip
        self._nlp = {"x": w, "p": P, "f": cost, "g": xdot[:6]}
        self._idle = [ca.nlpsol("trim", "ipopt", self._nlp, _IPOPT_OPTIONS)]
        self._idle_lock = threading.Lock()
        lim = model.aircraft.limits.input_bounds()
        bounds = {
            "V": (model.aircraft.V_min, model.aircraft.V_max),
            "alpha": ALPHA_RANGE,
            "beta": (-BETA_MAX, BETA_MAX),
            "phi": (-PHI_MAX, PHI_MAX),
            "gamma": (-GAMMA_MAX, GAMMA_MAX),
            **lim,
        }
        self.lbx = np.array([bounds[k][0] for k in self.names])
        self.ubx = np.array([bounds[k][1] for k in self.names])
        guess = {"V": 45.0, "alpha": 0.1, "beta": 0.0, "phi": 0.0, "de": -0.03, "da": 0.0, "dr": 0.0,
                 "pz": 20.0, "gamma": 0.0}  # fmt: skip
        self.guess = np.array([guess[k] for k in self.names])

    def solve(
        self, P: np.ndarray, w0: np.ndarray, V_range: tuple[float, float] | None = None
    ) -> tuple[np.ndarray, dict[str, Any], float]:
        lbx, ubx = self.lbx.copy(), self.ubx.copy()
        if V_range is not None:
            lbx[0], ubx[0] = V_range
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

    def active_bounds(self, w: np.ndarray, V_range: tuple[float, float] | None = None) -> tuple[str, ...]:
        out = []
        lbx, ubx = self.lbx.copy(), self.ubx.copy()
        if V_range is not None:
            lbx[0], ubx[0] = V_range
        for name, value, lo, hi in zip(self.names, w, lbx, ubx):
            tol = 1e-7 * (1.0 + abs(value))
            for bound, sign in ((lo, ">="), (hi, "<=")):
                if abs(value - bound) <= tol:
                    shown = f"{math.degrees(bound):g} deg" if name not in ("V", "pz", "n") else f"{bound:g}"
                    out.append(f"{name} {sign} {shown}")
        return tuple(out)


_PROBLEMS: weakref.WeakKeyDictionary[BeaverModel, dict[tuple[_Structure, str | None], _Problem]] = (
    weakref.WeakKeyDictionary()
)
_PROBLEMS_LOCK = threading.Lock()


def _problem(model: BeaverModel, s: _Structure, objective: str | None = None) -> _Problem:
    """The cached NLP of ``model`` and ``s``; threads asking at once build it once."""
    with _PROBLEMS_LOCK:
        cache = _PROBLEMS.setdefault(model, {})
        key = (s, objective)
        if key not in cache:
            cache[key] = _Problem(model, s, objective)
        return cache[key]


def _model(model: BeaverModel | None) -> BeaverModel:
    """``model``, or the bundled Beaver for None; a TypeError naming ``model`` for anything else."""
    if model is None:
        return default_model()
    if not isinstance(model, BeaverModel):
        raise TypeError(f"model = {model!r} must be a BeaverModel (or None for the bundled Beaver), "
                        f"got {type(model).__name__}")  # fmt: skip
    return model


@dataclasses.dataclass(frozen=True, eq=False)
class TrimPoint:
    """A trimmed flight condition.

    Attributes
    ----------
    condition : Condition
        What was asked for.
    x, u : numpy.ndarray
        State and input (12 each, SI units and radians; n [RPM], p_z ["Hg]).
    xdot : numpy.ndarray
        The model's ẋ at (x, u); ẋ₁…₆ ≈ 0.
    residual : float
        max |ẋ₁…₆| (SI units per second).
    iterations : int
        IPOPT iterations.
    solve_time : float
        Wall-clock time of the solve [s].
    status : str
        IPOPT's return status.
    aircraft_fingerprint : str
        `Aircraft.fingerprint` of the model that was trimmed.
    active_bounds : tuple of str
        Bounds the solution lies on (empty for an ordinary trim).
    """

    condition: Condition
    x: np.ndarray
    u: np.ndarray
    xdot: np.ndarray
    residual: float
    iterations: int
    solve_time: float
    status: str
    aircraft_fingerprint: str
    active_bounds: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for name in ("x", "u", "xdot"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    def values(self) -> dict[str, float]:
        """States and the six control/engine inputs by name."""
        names = BeaverModel.state_names + BeaverModel.input_names[:6]
        return dict(zip(names, [*map(float, self.x), *map(float, self.u[:6])]))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (schema `SCHEMA`, version `SCHEMA_VERSION`)."""
        return {
            "schema": SCHEMA,
            "schema_version": SCHEMA_VERSION,
            "aircraft_fingerprint": self.aircraft_fingerprint,
            "condition": self.condition.to_dict(),
            "x": self.x.tolist(),
            "u": self.u.tolist(),
            "xdot": self.xdot.tolist(),
            "residual": self.residual,
            "iterations": self.iterations,
            "solve_time": self.solve_time,
            "status": self.status,
            "active_bounds": list(self.active_bounds),
        }

    def save(self, path: str | Path) -> None:
        """Write JSON with a SHA-256 checksum, atomically (a crash never leaves a half file).

        A symlink is written through to its target; an existing file keeps its permissions, a
        new one is an ordinary file (0666 less the umask).

        Raises
        ------
        OSError
            The folder is missing or not writable; the message names ``path``.
        """
        payload = self.to_dict()
        payload["sha256"] = _checksum(payload)
        write_atomically(path, (json.dumps(payload, indent=2) + "\n").encode("utf-8"), "trim file")

    @classmethod
    def load(cls, path: str | Path, model: BeaverModel | None = None) -> TrimPoint:
        """Read a saved trim, refusing a corrupted file or one made for other aircraft data."""
        model = _model(model)
        try:
            data = json.loads(Path(path).read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise TrimFileError(f"{path}: cannot read a trim file: {exc}") from exc
        if not isinstance(data, dict) or data.get("schema") != SCHEMA:
            raise TrimFileError(f"{path}: not a {SCHEMA} file")
        if data.get("schema_version") != SCHEMA_VERSION:
            raise TrimFileError(f"{path}: schema_version {data.get('schema_version')!r}, expected {SCHEMA_VERSION}")
        stored = data.pop("sha256", None)
        if stored != _checksum(data):
            raise TrimFileError(f"{path}: checksum mismatch, the file is corrupted or was edited")
        if data["aircraft_fingerprint"] != model.aircraft.fingerprint:
            raise TrimFileError(
                f"{path}: trimmed for aircraft data {data['aircraft_fingerprint'][:12]}, "
                f"not for this model's {model.aircraft.fingerprint[:12]}"
            )
        try:
            fields = dict(data["condition"])
            condition = CONDITION_TYPES[fields.pop("kind")](**fields)
            arrays = {k: np.array(data[k], dtype=float) for k in ("x", "u", "xdot")}
            if any(a.shape != (12,) or not np.all(np.isfinite(a)) for a in arrays.values()):
                raise ValueError("x, u and xdot must be 12 finite numbers each")
            return cls(
                condition=condition,
                **arrays,
                residual=float(data["residual"]),
                iterations=int(data["iterations"]),
                solve_time=float(data["solve_time"]),
                status=str(data["status"]),
                aircraft_fingerprint=str(data["aircraft_fingerprint"]),
                active_bounds=tuple(data["active_bounds"]),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise TrimFileError(f"{path}: invalid trim file: {exc}") from exc

    def __str__(self) -> str:
        lines = [f"{self.condition}", f"  residual {self.residual:.2e}, {self.iterations} iterations, "
                 f"{self.solve_time * 1e3:.2f} ms, {self.status}"]  # fmt: skip
        for name, value in self.values().items():
            lines.append(f"  {name:6s} {value: .10g}")
        return "\n".join(lines)


def operating_point(
    point: TrimPoint | tuple[np.ndarray, np.ndarray], model: BeaverModel
) -> tuple[np.ndarray, np.ndarray]:
    """(x, u) of a `TrimPoint` or an (x, u) pair, validated by the model, shape (12,) each.

    Raises
    ------
    AircraftMismatchError
        ``point`` is a `TrimPoint` trimmed for other aircraft data than ``model``'s.
    TypeError
        ``model`` is not a `BeaverModel`, or ``point`` is neither a `TrimPoint` nor a pair.
    """
    if not isinstance(model, BeaverModel):
        raise TypeError(f"model = {model!r} must be a BeaverModel, got {type(model).__name__}")
    if isinstance(point, TrimPoint):
        if point.aircraft_fingerprint != model.aircraft.fingerprint:
            raise AircraftMismatchError(
                f"point was trimmed for aircraft data {point.aircraft_fingerprint[:12]}, but the model is of aircraft "
                f"data {model.aircraft.fingerprint[:12]}: pass model=BeaverModel(<the aircraft it was trimmed for>)"
            )
        x, u = point.x, point.u
    else:
        try:
            x, u = point
        except (TypeError, ValueError) as exc:
            raise TypeError(f"point must be a TrimPoint or an (x, u) pair, got {type(point).__name__}") from exc
    xs, us = model.check(x, u)
    if xs.shape[0] != 1 or us.shape[0] != 1:
        raise ValueError("point must be one operating point: x and u of shape (12,)")
    return xs[0], us[0]


def _checksum(payload: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def _check_settings(cond: Condition, model: BeaverModel) -> None:
    lim = model.aircraft.limits
    for name, lo, hi, unit in (
        ("df", lim.df_min, lim.df_max, "rad"),
        ("n", lim.n_min, lim.n_max, "RPM"),
        ("pz", lim.pz_min, lim.pz_max, '"Hg'),
    ):
        value = getattr(cond, name)
        if value is not None and not lo <= value <= hi:
            raise ValueError(
                f"{type(cond).__name__}.{name} = {value!r} is outside the aircraft's limits [{lo:g}, {hi:g}] {unit}"
            )


def _flight(problem: _Problem, w: np.ndarray, P: np.ndarray, model: BeaverModel) -> tuple[np.ndarray, ...]:
    """State, input and ẋ of the NLP solution ``w``."""
    x, u = (np.asarray(v).ravel() for v in problem.point(w, P))
    return x, u, np.asarray(model.f(x, u)).ravel()


def _failure(cond: Condition, stats: dict[str, Any], xdot: np.ndarray, active: tuple[str, ...]) -> TrimError:
    """The TrimError of a solve: IPOPT's status, the residual of each trim equation, the active bounds."""
    residuals = dict(zip(BeaverModel.state_names[:6], map(float, xdot[:6])))
    return TrimError(cond, str(stats.get("return_status", "unknown")), residuals, active)


def _finish(
    cond: Condition, model: BeaverModel, problem: _Problem, w: np.ndarray, stats: dict[str, Any], elapsed: float,
    P: np.ndarray,
) -> TrimPoint:  # fmt: skip
    x, u, xdot = _flight(problem, w, P, model)
    residual = float(np.max(np.abs(xdot[:6])))
    active = problem.active_bounds(w)
    if not stats.get("success", False) or residual > RESIDUAL_TOL or not np.all(np.isfinite(xdot)):
        raise _failure(cond, stats, xdot, active)
    model.check(x, u)
    status = str(stats.get("return_status", "unknown"))
    return TrimPoint(cond, x, u, xdot, residual, int(stats.get("iter_count", -1)), elapsed, status,
                     model.aircraft.fingerprint, active)  # fmt: skip


def _require_condition(cond: object) -> Condition:
    if not isinstance(cond, Condition):
        raise TypeError(f"condition = {cond!r} is not a flight condition (WingsLevel, SteadyTurn, ...)")
    return cond


def _trim(cond: Condition, model: BeaverModel, w0: np.ndarray | None) -> tuple[TrimPoint, np.ndarray]:
    _check_settings(_require_condition(cond), model)
    problem = _problem(model, _structure(cond))
    P = _parameters(cond)
    w, stats, elapsed = problem.solve(P, problem.guess if w0 is None else w0)
    return _finish(cond, model, problem, w, stats, elapsed, P), w


def trim(condition: Condition, model: BeaverModel | None = None) -> TrimPoint:
    """Trim the model for a flight condition.

    Parameters
    ----------
    condition : WingsLevel, SteadyTurn, PullUp, SteadyRoll or SteadySideslip
        The flight condition (SI units, radians).
    model : BeaverModel, optional
        The model; the bundled Beaver by default.

    Returns
    -------
    TrimPoint
        The trimmed state and input, with max |ẋ₁…₆| ≤ 1e-10.

    Raises
    ------
    TrimError
        The condition cannot be flown (engine or control limits, an impossible turn) or the solve
        did not converge; the message gives IPOPT's status, each residual and the active bounds.
    ValueError
        A setting (δf, n, p_z) outside the aircraft's limits.
    TypeError
        ``condition`` is not a flight condition or ``model`` not a `BeaverModel`.
    """
    return _trim(condition, _model(model), None)[0]


def _asked(cond: object) -> dict[str, Any]:
    """The columns a sweep row keeps when its trim fails: kind, V, H, γ [rad] and ψ̇ [rad/s] as asked for."""
    if not isinstance(cond, Condition):
        return {"kind": None, "V": np.nan, "H": np.nan, "gamma": np.nan, "turn_rate": np.nan}
    gamma = (cond.gamma or 0.0) if cond.power_given == "gamma" else np.nan
    turn_rate = 0.0
    if isinstance(cond, SteadyTurn):
        turn_rate = cond.turn_rate if cond.turn_rate is not None else cond.V * math.cos(gamma) / cond.radius
    return {"kind": cond.kind, "V": cond.V, "H": cond.H, "gamma": gamma, "turn_rate": turn_rate}


def trim_sweep(
    conditions: Iterable[Condition], model: BeaverModel | None = None, progress: bool | None = None
) -> pd.DataFrame:
    """Trim many conditions with warm starts; failures are rows, not exceptions.

    Each solve starts from the previous solution of the same kind (continuation) and, if that
    fails, once more from the default guess. An element that is not a flight condition, or whose
    settings are outside the aircraft's limits, is a failed row too. A progress bar is shown for
    sweeps of 50 or more conditions unless ``progress`` is False.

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
    model = _model(model)
    conditions = list(conditions)
    show = len(conditions) >= 50 if progress is None else progress
    items: Sequence[Condition] | Iterable[Condition] = (
        track(conditions, description="trimming", transient=True) if show else conditions
    )
    last: dict[_Structure, np.ndarray] = {}
    rows = []
    names = model.state_names + model.input_names[:6]
    gamma_index = model.output_names.index("gamma")
    V_min, V_max = model.aircraft.V_min, model.aircraft.V_max
    for cond in items:
        asked = _asked(cond)
        outside = isinstance(cond, Condition) and not V_min <= cond.V <= V_max
        row: dict[str, Any] = {"condition": cond, "kind": asked["kind"], "outside_validity": outside}
        try:
            s = _structure(_require_condition(cond))
            try:
                point, w = _trim(cond, model, last.get(s))
            except TrimError:
                if s not in last:
                    raise
                point, w = _trim(cond, model, None)
            last[s] = w
            gamma = float(model.outputs(point.x, point.u)[gamma_index])
            row.update(success=True, message="", residual=point.residual, iterations=point.iterations,
                       solve_time=point.solve_time, **point.values(), gamma=gamma,
                       turn_rate=float(point.xdot[6]))  # fmt: skip
        except (TrimError, TypeError, ValueError) as exc:
            values = dict.fromkeys(names, np.nan)
            values.update(V=asked["V"], H=asked["H"])
            row.update(success=False, message=str(exc), residual=np.nan, iterations=0, solve_time=np.nan,
                       **values, gamma=asked["gamma"], turn_rate=asked["turn_rate"])  # fmt: skip
        rows.append(row)
    return pd.DataFrame(rows)


def _performance(
    objective: str, cond: WingsLevel, model: BeaverModel, V_range: tuple[float, float] | None
) -> TrimPoint:
    _check_settings(cond, model)
    if V_range is not None:
        lo, hi = (float(v) for v in V_range)
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
            raise ValueError(f"V_range = {V_range!r} must be two finite speeds 0 < low < high [m/s]")
        V_range = (lo, hi)
    problem = _problem(model, _structure(cond), objective)
    P = _parameters(cond)
    w, stats, elapsed = problem.solve(P, problem.guess, V_range)
    active = problem.active_bounds(w, V_range)
    if not stats.get("success", False):
        raise _failure(cond, stats, _flight(problem, w, P, model)[2], active)
    point, _ = _trim(dataclasses.replace(cond, V=float(w[0])), model, w[1:])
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

    If the optimum lies on the edge of ``V_range``, ``active_bounds`` of the result says so
    (e.g. ``'V >= 35'``): the true optimum is beyond it.
    """
    return _performance("power", WingsLevel(V=45.0, H=H, gamma=0.0, n=n, df=df), _model(model), V_range)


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
    """
    if objective not in ("rate", "angle"):
        raise ValueError(f"objective = {objective!r} must be 'rate' or 'angle'")
    cond = WingsLevel(V=45.0, H=H, pz=pz, n=n, df=df)
    return _performance("climb_" + objective, cond, _model(model), V_range)
