"""The shared argument checks of beaver_cas._checks."""

from __future__ import annotations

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
    "value", [math.nan, math.inf, -math.inf, np.float32("nan"), True, False, np.bool_(True), "3.0", None, 1 + 2j,
              np.array([1.0]), np.array(True), 10**400],
)  # fmt: skip
def test_require_finite_refuses_non_finite_bool_strings_and_arrays(value: object) -> None:
    with pytest.raises(ValueError, match=r"^WingsLevel\.V = .* must be a finite number$"):
        require_finite("WingsLevel.V", value)


def test_require_finite_message_shows_the_value() -> None:
    with pytest.raises(ValueError, match=r"^pitch_rate = 'fast' must be a finite number$"):
        require_finite("pitch_rate", "fast")
    with pytest.raises(ValueError, match=r"^a = nan must"):
        require_finite("a", np.float64("nan"))


@given(lo=st.floats(-1e3, 1e3), width=st.floats(1e-3, 1e3), value=st.floats(-3e3, 3e3),
       open_lo=st.booleans(), open_hi=st.booleans())  # fmt: skip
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
    np.testing.assert_array_equal(half_open.contains([0.0, 1e-300, 60.0, 60.0001, math.nan]),
                                  [False, True, True, False, False])  # fmt: skip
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
