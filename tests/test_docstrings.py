"""Docstrings and keyword arguments of the public API, in the style of python-control's
tests/docstrings_test.py and tests/kwargs_test.py (no simulation: the checks read signatures and text).

The API is every function and class of ``beaver_cas.__all__`` (the modules and constants of ``__all__``
left out) with the public methods and properties a class defines or inherits from the package's own
classes; a class's constructor is checked when the class (or a package base) defines it.

The rule, which the code base meets today but for the exceptions listed below with their reason:

- every function, class, method and property has a docstring (a property may instead be an entry of
  its class's ``Attributes`` section);
- every parameter is documented: an entry of a numpydoc ``Parameters``, ``Other Parameters`` or
  ``Attributes`` section (``name : type``, ``a, b : type``, or a line of names), or named in the
  docstring as code (in single or double backquotes, also as ``name=value``) or as a one-line
  ``name : text`` entry. A bare word is not enough, since short names (``t``, ``v``, ``x``, ``H``) are
  words and symbols too. A
  constructor parameter may be documented by the class or a package base class, a method parameter by
  the same method of a package base class;
- ``*args`` and ``**kwargs`` are named with their stars (``**targets``), where it is said what they are
  and where they go;
- every function taking ``**kwargs`` is listed in `KWARG_TESTS` with the test that passes it an unknown
  keyword and expects a refusal (python-control's ``kwarg_unittest`` table);
- no default value is mutable (python-control's ``test_mutable_defaults``).

An exception that is no longer needed fails too, so the lists shrink as the docstrings are fixed.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import re
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

import beaver_cas as bc

SECTIONS = ("Parameters", "Other Parameters", "Attributes")
"""The numpydoc sections whose entries document a parameter."""

TESTS = Path(__file__).parent

MISSING_DOCSTRINGS: dict[str, str] = {}
"""Public objects without a docstring (qualified name: reason). None today."""

UNDOCUMENTED: dict[str, tuple[tuple[str, ...], str]] = {
    # -- functions -------------------------------------------------------------------------------------
    "best_climb": (("model",), "the Parameters section stops at V_range"),
    "compiled_model": (("model",), "the docstring says what is built and cached, not from which model"),
    "ils_approach": (("turbulence", "seed", "ils"), "the prose quotes ils_noise, point, t_final and model only"),
    "ils_noise": (("t_final", "seed", "filters"), "'seeded' and 'the filters' in prose; only sample_time is quoted"),
    "ils_noise_filters": (
        ("kind", "loc_sigma", "loc_L", "gs_sigma", "gs_L"),
        "the kinds are quoted ('agard', 'nasa') and σ, L written as symbols, not as the parameters",
    ),
    "jacobians": (("point", "model", "xfix"), "the docstring describes the result and its speed only"),
    "min_power_speed": (("model",), "the Parameters section stops at V_range"),
    "trim_sweep": (("model",), "the prose quotes chunk, client, progress and worker_timeout, not model"),
    "vor_intercept": (
        ("vor", "turbulence", "seed", "point", "t_final", "model"),
        "only the default start and intercept_heading_deg are described",
    ),
    # -- constructors ----------------------------------------------------------------------------------
    "BatchResult": (("data", "present", "groups"), "Attributes lists t, runs and units; the other fields are not"),
    "ConstantWind": (("down",), "speed and from_deg are quoted, the vertical component is not"),
    "ModelInputError": (("valid",), "Attributes lists signal and value, not the valid range"),
    "ParameterError": (("message",), "Attributes lists parameter and value, not the message"),
    "ParameterTypeError": (("message",), "Attributes lists parameter and value, not the message"),
    "Signals": (("infos",), "the docstring describes the tuple, not its constructor argument"),
    # -- methods ---------------------------------------------------------------------------------------
    "Aircraft.from_dict": (("data",), "'a `to_dict` form' in prose"),
    "BatchResult.load": (("path",), "'a file written by `to_parquet`' in prose"),
    "BatchResult.quantiles": (("q", "signals"), "'quantiles' and 'all kept signals by default' in prose"),
    "BeaverModel.cached": (("build",), "``build()`` is quoted as a call, not as the parameter"),
    "BeaverModel.evaluate": (("u",), "x and xfix are quoted, u only in '(x, u of shape (12,))'"),
    "BeaverModel.signal": (("name",), "'by name' in prose"),
    "Condition.motion": (("v",), "the trim's symbols are described, not named"),
    "ConstantWind.from_components": (("north", "east", "down"), "'velocity (north, east, down)' in prose"),
    "Controller.from_lti": (("sys", "name"), "'a python-control system' in prose; the block's name is not mentioned"),
    "Dryden.mil_low_altitude": (("sample_time",), "h and W20 are quoted, sample_time is not mentioned"),
    "Dryden.noise": (("seed",), "n is quoted, the seed is not mentioned"),
    "Environment.model_inputs": (("model",), "the one-line Parameters entries leave out model"),
    "Gust.velocity": (("t", "V_ref"), "the docstring describes the result only"),
    "ILS.expressions": (("x",), "'the aircraft state x (12)' in prose"),
    "ILS.signals": (("xe", "ye", "H"), "'position (x_e, y_e, H)' in prose; only noise is quoted"),
    "ILSErrors.glideslope": (("ils",), "the docstring describes the result only"),
    "ILSErrors.localiser": (("ils",), "the docstring describes the result only"),
    "Modes.plot": (("ax",), "slow is quoted, the axes to draw on are not mentioned"),
    "PullUp.motion": (("v",), "as Condition.motion"),
    "Signals.index": (("value", "start", "stop"), "tuple.index's signature; 'a signal given by name' in prose"),
    "SimResult.plot": (("inputs",), "path and signals are quoted, 'the inputs' panels in prose"),
    "SteadyRoll.motion": (("v",), "as Condition.motion"),
    "SteadySideslip.motion": (("v",), "as Condition.motion"),
    "SteadyTurn.motion": (("v",), "as Condition.motion"),
    "TimeResponse.to_frame": (("units",), "the column names with and without units are quoted, not the switch"),
    "TrajectoryProblem.bound": (("name", "lo", "hi"), "'lo ≤ name ≤ hi' in prose, not quoted"),
    "VOR.expressions": (("x",), "'the aircraft state x (12)' in prose"),
    "VOR.signals": (("xe", "ye", "H", "psi"), "'position (x_e, y_e, H) [m] with heading ψ' in prose"),
    "WingsLevel.motion": (("v",), "as Condition.motion"),
}
"""Parameters not documented by the rule today (qualified name: (parameters, reason)), for the docstrings to fix."""

UNDOCUMENTED_STARRED: dict[str, str] = {
    "BatchResult.at": "``batch.at(H=60.0)`` shows the keyword, but ``**level`` is not named as such",
    "TrajectoryProblem.final": "``name=value`` shows the keywords, but ``**targets`` is not named as such",
}
"""``*args``/``**kwargs`` not named with their stars today (qualified name: reason)."""

KWARG_TESTS: dict[str, tuple[str, str]] = {
    "BatchResult.at": ("test_batch.py", "test_crossing_in_level_flight_is_where_xe_equals_V_t"),
    "TrajectoryProblem.final": ("test_optimize.py", "test_bad_signal_names_and_bounds_raise_value_error"),
}
"""Every callable taking ``**kwargs``: (file, test) where an unknown or extra keyword is refused."""


@dataclasses.dataclass(frozen=True)
class Api:
    """One public callable: its qualified name, the function whose signature is checked, and its docstrings.

    ``docs`` are the object's own docstring and then those it inherits parameter documentation from.
    """

    name: str
    function: Callable[..., object] | None
    docs: tuple[str, ...]


def _doc(obj: object) -> str:
    return inspect.getdoc(obj) or ""


def _package(cls: type) -> tuple[type, ...]:
    """The classes of the MRO of ``cls`` that belong to beaver_cas."""
    return tuple(c for c in cls.__mro__ if c.__module__.split(".")[0] == "beaver_cas")


def _constructor(cls: type) -> Callable[..., object] | None:
    """``cls``'s ``__init__`` or ``__new__`` when the package defines it (None when it is a builtin's)."""
    for c in cls.__mro__:
        for name in ("__init__", "__new__"):
            if name in vars(c):
                return getattr(cls, name) if c.__module__.split(".")[0] == "beaver_cas" else None
    return None


def _exported() -> list[tuple[str, Any]]:
    """Every function and class of ``beaver_cas.__all__``, by name (``__all__`` lists a few names twice, as
    function and as module: ``simulate``, ``trim``, ``linearize``, ``modes``)."""
    out = []
    for name in dict.fromkeys(bc.__all__):
        obj = getattr(bc, name)
        if inspect.isclass(obj) or inspect.isfunction(inspect.unwrap(obj)):
            out.append((name, obj))
    return out


def api() -> Iterator[Api]:
    """The public callables, each once (a method inherited by several exported classes is one)."""
    seen: set[object] = set()
    for name, obj in _exported():
        if not inspect.isclass(obj):
            yield Api(name, inspect.unwrap(obj), (_doc(obj),))
            continue
        classes = _package(obj)
        yield Api(obj.__qualname__, _constructor(obj), tuple(_doc(c) for c in classes))
        for owner in classes:
            for attr, member in vars(owner).items():
                function = member.__func__ if isinstance(member, (staticmethod, classmethod)) else member
                if attr.startswith("_") or not inspect.isfunction(function) or function in seen:
                    continue
                seen.add(function)
                bases = [getattr(b, attr) for b in _package(owner)[1:] if attr in vars(b)]
                yield Api(f"{owner.__qualname__}.{attr}", function, (_doc(function), *map(_doc, bases)))


def properties() -> Iterator[tuple[str, property, tuple[str, ...]]]:
    """The public properties of the exported classes, with the docstrings of their class and its bases."""
    seen: set[object] = set()
    for _, obj in _exported():
        if not inspect.isclass(obj):
            continue
        for owner in _package(obj):
            for attr, member in vars(owner).items():
                if isinstance(member, property) and not attr.startswith("_") and member not in seen:
                    seen.add(member)
                    yield f"{owner.__qualname__}.{attr}", member, tuple(_doc(c) for c in _package(owner))


def section_entries(doc: str) -> set[str]:
    """The names that numpydoc ``Parameters``, ``Other Parameters`` and ``Attributes`` entries document."""
    lines = doc.splitlines()
    names: set[str] = set()
    title = None
    for i, line in enumerate(lines):
        if re.fullmatch(r"\s*-{3,}\s*", line):
            continue
        if line.strip() and i + 1 < len(lines) and re.fullmatch(r"\s*-{3,}\s*", lines[i + 1]):
            title = line.strip()
        elif title in SECTIONS and line.strip() and not line[0].isspace():
            for part in line.split(" :")[0].split(","):
                part = part.strip().lstrip("*")
                if re.fullmatch(r"\w+", part):
                    names.add(part)
    return names


def named(name: str, doc: str) -> bool:
    """Whether ``doc`` names ``name`` as code (````name````, ```name```, ``name=``) or as a ``name :`` entry."""
    quoted = r"(``|`)\*{0,2}" + re.escape(name) + r"(=[^`]*)?(``|`)"
    entry = r"(?<![\w.*])" + re.escape(name) + r"(=| :)"
    return re.search(quoted, doc) is not None or re.search(entry, doc) is not None


def undocumented(item: Api) -> tuple[list[str], list[str]]:
    """(plain parameters, starred parameters) of ``item`` that its docstrings do not document."""
    plain: list[str] = []
    starred: list[str] = []
    if item.function is None:
        return plain, starred
    documented = set().union(*map(section_entries, item.docs))
    for name, par in inspect.signature(item.function).parameters.items():
        if name in ("self", "cls") or name.startswith("_"):
            continue
        if par.kind in (par.VAR_POSITIONAL, par.VAR_KEYWORD):
            stars = "*" if par.kind is par.VAR_POSITIONAL else "**"
            if not any(stars + name in doc for doc in item.docs):
                starred.append(name)
        elif name not in documented and not any(named(name, doc) for doc in item.docs):
            plain.append(name)
    return plain, starred


def _gaps(found: dict[str, object], allowed: dict[str, object]) -> str:
    """The difference between the gaps found and the exceptions listed, as a message ('' when none)."""
    new = {k: v for k, v in found.items() if allowed.get(k) != v}
    stale = {k: v for k, v in allowed.items() if k not in found}
    return "".join(
        [f"\nundocumented, not listed: {k}: {v}" for k, v in sorted(new.items())]
        + [f"\nlisted, but documented now (remove the exception): {k}" for k in sorted(stale)]
    )


@pytest.fixture(scope="module")
def everything() -> list[Api]:
    return list(api())


def test_the_api_is_found(everything: list[Api]) -> None:
    """The walk reaches functions, constructors, methods and inherited methods (a walk that finds nothing passes)."""
    names = {item.name for item in everything}
    assert {"simulate", "trim", "linearize", "WingsLevel", "Controller", "Dryden"} <= names
    assert {"Controller.from_lti", "TrajectoryProblem.final", "Condition.motion", "TimeResponse.to_frame"} <= names
    assert len(names) == len(everything) > 150  # each once: a name is not reached twice
    assert {"SimResult.u", "Controller.discrete", "Trajectory.t_final"} <= {name for name, _, _ in properties()}


def test_every_public_object_has_a_docstring(everything: list[Api]) -> None:
    found: dict[str, object] = {}
    for item in everything:
        if not item.docs[0]:
            found[item.name] = MISSING_DOCSTRINGS.get(item.name, "no docstring")
    for name, prop, class_docs in properties():
        if (
            not _doc(prop)
            and prop.fget is not None
            and name.split(".")[-1] not in set().union(*map(section_entries, class_docs))
        ):
            found[name] = MISSING_DOCSTRINGS.get(name, "no docstring")
    assert not (message := _gaps(found, dict(MISSING_DOCSTRINGS))), message


def test_every_parameter_is_documented(everything: list[Api]) -> None:
    found: dict[str, object] = {}
    for item in everything:
        plain, _ = undocumented(item)
        if plain:
            reason = UNDOCUMENTED.get(item.name, ((), "?"))[1]
            found[item.name] = (tuple(plain), reason)
    assert not (message := _gaps(found, dict(UNDOCUMENTED))), message


def test_starred_arguments_are_named_with_their_stars(everything: list[Api]) -> None:
    found: dict[str, object] = {}
    for item in everything:
        _, starred = undocumented(item)
        if starred:
            found[item.name] = UNDOCUMENTED_STARRED.get(item.name, f"{starred} not named with stars")
    assert not (message := _gaps(found, dict(UNDOCUMENTED_STARRED))), message


def _refusals(test: ast.FunctionDef, method: str) -> int:
    """Calls ``….method(keyword=…)`` inside ``with pytest.raises(…)`` blocks of ``test``."""
    count = 0
    for node in ast.walk(test):
        if isinstance(node, ast.With) and any(
            isinstance(w.context_expr, ast.Call) and ast.unparse(w.context_expr.func) == "pytest.raises"
            for w in node.items
        ):
            for call in ast.walk(node):
                if (
                    isinstance(call, ast.Call)
                    and isinstance(call.func, ast.Attribute)
                    and call.func.attr == method
                    and call.keywords
                ):
                    count += 1
    return count


def test_every_kwargs_function_has_a_test_that_refuses_an_unknown_keyword(everything: list[Api]) -> None:
    """python-control's kwarg_unittest table: a ``**kwargs`` that swallows a misspelt keyword is a silent bug."""
    takes_kwargs = {
        item.name
        for item in everything
        if item.function is not None
        and any(p.kind is p.VAR_KEYWORD for p in inspect.signature(item.function).parameters.values())
    }
    assert takes_kwargs == set(KWARG_TESTS)
    for name, (file, test_name) in KWARG_TESTS.items():
        tree = ast.parse((TESTS / file).read_text(encoding="utf-8"))
        tests = [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == test_name]
        assert len(tests) == 1, f"{file}::{test_name} (the test of {name}'s keywords) does not exist"
        assert _refusals(tests[0], name.split(".")[-1]) >= 1, f"{file}::{test_name} refuses no keyword of {name}"


def _immutable(value: object) -> bool:
    if value is None or isinstance(value, (bool, int, float, complex, str, bytes, frozenset)):
        return True
    if isinstance(value, tuple):
        return all(map(_immutable, value))
    params = getattr(type(value), "__dataclass_params__", None)
    return bool(params is not None and params.frozen) or type(value).__name__ == "_HAS_DEFAULT_FACTORY_CLASS"


def test_no_default_is_mutable(everything: list[Api]) -> None:
    """A list or dict default is shared by every call (python-control's test_mutable_defaults)."""
    mutable = [
        f"{item.name}({name}={par.default!r})"
        for item in everything
        if item.function is not None
        for name, par in inspect.signature(item.function).parameters.items()
        if par.default is not par.empty and not _immutable(par.default)
    ]
    assert not mutable


def test_the_exceptions_name_real_parameters(everything: list[Api]) -> None:
    """Each listed exception names a public callable and parameters of its signature (no typo hides a gap)."""
    signatures = {
        item.name: set(inspect.signature(item.function).parameters) for item in everything if item.function is not None
    }
    for name, (params, reason) in UNDOCUMENTED.items():
        assert set(params) <= signatures[name] and reason
    assert set(UNDOCUMENTED_STARRED) <= set(signatures) and set(MISSING_DOCSTRINGS) <= set(signatures)


# -- the checker itself, on known cases ----------------------------------------------------------------
def _numpydoc(a: float, b: float, *, c: float = 0.0) -> None:
    """Sum.

    Parameters
    ----------
    a, b : float
        Terms.
    c : float
        Offset.
    """


def _compact(a: float, b: float) -> None:
    """Sum of ``a`` and b."""


def _compact_entries(x: float, y: float, t: float) -> None:
    """Parameters
    ----------
    x : first. y : second.
    """


def _starred(*args: float, **options: float) -> None:
    """``**options`` go to `simulate`; args are numbers."""


class _Base:
    """Base.

    Parameters
    ----------
    speed : float
        Speed [m/s].
    """

    def __init__(self, speed: float, extra: float) -> None:
        self.speed = speed

    def run(self, duration: float) -> None:
        """Run for ``duration`` [s]."""


class _Derived(_Base):
    def run(self, duration: float) -> None:
        """Run the derived way."""


@pytest.mark.parametrize(
    ("item", "plain", "starred"),
    [
        (Api("numpydoc", _numpydoc, (_doc(_numpydoc),)), [], []),
        (Api("compact", _compact, (_doc(_compact),)), ["b"], []),
        (Api("entries", _compact_entries, (_doc(_compact_entries),)), ["t"], []),
        (Api("starred", _starred, (_doc(_starred),)), [], ["args"]),
        (Api("base", _Base.__init__, (_doc(_Base),)), ["extra"], []),
        (Api("derived.run", _Derived.run, (_doc(_Derived.run), _doc(_Base.run))), [], []),
        (Api("derived.run alone", _Derived.run, (_doc(_Derived.run),)), ["duration"], []),
    ],
    ids=lambda v: v.name if isinstance(v, Api) else None,
)
def test_the_checker_tells_documented_from_undocumented(item: Api, plain: list[str], starred: list[str]) -> None:
    assert undocumented(item) == (plain, starred)


def test_the_kwargs_table_check_finds_a_refusal() -> None:
    source = "def test_x(b):\n    b.at(H=1.0)\n    with pytest.raises(TypeError):\n        b.at(H=1.0, V=2.0)\n"
    (tree,) = ast.parse(source).body
    assert isinstance(tree, ast.FunctionDef)
    assert _refusals(tree, "at") == 1 and _refusals(tree, "final") == 0


def test_mutable_defaults_are_found() -> None:
    assert not _immutable([]) and not _immutable({}) and not _immutable((1, [2]))
    assert _immutable((1, "a", None)) and _immutable(bc.Dryden())
