"""Export the model graph as dependency-free C99 (CasADi's CodeGenerator) and load it back.

`export` writes ``beaver.c``/``beaver.h`` with the functions ``f`` (x, u → ẋ), ``outputs``
(x, u → y), ``jac_f`` (x, u → A, B) and ``step`` (x, u, dt → one classic RK4 step of f), an
example ``main.c`` and a README. Their C symbols carry a prefix (``beaver_f``, ``beaver_step``,
... by default) so that the code links next to other generated code. The generated code
allocates nothing: the caller passes work arrays whose sizes the README (and ``beaver_sizes.h``)
give. `compiled_model` builds the same functions into a shared library, once per aircraft data
and CasADi version in the user's cache folder, and loads them with ``casadi.external`` for
faster evaluation from Python.

The example ``main.c`` starts from an operating point. Without one, `export` uses the point
bundled with the package, `EXAMPLE_POINT_FILE` (``beaver_cas/data/example_point.json``). It
is a saved `TrimPoint` (the trim file format of `beaver_cas.trimpoint`): the trim of
`EXAMPLE_CONDITION` (wings level at 45 m/s TAS and 609.6 m, 2000 ft; flaps 0, 1800 RPM) for
the bundled Beaver. It holds x and u, the condition, the aircraft data fingerprint and the
residual. Nothing is trimmed at export time. The point is checked against the model every time
it is loaded (`example_point`): the aircraft fingerprint must match, max |ẋ₁…₆| must be at
most 1e-10, and x and u must be the flight state of the condition. A model of other aircraft
data needs its own point, e.g. ``point=beaver_cas.trim(EXAMPLE_CONDITION, model)``. The file was
written by ``beaver_cas.trim(EXAMPLE_CONDITION).save(path)`` (Newton, max |ẋ₁…₆| = 2e-16); when
the bundled aircraft data change, it is written again the same way.
"""

from __future__ import annotations

import dataclasses
import os
import re
from collections.abc import Iterable, Sequence
from importlib import resources
from pathlib import Path

import casadi as ca
import numpy as np

from ._build import CodegenError, build_library, cache_dir, compile_library, load_external
from ._rk4 import rk4_step
from .aircraft import Aircraft
from .conditions import WingsLevel
from .errors import AircraftMismatchError, ParameterError, ParameterTypeError, TrimFileError
from .model import BeaverModel, resolve_model
from .trimpoint import TrimPoint, operating_point
from .variables import N_U, N_X, U, X

__all__ = [
    "EXAMPLE_CONDITION",
    "EXAMPLE_POINT_FILE",
    "FUNCTIONS",
    "CodegenError",
    "CompiledModel",
    "build_library",
    "cache_dir",
    "compile_library",
    "compiled_model",
    "example_point",
    "export",
]

FUNCTIONS = ("f", "outputs", "jac_f", "step")
"""The functions `export` can write."""
EXAMPLE_CONDITION = WingsLevel(V=45.0, H=609.6)
"""The flight condition the example ``main.c`` starts from when `export` is given no ``point``."""
EXAMPLE_POINT_FILE = "data/example_point.json"
"""Where the bundled trim of `EXAMPLE_CONDITION` lies, relative to the ``beaver_cas`` package (a trim file)."""
DEFAULT_PREFIX = "beaver_"
"""Prefix of the generated C symbols (``beaver_f``, ...)."""
_C_PREFIX = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def _functions(model: BeaverModel, prefix: str) -> dict[str, ca.Function]:
    x, u, dt = ca.SX.sym("x", N_X), ca.SX.sym("u", N_U), ca.SX.sym("dt")
    xdot = model.f(x, u)
    x_next = rk4_step(lambda z, _s: model.f(z, u), x, dt)
    return {
        "f": ca.Function(prefix + "f", [x, u], [xdot], ["x", "u"], ["xdot"]),
        "outputs": ca.Function(prefix + "outputs", [x, u], [model.outputs(x, u)], ["x", "u"], ["y"]),
        "jac_f": ca.Function(
            prefix + "jac_f",
            [x, u],
            [ca.densify(ca.jacobian(xdot, x)), ca.densify(ca.jacobian(xdot, u))],
            ["x", "u"],
            ["A", "B"],
        ),
        "step": ca.Function(prefix + "step", [x, u, dt], [x_next], ["x", "u", "dt"], ["x_next"]),
    }


def _select(functions: str | Sequence[str] | None) -> list[str]:
    if functions is None:
        names = list(FUNCTIONS)
    elif isinstance(functions, str):
        names = [functions]
    else:
        try:
            names = list(functions)
        except TypeError as exc:
            raise ParameterTypeError(
                "functions",
                functions,
                f"functions = {functions!r} must be a function name or a sequence of them ({', '.join(FUNCTIONS)})",
            ) from exc
    for name in names:
        if name not in FUNCTIONS:
            raise ParameterError(
                "functions", name, f"functions: unknown function {name!r}; valid: {', '.join(FUNCTIONS)}"
            )
    if not names:
        raise ParameterError("functions", functions, "functions must name at least one function")
    if len(set(names)) != len(names):
        raise ParameterError("functions", names, f"functions = {names!r} names a function more than once")
    return names


def _check_prefix(prefix: str) -> str:
    if not isinstance(prefix, str):
        raise ParameterTypeError("prefix", prefix, f"prefix = {prefix!r} must be a str, got {type(prefix).__name__}")
    if prefix and not _C_PREFIX.fullmatch(prefix):
        raise ParameterError(
            "prefix",
            prefix,
            f"prefix = {prefix!r} is not the start of a C identifier: use ASCII "
            "letters, digits and '_', not starting with a digit (or '' for none)",
        )
    return prefix


def _sizes(fn: ca.Function) -> dict[str, int]:
    return {"arg": fn.sz_arg(), "res": fn.sz_res(), "iw": fn.sz_iw(), "w": fn.sz_w()}


def _c_array(values: Iterable[float]) -> str:
    return ", ".join(repr(float(v)) for v in values)


def example_point(model: BeaverModel | None = None) -> TrimPoint:
    """The bundled trim of `EXAMPLE_CONDITION` (`EXAMPLE_POINT_FILE`), verified by ``model``.

    Loaded once per model with `TrimPoint.load`, which re-evaluates it: the aircraft fingerprint
    matches, max |ẋ₁…₆| ≤ 1e-10 and (x, u) is the flight state of the stored condition.

    Raises
    ------
    AircraftMismatchError
        ``model`` is of other aircraft data than the bundled Beaver: trim `EXAMPLE_CONDITION` with it.
    TrimFileError
        The bundled file is damaged or does not trim `EXAMPLE_CONDITION`; the message names the file.
    """
    model = resolve_model(model)
    return model.cached(("codegen", "example_point"), lambda: _load_example_point(model))


def _load_example_point(model: BeaverModel) -> TrimPoint:
    with resources.as_file(resources.files("beaver_cas").joinpath(EXAMPLE_POINT_FILE)) as path:
        return _verified_example(path, model)


def _verified_example(path: Path, model: BeaverModel) -> TrimPoint:
    """The trim file ``path`` as the example point: `TrimPoint.load`'s checks, and it trims `EXAMPLE_CONDITION`."""
    try:
        point = TrimPoint.load(path, model)
    except TrimFileError as exc:
        if model.aircraft.fingerprint != Aircraft.beaver().fingerprint:
            raise AircraftMismatchError(
                f"the example point {path} is the trim of {EXAMPLE_CONDITION} for the bundled Beaver, not for "
                f"this model's aircraft data {model.aircraft.fingerprint[:12]}: pass "
                "point=beaver_cas.trim(beaver_cas.codegen.EXAMPLE_CONDITION, model)"
            ) from exc
        raise
    if point.condition != EXAMPLE_CONDITION:
        found = f"the example point is the trim of {point.condition}, not of {EXAMPLE_CONDITION}"
        raise TrimFileError(f"{path}: {found}")
    return point


def _example(
    model: BeaverModel, point: TrimPoint | tuple[np.ndarray, np.ndarray] | None
) -> tuple[np.ndarray, np.ndarray, str]:
    """The example's start x, u and its description."""
    if point is None:
        bundled = example_point(model)
        return bundled.x, bundled.u, f"the trim {bundled.condition} (bundled: beaver_cas/{EXAMPLE_POINT_FILE})"
    x0, u0 = operating_point(point, model)
    return x0, u0, f"the trim {point.condition}" if isinstance(point, TrimPoint) else "the given state and input"


def export(
    directory: str | Path,
    model: BeaverModel | None = None,
    functions: str | Sequence[str] | None = None,
    *,
    prefix: str = DEFAULT_PREFIX,
    point: TrimPoint | tuple[np.ndarray, np.ndarray] | None = None,
) -> dict[str, Path]:
    """Write the C sources, header, example and README into ``directory``.

    Parameters
    ----------
    directory : folder to write (created if needed).
    model : the model to export; the bundled Beaver by default.
    functions : a name or names from `FUNCTIONS`; all by default (``main.c`` needs ``step``).
    prefix : start of every generated C symbol and size macro (``beaver_step``, ``BEAVER_STEP_SZ_W``),
        CasADi's helper symbols included; letters, digits and ``_``, or ``''`` for the bare names.
    point : TrimPoint or (x, u), optional
        The state and input the example ``main.c`` starts from (SI units, radians; only with
        ``step``). By default the bundled trim of `EXAMPLE_CONDITION` (`example_point`); a model of
        other aircraft data needs its own, e.g. ``beaver_cas.trim(EXAMPLE_CONDITION, model)``.

    Returns
    -------
    dict
        Paths of the written files by role: ``source``, ``header``, ``sizes``, ``readme`` and,
        with ``step``, ``example``.
    """
    model = resolve_model(model)
    names = _select(functions)
    prefix = _check_prefix(prefix)
    if point is not None and "step" not in names:
        message = f"point is the start of the example main.c, which needs 'step'; functions = {names!r}"
        raise ParameterError("point", point, message)
    example = _example(model, point) if "step" in names else None
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    fns = _functions(model, prefix)
    options: dict[str, bool | str] = {"with_header": True}
    if prefix.rstrip("_"):
        options["prefix"] = prefix.rstrip("_")  # CasADi's own helper symbols: <prefix>_casadi_version, ...
    cg = ca.CodeGenerator("beaver.c", options)
    for name in names:
        cg.add(fns[name])
    cg.generate(str(out) + os.sep)
    sizes = {name: _sizes(fns[name]) for name in names}
    lines = ["/* Work-array sizes of the exported functions (generated by beaver_cas). */", "#pragma once"]
    for name, sz in sizes.items():
        for key, value in sz.items():
            lines.append(f"#define {(prefix + name).upper()}_SZ_{key.upper()} {max(value, 1)}")
    (out / "beaver_sizes.h").write_text("\n".join(lines) + "\n")
    paths = {"source": out / "beaver.c", "header": out / "beaver.h", "sizes": out / "beaver_sizes.h"}
    start = None
    if example is not None:
        x0, u0, start = example
        (out / "main.c").write_text(
            _MAIN.format(
                start=start,
                nx=N_X,
                nu=N_U,
                x0=_c_array(x0),
                u0=_c_array(u0),
                step=prefix + "step",
                STEP=(prefix + "step").upper(),
            )
        )
        paths["example"] = out / "main.c"
    (out / "README.md").write_text(_readme(model, names, sizes, prefix, start))
    paths["readme"] = out / "README.md"
    return paths


_XU = f"x[{N_X}], u[{N_U}]"
_SIGNATURES = {
    "f": (_XU, f"xdot[{N_X}]", f"state derivative; x = [{' '.join(X.names)}], u = [{' '.join(U.names)}]"),
    "outputs": (_XU, "y[{ny}]", "every model output, in the order of beaver_cas.OUTPUTS"),
    "jac_f": (_XU, f"A[{N_X}x{N_X}], B[{N_X}x{N_U}]", "exact Jacobians of f, column-major (CasADi)"),
    "step": (f"{_XU}, dt[1]", f"x_next[{N_X}]", "one classic RK4 step of f over dt [s], u held"),
}
"""Arguments, results and meaning of each function, for the README (``{ny}``: the number of outputs)."""


def _readme(
    model: BeaverModel, names: list[str], sizes: dict[str, dict[str, int]], prefix: str, start: str | None
) -> str:
    rows = []
    for name in names:
        args, res, what = _SIGNATURES[name]
        sz = sizes[name]
        rows.append(
            f"| `{prefix}{name}` | {args} | {res.format(ny=len(model.output_names))} | {what} | "
            f"{sz['arg']} / {sz['res']} / {sz['iw']} / {sz['w']} |"
        )
    units = ", ".join(f"{s.name} [{s.unit}]" for s in (*model.states, *model.inputs))
    casadi_version = ca.__version__  # type: ignore[attr-defined]  # the casadi stub lacks the module's __version__
    example = (
        ""
        if start is None
        else f"""Build and run the example (it steps the model for 5 s from {start}):

    gcc -O2 *.c -lm -o beaver && ./beaver

"""
    )
    return f"""# DHC-2 Beaver model, C99 generated by beaver_cas

Generated from the beaver_cas model graph (aircraft data fingerprint `{model.aircraft.fingerprint[:12]}`,
CasADi {casadi_version}). No dependencies, no dynamic allocation.

{example}Shared library for `casadi.external('{prefix}{names[0]}', './libbeaver.so')`:

    gcc -O2 -shared -fPIC beaver.c -o libbeaver.so -lm

Every function has CasADi's calling convention
`int name(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem)`,
returning 0 on success. The caller provides `arg`, `res`, `iw` and `w` arrays of at least the sizes
below (also in `beaver_sizes.h` as `{prefix.upper()}NAME_SZ_ARG` etc.).

| function | inputs | outputs | meaning | sz_arg / sz_res / sz_iw / sz_w |
|---|---|---|---|---|
{chr(10).join(rows)}

Units (SI, radians; n in RPM, pz in inches of mercury): {units}.
Output names and units: see `beaver-cas model --json`.
"""


_MAIN = """/* Example: step the exported Beaver model from a trimmed state (generated by beaver_cas).
 * Start: {start}. Classic RK4, dt = 0.01 s, inputs held; prints the state every second.
 * Build: gcc -O2 *.c -lm -o beaver && ./beaver
 */
#include <stdio.h>
#include "beaver.h"
#include "beaver_sizes.h"

static const casadi_real x0[{nx}] = {{{x0}}};
static const casadi_real u0[{nu}] = {{{u0}}};

int main(void) {{
    casadi_real x[{nx}], x_next[{nx}], dt = 0.01;
    const casadi_real* arg[{STEP}_SZ_ARG];
    casadi_real* res[{STEP}_SZ_RES];
    casadi_int iw[{STEP}_SZ_IW];
    casadi_real w[{STEP}_SZ_W];
    int i, k;
    for (i = 0; i < {nx}; ++i) x[i] = x0[i];
    for (k = 0; k <= 500; ++k) {{
        if (k % 100 == 0) {{
            printf("t=%.2f", k * dt);
            for (i = 0; i < {nx}; ++i) printf(" %.17g", x[i]);
            printf("\\n");
        }}
        arg[0] = x; arg[1] = u0; arg[2] = &dt;
        res[0] = x_next;
        if ({step}(arg, res, iw, w, 0) != 0) return 1;
        for (i = 0; i < {nx}; ++i) x[i] = x_next[i];
    }}
    return 0;
}}
"""


@dataclasses.dataclass(frozen=True)
class CompiledModel:
    """The exported functions, compiled and loaded with ``casadi.external``.

    Attributes ``f``, ``outputs``, ``jac_f``, ``step`` have the signatures of `export`'s functions
    (C symbols ``beaver_f``, ...); ``library`` is the shared library they come from.
    """

    f: ca.Function
    outputs: ca.Function
    jac_f: ca.Function
    step: ca.Function
    library: Path


def compiled_model(model: BeaverModel | None = None) -> CompiledModel:
    """Build (once per model graph and CasADi version, cached on disk) and load the compiled model.

    A cached library that is damaged (truncated, overwritten) or fails to load is rebuilt.

    Parameters
    ----------
    model : BeaverModel, optional
        The model compiled; the bundled Beaver by default.
    """
    model = resolve_model(model)

    def build() -> CompiledModel:
        fns = _functions(model, DEFAULT_PREFIX)
        symbols = [DEFAULT_PREFIX + name for name in FUNCTIONS]
        loaded, library = load_external(symbols, [fns[name] for name in FUNCTIONS], "beaver")
        f, outputs, jac_f, step = (loaded[symbol] for symbol in symbols)
        return CompiledModel(f, outputs, jac_f, step, library)

    return model.cached("compiled_model", build)
