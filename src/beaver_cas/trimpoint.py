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
import numbers
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._build import write_atomically
from ._files import brief, decode_text, parse_json, read_regular_file
from .aircraft import Aircraft
from .conditions import CONDITION_TYPES, GAMMA_MAX, Condition
from .errors import AircraftMismatchError, ModelInputError, ParameterError, ParameterTypeError, TrimFileError
from .model import BeaverModel, resolve_model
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
MAX_FILE_BYTES = 1 << 20
"""Largest trim file read [bytes] (1 MiB; a saved trim takes about 2 KiB)."""
FILE_KEYS: tuple[str, ...] = (
    "schema",
    "schema_version",
    "aircraft_fingerprint",
    "condition",
    "x",
    "u",
    "xdot",
    "residual",
    "iterations",
    "solve_time",
    "status",
    "active_bounds",
)
"""The keys of a trim file besides its checksum ``sha256``, each required; any other key is refused."""
_STATE_MATCH = 1e-9
"""Largest difference (relative to 1 + |value|) between a file's state and its condition's flight state."""
TRIM_EQUATIONS = X.slice("dynamic")
"""The components of ẋ that a trim sets to zero: ẋ₁…₆, the derivatives of V, α, β, p, q, r."""
VALUE_NAMES = X.names + U.names[U.slice("controls")]
"""Names of `TrimPoint.values`: the states, then the controls and engine settings (δe … p_z)."""


def trim_residual(xdot: np.ndarray) -> float:
    """max |ẋ₁…₆| of the state derivative ``xdot`` (12,), the number a trim brings below `RESIDUAL_TOL`."""
    return float(np.max(np.abs(xdot[TRIM_EQUATIONS])))


def trim_bounds(aircraft: Aircraft) -> dict[str, tuple[float, float]]:
    """Bounds of every trim unknown by name: V [m/s], α, β, φ, γ [rad] and the inputs (the limits of
    ``aircraft``)."""
    return {
        "V": (aircraft.V_min, aircraft.V_max),
        "alpha": ALPHA_RANGE,
        "beta": (-BETA_MAX, BETA_MAX),
        "phi": (-PHI_MAX, PHI_MAX),
        "gamma": (-GAMMA_MAX, GAMMA_MAX),
        **aircraft.limits.input_bounds(),
    }


def shown_bound(name: str, bound: float) -> str:
    """The bound ``bound`` of the trim unknown ``name`` as printed in messages: degrees for angles, else the
    number in its unit (V [m/s], p_z ["Hg], n [RPM])."""
    return f"{bound:g}" if name in ("V", "pz", "n") else f"{math.degrees(bound):g} deg"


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
        ParameterTypeError, ParameterError
            ``path`` is not a str or ``os.PathLike``, or it is empty.
        OSError
            The folder is missing or not writable; the message names ``path``.
        """
        payload = self.to_dict()
        payload["sha256"] = _checksum(payload)
        write_atomically(path, (json.dumps(payload, indent=2) + "\n").encode("utf-8"), "trim file")

    @classmethod
    def load(cls, path: str | Path, model: BeaverModel | None = None) -> TrimPoint:
        """Read a saved trim and verify it with ``model`` (the bundled Beaver by default).

        Only a regular file of at most `MAX_FILE_BYTES` is read (a FIFO or a device such as
        ``/dev/zero`` is refused before it is opened). Every field is checked: the file holds exactly
        the keys of `FILE_KEYS` and its checksum, each of its type, and the condition is one of
        `CONDITION_TYPES` with the fields of that class.

        Raises
        ------
        TrimFileError
            The file cannot be read, is not a regular file, is too large, is not JSON (or nested too
            deeply to parse), is corrupted (checksum), of another schema, has a missing, unknown or
            mistyped field, was made for other aircraft data, or its numbers do not trim: a state or
            input outside the model's domain or the trim bounds, a state that is not the flight state
            of its condition, or max |ẋ₁…₆| above `RESIDUAL_TOL`. The message names the file, the
            field or quantity, its value and what is valid.
        ParameterTypeError
            ``path`` is not a str or path, or ``model`` is not a `BeaverModel`.
        """
        model = resolve_model(model)
        raw = read_regular_file(path, "a trim file", MAX_FILE_BYTES, TrimFileError)
        data = parse_json(decode_text(raw, path, TrimFileError), path, "a trim file", TrimFileError)
        if not isinstance(data, dict) or data.get("schema") != SCHEMA:
            raise TrimFileError(f"{path}: not a {SCHEMA} file")
        version = data.get("schema_version")
        if type(version) is not int or version != SCHEMA_VERSION:
            raise TrimFileError(f"{path}: schema_version {brief(version)}, expected {SCHEMA_VERSION}")
        stored = data.pop("sha256", None)
        try:
            intact = stored == _checksum(data)
        except RecursionError as exc:
            raise TrimFileError(f"{path}: cannot read a trim file: nested too deeply to parse") from exc
        if not intact:
            raise TrimFileError(f"{path}: checksum mismatch, the file is corrupted or was edited")
        problem = _unknown_or_missing("key", data, FILE_KEYS, FILE_KEYS)
        if problem:
            raise TrimFileError(f"{path}: {problem}; a trim file has the keys {', '.join(FILE_KEYS)} and sha256")
        fingerprint = _field(path, data, "aircraft_fingerprint", _is_fingerprint, "a string of 64 hex digits")
        if fingerprint != model.aircraft.fingerprint:
            ours = model.aircraft.fingerprint[:12]
            raise TrimFileError(f"{path}: trimmed for aircraft data {fingerprint[:12]}, not for this model's {ours}")
        condition = _condition(path, data["condition"])
        x, u, _ = (_numbers(path, data, key, size) for key, size in (("x", N_X), ("u", N_U), ("xdot", N_X)))
        _field(path, data, "residual", _is_non_negative, "a finite number >= 0 (max |xdot_1..6|)")
        meta = {
            "iterations": _field(path, data, "iterations", _is_count, "an int >= 0"),
            "solve_time": float(_field(path, data, "solve_time", _is_non_negative, "a finite number >= 0 [s]")),
            "status": _field(path, data, "status", _is_text, "a non-empty string (the solver's status)"),
            "active_bounds": tuple(_field(path, data, "active_bounds", _is_texts, "a list of strings")),
        }
        xdot = _verify(path, condition, x, u, model)
        return cls(condition, x, u, xdot, trim_residual(xdot), aircraft_fingerprint=model.aircraft.fingerprint, **meta)

    def __str__(self) -> str:
        summary = (
            f"  residual {self.residual:.2e}, {self.iterations} iterations, {self.solve_time * 1e3:.2f} ms, "
            f"{self.status}"
        )
        lines = [f"{self.condition}", summary]
        for name, value in self.values().items():
            lines.append(f"  {name:6s} {value: .10g}")
        return "\n".join(lines)


def _field(path: str | Path, data: dict[str, Any], key: str, valid: Callable[[Any], bool], what: str) -> Any:
    """``data[key]`` if ``valid`` accepts it, else a `TrimFileError` naming the file, key, value and ``what``."""
    value = data[key]
    if not valid(value):
        raise TrimFileError(f"{path}: {key} = {brief(value)} must be {what}")
    return value


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _numbers(path: str | Path, data: dict[str, Any], key: str, size: int) -> np.ndarray:
    """``data[key]`` as an array if it is a list of ``size`` numbers (NaN and inf too: the model's check names
    them), else a `TrimFileError` naming the file, the key and the first value that is not a number."""
    values = _field(path, data, key, lambda v: isinstance(v, list) and len(v) == size, f"a list of {size} numbers")
    bad = next((i for i, v in enumerate(values) if not _is_number(v)), None)
    if bad is not None:
        raise TrimFileError(f"{path}: {key}[{bad}] = {brief(values[bad])} is not a number ({key} is {size} numbers)")
    return np.array(values, dtype=float)


def _is_non_negative(value: Any) -> bool:
    return _is_number(value) and math.isfinite(value) and value >= 0


def _is_count(value: Any) -> bool:
    return type(value) is int and value >= 0


def _is_text(value: Any) -> bool:
    return isinstance(value, str) and value != ""


def _is_texts(value: Any) -> bool:
    return isinstance(value, list) and all(isinstance(v, str) for v in value)


def _is_fingerprint(value: Any) -> bool:
    return isinstance(value, str) and len(value) == 64 and all(c in "0123456789abcdef" for c in value)


def _unknown_or_missing(noun: str, data: Mapping[str, Any], valid: Sequence[str], required: Sequence[str]) -> str:
    """What is wrong with the keys of ``data`` ("unknown key(s) 'a'; missing key(s) 'b'"), or '' if nothing."""
    unknown = [str(k) for k in data if k not in valid]
    missing = [k for k in required if k not in data]
    found = [(what, keys) for what, keys in (("unknown", unknown), ("missing", missing)) if keys]
    return "; ".join(f"{what} {noun}(s) {', '.join(map(repr, keys))}" for what, keys in found)


def _condition(path: str | Path, fields: Any) -> Condition:
    """The condition of a file's ``condition`` object: a known kind with the fields of its class, each valid."""
    if not isinstance(fields, dict):
        raise TrimFileError(f"{path}: condition = {brief(fields)} must be a JSON object of a kind and its fields")
    kind = fields.get("kind")
    if not isinstance(kind, str) or kind not in CONDITION_TYPES:
        raise TrimFileError(f"{path}: unknown condition kind {brief(kind)}; valid: {', '.join(CONDITION_TYPES)}")
    cls = CONDITION_TYPES[kind]
    init = [f for f in dataclasses.fields(cls) if f.init]
    given = {k: v for k, v in fields.items() if k != "kind"}
    required = [f.name for f in init if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    problem = _unknown_or_missing("field", given, [f.name for f in init], required)
    if problem:
        raise TrimFileError(f"{path}: condition {kind}: {problem}; its fields are {', '.join(f.name for f in init)}")
    try:
        return cls(**given)
    except (ValueError, TypeError) as exc:  # the condition's own checks (ParameterError, ParameterTypeError)
        raise TrimFileError(f"{path}: condition: {exc}") from exc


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

    ``x`` and ``u`` are sequences or arrays of 12 real numbers each (a shape (1, 12) is one point too);
    strings (numeric ones too), booleans, complex numbers and other objects are refused, and so is a
    mapping: a dict such as ``{'x': x, 'u': u}`` is not an (x, u) pair.

    Raises
    ------
    AircraftMismatchError
        ``point`` is a `TrimPoint` trimmed for other aircraft data than ``model``'s.
    ParameterTypeError
        ``model`` is not a `BeaverModel`; ``point`` is neither a `TrimPoint` nor a pair; ``x`` or ``u``
        holds something that is not a real number.
    ParameterError
        ``x`` or ``u`` is not 12 numbers.
    ModelInputError
        A state or input is non-finite or outside the model's domain.
    """
    if not isinstance(model, BeaverModel):
        shown = f"model = {brief(model)} must be a BeaverModel, got {type(model).__name__}"
        raise ParameterTypeError("model", model, shown)
    if isinstance(point, TrimPoint):
        if point.aircraft_fingerprint != model.aircraft.fingerprint:
            raise AircraftMismatchError(
                f"point was trimmed for aircraft data {point.aircraft_fingerprint[:12]}, but the model is of aircraft "
                f"data {model.aircraft.fingerprint[:12]}: pass model=BeaverModel(<the aircraft it was trimmed for>)"
            )
        x, u = point.x, point.u
    else:
        x, u = _pair(point)
    xs, us = model.check(x, u)
    return xs[0], us[0]


def _pair(point: Any) -> tuple[np.ndarray, np.ndarray]:
    """The (x, u) of a point given as a pair, each as 12 floats, or a typed error naming ``point``, ``x`` or ``u``."""
    pair = isinstance(point, Sequence) or (isinstance(point, np.ndarray) and point.ndim >= 1)
    if not pair or isinstance(point, (str, bytes)) or len(point) != 2:
        valid = f"a TrimPoint or an (x, u) pair of {N_X} states and {N_U} inputs"
        hint = " (a mapping is not unpacked: give (point['x'], point['u']))" if isinstance(point, Mapping) else ""
        message = f"point = {brief(point)} must be {valid}, got {type(point).__name__}{hint}"
        raise ParameterTypeError("point", point, message)
    return _real_vector("x", point[0], N_X), _real_vector("u", point[1], N_U)


def _real_vector(name: str, value: Any, size: int) -> np.ndarray:
    """``value`` as a float array of shape (``size``,) if it is ``size`` real numbers, else an error naming ``name``."""
    what = f"{size} real numbers ({'states' if name == 'x' else 'inputs'}, SI units and radians)"
    try:
        arr = None if isinstance(value, (str, bytes, Mapping)) else np.asarray(value)
    except (ValueError, TypeError):  # ragged nesting
        arr = None
    if arr is None or arr.ndim == 0:
        raise ParameterTypeError(name, value, f"{name} = {brief(value)} must be {what}, got {type(value).__name__}")
    if arr.dtype.kind not in "iufO":
        kind = {"b": "booleans", "c": "complex numbers", "U": "strings", "S": "bytes"}.get(arr.dtype.kind, "")
        raise ParameterTypeError(name, value, f"{name} = {brief(value)} must be {what}; it holds {kind or arr.dtype}")
    if arr.dtype.kind == "O" or not isinstance(value, np.ndarray):  # a bool among numbers would become 0 or 1
        bad = next((v for v in np.asarray(value, dtype=object).ravel() if not _is_real(v)), None)
        if bad is not None:
            found = f"{brief(bad)} ({type(bad).__name__})"
            raise ParameterTypeError(name, value, f"{name} = {brief(value)} must be {what}; it holds {found}")
    if arr.shape not in ((size,), (1, size)):
        shape = f"shape ({size},), got shape {arr.shape}"
        raise ParameterError(name, value, f"{name} = {brief(value)} must be {what} ({shape})")
    return np.asarray(arr, dtype=float).reshape(size)


def _is_real(value: Any) -> bool:
    """A real number: int, float or a numpy one, not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _checksum(payload: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()
