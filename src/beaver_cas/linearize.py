"""Exact linearisation (FDC's ACLIN) into named python-control state-space models.

A, B, C and D are CasADi's exact Jacobians of the model graph (`BeaverModel.f_fixed` and
`BeaverModel.outputs_fixed`), built once per model and evaluated in one call; there is no
finite-difference step and none of its artefacts. Any model output can be an output of the
linear model, and a subset of the states is the truncation FDC uses (the neglected states are
held at their operating values; it is not a residualisation).
"""

from __future__ import annotations

import io
import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import casadi as ca
import control
import numpy as np

from ._build import write_atomically
from ._checks import names_in
from ._fastcall import FastFunction
from ._files import read_npz, read_regular_file
from .blocks import as_controllers
from .closedloop import linear_loop
from .environment import Environment
from .errors import LinearModelFileError, ParameterError, ParameterTypeError
from .model import BeaverModel, resolve_model, xfix_vector
from .nav import Navaid, nav_function, navaids
from .trimpoint import TrimPoint, operating_point
from .variables import N_U, N_X
from .wind import Wind

SUBSYSTEMS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "symmetric": (("V", "alpha", "q", "theta"), ("de", "df", "n", "pz")),
    "symmetric+H": (("V", "alpha", "q", "theta", "H"), ("de", "df", "n", "pz")),
    "asymmetric": (("beta", "p", "r", "phi"), ("da", "dr")),
    "asymmetric+psi": (("beta", "p", "r", "phi", "psi"), ("da", "dr")),
}
"""Named subsystems: their states and their default inputs (FDC / thesis decoupling)."""

FDC_OUTPUTS: tuple[str, ...] = (
    "V",
    "alpha",
    "beta",
    "p",
    "q",
    "r",
    "psi",
    "theta",
    "phi",
    "xe",
    "ye",
    "H",
    "Hdot",
    "pb2V",
    "qcV",
    "rb2V",
)
"""FDC's 16 outports: the states, Ḣ, pb/2V, qc̄/V and rb/2V (``outputs='fdc'``)."""


class _Jacobians:
    """Exact Jacobian Functions of one model, built once."""

    def __init__(self, model: BeaverModel) -> None:
        x, u, xfix = ca.SX.sym("x", N_X), ca.SX.sym("u", N_U), ca.SX.sym("xfix", N_X)
        xdot = model.f_fixed(x, u, xfix)
        y = model.outputs_fixed(x, u, xfix)
        self.all = ca.Function(
            "linearization",
            [x, u, xfix],
            [ca.jacobian(xdot, x), ca.jacobian(xdot, u), ca.jacobian(y, x), ca.jacobian(y, u)],
            ["x", "u", "xfix"],
            ["A", "B", "C", "D"],
        )
        self.AB = ca.Function(
            "jac_f",
            [x, u, xfix],
            [ca.densify(ca.jacobian(xdot, x)), ca.densify(ca.jacobian(xdot, u))],
            ["x", "u", "xfix"],
            ["A", "B"],
        )
        self.AB_fast = FastFunction(self.AB)


def _jacobians(model: BeaverModel) -> _Jacobians:
    return model.cached("jacobians", lambda: _Jacobians(model))


def jacobians(
    point: TrimPoint | tuple[np.ndarray, np.ndarray], model: BeaverModel | None = None, xfix: Any = None
) -> tuple[np.ndarray, np.ndarray]:
    """Full exact A (12×12) and B (12×12) at an operating point, as numpy arrays.

    The fast path for loops (≈30 µs): no `control.StateSpace` is built. Safe to call from
    several threads at once.

    Parameters
    ----------
    point : TrimPoint or (x, u)
        Operating point (x, u of shape (12,); SI units, radians, n [RPM], p_z ["Hg]).
    model : BeaverModel, optional
        The bundled Beaver by default.
    xfix : FIXSTATE spec, optional
        States to hold (rows of A and B become zero), as in `xfix_vector`.
    """
    model = resolve_model(model)
    x, u = operating_point(point, model)
    A, B = _jacobians(model).AB_fast(x, u, xfix_vector(xfix))
    return A, B


def _resolve(
    states: Any, inputs: Any, outputs: Any, model: BeaverModel, nav_names: tuple[str, ...] = ()
) -> tuple[list[str], list[str], list[str]]:
    if isinstance(states, str) and states in SUBSYSTEMS:
        state_list, default_inputs = (list(v) for v in SUBSYSTEMS[states])
    else:
        state_list = list(model.state_names) if states is None else names_in(states, model.state_names, "states")
        default_inputs = list(model.input_names)
    input_list = default_inputs if inputs is None else names_in(inputs, model.input_names, "inputs")
    if outputs is None:
        output_list = list(state_list)
    elif isinstance(outputs, str) and outputs == "fdc":
        output_list = list(FDC_OUTPUTS)
    else:
        output_list = names_in(outputs, model.state_names + model.output_names + nav_names, "outputs")
    for kind, names in (("states", state_list), ("inputs", input_list), ("outputs", output_list)):
        if len(set(names)) != len(names) or not names:
            raise ParameterError(kind, names, f"{kind} = {names!r} must be non-empty and without repeats")
    return state_list, input_list, output_list


def linearize(
    point: TrimPoint | tuple[np.ndarray, np.ndarray],
    states: str | Sequence[str] | None = None,
    inputs: Sequence[str] | None = None,
    outputs: str | Sequence[str] | None = None,
    model: BeaverModel | None = None,
    xfix: str | Iterable[str] | np.ndarray | None = None,
    nav: Navaid | Sequence[Navaid] | None = None,
    *,
    controllers: Sequence[Any] | None = None,
    wind: Wind | Sequence[Wind] | None = None,
    limits: bool = True,
) -> control.StateSpace:
    """Linearise the model, or a closed loop around it, at an operating point into a named `control.StateSpace`.

    Parameters
    ----------
    point : TrimPoint or (x, u)
        Operating point (x, u of shape (12,); SI units, radians, n [RPM], p_z ["Hg]).
    states : subsystem name or state names, optional
        All 12 states by default. A name of `SUBSYSTEMS` (``'symmetric'`` = [V α q θ],
        ``'symmetric+H'``, ``'asymmetric'`` = [β p r φ], ``'asymmetric+psi'``) also picks that
        subsystem's inputs. A subset is FDC's truncation: the other states are held at their
        operating values, their coupling is dropped; the more states neglected, the larger the
        error.
    inputs : input names, optional
        All 12 inputs by default (or the subsystem's).
    outputs : ``'fdc'`` or names, optional
        Any state or model output (e.g. ``'Hdot'``, ``'qdyn'``, ``'nz'``); the states by default;
        ``'fdc'`` gives FDC's 16 outports (`FDC_OUTPUTS`).
    model : BeaverModel, optional
        The bundled Beaver by default.
    xfix : FIXSTATE spec, optional
        States to hold (rows of A and B become zero), as in `xfix_vector`.
    nav : ILS, VOR or a sequence of them, optional
        Navaids whose signals (e.g. ``'eps_gs'``, ``'Gamma_loc'``, ``'Gamma_vor'``) may then be
        outputs.
    controllers : sequence of Controller or python-control systems, optional
        Close the loop as `beaver_cas.simulate.simulate` does and linearise it: the states are
        the aircraft's (``states``) and the blocks' (``<block>_<state>``), transport delays enter
        as Padé approximations, quantisers, rate limits and noise as pass-throughs; the inputs are
        the references nothing drives (e.g. ``theta_ref``) unless ``inputs`` names them or model
        inputs; the outputs may also be block labels.
    wind : Wind or list of Wind, optional
        Deterministic wind through the same environment path as `simulate` (its dependence on
        attitude and altitude, and the wind force of a shear, enter A).
    limits : bool
        With ``controllers``: the aircraft's limits (inactive at a trim inside them).

    Returns
    -------
    control.StateSpace
        With ``state_labels``, ``input_labels`` and ``output_labels`` set to the names; units
        as in `BeaverModel.signal`.
    """
    model = resolve_model(model)
    x, u = operating_point(point, model)
    if controllers is not None or wind is not None:
        if isinstance(states, str) and states in SUBSYSTEMS:
            states = SUBSYSTEMS[states][0]
        return linear_loop(
            model,
            x,
            u,
            as_controllers(controllers),
            xfix=xfix_vector(xfix),
            navs=navaids(nav),
            states=states,
            inputs=inputs,
            outputs=outputs,
            env=Environment.of(wind, None),
            limits=limits,
        )
    nav_fn, nav_names = nav_function(navaids(nav))
    state_list, input_list, output_list = _resolve(states, inputs, outputs, model, nav_names)
    A, B, C_out, D_out = (np.asarray(m) for m in _jacobians(model).all(x, u, xfix_vector(xfix)))
    C_nav = np.asarray(nav_fn(x)[1]).reshape(len(nav_names), N_X)
    si = [model.state_names.index(n) for n in state_list]
    ii = [model.input_names.index(n) for n in input_list]
    eye = np.eye(N_X)
    C_rows, D_rows = [], []
    for name in output_list:
        if name in model.state_names:
            C_rows.append(eye[model.state_names.index(name)])
            D_rows.append(np.zeros(N_U))
        elif name in nav_names:
            C_rows.append(C_nav[nav_names.index(name)])
            D_rows.append(np.zeros(N_U))
        else:
            k = model.output_names.index(name)
            C_rows.append(C_out[k])
            D_rows.append(D_out[k])
    C, D = np.array(C_rows), np.array(D_rows)
    return control.ss(
        A[np.ix_(si, si)],
        B[np.ix_(si, ii)],
        C[:, si],
        D[:, ii],
        states=state_list,
        inputs=input_list,
        outputs=output_list,
        name="beaver",
    )


_SCHEMA = "beaver_cas.linear"
_SCHEMA_VERSION = 1
MAX_FILE_BYTES = 64 << 20
"""Largest linear model file read by `load_linear` [bytes] (64 MiB: A of about 2900 states)."""
MAX_ARRAY_BYTES = 64 << 20
"""Largest total size of the arrays of a linear model file [bytes], as its archive and its arrays' headers
declare it; checked before any array is inflated."""
_ARRAYS = ("A", "B", "C", "D", "meta", "x", "u")
"""The arrays a linear model file may hold (x and u, the operating point, are optional)."""


def save_linear(sys: control.StateSpace, path: str | Path, point: TrimPoint | None = None) -> None:
    """Save a linear model (and optionally its operating point) to ``.npz``, like FDC's ``.lin``.

    The file is written atomically: readers see the old file or the new one, a failed save
    leaves neither a part nor a temporary file. A symlink is written through to its target; an
    existing file keeps its permissions.

    Raises
    ------
    ParameterTypeError
        ``sys`` is not a `control.StateSpace`, ``point`` not a `TrimPoint` or ``path`` not a str or
        ``os.PathLike``.
    ParameterError
        A matrix of ``sys`` holds NaN or inf, or ``path`` is empty.
    OSError
        The folder is missing or not writable; the message names ``path``.
    """
    if not isinstance(sys, control.StateSpace):
        raise ParameterTypeError("sys", sys, f"sys must be a control.StateSpace, got {type(sys).__name__}")
    if point is not None and not isinstance(point, TrimPoint):
        raise ParameterTypeError("point", point, f"point must be a TrimPoint or None, got {type(point).__name__}")
    matrices = {k: np.asarray(getattr(sys, k), dtype=float) for k in "ABCD"}
    for k, m in matrices.items():
        if not np.all(np.isfinite(m)):
            raise ParameterError("sys", sys, f"sys.{k} holds NaN or inf; only finite linear models can be saved")
    meta: dict[str, Any] = {
        "schema": _SCHEMA,
        "schema_version": _SCHEMA_VERSION,
        "states": list(sys.state_labels),
        "inputs": list(sys.input_labels),
        "outputs": list(sys.output_labels),
    }
    arrays: dict[str, np.ndarray] = {}
    if point is not None:
        meta["trim"] = point.to_dict()
        arrays.update(x=point.x, u=point.u)
    buffer = io.BytesIO()
    np.savez(buffer, allow_pickle=False, **matrices, meta=np.array(json.dumps(meta)), **arrays)
    write_atomically(path, buffer.getvalue(), "linear model file")


def _read_npz(path: str | Path) -> dict[str, np.ndarray]:
    """Every array of a linear model file, read within the limits (no pickles); else `LinearModelFileError`."""
    data = read_regular_file(path, "a linear model file", MAX_FILE_BYTES, LinearModelFileError)
    where = f"{path}: not a beaver_cas linear model file (an .npz of save_linear)"
    expected = "A, B, C, D, meta (and x, u)"
    return read_npz(data, _ARRAYS, expected, MAX_ARRAY_BYTES, where, LinearModelFileError)


def _labels(meta: dict[str, Any], key: str, path: str | Path) -> list[str]:
    names = meta.get(key)
    valid = isinstance(names, list) and all(isinstance(n, str) for n in names) and len(set(names)) == len(names)
    if not valid or not names:
        raise LinearModelFileError(f"{path}: meta[{key!r}] = {names!r} must be a non-empty list of distinct names")
    return names


def load_linear(path: str | Path) -> tuple[control.StateSpace, dict[str, Any]]:
    """Load a model saved by `save_linear`: the system and its metadata (``meta['trim']``, if saved).

    Only a regular file of at most `MAX_FILE_BYTES` is read (a FIFO or a device such as
    ``/dev/zero`` is refused before it is opened), and only if its arrays declare at most
    `MAX_ARRAY_BYTES` in all, checked before any array is inflated.

    Raises
    ------
    LinearModelFileError
        (a ``ValueError``) The file is missing, not a regular file, too large, unreadable,
        truncated or corrupted, not an ``.npz`` of this schema (another archive, a text file,
        pickled objects, an array of another name), declares arrays beyond the limit, or is
        inconsistent: arrays missing, matrices not finite real numbers or of shapes that do not
        fit the numbers of state, input and output names, metadata that is not a JSON object.
    ParameterTypeError
        ``path`` is not a str or path.
    """
    arrays = _read_npz(path)
    missing = {"A", "B", "C", "D", "meta"} - set(arrays)
    if missing:
        raise LinearModelFileError(
            f"{path}: not a beaver_cas linear model: arrays {sorted(arrays)}, expected A, B, C, D, meta (and x, u)"
        )
    raw = arrays["meta"]
    if raw.dtype.kind != "U" or raw.ndim != 0:
        got = f"a {raw.dtype} array of shape {raw.shape}"
        raise LinearModelFileError(f"{path}: meta must be one JSON string, got {got}")
    try:
        meta = json.loads(str(raw))
    except json.JSONDecodeError as exc:
        raise LinearModelFileError(f"{path}: meta is not valid JSON: {exc}") from exc
    except RecursionError as exc:
        raise LinearModelFileError(f"{path}: meta is nested too deeply to parse") from exc
    if not isinstance(meta, dict):
        raise LinearModelFileError(f"{path}: meta must be a JSON object, got {type(meta).__name__}")
    if meta.get("schema") != _SCHEMA or meta.get("schema_version") != _SCHEMA_VERSION:
        found = f"schema {meta.get('schema')!r}, version {meta.get('schema_version')!r}"
        expected = f"expected {_SCHEMA!r}, {_SCHEMA_VERSION}"
        raise LinearModelFileError(f"{path}: not a beaver_cas linear model ({found}; {expected})")
    states, inputs, outputs = (_labels(meta, key, path) for key in ("states", "inputs", "outputs"))
    if "trim" in meta and not isinstance(meta["trim"], dict):
        raise LinearModelFileError(f"{path}: meta['trim'] must be a JSON object, got {type(meta['trim']).__name__}")
    n, m, p = len(states), len(inputs), len(outputs)
    shapes: dict[str, tuple[int, ...]] = {"A": (n, n), "B": (n, m), "C": (p, n), "D": (p, m)}
    if ("x" in arrays) != ("u" in arrays):
        only = "x" if "x" in arrays else "u"
        raise LinearModelFileError(f"{path}: the operating point needs both x and u, found only {only}")
    shapes.update({k: (n,) for k, n in (("x", N_X), ("u", N_U)) if k in arrays})
    for key, shape in shapes.items():
        a = arrays[key]
        if a.dtype.kind != "f":
            raise LinearModelFileError(f"{path}: {key} must hold real floating-point numbers, got dtype {a.dtype}")
        if a.shape != shape:
            raise LinearModelFileError(
                f"{path}: {key} has shape {a.shape}; {n} states, {m} inputs and {p} outputs need {shape}"
            )
        if not np.all(np.isfinite(a)):
            raise LinearModelFileError(f"{path}: {key} holds NaN or inf")
    A, B, C, D = (arrays[k].astype(float) for k in "ABCD")
    sys = control.ss(A, B, C, D, states=states, inputs=inputs, outputs=outputs, name="beaver")
    return sys, meta
