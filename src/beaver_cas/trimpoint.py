"""Trimmed flight conditions (`TrimPoint`), their file format, and the checks that make them trusted.

A trim file is JSON (schema `SCHEMA`, version `SCHEMA_VERSION`) with a SHA-256 checksum. A
checksum only proves that the file was not damaged, not that its numbers trim (anyone can
recompute it), so `TrimPoint.load` re-evaluates the point with the model: the state and input
must be the flight state of the stored condition, inside the model's domain and the trim bounds
(`trim_bounds`: the aircraft's control and engine limits, α, β, φ, γ), and max |ẋ₁…₆| must be
at most `RESIDUAL_TOL`. ẋ and the residual of the loaded point are the model's, not the file's.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ._build import write_atomically
from .aircraft import Aircraft
from .conditions import CONDITION_TYPES, Condition
from .errors import AircraftMismatchError, ModelInputError, TrimFileError
from .model import BeaverModel, default_model
from .variables import N_U, N_X, U, X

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
_STATE_MATCH = 1e-9
"""Largest difference (relative to 1 + |value|) between a file's state and its condition's flight state."""
TRIM_EQUATIONS = X.slice("dynamic")
"""The components of ẋ that a trim sets to zero: ẋ₁…₆, the derivatives of V, α, β, p, q, r."""
VALUE_NAMES = X.names + U.names[U.slice("controls")]
"""Names of `TrimPoint.values`: the states, then the controls and engine settings (δe … p_z)."""


def trim_residual(xdot: np.ndarray) -> float:
    """max |ẋ₁…₆| of a state derivative (12,), the number a trim brings below `RESIDUAL_TOL`."""
    return float(np.max(np.abs(xdot[TRIM_EQUATIONS])))


def trim_bounds(aircraft: Aircraft) -> dict[str, tuple[float, float]]:
    """Bounds of every trim unknown by name: V, α, β, φ, γ [rad] and the inputs (aircraft limits)."""
    return {
        "V": (aircraft.V_min, aircraft.V_max),
        "alpha": ALPHA_RANGE,
        "beta": (-BETA_MAX, BETA_MAX),
        "phi": (-PHI_MAX, PHI_MAX),
        "gamma": (-GAMMA_MAX, GAMMA_MAX),
        **aircraft.limits.input_bounds(),
    }


def shown_bound(name: str, bound: float) -> str:
    """A bound as printed in messages: degrees for angles, else the number in its SI unit."""
    return f"{bound:g}" if name in ("V", "pz", "n") else f"{math.degrees(bound):g} deg"


def resolve_model(model: BeaverModel | None) -> BeaverModel:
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
        IPOPT iterations; 0 when the Newton root was accepted and IPOPT was not needed.
    solve_time : float
        Wall-clock time of the solve [s].
    status : str
        ``'Newton_Converged'`` for a root found by Newton's method, else IPOPT's return status.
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
        """States and the six control/engine inputs by name (`VALUE_NAMES`)."""
        return dict(zip(VALUE_NAMES, map(float, [*self.x, *self.u[U.slice("controls")]]), strict=True))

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
        """Read a saved trim and verify it with ``model`` (the bundled Beaver by default).

        Raises
        ------
        TrimFileError
            The file cannot be read, is corrupted (checksum), of another schema, made for other
            aircraft data, or its numbers do not trim: a state or input outside the model's domain
            or the trim bounds, a state that is not the flight state of its condition, or
            max |ẋ₁…₆| above `RESIDUAL_TOL`. The message names the quantity, its value and what is valid.
        TypeError
            ``model`` is not a `BeaverModel`.
        """
        model = resolve_model(model)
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
            x, u = (np.array(data[k], dtype=float) for k in ("x", "u"))
            if x.shape != (N_X,) or u.shape != (N_U,):
                raise ValueError(f"x and u must be {N_X} and {N_U} numbers, got shapes {x.shape} and {u.shape}")
            meta = {"iterations": int(data["iterations"]), "solve_time": float(data["solve_time"]),
                    "status": str(data["status"]), "active_bounds": tuple(data["active_bounds"])}  # fmt: skip
        except (KeyError, TypeError, ValueError) as exc:
            raise TrimFileError(f"{path}: invalid trim file: {exc}") from exc
        xdot = _verify(path, condition, x, u, model)
        return cls(condition, x, u, xdot, trim_residual(xdot), aircraft_fingerprint=model.aircraft.fingerprint, **meta)

    def __str__(self) -> str:
        summary = (f"  residual {self.residual:.2e}, {self.iterations} iterations, {self.solve_time * 1e3:.2f} ms, "
                   f"{self.status}")  # fmt: skip
        lines = [f"{self.condition}", summary]
        for name, value in self.values().items():
            lines.append(f"  {name:6s} {value: .10g}")
        return "\n".join(lines)


def _verify(path: str | Path, condition: Condition, x: np.ndarray, u: np.ndarray, model: BeaverModel) -> np.ndarray:
    """The model's ẋ at a file's (x, u), after checking that they trim ``condition``; else `TrimFileError`."""
    try:
        model.check(x, u)
    except ModelInputError as exc:
        raise TrimFileError(f"{path}: does not trim: {exc}") from exc
    gamma = float(model.outputs(x, u)[model.output_names.index("gamma")])
    values = {**dict(zip(X.names, x)), **dict(zip(U.names, u)), "gamma": gamma}
    bounds = trim_bounds(model.aircraft)
    for name in (*condition.unknowns(), "df", "n", "pz"):
        lo, hi = bounds[name]
        if not lo <= values[name] <= hi:
            raise TrimFileError(
                f"{path}: does not trim: {name} = {float(values[name])!r} is outside the trim bounds "
                f"[{shown_bound(name, lo)}, {shown_bound(name, hi)}] of this aircraft"
            )
    w = np.array([values[k] for k in condition.unknowns()])
    x_c, u_c = (np.asarray(v).ravel() for v in condition.state_function()(w, np.array(condition.parameter_values())))
    names = X.names + U.names
    for name, got, want in zip(names, np.concatenate([x, u]), np.concatenate([x_c, u_c]), strict=True):
        if not abs(got - want) <= _STATE_MATCH * (1.0 + abs(want)):
            raise TrimFileError(
                f"{path}: does not trim: {name} = {float(got)!r} is not the flight state of {condition}, which has "
                f"{name} = {float(want)!r}"
            )
    xdot = np.asarray(model.f(x, u)).ravel()
    worst = TRIM_EQUATIONS.start + int(np.argmax(np.abs(xdot[TRIM_EQUATIONS])))
    if not abs(xdot[worst]) <= RESIDUAL_TOL:
        raise TrimFileError(
            f"{path}: does not trim: the model gives {names[worst]}_dot = {xdot[worst]:.3g} at the stored point; "
            f"a trim has max |xdot_1..6| <= {RESIDUAL_TOL:g}"
        )
    return xdot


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
        raise ValueError(f"point must be one operating point: x of shape ({N_X},) and u of shape ({N_U},)")
    return xs[0], us[0]


def _checksum(payload: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()
