"""The shared argument checks of beaver_cas._checks, and the structured errors every module raises."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import beaver_cas as bc
from beaver_cas._checks import Interval, names_in, require_finite, require_range, require_seed

finite = st.floats(allow_nan=False, allow_infinity=False)
NUMPY_REALS = (np.float64, np.float32, np.float16, np.int64, np.int32, np.uint8)


@given(value=st.floats(-1e4, 1e4), kind=st.sampled_from([float, *NUMPY_REALS[:3]]))
def test_require_finite_returns_a_python_float_of_any_real_type(value: float, kind: type) -> None:
    result = require_finite("x", kind(value))
    assert type(result) is float and result == float(kind(value))


@given(value=st.integers(0, 200), kind=st.sampled_from([int, *NUMPY_REALS[3:]]))
def test_require_finite_accepts_integers_and_0d_arrays(value: int, kind: type) -> None:
    assert require_finite("x", kind(value)) == value
    assert require_finite("x", np.array(kind(value))) == value


@given(value=finite)
def test_require_finite_positive_refuses_exactly_the_non_positive(value: float) -> None:
    if value > 0.0:
        assert require_finite("t", value, positive=True) == value
    else:
        with pytest.raises(ValueError, match=r"^t = .* must be a finite number > 0$"):
            require_finite("t", value, positive=True)


@pytest.mark.parametrize(
    "value",
    [
        math.nan,
        math.inf,
        -math.inf,
        np.float32("nan"),
        True,
        False,
        np.bool_(True),
        "3.0",
        None,
        1 + 2j,
        np.array([1.0]),
        np.array(True),
        10**400,
    ],
)
def test_require_finite_refuses_non_finite_bool_strings_and_arrays(value: object) -> None:
    with pytest.raises(ValueError, match=r"^WingsLevel\.V = .* must be a finite number$"):
        require_finite("WingsLevel.V", value)


def test_require_finite_message_shows_the_value() -> None:
    with pytest.raises(ValueError, match=r"^pitch_rate = 'fast' must be a finite number$"):
        require_finite("pitch_rate", "fast")
    with pytest.raises(ValueError, match=r"^a = nan must"):
        require_finite("a", np.float64("nan"))


@given(
    lo=st.floats(-1e3, 1e3),
    width=st.floats(1e-3, 1e3),
    value=st.floats(-3e3, 3e3),
    open_lo=st.booleans(),
    open_hi=st.booleans(),
)
def test_require_range_accepts_exactly_the_interval(
    lo: float, width: float, value: float, open_lo: bool, open_hi: bool
) -> None:
    hi = lo + width
    inside = (lo < value if open_lo else lo <= value) and (value < hi if open_hi else value <= hi)
    if inside:
        assert require_range("v", value, lo, hi, "m", open_lo=open_lo, open_hi=open_hi) == value
    else:
        left, right = "(" if open_lo else "[", ")" if open_hi else "]"
        with pytest.raises(ValueError) as info:
            require_range("v", value, lo, hi, "m", open_lo=open_lo, open_hi=open_hi)
        assert str(info.value) == f"v = {value!r} is outside the valid range {left}{lo:g}, {hi:g}{right} m"


def test_require_range_ends_and_messages() -> None:
    assert require_range("H", 0.0, 0.0, 11000.0, "m") == 0.0
    assert require_range("H", np.float32(11000.0), 0.0, 11000.0, "m") == 11000.0
    with pytest.raises(ValueError, match=r"^V = 0\.0 is outside the valid range \(0, inf\) m/s$"):
        require_range("V", 0, 0.0, math.inf, "m/s", open_lo=True, open_hi=True)
    with pytest.raises(ValueError, match=r"^k = 2\.0 is outside the valid range \[0, 1\)$"):
        require_range("k", 2.0, 0.0, 1.0, open_hi=True)
    with pytest.raises(ValueError, match="must be a finite number"):
        require_range("V", math.nan, 0.0, 1.0)


def test_interval_contains_is_element_wise_and_refuses_nan() -> None:
    half_open = Interval(0.0, 60.0, '"Hg', open_lo=True)
    np.testing.assert_array_equal(
        half_open.contains([0.0, 1e-300, 60.0, 60.0001, math.nan]), [False, True, True, False, False]
    )
    assert str(half_open) == '(0, 60] "Hg' and str(Interval(-1.0, 1.0)) == "[-1, 1]"


@given(seed=st.integers(0, 2**63 - 1))
def test_require_seed_accepts_non_negative_ints(seed: int) -> None:
    assert require_seed(seed) == seed and type(require_seed(np.int64(seed))) is int


def test_require_seed_none_and_refusals() -> None:
    assert require_seed(None) is None and require_seed(np.uint8(7)) == 7
    with pytest.raises(ValueError, match=r"^seed = -1 must be None or an int >= 0"):
        require_seed(-1)
    for bad in (True, np.bool_(False), 1.0, "1", [1]):
        with pytest.raises(TypeError, match="seed"):
            require_seed(bad)
    with pytest.raises(TypeError, match=r"^seeds\[2\] = 2\.5"):
        require_seed(2.5, "seeds[2]")


def test_names_in_takes_a_str_as_one_name_and_any_iterable() -> None:
    valid = ("V", "H", "VH")
    assert names_in("VH", valid, "xfix") == ["VH"]
    assert names_in(("V", "H"), valid, "xfix") == ["V", "H"]
    assert names_in((n for n in ["H"]), valid, "xfix") == ["H"]
    assert names_in([], valid, "xfix") == []


def test_names_in_refusals_name_the_parameter() -> None:
    with pytest.raises(ValueError, match=r"^outputs: unknown name 'Vee'; valid: V, H$"):
        names_in(["V", "Vee"], ("V", "H"), "outputs")
    with pytest.raises(ValueError, match=r"unknown name 'HV'"):
        names_in("HV", ("V", "H"), "states")
    with pytest.raises(TypeError, match=r"^states = 3 must be a name or an iterable of names$"):
        names_in(3, ("V", "H"), "states")  # type: ignore[arg-type]


def test_flight_conditions_use_the_shared_checks() -> None:
    turn = bc.SteadyTurn(np.float32(45.0), np.int64(1000), turn_rate=np.array(0.05), phi=None)
    assert all(type(v) is float for v in (turn.V, turn.H, turn.turn_rate, turn.n, turn.psi))
    assert (turn.V, turn.H, turn.turn_rate) == (45.0, 1000.0, 0.05)
    with pytest.raises(ValueError, match=r"^WingsLevel\.V = True must be a finite number$"):
        bc.WingsLevel(True, 1000.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^WingsLevel\.H = None must be a finite number$"):
        bc.WingsLevel(45.0, None)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^PullUp\.n = 0\.0 is outside the valid range \(0, 5000\] RPM$"):
        bc.PullUp(45.0, 1000.0, n=0.0)
    with pytest.raises(ValueError, match=r"^SteadyTurn\.phi = 1\.6 is outside the valid range \(-1\.5708, 1\.5708\)"):
        bc.SteadyTurn(45.0, 1000.0, turn_rate=0.1, coordinated=False, phi=1.6)
    with pytest.raises(TypeError, match=r"^SteadyTurn\.coordinated = 'yes' must be True or False$"):
        bc.SteadyTurn(45.0, 1000.0, turn_rate=0.1, coordinated="yes")  # type: ignore[arg-type]


# -- the one reader of the files a user names (beaver_cas._files) ------------------------------------------------
@given(size=st.integers(0, 64), limit=st.integers(0, 64))
def test_read_regular_file_returns_the_bytes_up_to_exactly_the_limit(
    tmp_path_factory: pytest.TempPathFactory, size: int, limit: int
) -> None:
    from beaver_cas._files import read_regular_file

    path = tmp_path_factory.mktemp("read") / "f.bin"
    data = bytes(range(size))
    path.write_bytes(data)
    if size <= limit:
        assert read_regular_file(path, "a test file", limit, bc.TrimFileError) == data
    else:
        refused = rf"f\.bin: cannot read a test file: its {size} bytes exceed the limit of {limit} bytes for a test"
        with pytest.raises(bc.TrimFileError, match=refused):
            read_regular_file(path, "a test file", limit, bc.TrimFileError)


def test_read_regular_file_follows_a_symlink_to_a_file_only(tmp_path: Path) -> None:
    from beaver_cas._files import read_regular_file

    target = tmp_path / "target.txt"
    target.write_bytes(b"abc")
    (tmp_path / "to_file").symlink_to(target)
    (tmp_path / "to_zero").symlink_to("/dev/zero")
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    assert read_regular_file(tmp_path / "to_file", "a file", 10, bc.AircraftDataError) == b"abc"
    with pytest.raises(bc.AircraftDataError, match=r"to_zero: cannot read a file: it is a character device"):
        read_regular_file(tmp_path / "to_zero", "a file", 10, bc.AircraftDataError)
    with pytest.raises(bc.AircraftDataError, match=r"dangling: cannot read a file: No such file or directory$"):
        read_regular_file(tmp_path / "dangling", "a file", 10, bc.AircraftDataError)
    with pytest.raises(bc.errors.ParameterTypeError, match=r"^path = b'x' must be a str or a path"):
        read_regular_file(b"x", "a file", 10, bc.AircraftDataError)  # type: ignore[arg-type]


def test_brief_is_one_bounded_line() -> None:
    from beaver_cas._files import brief

    assert brief(np.zeros((3, 4))) == "array of dtype float64 and shape (3, 4)"
    assert brief([np.float64(1.5), np.True_]) == "[1.5, True]"
    long = brief({"x": "y" * 10_000, "list": list(range(10_000))})
    assert len(long) < 200 and "\n" not in brief("a\nb" * 50)


# -- structured argument errors everywhere (issue 23, item 3) -------------------------------------------------
SRC = Path(bc.__file__).parent
PLAIN = ("ValueError", "TypeError")
# A plain ``raise ValueError``/``TypeError`` that is right, as (file relative to the package, function) -> why.
# Empty: every argument check raises `ParameterError` or `ParameterTypeError`, which carry ``.parameter`` and
# ``.value`` (the CLI maps them to its options by ``.parameter`` alone), and an invariant of the package itself
# raises ``RuntimeError``. An entry needs a reason that no structured error fits.
ALLOWED_PLAIN_RAISES: dict[tuple[str, str], str] = {}


def plain_raises(source: str) -> list[tuple[int, str, str]]:
    """(line, class, enclosing function) of each ``raise`` of the builtin ``ValueError`` or ``TypeError``
    (called or bare, ``builtins.`` included) in ``source``; the function is ``'<module>'`` at the top level."""
    found: list[tuple[int, str, str]] = []

    def visit(node: ast.AST, where: str) -> None:
        if isinstance(node, ast.Raise) and node.exc is not None:
            exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
            if isinstance(exc, ast.Name) and exc.id in PLAIN:
                found.append((node.lineno, exc.id, where))
            elif (
                isinstance(exc, ast.Attribute)
                and isinstance(exc.value, ast.Name)
                and exc.value.id == "builtins"
                and exc.attr in PLAIN
            ):
                found.append((node.lineno, exc.attr, where))
        inner = where
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            inner = node.name if where == "<module>" else f"{where}.{node.name}"
        for child in ast.iter_child_nodes(node):
            visit(child, inner)

    visit(ast.parse(source), "<module>")
    return sorted(found)


def test_the_scan_finds_every_form_of_a_plain_raise() -> None:
    source = (
        "def f(x):\n    if x:\n        raise ValueError(f'x = {x!r}')\n    raise TypeError('no') from None\n"
        "class C:\n    def g(self):\n        raise builtins.ValueError\n"
        "def h():\n    raise ParameterError('x', 1, 'x = 1')\n    raise errors.TypeError('a module of ours')\n"
        "    raise RuntimeError('an invariant')\n    raise\n"
        "raise TypeError\n"
    )
    assert plain_raises(source) == [
        (3, "ValueError", "f"),
        (4, "TypeError", "f"),
        (7, "ValueError", "C.g"),
        (13, "TypeError", "<module>"),
    ]


def test_no_module_raises_a_plain_value_or_type_error() -> None:
    found = {
        (str(path.relative_to(SRC)), where): f"{path.relative_to(SRC)}:{line}: raise {name} in {where}"
        for path in sorted(SRC.rglob("*.py"))
        for line, name, where in plain_raises(path.read_text("utf-8"))
    }
    unexplained = sorted(text for key, text in found.items() if key not in ALLOWED_PLAIN_RAISES)
    advice = "use ParameterError / ParameterTypeError (RuntimeError for an invariant of the package)"
    assert not unexplained, f"{advice}: {'; '.join(unexplained)}"
    assert set(ALLOWED_PLAIN_RAISES) <= set(found), "an allowed raise is gone: drop it from ALLOWED_PLAIN_RAISES"


def _controller(name: str, inputs: list[str], outputs: list[str]) -> object:
    from beaver_cas.blocks import Controller

    return Controller(name, [], inputs, outputs, None, lambda x, u: u[0])


def _sparse() -> object:
    import casadi as ca

    from beaver_cas._fastcall import FastFunction

    x = ca.SX.sym("x", 2)
    return FastFunction(ca.Function("sparse", [x], [ca.SX(2, 1)]))


def _sample_cases(lin_point: tuple[np.ndarray, np.ndarray], tmp_path: Path) -> list[tuple]:
    """(call, error class, parameter, value, start of the message) of argument checks of every converted module."""
    from beaver_cas import actuators, codegen, sensors, signals
    from beaver_cas.blocks import as_controllers
    from beaver_cas.conditions import Condition
    from beaver_cas.environment import Environment
    from beaver_cas.nav import ils_noise, navaids
    from beaver_cas.variables import X

    sim = bc.simulate
    E, T = bc.errors.ParameterError, bc.errors.ParameterTypeError
    return [
        (
            lambda: codegen.export(tmp_path, functions=["f", "foo"]),
            E,
            "functions",
            "foo",
            "functions: unknown function 'foo'; valid: f, outputs, jac_f, step",
        ),
        (lambda: codegen.export(tmp_path, functions=[]), E, "functions", [], "functions must name at least one"),
        (lambda: codegen.export(tmp_path, functions=3), T, "functions", 3, "functions = 3 must be a function name"),
        (lambda: codegen.export(tmp_path, prefix="1x"), E, "prefix", "1x", "prefix = '1x' is not the start of a C"),
        (lambda: codegen.export(tmp_path, prefix=b"x"), T, "prefix", b"x", "prefix = b'x' must be a str, got bytes"),
        (lambda: sim(lin_point, 1.0, {"foo": 0.1}), E, "inputs['foo']", "foo", "inputs: 'foo' is neither a model"),
        (lambda: sim(lin_point, 1.0, {"de": "x"}), T, "inputs['de']", "x", "inputs['de'] = 'x' is not a signal"),
        (lambda: sim(lin_point, 1.0, [("de", 0.1)]), T, "inputs", [("de", 0.1)], "inputs = [('de', 0.1)] must be a"),
        (lambda: sim(lin_point, 1.0, {"V": 0.1}), E, "inputs['V']", "V", "inputs: 'V' names a state, model output"),
        (lambda: sim(lin_point, 1.0, method="euler"), E, "method", "euler", "method = 'euler'; valid: "),
        (lambda: sim(lin_point, 1.0, rtol=0.1), E, "rtol", 0.1, "rtol = 0.1 is outside the valid range (0, 1e-3]"),
        (
            lambda: sim(lin_point, 1.0, controllers=[_controller("c", ["nope"], ["de"])], compiled=False),
            E,
            "controllers",
            "nope",
            "controller 'c': input label 'nope' is not wired",
        ),
        (
            lambda: sim(lin_point, 1.0, controllers=[_controller("c", ["V"], ["de"])] * 2, compiled=False),
            E,
            "controllers",
            ["c", "c"],
            "controllers: block names ['c', 'c'] repeat a name",
        ),
        (
            lambda: sim(lin_point, 1.0, ils_noise="agard", compiled=False),
            E,
            "ils_noise",
            "agard",
            "ils_noise needs an ILS in nav",
        ),
        (
            lambda: bc.trim(bc.WingsLevel(45.0, 1000.0, df=-0.1)),
            E,
            "WingsLevel.df",
            -0.1,
            "WingsLevel.df = -0.1 is outside the aircraft's limits [0, 0.698132] rad",
        ),
        (lambda: bc.trim("cruise"), T, "condition", "cruise", "condition = 'cruise' is not a flight condition"),
        (lambda: bc.trim(bc.WingsLevel(45.0, 1000.0), method="lm"), E, "method", "lm", "method = 'lm' must be"),
        (lambda: bc.wind.Gust(3.0, direction="up"), E, "Gust.direction", "up", "Gust.direction = 'up'; valid: u, v"),
        (
            lambda: bc.wind.Gust(3.0, direction=(1.0, 1.0, 0.0)),
            E,
            "Gust.direction",
            (1.0, 1.0, 0.0),
            "Gust.direction = (1.0, 1.0, 0.0) must be a unit vector (its norm is 1.41421)",
        ),
        (lambda: bc.wind.Dryden(sigma=(1.0, 2.0)), E, "Dryden.sigma", (1.0, 2.0), "Dryden.sigma = (1.0, 2.0) must be"),
        (lambda: bc.wind.Dryden(L=None), T, "Dryden.L", None, "Dryden.L = None must be one number or three (u, v, w)"),
        (lambda: bc.wind.Dryden.mil_low_altitude(5.0, 10.0), E, "Dryden.h", 5.0, "h = 5.0 is outside the low-alt"),
        (lambda: bc.wind.ConstantWind(-1.0), E, "ConstantWind.speed", -1.0, "ConstantWind.speed = -1.0 must be >= 0"),
        (lambda: bc.ILSErrors(category=4), E, "ILSErrors.category", 4, "ILSErrors.category = 4 must be 1, 2 or 3"),
        (lambda: bc.ILSErrors(category=2.0), T, "ILSErrors.category", 2.0, "ILSErrors.category = 2.0 must be the int"),
        (lambda: bc.ILS(threshold=(1.0, 2.0)), E, "ILS.threshold", (1.0, 2.0), "ILS.threshold = (1.0, 2.0) must be"),
        (lambda: bc.ILS(glideslope=0.5), E, "ILS.glideslope", 0.5, "ILS.glideslope = 0.5 rad must be within (0, 20"),
        (lambda: navaids([bc.ILS(), bc.ILS()]), E, "nav", [bc.ILS(), bc.ILS()], "nav: two navaids of the same kind"),
        (lambda: navaids([bc.ILS(), 3]), T, "nav", 3, "nav = 3 is not an ILS or VOR"),
        (lambda: ils_noise(1.0, sample_time=0.0), E, "sample_time", 0.0, "t_final = 1.0 and sample_time = 0.0 must"),
        (lambda: Environment.of([bc.wind.ConstantWind(1.0), "gale"], None), T, "wind", "gale", "wind = 'gale' is not"),
        (lambda: Environment.of(None, 1.0), T, "turbulence", 1.0, "turbulence = 1.0 is not a Dryden model"),
        (lambda: Condition(45.0, 1000.0), T, "Condition", Condition, "Condition is the base of the flight conditions"),
        (lambda: as_controllers([3]), T, "controllers", 3, "controllers: 3 is not a Controller"),
        (lambda: _controller("1c", [], ["de"]), E, "Controller.name", "1c", "Controller.name = '1c' must be an ident"),
        (
            lambda: _controller("c", ["de"], ["de"]),
            E,
            "Controller 'c'.outputs",
            ["de"],
            "Controller 'c': labels ['de'] are both input and output",
        ),
        (lambda: actuators.first_order("H", 0.1), E, "signal", "H", "signal = 'H' is not a control input; valid: de"),
        (lambda: sensors.noise("H", -1.0), E, "sigma", -1.0, "sigma = -1.0 must be >= 0"),
        (lambda: sensors.fdc(altitude_filter="kalman"), E, "altitude_filter", "kalman", "altitude_filter = 'kalman'"),
        (lambda: signals.parse("de=step:2:1"), E, "text", "de=step:2:1", "signal 'de=step:2:1': de is an angle"),
        (lambda: signals.parse("de=hop:2deg:1"), E, "text", "de=hop:2deg:1", "signal 'de=hop:2deg:1': unknown kind"),
        (lambda: signals.sampled([0.0, 0.0], [1.0, 2.0]), E, "times", [0.0, 0.0], "times = [0.0, 0.0] must be"),
        (lambda: signals.sampled([0.0, 1.0], [1.0, math.nan]), E, "values", [1.0, math.nan], "times and values"),
        (lambda: signals.multistep([], 1.0, 1.0), E, "amplitudes", [], "amplitudes = [] must hold at least one level"),
        (lambda: X.index("Vee"), E, "name", "Vee", "name: unknown signal 'Vee'; valid: V, alpha"),
        (lambda: X.slice("wind"), E, "part", "wind", "part: unknown part 'wind'; valid: "),
    ]


def test_argument_errors_carry_the_parameter_the_value_and_the_old_message(
    lin_point: tuple[np.ndarray, np.ndarray], tmp_path: Path
) -> None:
    for call, kind, parameter, value, message in _sample_cases(lin_point, tmp_path):
        with pytest.raises(kind) as info:
            call()
        error = info.value
        assert type(error) is kind, (parameter, error)
        assert isinstance(error, ValueError if kind is bc.errors.ParameterError else TypeError)
        assert error.parameter == parameter and str(error).startswith(message), (parameter, str(error))
        same = error.value is value or error.value == value or str(error.value) == str(value)
        assert same, (parameter, error.value, value)
    assert not list(tmp_path.iterdir()), "a refused export wrote files"


@pytest.mark.parametrize("sigma", [np.float32(1.5), np.int64(1), np.array(1.5), 1.5])
def test_a_dryden_intensity_may_be_any_real_scalar_as_elsewhere(sigma: object) -> None:
    """One number for the three axes is any real scalar that `require_finite` takes (numpy's were a raw TypeError)."""
    assert bc.wind.Dryden(sigma=sigma).sigma == (float(sigma),) * 3  # type: ignore[arg-type]


def test_an_invariant_of_the_package_is_a_runtime_error_not_a_users_mistake() -> None:
    with pytest.raises(RuntimeError, match=r"^output 0 of sparse is not dense$"):
        _sparse()


def test_the_cli_treats_a_plain_value_error_raised_in_beaver_cas_as_a_bug(monkeypatch: pytest.MonkeyPatch) -> None:
    """Only the structured errors are usage errors: a plain ValueError that a ``raise`` in beaver_cas code
    throws, even one whose message starts like a check's (``'H = ...'``), keeps its traceback (exit 1)."""
    from click.testing import CliRunner

    from beaver_cas import cli

    namespace: dict = {"__name__": "beaver_cas.broken"}
    exec("def broken(*args, **kwargs):\n    raise ValueError('H = 3 looks like a check but is a bug')\n", namespace)
    monkeypatch.setattr(cli, "trim", namespace["broken"])
    result = CliRunner().invoke(cli.main, ["trim", "--H", "1000"])
    assert isinstance(result.exception, ValueError) and result.exit_code == 1
    assert not isinstance(result.exception, bc.errors.ParameterError)


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["--wind", "10"], "--wind"),
        (["--shear", "10@270@3"], "--shear"),
        (["--gust", "3"], "--gust"),
        (["--gust", "3@5:120:up"], "--gust"),
        (["--input", "de=step:2:1"], "--input"),
    ],
)
def test_the_cli_names_the_option_of_a_converted_check(args: list[str], option: str) -> None:
    from click.testing import CliRunner

    from beaver_cas import cli

    result = CliRunner().invoke(cli.main, ["simulate", "--H", "1000", "--t-final", "1", *args])
    assert isinstance(result.exception, SystemExit) and result.exit_code == 2, result.output
    errors = [line for line in result.output.splitlines() if line.startswith("Error:")]
    assert len(errors) == 1 and errors[0].startswith(f"Error: Invalid value for '{option}':"), result.output


def test_one_home_checks_keep_their_refusals(tmp_path: Path) -> None:
    """require_int, the one path check, lookups by name and the ILS noise arguments (issue 23 item 8)."""
    from beaver_cas._checks import require_int
    from beaver_cas._files import checked_path

    with pytest.raises(bc.ParameterError, match=r"^n = 0 must be an int >= 1$"):
        require_int("n", 0, 1)
    with pytest.raises(bc.ParameterTypeError, match=r"^n = 1.5 must be an int >= 1$"):
        require_int("n", 1.5, 1)
    with pytest.raises(bc.ParameterError, match="empty"):
        checked_path("")
    point = bc.trim(bc.WingsLevel(45.0, 1000.0))
    with pytest.raises(bc.ParameterTypeError):
        point.save(5)  # type: ignore[arg-type]
    with pytest.raises(KeyError) as missing:
        bc.STATES["x"]
    assert isinstance(missing.value, bc.ParameterError) and "phi" in missing.value.valid
    for kwargs in ({"filters": {}}, {"seed": -1}):
        with pytest.raises(bc.ParameterError):
            bc.ils_noise(1.0, **kwargs)
