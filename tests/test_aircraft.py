"""Aircraft data: the bundled file, derived inertia parameters and refusal of bad data."""

from __future__ import annotations

import dataclasses
import math
import re
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import beaver_cas as bc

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
        (_edit(r"^CXq = .*$", ""), "missing coefficient.*CXq"),
        (_edit(r"^Cmq = .*$", 'Cmq = "large"'), r"aerodynamics\.Cmq = 'large' is not a number"),
        (_edit(r"^Cnr = .*$", "Cnr = true"), r"aerodynamics\.Cnr = True is not a number"),
        (_edit(r"^CZdpt = .*$", "CZdpt = nan"), r"propulsion\.CZdpt = nan is not finite"),
        (_edit(r"^C2 = .*$", "C2 = 191.18\nC3 = 1.0"), "unknown coefficient.*C3"),
        (_edit(r"^m = .*$", "m = 0.0"), r"mass\.m = 0\.0 must be > 0"),
        (_edit(r"^m = .*$", "m = -5.0"), r"mass\.m = -5\.0 must be > 0"),
        (_edit(r"^Iz = .*$", "Iz = 20000.0"), "triangle inequality"),
        (_edit(r"^Jxz = .*$", "Jxz = 9000.0"), "not positive definite"),
        (_edit(r"^S = .*$", ""), r"missing field geometry\.S"),
        (_edit(r"^\[envelope\].*$", "[envelope_]"), r"missing section \[envelope\]"),
        (_edit(r"^V_max = .*$", "V_max = 30.0"), "V_min < V_max"),
        (_edit(r"^pz_max = .*$", "pz_max = 5.0"), r"limits\.pz_min = 10\.0 must be below limits\.pz_max = 5\.0"),
        (_edit(r"^de_max_deg = .*$", "de_max_deg = 0.0"), r"limits\.de_max = 0\.0 must be > 0"),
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
