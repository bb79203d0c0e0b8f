"""Aircraft data: the bundled file, derived inertia parameters, actuator models and refusal of bad data."""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
import pickle
import re
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import beaver_cas as bc
from beaver_cas import actuators, signals
from beaver_cas.aircraft import ActuatorModel, ActuatorSet
from beaver_cas.autopilot import Autopilot
from conftest import REFERENCE

DEG = math.pi / 180.0
BUNDLED = resources.files("beaver_cas").joinpath("data/beaver.toml").read_text(encoding="utf-8")

# model.md §2.13 inertia-parameter table (rows p, q, r; columns L M N p² pq pr q² qr r²).
SPEC_PARAMETERS = np.array(
    [
        [1.863186307e-4, 0, 1.964245432e-6, 0, 1.885324015e-2, 0, 0, -0.7883253443, 0],
        [0, 1.443224278e-4, 0, -1.697809041e-2, 0, 0.8356788133, 0, 0, 1.697809041e-2],
        [1.964245432e-6, 0, 8.963648024e-5, 0, -0.139650239, 0, 0, -1.885324015e-2, 0],
    ]
)


def test_bundled_beaver_matches_spec() -> None:
    ac = bc.Aircraft.beaver()
    assert (ac.cbar, ac.b, ac.S, ac.m) == (1.5875, 14.63, 23.23, 2288.231)
    assert (ac.Ix, ac.Iy, ac.Iz, ac.Jxz) == (5368.39, 6928.93, 11158.75, 117.64)
    assert ac.aero["CYbdot"] == -0.16 and ac.aero["Cmq"] == -15.56
    assert ac.prop["C1"] == 0.08696 and ac.prop["C2"] == 191.18
    assert (ac.V_min, ac.V_max) == (35.0, 55.0)
    assert ac.limits.de_max == pytest.approx(math.radians(30.0))
    assert ac.limits.input_bounds()["pz"] == (10.0, 36.0)


def test_inertia_parameters_derived_match_nasa_tp2768_table() -> None:
    got = bc.Aircraft.beaver().inertia_parameters
    np.testing.assert_allclose(got, SPEC_PARAMETERS, rtol=1e-9, atol=1e-15)


def test_from_toml_reads_a_file(tmp_path: Path) -> None:
    path = tmp_path / "beaver.toml"
    path.write_text(BUNDLED.replace("m = 2288.231", "m = 2500.0"))
    ac = bc.Aircraft.from_toml(path)
    assert ac.m == 2500.0
    assert ac.fingerprint != bc.Aircraft.beaver().fingerprint


def test_fingerprint_is_stable_and_ignores_the_name() -> None:
    a, b = bc.Aircraft.beaver(), bc.Aircraft.beaver()
    assert a.fingerprint == b.fingerprint
    assert dataclasses.replace(a, name="other").fingerprint == a.fingerprint


def _edit(pattern: str, replacement: str) -> str:
    text, count = re.subn(pattern, replacement, BUNDLED, count=1, flags=re.MULTILINE)
    assert count == 1, pattern
    return text


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (_edit(r"^CXq = .*$", ""), r"\[aerodynamics\]: missing key\(s\) CXq; valid keys: CX0, CXa, "),
        (_edit(r"^Cmq = .*$", 'Cmq = "large"'), r"aerodynamics\.Cmq = 'large' is not a number"),
        (_edit(r"^Cnr = .*$", "Cnr = true"), r"aerodynamics\.Cnr = True is not a number"),
        (_edit(r"^CZdpt = .*$", "CZdpt = nan"), r"propulsion\.CZdpt = nan is not finite"),
        (_edit(r"^C2 = .*$", "C2 = 191.18\nC3 = 1.0"), r"\[propulsion\]: unknown key\(s\) C3; valid keys: CXdpt, "),
        (_edit(r"^m = .*$", "m = 0.0"), r"mass\.m = 0\.0 is outside the valid range \[10, 100000\] kg"),
        (_edit(r"^m = .*$", "m = -5.0"), r"mass\.m = -5\.0 is outside the valid range \[10, 100000\] kg"),
        (_edit(r"^Iz = .*$", "Iz = 20000.0"), "triangle inequality"),
        (_edit(r"^Jxz = .*$", "Jxz = 9000.0"), "not positive definite"),
        (_edit(r"^S = .*$", ""), r"\[geometry\]: missing key\(s\) S; valid keys: cbar, b, S"),
        (_edit(r"^\[envelope\].*\nV_min.*\nV_max.*\n", ""), r"missing section \[envelope\]"),
        (_edit(r"^\[envelope\].*$", "[envelope_]"), r"unknown top-level key\(s\) envelope_; valid keys: .*envelope"),
        (_edit(r"^\[propulsion\.power\].*$", "[propulsion.powr]"), r"\[propulsion\]: unknown key\(s\) powr"),
        (_edit(r"^V_max = .*$", "V_max = 30.0"), r"envelope\.V_min = 35\.0 must be below envelope\.V_max = 30\.0"),
        (_edit(r"^pz_max = .*$", "pz_max = 5.0"), r"limits\.pz_min = 10\.0 must be below limits\.pz_max = 5\.0"),
        (_edit(r"^de_max_deg = .*$", "de_max_deg = 0.0"), r"limits\.de_max_deg = 0\.0 is outside the valid range"),
        ("not = [valid", "not valid TOML"),
    ],
)
def test_bad_files_are_refused_naming_the_field(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(bc.AircraftDataError, match=message):
        bc.Aircraft.from_toml(path)


def test_replace_revalidates() -> None:
    with pytest.raises(bc.AircraftDataError, match=r"mass\.Ix"):
        dataclasses.replace(bc.Aircraft.beaver(), Ix=-1.0)
    assert isinstance(bc.AircraftDataError("x"), ValueError)


AC = bc.Aircraft.beaver()


def _set(key: str, value: str) -> str:
    """The bundled file with the first line setting ``key`` replaced by ``key = value``."""
    return _edit(rf"^{re.escape(key)} = .*$", f"{key} = {value}")


def _load(tmp_path: Path, text: str) -> bc.Aircraft:
    path = tmp_path / "variant.toml"
    path.write_text(text, encoding="utf-8")
    return bc.Aircraft.from_toml(path)


@pytest.mark.parametrize(
    ("key", "message"),
    [
        ("name", r"unknown top-level key\(s\) NAME; valid keys: schema_version, name, geometry, mass, envelope, "),
        ("b", r"\[geometry\]: unknown key\(s\) B; valid keys: cbar, b, S$"),
        ("m", r"\[mass\]: unknown key\(s\) M; valid keys: m, Ix, Iy, Iz, Jxy, Jxz, Jyz$"),
        ("CX0", r"\[aerodynamics\]: unknown key\(s\) cx0; valid keys: CX0, CXa, .*, Cndr$"),
        ("C1", r"\[propulsion\]: unknown key\(s\) c1; valid keys: CXdpt, .*, C2, power$"),
        ("P0", r"\[propulsion\.power\]: unknown key\(s\) p0; valid keys: kW_per_hp, P0, Ppn, pz0, n0, Pr0, Prn, rho"),
        ("V_min", r"\[envelope\]: unknown key\(s\) v_MIN; valid keys: V_min, V_max$"),
        ("n_min", r"\[limits\]: unknown key\(s\) N_MIN; valid keys: de_max_deg, da_max_deg, .*, pz_max$"),
    ],
)
def test_a_typo_next_to_a_key_is_refused_in_every_section(tmp_path: Path, key: str, message: str) -> None:
    # e.g. `M = 9999` next to `m = 2288.231` in [mass]: TOML keys are case-sensitive, so it used to load
    text = _edit(rf"^{re.escape(key)} = .*$", rf"\g<0>\n{key.swapcase()} = 9999")
    with pytest.raises(bc.AircraftDataError, match=message):
        _load(tmp_path, text)


@pytest.mark.parametrize(
    ("value", "shown"), [("2", "2"), ("0", "0"), ('"1"', "'1'"), ("1.0", r"1\.0"), ("true", "True")]
)
def test_an_unsupported_schema_version_is_refused(tmp_path: Path, value: str, shown: str) -> None:
    expected = rf"schema_version = {shown} is not supported; the supported version is 1$"
    with pytest.raises(bc.AircraftDataError, match=expected):
        _load(tmp_path, _set("schema_version", value))


def test_a_missing_schema_version_is_refused(tmp_path: Path) -> None:
    with pytest.raises(bc.AircraftDataError, match=r"missing schema_version \(the supported version is 1\)$"):
        _load(tmp_path, _edit(r"^schema_version = .*\n", ""))


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("m", "1e-9", r"mass\.m = 1e-09 is outside the valid range \[10, 100000\] kg$"),
        ("m", "2e5", r"mass\.m = 200000\.0 is outside the valid range \[10, 100000\] kg$"),
        ("cbar", "0.0", r"geometry\.cbar = 0\.0 is outside the valid range \[0\.05, 20\] m$"),
        ("cbar", "150.0", r"geometry\.cbar = 150\.0 is outside the valid range \[0\.05, 20\] m$"),
        ("b", "1e4", r"geometry\.b = 10000\.0 is outside the valid range \[0\.2, 100\] m$"),
        ("S", "1e-6", r"geometry\.S = 1e-06 is outside the valid range \[0\.01, 1000\] m\^2$"),
        ("Ix", "1e12", r"mass\.Ix = 1000000000000\.0 is outside the valid range \[0\.01, 1e\+08\] kg m\^2$"),
        ("Jxz", "-1e9", r"mass\.Jxz = -1000000000\.0 is outside the valid range \[-1e\+08, 1e\+08\] kg m\^2$"),
        ("V_min", "0.5", r"envelope\.V_min = 0\.5 is outside the valid range \[1, 300\] m/s$"),
        ("V_max", "400.0", r"envelope\.V_max = 400\.0 is outside the valid range \[1, 300\] m/s$"),
        ("de_max_deg", "400.0", r"limits\.de_max_deg = 400\.0 is outside the valid range \[0\.1, 90\] deg$"),
        ("da_max_deg", "90.5", r"limits\.da_max_deg = 90\.5 is outside the valid range \[0\.1, 90\] deg$"),
        ("dr_max_deg", "-30.0", r"limits\.dr_max_deg = -30\.0 is outside the valid range \[0\.1, 90\] deg$"),
        ("df_min_deg", "-95.0", r"limits\.df_min_deg = -95\.0 is outside the valid range \[-90, 90\] deg$"),
        ("df_max_deg", "120.0", r"limits\.df_max_deg = 120\.0 is outside the valid range \[-90, 90\] deg$"),
        ("n_min", "0.0", r"limits\.n_min = 0\.0 is outside the valid range \[10, 30000\] RPM$"),
        ("n_max", "-2300.0", r"limits\.n_max = -2300\.0 is outside the valid range \[10, 30000\] RPM$"),
        ("pz_min", "0.0", r'limits\.pz_min = 0\.0 is outside the valid range \[1, 100\] "Hg$'),
        ("pz_max", "-36.0", r'limits\.pz_max = -36\.0 is outside the valid range \[1, 100\] "Hg$'),
        ("CXa", "1e5", r"aerodynamics\.CXa = 100000\.0 is outside the valid range \[-10000, 10000\]$"),
        ("Cmq", "-2e4", r"aerodynamics\.Cmq = -20000\.0 is outside the valid range \[-10000, 10000\]$"),
        ("C2", "1e6", r"propulsion\.C2 = 1000000\.0 is outside the valid range \[-10000, 10000\]$"),
        ("rho_ref", "0.0", r"propulsion\.power\.rho_ref = 0\.0 is outside the valid range \[0\.01, 2\] kg/m\^3$"),
        ("rho_ref", "-1.225", r"propulsion\.power\.rho_ref = -1\.225 is outside the valid range"),
        ("kW_per_hp", "0.0", r"propulsion\.power\.kW_per_hp = 0\.0 is outside the valid range \[0\.7, 1\] kW/hp$"),
        ("Ppn", "0.0", r"propulsion\.power\.Ppn = 0\.0 is outside the valid range \[1e-07, 10\]"),
        ("P0", "1e9", r"propulsion\.power\.P0 = 1000000000\.0 is outside the valid range \[-100000, 100000\] hp$"),
        ("n0", "1e6", r"propulsion\.power\.n0 = 1000000\.0 is outside the valid range \[-30000, 30000\] RPM$"),
        ("pz0", "inf", r"propulsion\.power\.pz0 = inf is not finite; expected a number in the valid range \[-100, "),
        ("Prn", '"fast"', r"propulsion\.power\.Prn = 'fast' is not a number; expected one in the valid range"),
    ],
)
def test_absurd_numbers_in_a_file_are_refused_naming_section_key_value_and_range(
    tmp_path: Path, key: str, value: str, message: str
) -> None:
    path = tmp_path / "absurd.toml"
    path.write_text(_set(key, value), encoding="utf-8")
    with pytest.raises(bc.AircraftDataError, match=message) as info:
        bc.Aircraft.from_toml(path)
    assert str(info.value).startswith(f"{path}: ")


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"m": 1e-9}, r"^mass\.m = 1e-09 is outside the valid range \[10, 100000\] kg$"),
        ({"cbar": 50.0}, r"^geometry\.cbar = 50\.0 is outside the valid range \[0\.05, 20\] m$"),
        ({"S": -23.23}, r"^geometry\.S = -23\.23 is outside the valid range"),
        ({"Iy": 5e9}, r"^mass\.Iy = 5000000000\.0 is outside the valid range \[0\.01, 1e\+08\] kg m\^2$"),
        ({"Iz": math.inf}, r"^mass\.Iz = inf is not finite"),
        ({"Jxy": np.nan}, r"^mass\.Jxy = nan is not finite"),
        ({"V_min": 0.0}, r"^envelope\.V_min = 0\.0 is outside the valid range \[1, 300\] m/s$"),
        ({"V_max": 301.0}, r"^envelope\.V_max = 301\.0 is outside the valid range \[1, 300\] m/s$"),
        ({"m": 10**400}, r"^mass\.m = 1000.* is not finite"),
        ({"m": np.bool_(True)}, r"^mass\.m = .*True.* is not a number"),
        ({"name": 42}, r"^name = 42 is not a string$"),
        ({"aero": {**AC.aero, "Cmq": 1e5}}, r"^aerodynamics\.Cmq = 100000\.0 is outside the valid range \[-10000, "),
        ({"aero": {**AC.aero, "CMQ": -15.56}}, r"^aerodynamics: unknown key\(s\) CMQ; valid keys: CX0, "),
        ({"prop": {k: v for k, v in AC.prop.items() if k != "C2"}}, r"^propulsion: missing key\(s\) C2; valid keys: "),
        ({"prop": [1.0, 2.0]}, r"^propulsion = \[1\.0, 2\.0\] is not a mapping of CXdpt, "),
        ({"power": {**AC.power, "rho_ref": -1.0}}, r"^propulsion\.power\.rho_ref = -1\.0 is outside the valid range"),
        ({"limits": "wide"}, r"^limits = 'wide' is not a Limits instance$"),
    ],
)
def test_building_or_replacing_an_aircraft_refuses_absurd_data(changes: dict[str, Any], message: str) -> None:
    with pytest.raises(bc.AircraftDataError, match=message):
        dataclasses.replace(AC, **changes)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"de_max": math.radians(400.0)}, r"^limits\.de_max = 6\.98\d* is outside the valid range \[0\.00174533, "),
        ({"da_max": math.pi / 2 + 1e-9}, r"^limits\.da_max = 1\.57\d* is outside the valid range"),
        ({"dr_max": 0.0}, r"^limits\.dr_max = 0\.0 is outside the valid range"),
        ({"df_min": -math.radians(91.0)}, r"^limits\.df_min = -1\.58\d* is outside the valid range \[-1\.5708, "),
        ({"n_min": 0.0}, r"^limits\.n_min = 0\.0 is outside the valid range \[10, 30000\] RPM$"),
        ({"n_max": -1.0}, r"^limits\.n_max = -1\.0 is outside the valid range \[10, 30000\] RPM$"),
        ({"pz_min": 0.0}, r'^limits\.pz_min = 0\.0 is outside the valid range \[1, 100\] "Hg$'),
        ({"pz_max": math.nan}, r"^limits\.pz_max = nan is not finite"),
        ({"dr_max": True}, r"^limits\.dr_max = True is not a number"),
        ({"df_min": 0.5, "df_max": 0.2}, r"^limits\.df_min = 0\.5 must be below limits\.df_max = 0\.2$"),
    ],
)
def test_limits_refuse_absurd_values(changes: dict[str, Any], message: str) -> None:
    with pytest.raises(bc.AircraftDataError, match=message):
        dataclasses.replace(AC.limits, **changes)


def test_the_ranges_admit_a_small_model_and_a_heavy_transport() -> None:
    # a 12 kg radio-controlled model and a C-130-class 70 t transport (rounded published figures)
    small = dataclasses.replace(
        AC, cbar=0.25, b=2.0, S=0.5, m=12.0, Ix=0.8, Iy=1.0, Iz=1.7, Jxz=0.01, V_min=10.0, V_max=35.0
    )
    heavy = dataclasses.replace(
        AC, cbar=4.2, b=40.4, S=162.1, m=70_000.0, Ix=1.3e6, Iy=1.6e6, Iz=2.8e6, Jxz=1e4, V_min=50.0, V_max=180.0
    )
    assert (small.m, heavy.m) == (12.0, 70_000.0)
    # the documented ends are inside: 90° control limits, flaps from −90° to 90°, 10 kg and 100 t
    wide = bc.Limits(math.pi / 2, math.pi / 2, math.pi / 2, -math.pi / 2, math.pi / 2, 10.0, 30_000.0, 1.0, 100.0)
    assert wide.input_bounds()["df"] == (-math.pi / 2, math.pi / 2)
    assert dataclasses.replace(AC, m=10.0).m == 10.0 and dataclasses.replace(AC, m=100_000.0).m == 100_000.0


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_a_mass_is_accepted_exactly_within_10_kg_to_100_t(m: float) -> None:
    if 10.0 <= m <= 100_000.0:
        assert dataclasses.replace(AC, m=m).m == m
    else:
        with pytest.raises(bc.AircraftDataError, match=r"mass\.m = .* is outside the valid range \[10, 100000\] kg"):
            dataclasses.replace(AC, m=m)


def test_integers_and_numpy_scalars_are_numbers_stored_as_floats(tmp_path: Path) -> None:
    ac = _load(tmp_path, _set("m", "2500").replace("n_min = 1500.0", "n_min = 1500"))
    assert (ac.m, ac.limits.n_min) == (2500.0, 1500.0)
    assert type(ac.m) is float and type(ac.limits.n_min) is float
    numpy_limits = dataclasses.replace(AC.limits, n_min=np.int64(1500))
    from_numpy = dataclasses.replace(AC, m=np.float32(2500.0), limits=numpy_limits)
    assert type(from_numpy.m) is float and type(from_numpy.limits.n_min) is float
    assert from_numpy.fingerprint == ac.fingerprint == dataclasses.replace(AC, m=2500.0).fingerprint


def test_a_binary_or_non_utf8_file_is_an_aircraft_data_error(tmp_path: Path) -> None:
    binary = tmp_path / "image.toml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xd8")
    with pytest.raises(bc.AircraftDataError, match=rf"^{re.escape(str(binary))}: not a UTF-8 text file \(byte 0: "):
        bc.Aircraft.from_toml(binary)
    latin1 = tmp_path / "latin1.toml"
    latin1.write_bytes(b'schema_version = 1\nname = "Beaver \xe9t\xe9"\n')  # "été" in Latin-1
    with pytest.raises(bc.AircraftDataError, match=rf"^{re.escape(str(latin1))}: not a UTF-8 text file"):
        bc.Aircraft.from_toml(latin1)


def test_a_missing_file_or_a_directory_is_an_aircraft_data_error_naming_the_path(tmp_path: Path) -> None:
    missing = tmp_path / "nowhere.toml"
    for path in (missing, tmp_path):
        expected = rf"^{re.escape(str(path))}: cannot read the aircraft data file: "
        with pytest.raises(bc.AircraftDataError, match=expected):
            bc.Aircraft.from_toml(path)


def _expected_fingerprint(text: str) -> str:
    """SHA-256 of a data file's numbers in SI units, computed here from the TOML text alone."""
    data = tomllib.loads(text)
    limits = {k.removesuffix("_deg"): math.radians(v) if k.endswith("_deg") else v for k, v in data["limits"].items()}
    numbers = {
        **data["geometry"],
        **data["mass"],
        **data["envelope"],
        "aero": data["aerodynamics"],
        "prop": {k: v for k, v in data["propulsion"].items() if k != "power"},
        "power": data["propulsion"]["power"],
        "limits": limits,
    }
    if data.get("actuators"):  # the [[actuators]] tables sorted by speed, every number a float

        def surface(table: dict[str, list[list[float]]]) -> dict[str, list[list[float]]]:
            return {key: [[float(v) for v in row] for row in rows] for key, rows in table.items()}

        numbers["actuators"] = [
            {"V": float(t["V"]), **{s: surface(t[s]) for s in ("elevator", "aileron", "rudder")}}
            for t in sorted(data["actuators"], key=lambda t: t["V"])
        ]
    return hashlib.sha256(json.dumps(numbers, sort_keys=True).encode()).hexdigest()


def test_fingerprint_is_the_hash_of_the_numbers_computed_once_per_instance() -> None:
    ac = bc.Aircraft.beaver()
    assert ac.fingerprint == _expected_fingerprint(BUNDLED)
    assert ac.fingerprint is ac.fingerprint  # the same str object: kept, not re-hashed on each access


def test_replace_gives_a_new_correct_fingerprint() -> None:
    ac = bc.Aircraft.beaver()
    original = ac.fingerprint  # computed and kept before the replace
    heavy = dataclasses.replace(ac, m=2500.0)
    assert heavy.fingerprint == _expected_fingerprint(_set("m", "2500.0")) != original
    narrow = dataclasses.replace(ac, limits=dataclasses.replace(ac.limits, pz_max=30.0))
    assert narrow.fingerprint == _expected_fingerprint(_set("pz_max", "30.0")) != original
    assert ac.fingerprint == original


# -- the [validity] section: the alpha and beta range of the aerodynamic data ----------------------
def _validity(alpha_min: str, alpha_max: str, beta_max: str) -> str:
    """The bundled file with the three [validity] values replaced (degrees, as TOML text)."""
    text = _edit(r"^alpha_min_deg = .*$", f"alpha_min_deg = {alpha_min}")
    text = re.sub(r"^alpha_max_deg = .*$", f"alpha_max_deg = {alpha_max}", text, count=1, flags=re.MULTILINE)
    return re.sub(r"^beta_max_deg = .*$", f"beta_max_deg = {beta_max}", text, count=1, flags=re.MULTILINE)


def test_validity_is_read_in_degrees_and_stored_in_radians(tmp_path: Path) -> None:
    bundled = bc.Aircraft.beaver()
    assert (bundled.alpha_min, bundled.alpha_max, bundled.beta_max) == pytest.approx((-5 * DEG, 20 * DEG, 15 * DEG))
    ac = _load(tmp_path, _validity("-4.5", "18", "12.0"))  # an integer is a number too
    assert (ac.alpha_min, ac.alpha_max, ac.beta_max) == pytest.approx((-4.5 * DEG, 18 * DEG, 12 * DEG), rel=1e-15)
    assert ac.alpha_range == (ac.alpha_min, ac.alpha_max)
    assert all(type(getattr(ac, k)) is float for k in ("alpha_min", "alpha_max", "beta_max"))


def test_a_file_without_validity_gets_minus_5_to_20_deg_and_15_deg(tmp_path: Path) -> None:
    without = _edit(r"^\[validity\]\n(?:.*_deg = .*\n){3}", "")
    assert "validity" not in tomllib.loads(without)
    ac = _load(tmp_path, without)
    assert (ac.alpha_min, ac.alpha_max, ac.beta_max) == pytest.approx((-5 * DEG, 20 * DEG, 15 * DEG), rel=1e-15)


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("alpha_min_deg", "-95.0", r"validity\.alpha_min_deg = -95\.0 is outside the valid range \[-90, 90\] deg$"),
        ("alpha_max_deg", "90.5", r"validity\.alpha_max_deg = 90\.5 is outside the valid range \[-90, 90\] deg$"),
        ("beta_max_deg", "0.0", r"validity\.beta_max_deg = 0\.0 is outside the valid range \[0\.1, 90\] deg$"),
        ("beta_max_deg", "-15.0", r"validity\.beta_max_deg = -15\.0 is outside the valid range \[0\.1, 90\] deg$"),
        ("beta_max_deg", "100.0", r"validity\.beta_max_deg = 100\.0 is outside the valid range \[0\.1, 90\] deg$"),
        ("alpha_min_deg", "nan", r"validity\.alpha_min_deg = nan is not finite; expected a number in the valid "),
        ("alpha_max_deg", '"20"', r"validity\.alpha_max_deg = '20' is not a number; expected one in the valid range"),
        ("beta_max_deg", "true", r"validity\.beta_max_deg = True is not a number"),
    ],
)
def test_validity_values_outside_their_range_are_refused_in_degrees(
    tmp_path: Path, key: str, value: str, message: str
) -> None:
    with pytest.raises(bc.AircraftDataError, match=message) as info:
        _load(tmp_path, _set(key, value))
    assert str(info.value).startswith(f"{tmp_path / 'variant.toml'}: ")


@pytest.mark.parametrize(("alpha_min", "alpha_max"), [("20.0", "20.0"), ("10.0", "-5.0"), ("90", "-90")])
def test_alpha_min_at_or_above_alpha_max_is_refused(tmp_path: Path, alpha_min: str, alpha_max: str) -> None:
    lo, hi = math.radians(float(alpha_min)), math.radians(float(alpha_max))
    expected = (
        rf"validity\.alpha_min = {re.escape(repr(lo))} rad must be below "
        rf"validity\.alpha_max = {re.escape(repr(hi))} rad$"
    )
    with pytest.raises(bc.AircraftDataError, match=expected):
        _load(tmp_path, _validity(alpha_min, alpha_max, "15.0"))
    with pytest.raises(bc.AircraftDataError, match=expected):
        dataclasses.replace(AC, alpha_min=lo, alpha_max=hi)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            _edit(r"^beta_max_deg = .*$", "\\g<0>\nbeta_min_deg = -15.0"),
            r"\[validity\]: unknown key\(s\) beta_min_deg; valid keys: alpha_min_deg, alpha_max_deg, beta_max_deg$",
        ),
        (
            _edit(r"^alpha_min_deg = .*$", "alpha_min = -0.0873"),  # radians under the name of the field
            r"\[validity\]: unknown key\(s\) alpha_min; missing key\(s\) alpha_min_deg; valid keys: alpha_min_deg",
        ),
        (_edit(r"^alpha_max_deg = .*\n", ""), r"\[validity\]: missing key\(s\) alpha_max_deg; valid keys: "),
        (
            _edit(r"^\[validity\]\n(?:.*_deg = .*\n){3}", "").replace("\nname = ", "\nvalidity = 15.0\nname = "),
            r"\[validity\] is not a table$",
        ),
    ],
)
def test_unknown_missing_or_misplaced_validity_keys_are_refused(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(bc.AircraftDataError, match=message):
        _load(tmp_path, text)


def test_the_validity_range_does_not_change_the_fingerprint(tmp_path: Path) -> None:
    # the hash is of the numbers of the model's equations and trims, computed here without [validity]
    narrow = _load(tmp_path, _validity("-2.0", "12.0", "5.0"))
    without = _load(tmp_path, _edit(r"^\[validity\]\n(?:.*_deg = .*\n){3}", ""))
    assert narrow.alpha_max != without.alpha_max
    assert narrow.fingerprint == without.fingerprint == AC.fingerprint == _expected_fingerprint(BUNDLED)


@given(
    st.floats(-math.pi, math.pi, allow_nan=False),
    st.floats(-math.pi, math.pi, allow_nan=False),
    st.floats(-0.1, math.pi, allow_nan=False),
)
def test_any_validity_range_within_90_deg_is_accepted_with_the_same_fingerprint(
    alpha_min: float, alpha_max: float, beta_max: float
) -> None:
    half = math.pi / 2
    valid = -half <= alpha_min < alpha_max <= half and math.radians(0.1) <= beta_max <= half
    if valid:
        ac = dataclasses.replace(AC, alpha_min=alpha_min, alpha_max=alpha_max, beta_max=beta_max)
        assert (ac.alpha_min, ac.alpha_max, ac.beta_max) == (alpha_min, alpha_max, beta_max)
        assert ac.fingerprint == AC.fingerprint
    else:
        with pytest.raises(bc.AircraftDataError, match=r"^validity\.(alpha_min|alpha_max|beta_max) = "):
            dataclasses.replace(AC, alpha_min=alpha_min, alpha_max=alpha_max, beta_max=beta_max)


# -- pickling (Dask sends aircraft data to its workers) and the to_dict form ----------------------
VARIANT = dataclasses.replace(
    AC,
    name="heavy Beaver",
    m=2600.0,
    Iy=7100.0,
    alpha_max=math.radians(18.0),
    aero={**AC.aero, "Cmq": -16.0},
    limits=dataclasses.replace(AC.limits, pz_max=30.0),
)


@pytest.mark.parametrize("protocol", range(pickle.HIGHEST_PROTOCOL + 1))
def test_an_aircraft_survives_pickling_with_every_field_and_its_fingerprint(protocol: int) -> None:
    copy_ = pickle.loads(pickle.dumps(VARIANT, protocol=protocol))
    assert copy_ == VARIANT and copy_ is not VARIANT
    assert copy_.to_dict() == VARIANT.to_dict()
    assert (copy_.name, copy_.m, copy_.aero["Cmq"], copy_.limits.pz_max, copy_.alpha_max) == (
        "heavy Beaver",
        2600.0,
        -16.0,
        30.0,
        math.radians(18.0),
    )
    assert (
        copy_.fingerprint
        == VARIANT.fingerprint
        == _expected_fingerprint(
            _set("m", "2600.0")
            .replace("Iy = 6928.93", "Iy = 7100.0")
            .replace("Cmq = -15.56", "Cmq = -16.0")
            .replace("pz_max = 36.0", "pz_max = 30.0")
        )
    )
    with pytest.raises(TypeError):
        copy_.aero["Cmq"] = 0.0  # type: ignore[index]  # the tables stay read-only


def test_copy_and_deepcopy_give_an_equal_aircraft() -> None:
    for copied in (copy.copy(VARIANT), copy.deepcopy(VARIANT)):
        assert copied == VARIANT and copied.fingerprint == VARIANT.fingerprint


def test_from_dict_inverts_to_dict_and_revalidates() -> None:
    data = VARIANT.to_dict()
    assert json.loads(json.dumps(data)) == data  # plain data
    assert bc.Aircraft.from_dict(data) == VARIANT
    assert bc.Aircraft.from_dict({**data, "limits": VARIANT.limits}) == VARIANT
    with pytest.raises(bc.AircraftDataError, match=r"^mass\.m = 5\.0 is outside the valid range \[10, 100000\] kg$"):
        bc.Aircraft.from_dict({**data, "m": 5.0})
    with pytest.raises(bc.AircraftDataError, match=r"^limits\.n_min = 2400\.0 must be below limits\.n_max = 2300"):
        bc.Aircraft.from_dict({**data, "limits": {**data["limits"], "n_min": 2400.0}})
    with pytest.raises(TypeError, match="wingspan"):
        bc.Aircraft.from_dict({**data, "wingspan": 14.63})


def test_a_deeply_nested_or_oversized_file_is_an_aircraft_data_error(tmp_path: Path) -> None:
    """The audit's toml-deep (a raw RecursionError) and a file above `MAX_FILE_BYTES` (read whole before)."""
    from beaver_cas.aircraft import MAX_FILE_BYTES

    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 200_000 + "]" * 200_000)
    with pytest.raises(bc.AircraftDataError, match=rf"^{re.escape(str(deep))}: not valid TOML: nested too deeply"):
        bc.Aircraft.from_toml(deep)
    assert MAX_FILE_BYTES == 1 << 20
    big = tmp_path / "big.toml"
    big.write_text(BUNDLED + "#" * MAX_FILE_BYTES)  # valid TOML (a comment), but above the limit
    limit = r"its .* bytes .* exceed the limit of 1048576 bytes \(1 MiB\)"
    with pytest.raises(bc.AircraftDataError, match=rf"big\.toml: cannot read the aircraft data file: {limit}"):
        bc.Aircraft.from_toml(big)
    exact = tmp_path / "exact.toml"
    exact.write_text(BUNDLED + "#" * (MAX_FILE_BYTES - len(BUNDLED.encode()) - 1) + "\n")
    assert exact.stat().st_size == MAX_FILE_BYTES
    assert bc.Aircraft.from_toml(exact).fingerprint == bc.Aircraft.beaver().fingerprint


# -- the [[actuators]] tables: the aircraft file owns its actuator models --------------------------
SURFACE_KEYS = {"elevator": "elv", "aileron": "ail", "rudder": "rud"}
"""The surfaces of an ActuatorSet and the matrix suffixes of FDC's actmod*.dat."""
SPEC_DC_GAINS = {"de": (1.848, 1.900, 1.963), "da": (1.662, 1.429, 1.196), "dr": (0.784, 0.661, 0.582)}
"""DC gain command -> deflection at 35, 45 and 55 m/s (spec autopilot.md §7.5)."""
PRE_ACTUATOR_FINGERPRINT = "c7dda1498d3b22899e115679a08761d36fb5737a843d0c4e3eb02ded683d586f"
"""The bundled Beaver's fingerprint before the file held actuators (the old example_point.json's)."""
LAG = ActuatorModel(A=[[-20.0]], B=[[20.0, 0.0]], C=[[1.0]], D=[[0.0, 0.0]])
"""A first-order lag 20/(s + 20) on the command, blind to the rate: DC gain 1, pole -20 rad/s."""
WITHOUT_ACTUATORS = BUNDLED[: BUNDLED.index("\n[[actuators]]")] + "\n"
"""The bundled file cut before its [[actuators]] tables."""


def _linear(block: bc.Controller) -> tuple[np.ndarray, ...]:
    """A, B, C, D of a block at the origin, from the Jacobians of its CasADi expressions."""
    x, u = ca.SX.sym("x", len(block.states)), ca.SX.sym("u", len(block.inputs))
    f, g = block.function(x, u)
    xu, zero = ca.vertcat(x, u), ca.DM.zeros(x.numel() + u.numel())
    pairs = ((f, x), (f, u), (g, x), (g, u))
    return tuple(
        np.asarray(ca.evalf(ca.substitute(ca.jacobian(e, v), xu, zero))).reshape(e.numel(), v.numel()) for e, v in pairs
    )


def _dc_gain(block: bc.Controller) -> float:
    A, B, C, D = _linear(block)
    return float((D - C @ np.linalg.solve(A, B))[0, 0])


def _tables(entries: list[dict[str, Any]]) -> str:
    """``Aircraft.to_dict()['actuators']`` as TOML [[actuators]] tables (JSON arrays are TOML arrays)."""
    lines = []
    for entry in entries:
        lines += ["[[actuators]]", f"V = {entry['V']!r}"]
        for surface in SURFACE_KEYS:
            lines.append(f"[actuators.{surface}]")
            lines += [f"{key} = {json.dumps(rows)}" for key, rows in entry[surface].items()]
    return "\n".join(lines) + "\n"


def test_the_bundled_actuator_models_are_fdcs_stored_ones() -> None:
    assert list(AC.actuators) == [35.0, 45.0, 55.0]
    for V, models in AC.actuators.items():
        stored = REFERENCE["actuator_models"][f"actmod{V:.0f}.dat"]
        for surface, key in SURFACE_KEYS.items():
            for m in "ABCD":
                expected = tuple(tuple(float(v) for v in row) for row in stored[f"{m}{key}"])
                assert getattr(getattr(models, surface), m) == expected, (V, surface, m)


@pytest.mark.parametrize(("index", "V"), [(0, 35), (1, 45), (2, 55.0)])
def test_the_bundled_actuator_blocks_have_fdcs_dc_gains_at_every_speed(index: int, V: float) -> None:
    """The blocks `actuators.fdc` builds from the file, the aileron output doubled, against spec §7.5."""
    gains = {block.outputs[0]: _dc_gain(block) for block in actuators.fdc(V)}
    assert {s: round(g, 3) for s, g in gains.items()} == {s: g[index] for s, g in SPEC_DC_GAINS.items()}


def test_the_actuator_section_round_trips(tmp_path: Path) -> None:
    plain = AC.to_dict()["actuators"]
    assert plain == tomllib.loads(BUNDLED)["actuators"]  # the file's tables, number for number
    assert json.loads(json.dumps(plain)) == plain
    assert bc.Aircraft.from_dict(AC.to_dict()).actuators == AC.actuators
    assert bc.Aircraft.from_dict({**AC.to_dict(), "actuators": AC.actuators}) == AC
    assert bc.Aircraft(**{**AC.to_dict(), "limits": AC.limits}) == AC  # the constructor takes the list too
    copied = pickle.loads(pickle.dumps(AC))
    assert copied.actuators == AC.actuators and copied.fingerprint == AC.fingerprint
    written = _load(tmp_path, WITHOUT_ACTUATORS + _tables(plain))
    assert written == AC and written.fingerprint == AC.fingerprint
    # the tables in another order, integers for the zeros: the same models, sorted by speed, the same fingerprint
    shuffled = _tables([plain[2], plain[0], plain[1]]).replace("[0.0, 0.0]]", "[0, 0]]")
    assert "[0, 0]]" in shuffled
    other = _load(tmp_path, WITHOUT_ACTUATORS + shuffled)
    assert list(other.actuators) == [35.0, 45.0, 55.0] and other.actuators == AC.actuators
    assert other.fingerprint == AC.fingerprint
    assert type(other.actuators[45.0].elevator.D[0][0]) is float
    with pytest.raises(TypeError):
        other.actuators[40.0] = other.actuators[45.0]  # type: ignore[index]  # read-only


def test_the_fingerprint_covers_the_actuator_models(tmp_path: Path) -> None:
    assert AC.fingerprint == _expected_fingerprint(BUNDLED) != PRE_ACTUATOR_FINGERPRINT
    # without actuator models: the fingerprint the data had before the file held them
    without = _load(tmp_path, WITHOUT_ACTUATORS)
    assert without.actuators == {} and without.fingerprint == PRE_ACTUATOR_FINGERPRINT
    assert dataclasses.replace(AC, actuators={}).fingerprint == PRE_ACTUATOR_FINGERPRINT
    # one number of one model changed, in the file or by replace
    text = _edit(r"^C = \[\[0\.0, 83\.87529162920121, 0\.0\]\]$", "C = [[0.0, 80.0, 0.0]]")  # the 45 m/s aileron
    models = AC.actuators[45.0]
    aileron = dataclasses.replace(models.aileron, C=[[0.0, 80.0, 0.0]])
    replaced = dataclasses.replace(AC, actuators={**AC.actuators, 45.0: dataclasses.replace(models, aileron=aileron)})
    assert _load(tmp_path, text).fingerprint == replaced.fingerprint == _expected_fingerprint(text) != AC.fingerprint
    assert replaced.actuators[45.0].aileron.C == ((0.0, 80.0, 0.0),)


FIRST_A_ROW = r"^    \[-10\.950988937452216, 7\.724574326492542, 22\.099426571460153\],$"
"""The first row of the first model's A (the elevator at 35 m/s)."""
MIDDLE_ROW = r"^    \[0\.0, 0\.0, 1\.0\],$"
"""The middle row of that A."""
AT_35 = r"\[\[actuators\]\] #1 \(V = 35 m/s\): "


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            _edit(r"^D = \[\[0\.0, 0\.0\]\]$", "D = [[0.0, 0.0, 0.0]]"),
            AT_35 + r"elevator\.D has shape 1x3; expected 1x2 \(A n x n, B n x 2, C 1 x n, D 1 x 2 for n = 3 states",
        ),
        (
            _edit(r"^C = \[\[0\.0, 57\.29577951308232, 0\.0\]\]$", "C = [[0.0, 57.3, 0.0], [0.0, 0.0, 0.0]]"),
            AT_35 + r"elevator\.C has shape 2x3; expected 1x3 ",
        ),
        (_edit(MIDDLE_ROW + r"\n", ""), AT_35 + r"elevator\.A has shape 2x3; expected 2x2 "),
        (
            _edit(r"^    \[25\.156772968805655, 0\.0025143963433869195\],$", "    [25.2, 0.0025, 1.0],"),
            AT_35
            + r"elevator\.B = \[\[25\.2, 0\.0025, 1\.0\], \[0\.0, 0\.0\], .*\]\] is not a matrix: its rows differ",
        ),
        (
            _edit(r"^C = \[\[0\.0, 57\.29577951308232, 0\.0\]\]$", "C = [0.0, 57.3, 0.0]"),
            AT_35 + r"elevator\.C = \[0\.0, 57\.3, 0\.0\] is not a matrix \(a non-empty array of non-empty rows\)$",
        ),
        (
            _edit(r"^D = \[\[0\.0, 0\.0\]\]$", "D = [[0.0, 0.0]]\nE = [[1.0]]"),
            AT_35 + r"\[actuators\.elevator\]: unknown key\(s\) E; valid keys: A, B, C, D$",
        ),
        (
            _edit(r"^D = \[\[0\.0, 0\.0\]\]$", ""),
            AT_35 + r"\[actuators\.elevator\]: missing key\(s\) D; valid keys: A, ",
        ),
        (
            _edit(r"^V = 35\.0 .*$", "V = 35.0\ntau = 0.1"),
            r"\[\[actuators\]\] #1: unknown key\(s\) tau; valid keys: V, elevator, aileron, rudder$",
        ),
        (
            _edit(r"^\[actuators\.rudder\]", "[actuators.rudder_]"),
            r"\[\[actuators\]\] #1: unknown key\(s\) rudder_; missing key\(s\) rudder; valid keys: V, elevator, ",
        ),
        (_edit(r"^V = 35\.0 .*$", ""), r"\[\[actuators\]\] #1: missing key\(s\) V; valid keys: V, elevator, aileron, "),
        (
            _edit(FIRST_A_ROW, "    [5.0, 0.0, 0.0],"),
            AT_35 + r"elevator\.A has the eigenvalue 5\+0j, whose real part is not negative: the .* is not stable$",
        ),
        (_edit(MIDDLE_ROW, "    [0.0, nan, 1.0],"), AT_35 + r"elevator\.A\[1\]\[1\] = nan is not finite$"),
        (_edit(MIDDLE_ROW, "    [0.0, -inf, 1.0],"), AT_35 + r"elevator\.A\[1\]\[1\] = -inf is not finite$"),
        (_edit(MIDDLE_ROW, '    [0.0, "0", 1.0],'), AT_35 + r"elevator\.A\[1\]\[1\] = '0' is not a number$"),
        (_edit(MIDDLE_ROW, "    [0.0, true, 1.0],"), AT_35 + r"elevator\.A\[1\]\[1\] = True is not a number$"),
        (
            _edit(r"^V = 55\.0 .*$", "V = 45.0"),
            r"\[\[actuators\]\] #3: actuators\.V = 45\.0 m/s repeats the speed of \[\[actuators\]\] #2; give each",
        ),
        (_edit(r"^V = 55\.0 .*$", "V = 45"), r"\[\[actuators\]\] #3: actuators\.V = 45\.0 m/s repeats the speed of "),
        (
            _edit(r"^V = 35\.0 .*$", "V = 0.0"),
            r"\[\[actuators\]\] #1: actuators\.V = 0\.0 is outside the valid range \[1, 300\] m/s$",
        ),
        (_edit(r"^V = 35\.0 .*$", "V = -35.0"), r"\[\[actuators\]\] #1: actuators\.V = -35\.0 is outside the valid "),
        (_edit(r"^V = 35\.0 .*$", 'V = "35"'), r"\[\[actuators\]\] #1: actuators\.V = '35' is not a number"),
        (
            WITHOUT_ACTUATORS.replace("\n[geometry]", "actuators = 5\n[geometry]", 1),
            r"actuators = 5 is not an array of tables \(\[\[actuators\]\], one per speed\)$",
        ),
        (
            WITHOUT_ACTUATORS.replace("\n[geometry]", "actuators = [5]\n[geometry]", 1),
            r"\[\[actuators\]\] #1 = 5 is not a table$",
        ),
    ],
)
def test_bad_actuator_tables_are_refused_naming_the_file_table_and_field(
    tmp_path: Path, text: str, message: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(bc.AircraftDataError, match=message) as info:
        bc.Aircraft.from_toml(path)
    assert str(info.value).startswith(f"{path}: ")


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (
            lambda: ActuatorModel(A=[[0.0]], B=[[1.0, 0.0]], C=[[1.0]], D=[[0.0, 0.0]]),
            r"^A has the eigenvalue 0\+0j, whose real part is not negative: the actuator model is not stable$",
        ),
        (
            lambda: ActuatorModel(A=[[-1.0, 0.0], [0.0, 1e-9]], B=[[1.0, 0.0]] * 2, C=[[1.0, 0.0]], D=[[0.0, 0.0]]),
            r"^A has the eigenvalue 1e-09\+0j, whose real part is not negative",
        ),
        (lambda: ActuatorModel(A=[[-1.0]], B=[[1.0, 0.0]], C=[[1.0]], D=[[0.0]]), r"^D has shape 1x1; expected 1x2 "),
        (lambda: ActuatorModel(A=[[-1.0]], B=[[1.0]], C=[[1.0]], D=[[0.0, 0.0]]), r"^B has shape 1x1; expected 1x2 "),
        (
            lambda: ActuatorModel(A=[[-1.0]], B=[[1.0, 0.0]], C=[[1.0, 0.0]], D=[[0.0, 0.0]]),
            r"^C has shape 1x2; expected 1x1 ",
        ),
        (lambda: ActuatorModel(A=[], B=[[1.0, 0.0]], C=[[1.0]], D=[[0.0, 0.0]]), r"^A = \[\] is not a matrix"),
        (lambda: ActuatorModel(A=[[]], B=[[1.0, 0.0]], C=[[1.0]], D=[[0.0, 0.0]]), r"^A = \[\[\]\] is not a matrix"),
        (lambda: ActuatorModel(A="-1", B=[[1.0, 0.0]], C=[[1.0]], D=[[0.0, 0.0]]), r"^A = '-1' is not a matrix"),
        (
            lambda: ActuatorModel(A=np.array([-1.0]), B=[[1.0, 0.0]], C=[[1.0]], D=[[0.0, 0.0]]),
            r"^A = \[-1\.0\] is not a matrix",
        ),
        (
            lambda: ActuatorModel(A=[[-1.0]], B=[[1.0, np.nan]], C=[[1.0]], D=[[0.0, 0.0]]),
            r"^B\[0\]\[1\] = nan is not finite$",
        ),
        (
            lambda: ActuatorModel(A=[[-(10**400)]], B=[[1.0, 0.0]], C=[[1.0]], D=[[0.0, 0.0]]),
            r"^A\[0\]\[0\] = -1000.* is not finite$",
        ),
        (
            lambda: ActuatorModel(A=[[-1.0]], B=[[1.0, 0.0]], C=[[1.0]], D=[[0.0, 1j]]),
            r"^D\[0\]\[1\] = 1j is not a num",
        ),
        (
            lambda: ActuatorModel(
                A=[[-1e308, 1e308], [1e308, -1e308]], B=[[1.0, 0.0]] * 2, C=[[1.0, 0.0]], D=[[0.0] * 2]
            ),
            r"^A = \(\(-1e\+308, 1e\+308\), \(1e\+308, -1e\+308\)\): its eigenvalues overflow \(\[",
        ),
        (lambda: ActuatorSet(LAG, LAG, "lag"), r"^rudder = 'lag' is not an ActuatorModel$"),
        (lambda: dataclasses.replace(AC, actuators={45.0: "lags"}), r"^actuators\[45\.0\] = 'lags' is not an Actuat"),
        (
            lambda: dataclasses.replace(AC, actuators={0.5: AC.actuators[45.0]}),
            r"^actuators\.V = 0\.5 is outside the valid range \[1, 300\] m/s$",
        ),
        (lambda: dataclasses.replace(AC, actuators={math.nan: AC.actuators[45.0]}), r"^actuators\.V = nan is not fin"),
        (lambda: dataclasses.replace(AC, actuators={True: AC.actuators[45.0]}), r"^actuators\.V = True is not a num"),
        (
            lambda: dataclasses.replace(AC, actuators=[AC.actuators[45.0]]),
            r"^\[\[actuators\]\] #1 = ActuatorSet\(elevator=ActuatorModel\(.* is not a table$",
        ),
        (
            lambda: dataclasses.replace(AC, actuators="lags"),
            r"^actuators = 'lags' is not a mapping of airspeed \[m/s\] to ActuatorSet, nor a list of tables$",
        ),
        (
            lambda: bc.Aircraft.from_dict(
                {**AC.to_dict(), "actuators": [{**AC.to_dict()["actuators"][1], "elevator": 5}]}
            ),
            r"^\[\[actuators\]\] #1 \(V = 45 m/s\): elevator = 5 is not a table of A, B, C, D$",
        ),
        (
            lambda: bc.Aircraft.from_dict({**AC.to_dict(), "actuators": [{"V": 45.0}]}),
            r"^\[\[actuators\]\] #1: missing key\(s\) elevator, aileron, rudder; valid keys: V, elevator, aileron, rud",
        ),
        (lambda: dataclasses.replace(LAG, A=[[1.0]]), r"^A has the eigenvalue 1\+0j, whose real part is not negative"),
    ],
)
def test_building_or_replacing_actuator_models_refuses_bad_data(build: Any, message: str) -> None:
    with pytest.raises(bc.AircraftDataError, match=message):
        build()


@given(st.floats(-1e6, 1e6))
def test_a_first_order_actuator_is_accepted_exactly_when_its_pole_is_negative(pole: float) -> None:
    def lag() -> ActuatorModel:
        return ActuatorModel(A=[[pole]], B=[[1.0, 0.0]], C=[[1.0]], D=[[0.0, 0.0]])

    if pole < 0.0:
        assert ((pole,),) == lag().A
    else:
        with pytest.raises(bc.AircraftDataError, match="not stable"):
            lag()


def test_actuator_models_take_arrays_and_are_frozen_comparable_and_hashable() -> None:
    arrays = ActuatorModel(A=np.array([[-20.0]]), B=np.array([[20, 0]]), C=np.eye(1), D=np.zeros((1, 2)))
    assert arrays == LAG and hash(arrays) == hash(LAG) and type(arrays.B[0][0]) is float
    assert [m.tolist() for m in LAG.arrays()] == [[[-20.0]], [[20.0, 0.0]], [[1.0]], [[0.0, 0.0]]]
    assert ActuatorSet(LAG, LAG, LAG) == ActuatorSet(arrays, arrays, arrays)
    with pytest.raises(dataclasses.FrozenInstanceError):
        LAG.A = ((-1.0,),)  # type: ignore[misc]


@pytest.fixture(scope="module")
def lagged() -> bc.BeaverModel:
    """The Beaver with first-order actuators (`LAG`) at 40 m/s only."""
    return bc.BeaverModel(dataclasses.replace(AC, name="lagged Beaver", actuators={40.0: ActuatorSet(LAG, LAG, LAG)}))


def test_other_actuator_numbers_give_other_actuator_blocks(lagged: bc.BeaverModel) -> None:
    blocks = actuators.fdc(40, aircraft=lagged.aircraft)
    assert [(b.name, b.inputs, b.outputs, len(b.states)) for b in blocks] == [
        ("de_actuator", ("de_cmd", "qcV"), ("de",), 1),
        ("da_actuator", ("da_cmd", "pb2V"), ("da",), 1),
        ("dr_actuator", ("dr_cmd", "rb2V"), ("dr",), 1),
    ]
    for block in blocks:
        A, B, C, D = _linear(block)
        assert A.tolist() == [[-20.0]] and B.tolist() == [[20.0, 0.0]] and D.tolist() == [[0.0, 0.0]]
        assert C.tolist() == [[2.0 if block.outputs == ("da",) else 1.0]]  # FDC's aileron output doubled
    assert [b.key for b in actuators.fdc(40.0, aircraft=lagged)] == [b.key for b in blocks]  # a model: its aircraft
    assert [len(b.states) for b in actuators.fdc(45)] == [3, 3, 3]  # the bundled Beaver's by default
    assert [b.key for b in actuators.fdc(45, aircraft=bc.default_model())] == [b.key for b in actuators.fdc(45)]


def test_a_speed_the_aircraft_holds_no_actuators_for_is_refused_listing_its_speeds(lagged: bc.BeaverModel) -> None:
    held = r"^V = 45 m/s must be a speed of the actuator models of 'lagged Beaver': 40 m/s$"
    with pytest.raises(bc.ParameterError, match=held) as info:
        actuators.fdc(45, aircraft=lagged)
    assert (info.value.parameter, info.value.value) == ("V", 45)
    with pytest.raises(bc.ParameterError, match=r"^V = 40 m/s must be a speed of .*'DHC-2 Beaver PH-VTH': 35, 45, 55"):
        actuators.fdc(40)
    bare = dataclasses.replace(AC, actuators={})
    with pytest.raises(bc.ParameterError, match=r"^V = 45 m/s: the aircraft data 'DHC-2 Beaver PH-VTH' hold no actuat"):
        actuators.fdc(45, aircraft=bare)
    for bad in ("45", True, math.nan):
        with pytest.raises(bc.ParameterError, match="^V = "):
            actuators.fdc(bad, aircraft=lagged)  # type: ignore[arg-type]
    kinds = r"^aircraft = 'beaver.toml' must be an Aircraft, a BeaverModel"
    with pytest.raises(bc.ParameterTypeError, match=kinds) as err:
        actuators.fdc(45, aircraft="beaver.toml")  # type: ignore[arg-type]
    assert err.value.parameter == "aircraft"


def test_the_autopilot_flies_the_actuators_of_its_points_aircraft(lagged: bc.BeaverModel) -> None:
    condition = bc.WingsLevel(45.0, 1000.0)
    point, bundled = bc.trim(condition, model=lagged), bc.trim(condition)
    assert np.array_equal(point.x, bundled.x) and np.array_equal(point.u, bundled.u)  # actuators do not change trims
    ap = Autopilot(point, ("PAH", "RAH"), actuator_speed=40, model=lagged)
    assert ap.model is lagged and ap.actuator_speed == 40
    fitted = [b for b in ap.controllers() if b.name.endswith("_actuator")]
    assert [b.key for b in fitted] == [b.key for b in actuators.fdc(40, aircraft=lagged)]
    stock = [b for b in Autopilot(bundled, ("PAH", "RAH")).controllers() if b.name.endswith("_actuator")]
    assert [len(b.states) for b in fitted] == [1, 1, 1] and [len(b.states) for b in stock] == [3, 3, 3]
    # simulate runs the point's model (another model refuses the point): other actuators, another elevator
    step = {"theta_ref": signals.step(0.01, 0.0)}
    de_lagged = ap.simulate(0.5, inputs=step)["de"]
    de_stock = Autopilot(bundled, ("PAH", "RAH")).simulate(0.5, inputs=step)["de"]
    assert np.max(np.abs(de_lagged - de_stock)) > 1e-4
    held = r"^actuator_speed = 45 m/s must be a speed of the actuator models of 'lagged Beaver': 40 m/s$"
    with pytest.raises(bc.ParameterError, match=held) as info:
        Autopilot(point, ("PAH", "RAH"), model=lagged)
    assert info.value.parameter == "actuator_speed"
    with pytest.raises(bc.AircraftMismatchError, match="pass model=BeaverModel"):
        Autopilot(point, ("PAH", "RAH"), actuator_speed=40)  # the bundled model: not the point's
    with pytest.raises(bc.AircraftMismatchError, match="pass model=BeaverModel"):
        Autopilot(bundled, ("PAH", "RAH"), actuator_speed=40, model=lagged)
    with pytest.raises(bc.ParameterTypeError, match="^model = ") as wrong:
        Autopilot(point, ("PAH", "RAH"), model=lagged.aircraft)  # type: ignore[arg-type]
    assert wrong.value.parameter == "model"
