"""ILS and VOR against hand-computed geometry, the ICAO table, noise theory, and the graph."""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.linalg import solve_continuous_lyapunov

import beaver_cas as bc
from beaver_cas.nav import I_MAX, nav_function

DEG = math.pi / 180.0
ILS = bc.ILS()  # threshold (20000, -100, 0), runway heading north, LOC 2200 m, GS 300 m / 100 m left, 3 deg
TAN3 = math.tan(3 * DEG)


def sig(ils: bc.ILS, xe: float, ye: float, H: float) -> dict[str, float]:
    return {k: float(v) for k, v in ils.signals(xe, ye, H).items()}


def test_sensitivities() -> None:
    assert ILS.S_gs == pytest.approx(625 / (3 * DEG)) == pytest.approx(11936.6, abs=0.1)
    assert ILS.S_loc == pytest.approx(3080.0)
    assert ILS.gamma_gs == pytest.approx(-3 * DEG)


def test_on_the_centreline_and_glide_path() -> None:
    # 4 km before the GS antenna, on the glide path (R_gs includes the 100 m lateral offset)
    x_f = -3700.0
    R_gs = math.hypot(300.0 - x_f, 100.0)
    s = sig(ILS, 20000.0 + x_f, -100.0, R_gs * TAN3)
    assert s["xf"] == pytest.approx(x_f) and s["yf"] == 0.0
    assert s["R_gs"] == pytest.approx(R_gs) and s["R_loc"] == pytest.approx(2200.0 - x_f)
    assert s["eps_gs"] == pytest.approx(0.0, abs=1e-15) and s["i_gs"] == pytest.approx(0.0, abs=1e-10)
    assert s["Gamma_loc"] == 0.0 and s["i_loc"] == 0.0 and s["d_gs"] == pytest.approx(0.0, abs=1e-9)
    assert s["Gamma_gs"] == pytest.approx(math.asin(100.0 / R_gs))
    assert s["loc_flag"] == 0.0 and s["gs_flag"] == 0.0


@pytest.mark.parametrize("dh", [10.0, -10.0])
def test_above_and_below_the_glide_path(dh: float) -> None:
    x_f = -3700.0
    R_gs = math.hypot(300.0 - x_f, 100.0)
    s = sig(ILS, 20000.0 + x_f, -100.0, R_gs * TAN3 + dh)
    expected = -3 * DEG + math.atan((R_gs * TAN3 + dh) / R_gs)
    assert s["eps_gs"] == pytest.approx(expected, rel=1e-12) and math.copysign(1, s["eps_gs"]) == math.copysign(1, dh)
    assert s["i_gs"] == pytest.approx(ILS.S_gs * expected, rel=1e-12)
    assert s["d_gs"] == pytest.approx(dh * math.cos(3 * DEG), rel=1e-9)


@pytest.mark.parametrize("dy", [50.0, -50.0])
def test_left_and_right_of_the_centreline(dy: float) -> None:
    s = sig(ILS, 20000.0 - 5000.0, -100.0 + dy, 300.0)
    R_loc = math.hypot(dy, 7200.0)
    assert s["Gamma_loc"] == pytest.approx(math.asin(dy / R_loc), rel=1e-12)  # positive right (east)
    assert s["i_loc"] == pytest.approx(3080.0 * math.asin(dy / R_loc), rel=1e-12)


def test_at_the_threshold_and_beyond_the_antennas() -> None:
    s = sig(ILS, 20000.0, -100.0, 0.0)
    assert (s["xf"], s["yf"], s["hf"]) == (0.0, 0.0, 0.0)
    assert s["eps_gs"] == pytest.approx(-3 * DEG) and s["i_gs"] == -150.0  # far below: saturated
    beyond = sig(ILS, 20000.0 + 3000.0, -100.0 + 20.0, 50.0)  # past the LOC antenna at 2200 m
    assert beyond["R_loc"] == pytest.approx(math.hypot(20.0, 800.0))
    assert beyond["Gamma_loc"] == pytest.approx(math.asin(20.0 / math.hypot(20.0, 800.0)))
    assert beyond["R_gs"] == pytest.approx(math.hypot(2700.0, 120.0))


def test_saturation_of_the_currents() -> None:
    far_right = sig(ILS, 20000.0 - 5000.0, 2000.0, 300.0)
    far_left = sig(ILS, 20000.0 - 5000.0, -2000.0, 300.0)
    high = sig(ILS, 20000.0 - 5000.0, -100.0, 2000.0)
    assert far_right["i_loc"] == 150.0 and far_left["i_loc"] == -150.0 and high["i_gs"] == 150.0


@pytest.mark.parametrize("heading_deg", [90.0, 225.0, -30.0])
def test_other_runway_headings(heading_deg: float) -> None:
    h = heading_deg * DEG
    ils = bc.ILS(runway_heading=h, threshold=(1000.0, 2000.0, 50.0))
    # 3 km before the threshold on the extended centreline, 40 m to the right, 200 m up
    along, right = -3000.0, 40.0
    xe = 1000.0 + along * math.cos(h) - right * math.sin(h)
    ye = 2000.0 + along * math.sin(h) + right * math.cos(h)
    s = sig(ils, xe, ye, 250.0)
    assert (s["xf"], s["yf"], s["hf"]) == pytest.approx((along, right, 200.0))
    assert s["Gamma_loc"] == pytest.approx(math.asin(right / math.hypot(right, 2200.0 - along)))


def test_coverage_flags_use_nautical_miles_and_absolute_angles() -> None:
    nm = 1852.0
    inside = sig(ILS, 20000.0 - 9 * nm, -100.0, 800.0)
    assert inside["loc_flag"] == 0.0 and inside["gs_flag"] == 0.0
    gs_far = sig(ILS, 20000.0 - 11 * nm, -100.0, 800.0)
    assert gs_far["gs_flag"] == 1.0 and gs_far["loc_flag"] == 0.0
    # 20° to the LEFT at 18 NM from the localiser: outside (|Γ| > 10° beyond 17 NM)
    R = 18 * nm
    left = sig(ILS, 20000.0 + 2200.0 - R * math.cos(20 * DEG), -100.0 - R * math.sin(20 * DEG), 1000.0)
    assert left["Gamma_loc"] < 0 and left["loc_flag"] == 1.0
    assert sig(ILS, 20000.0 - 26 * nm, -100.0, 1000.0)["loc_flag"] == 1.0
    wide = sig(ILS, 20000.0 - 1000.0, -100.0 - 1200.0, 100.0)  # |Γ_gs| > 8°
    assert wide["gs_flag"] == 1.0


@pytest.mark.parametrize(
    ("category", "d_loc", "d_gs", "k_loc", "k_gs"),
    [(1, 14.70, -46.875, 1.17, 1.25), (2, 10.50, -46.875, 1.17, 1.20), (3, 4.20, -25.0, 1.10, 1.15)],
)
def test_icao_steady_errors(category: int, d_loc: float, d_gs: float, k_loc: float, k_gs: float) -> None:
    errors = bc.ILSErrors(category)  # type: ignore[arg-type]
    got_loc, got_kloc = errors.localiser(ILS)
    got_gs, got_kgs = errors.glideslope(ILS)
    assert got_loc == pytest.approx(d_loc, abs=0.005) and got_gs == pytest.approx(d_gs, rel=1e-12)
    assert (got_kloc, got_kgs) == pytest.approx((k_loc, k_gs))
    # on the centreline and the glide path the receiver shows K (0 + Δi)
    x_f = -3700.0
    R_gs = math.hypot(300.0 - x_f, 100.0)
    s = sig(bc.ILS(errors=errors), 20000.0 + x_f, -100.0, R_gs * TAN3)
    assert s["i_loc"] == pytest.approx(k_loc * got_loc) and s["i_gs"] == pytest.approx(k_gs * got_gs)
    half = bc.ILSErrors(category, sensitivity_percent=50.0, misalignment_percent=50.0)  # type: ignore[arg-type]
    assert half.localiser(ILS)[0] == pytest.approx(got_loc / 2)
    assert half.glideslope(ILS)[1] == pytest.approx(1 + (k_gs - 1) / 2)
    with pytest.raises(ValueError, match="category = 4"):
        bc.ILSErrors(4)  # type: ignore[arg-type]


def h2_variance(tf) -> float:  # type: ignore[no-untyped-def]
    """Output variance of a stable filter driven by unit two-sided white noise (Lyapunov)."""
    import control

    ss = control.ss(tf)
    P = solve_continuous_lyapunov(ss.A, -ss.B @ ss.B.T)
    return float((ss.C @ P @ ss.C.T)[0, 0])


def test_noise_filters_and_their_standard_deviations() -> None:
    agard = bc.ils_noise_filters("agard", V=40.0, loc_sigma=15.0, loc_L=130.0, gs_sigma=15.0, gs_L=85.0)
    assert h2_variance(agard["loc"]) == pytest.approx(15.0**2, rel=1e-12)
    assert h2_variance(agard["gs"]) == pytest.approx(15.0**2, rel=1e-12)
    nasa = bc.ils_noise_filters("nasa")
    assert float(np.real(nasa["loc"].dcgain())) == pytest.approx(5 * 1.5 / (0.35 * 10))
    assert float(np.real(nasa["gs"].dcgain())) == pytest.approx(3.9875 / 0.25)
    for filters, sample_time in ((agard, 0.05), (nasa, 0.01)):
        out = bc.ils_noise(20000.0, sample_time, seed=5, filters=filters)
        for name in ("loc", "gs"):
            assert out[name].std() == pytest.approx(math.sqrt(h2_variance(filters[name])), rel=0.06)
    a, b = bc.ils_noise(100.0, seed=1), bc.ils_noise(100.0, seed=1)
    np.testing.assert_array_equal(a["loc"], b["loc"])
    assert np.abs(a["gs"] - bc.ils_noise(100.0, seed=2)["gs"]).max() > 1.0
    rate = bc.ILS.rate_filter()
    assert rate.num[0][0].tolist() == [1.0, 0.0] and rate.den[0][0].tolist() == [1.0, 1.0]  # s/(s+1)


VOR = bc.VOR(x=1000.0, y=2000.0, H=0.0, course=0.0)


@pytest.mark.parametrize(
    ("dx", "dy", "qdr_deg"),
    [
        (100.0, 100.0, 45.0),
        (-100.0, 100.0, 135.0),
        (-100.0, -100.0, 225.0),
        (100.0, -100.0, 315.0),
        (1000.0, -1.0, 360.0 - math.degrees(math.atan(1e-3))),
        (1000.0, 1.0, math.degrees(math.atan(1e-3))),
    ],
)
def test_vor_bearing_in_all_quadrants_and_across_north(dx: float, dy: float, qdr_deg: float) -> None:
    s = VOR.signals(1000.0 + dx, 2000.0 + dy, 500.0, 0.0)
    assert float(s["qdr"]) == pytest.approx(qdr_deg * DEG, rel=1e-12)
    assert float(s["R_vor"]) == pytest.approx(math.hypot(dx, dy))


def test_vor_course_deviation_wraps_and_saturates() -> None:
    north_west = (1000.0 + 1000.0, 2000.0 - 1000.0 * math.tan(2 * DEG))  # radial 358°
    course2 = bc.VOR(1000.0, 2000.0, 0.0, course=2 * DEG)
    assert float(course2.signals(*north_west, 0.0, 0.0)["Gamma_vor"]) == pytest.approx(4 * DEG)
    course20 = bc.VOR(1000.0, 2000.0, 0.0, course=20 * DEG)
    assert float(course20.signals(*north_west, 0.0, 0.0)["Gamma_vor"]) == pytest.approx(10 * DEG)
    erred = bc.VOR(1000.0, 2000.0, 0.0, course=2 * DEG, error_percent=5.0)
    assert float(erred.signals(*north_west, 0.0, 0.0)["Gamma_vor"]) == pytest.approx(4.2 * DEG)


def test_vor_to_from_cone_and_range() -> None:
    east_of_station = (1000.0, 2000.0 + 5000.0)  # radial 090
    assert float(VOR.signals(*east_of_station, 500.0, -90 * DEG)["to_from"]) == 1.0  # flying west: to
    assert float(VOR.signals(*east_of_station, 500.0, 90 * DEG)["to_from"]) == 0.0  # flying east: from
    assert float(VOR.signals(1000.0 + 100.0, 2000.0, 1000.0, 0.0)["cone_flag"]) == 1.0  # 84° elevation
    assert float(VOR.signals(1000.0 + 5000.0, 2000.0, 1000.0, 0.0)["cone_flag"]) == 0.0
    assert float(VOR.range_limit(0.0)) == pytest.approx(80861.2)
    assert float(VOR.range_limit(500.0)) == pytest.approx(108.8e3, rel=1e-3)
    assert float(VOR.range_limit(1828.8)) == pytest.approx(177.4e3, rel=1e-3)
    assert float(VOR.signals(1000.0 + 90e3, 2000.0, 0.0, 0.0)["range_flag"]) == 1.0
    assert float(VOR.signals(1000.0 + 90e3, 2000.0, 500.0, 0.0)["range_flag"]) == 0.0


def test_signals_accept_casadi_expressions() -> None:
    x = ca.SX.sym("x", 3)
    s = ILS.signals(x[0], x[1], x[2])
    assert isinstance(s["eps_gs"], ca.SX)
    f = ca.Function("f", [x], [s["eps_gs"], s["i_loc"]])
    eps, iloc = f([15000.0, -80.0, 300.0])
    direct = sig(ILS, 15000.0, -80.0, 300.0)
    assert float(eps) == pytest.approx(direct["eps_gs"]) and float(iloc) == pytest.approx(direct["i_loc"])


def test_ils_signals_in_linearize_and_simulate() -> None:
    ils = bc.ILS(threshold=(6000.0, 0.0, 0.0))
    x_f = -6000.0
    R_gs = math.hypot(300.0 - x_f, 100.0)
    point = bc.trim(bc.WingsLevel(40.0, R_gs * TAN3, gamma=-3 * DEG, df=10 * DEG))
    sys = bc.linearize(point, outputs=["eps_gs", "Gamma_loc"], inputs=["de"], nav=ils)
    h = R_gs * TAN3
    # ∂ε/∂H = R/(R² + h²); ∂Γ_loc/∂ye = 1/R_loc at yf = 0
    assert sys.C[0, 11] == pytest.approx(R_gs / (R_gs**2 + h**2), rel=1e-12)
    assert sys.C[1, 10] == pytest.approx(1.0 / (2200.0 - x_f), rel=1e-12)
    run = bc.simulate(point, 20.0, dt=0.5, nav=ils)
    assert run["eps_gs"][0] == pytest.approx(0.0, abs=1e-9)
    assert abs(run["eps_gs"][-1]) < 1e-4  # still on the glide path after 20 s of trimmed descent
    assert "i_gs [uA]" in run.to_frame().columns
    with pytest.raises(ValueError, match="unknown name 'eps_gs'"):
        bc.linearize(point, outputs=["eps_gs"])
    with pytest.raises(TypeError, match="not an ILS or VOR"):
        bc.simulate(point, 1.0, nav="ILS 27")  # type: ignore[arg-type]


# -- hardening: ranges, types, the antennas themselves, float results ----------------------------
LOC_ANTENNA = (20000.0 + 2200.0, -100.0)  # (x_e, y_e) of the default ILS's localiser antenna
GS_ANTENNA = (20000.0 + 300.0, -100.0 - 100.0)  # 300 m past the threshold, 100 m left of the centreline


@pytest.mark.parametrize("name", ["sensitivity_percent", "misalignment_percent"])
@pytest.mark.parametrize("value", [100.5, -101.0, 1e3, -1e6, math.nan, math.inf])
def test_ils_error_percentages_beyond_the_icao_maximum_are_refused(name: str, value: float) -> None:
    with pytest.raises(
        ValueError,
        match=rf"ILSErrors\.{name} = .* is outside the valid range \[-100, 100\] %|"
        rf"ILSErrors\.{name} = .* must be a finite number",
    ):
        bc.ILSErrors(2, **{name: value})


@pytest.mark.parametrize("name", ["sensitivity_percent", "misalignment_percent"])
@pytest.mark.parametrize("value", [True, "50", None])
def test_ils_error_percentages_must_be_numbers(name: str, value: object) -> None:
    with pytest.raises(ValueError, match=rf"ILSErrors\.{name} = .* must be a finite number"):
        bc.ILSErrors(2, **{name: value})


@given(st.sampled_from([1, 2, 3]), st.floats(-100.0, 100.0))
def test_the_sensitivity_error_never_nulls_or_reverses_a_signal(category: int, percent: float) -> None:
    errors = bc.ILSErrors(category, sensitivity_percent=percent, misalignment_percent=0.0)  # type: ignore[arg-type]
    # ICAO's largest sensitivity increment is 25 % (category 1 glideslope), so K_S >= 1 - 0.25
    assert errors.localiser(ILS)[1] >= 0.75 and errors.glideslope(ILS)[1] >= 0.75
    # 5 km before the threshold, 10 m right of the centreline and 200 m high: below the 278 m glide path
    right = sig(bc.ILS(errors=errors), 15000.0, -100.0 + 10.0, 200.0)
    assert right["i_loc"] > 0.0 and right["i_gs"] < 0.0


@pytest.mark.parametrize("category", [True, False, 2.0, "2", None, np.bool_(True)])
def test_ils_category_must_be_an_int(category: object) -> None:
    with pytest.raises(TypeError, match=r"ILSErrors\.category = .* must be the int 1, 2 or 3"):
        bc.ILSErrors(category)  # type: ignore[arg-type]


@pytest.mark.parametrize("category", [0, 4, -1])
def test_ils_category_must_be_1_2_or_3(category: int) -> None:
    with pytest.raises(ValueError, match=rf"ILSErrors\.category = {category} must be 1, 2 or 3"):
        bc.ILSErrors(category)  # type: ignore[arg-type]


def test_numpy_scalars_are_accepted_for_ils_errors_and_stored_as_python_numbers() -> None:
    errors = bc.ILSErrors(np.int64(3), np.float32(50.0), np.array(-20.0))  # type: ignore[arg-type]
    assert errors == bc.ILSErrors(3, 50.0, -20.0)
    assert type(errors.category) is int and type(errors.sensitivity_percent) is float
    assert type(errors.misalignment_percent) is float


@pytest.mark.parametrize("value", [50.5, -50.5, -100.0, -200.0, 1e3, math.nan, True])
def test_vor_error_that_could_null_or_reverse_the_deviation_is_refused(value: float) -> None:
    expected = r"VOR\.error_percent = .* (is outside the valid range \[-50, 50\] %|must be a finite number)"
    with pytest.raises(ValueError, match=expected):
        bc.VOR(0.0, 0.0, 0.0, 0.0, error_percent=value)


@given(st.floats(-50.0, 50.0), st.floats(-9.0, 9.0).filter(lambda d: abs(d) > 1e-3))
def test_the_vor_error_keeps_the_sign_of_the_deviation(error: float, radial_deg: float) -> None:
    vor = bc.VOR(0.0, 0.0, 0.0, course=0.0, error_percent=error)
    r = math.radians(radial_deg)
    gamma = vor.signals(10_000.0 * math.cos(r), 10_000.0 * math.sin(r), 0.0, 0.0)["Gamma_vor"]
    # course 0 minus QDR = radial: |Γ| = (1 + e/100)|radial| (up to the ±10° saturation), sign opposite to the radial
    assert math.copysign(1.0, gamma) == -math.copysign(1.0, radial_deg)
    assert abs(gamma) == pytest.approx(min((1.0 + error / 100.0) * abs(r), math.radians(10.0)), rel=1e-9)


def test_ils_errors_of_the_wrong_type_fail_at_construction() -> None:
    with pytest.raises(TypeError, match=r"ILS\.errors = 'category 2' must be None or an ILSErrors"):
        bc.ILS(errors="category 2")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"ILS\.errors = 2 must be None or an ILSErrors"):
        bc.ILS(errors=2)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"loc_distance": 0.0}, r"ILS\.loc_distance = 0\.0 is outside the valid range \(0, 20000\] m"),
        ({"loc_distance": -2200.0}, r"ILS\.loc_distance = -2200\.0 is outside the valid range \(0, 20000\] m"),
        ({"loc_distance": 25_000.0}, r"ILS\.loc_distance = 25000\.0 is outside"),
        ({"loc_distance": math.nan}, r"ILS\.loc_distance = nan must be a finite number"),
        ({"gs_distance": -1.0}, r"ILS\.gs_distance = -1\.0 is outside the valid range \[0, 3000\] m"),
        ({"gs_distance": 3500.0}, r"ILS\.gs_distance = 3500\.0 is outside the valid range \[0, 3000\] m"),
        ({"gs_offset": 1500.0}, r"ILS\.gs_offset = 1500\.0 is outside the valid range \[-1000, 1000\] m"),
        ({"glideslope": 0.0}, r"ILS\.glideslope = 0\.0 rad must be within \(0, 20 deg\)"),
        ({"threshold": (1.0, 2.0)}, r"ILS\.threshold = \(1\.0, 2\.0\) must be \(x_e, y_e, H\)"),
        ({"threshold": (1.0, 2.0, True)}, r"ILS\.threshold\[2\] = True must be a finite number"),
        ({"threshold": (1.0, math.inf, 0.0)}, r"ILS\.threshold\[1\] = inf must be a finite number"),
        ({"loc_distance": True}, r"ILS\.loc_distance = True must be a finite number"),
    ],
)
def test_ils_geometry_outside_its_range_is_refused(changes: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        bc.ILS(**changes)


def test_an_ils_threshold_that_is_not_a_sequence_is_a_type_error() -> None:
    with pytest.raises(TypeError, match=r"ILS\.threshold = 5\.0 must be a sequence \(x_e, y_e, H\)"):
        bc.ILS(threshold=5.0)  # type: ignore[arg-type]


def test_numpy_scalars_are_accepted_for_navaids_and_stored_as_floats() -> None:
    ils = bc.ILS(
        runway_heading=np.float32(0.0),
        threshold=np.array([20000.0, -100.0, 0.0]),
        loc_distance=np.int64(2200),
        gs_distance=np.float32(300.0),
        gs_offset=np.array(100.0),
        glideslope=np.float64(math.radians(3.0)),
    )
    assert ils == bc.ILS() and hash(ils) == hash(bc.ILS())  # the same navaid: one cached nav Function
    assert all(type(v) is float for v in (ils.runway_heading, ils.loc_distance, ils.gs_distance, ils.gs_offset))
    assert all(type(v) is float for v in ils.threshold)
    vor = bc.VOR(np.float32(1000.0), np.int64(2000), np.array(0.0), np.float64(0.0), error_percent=np.float32(5.0))
    assert vor == bc.VOR(1000.0, 2000.0, 0.0, 0.0, error_percent=5.0)
    with pytest.raises(ValueError, match=r"VOR\.x = True must be a finite number"):
        bc.VOR(True, 0.0, 0.0, 0.0)  # type: ignore[arg-type]


def test_ils_signals_of_floats_are_python_floats() -> None:
    for ils in (ILS, bc.ILS(errors=bc.ILSErrors(1))):
        for position in ((15000.0, -80.0, 300.0), (np.float32(15000.0), np.int64(-80), np.array(300.0))):
            out = ils.signals(*position)
            assert set(out) == set(ils.output_names)
            assert {k: type(v) for k, v in out.items()} == dict.fromkeys(out, float)


def test_vor_signals_of_floats_are_python_floats() -> None:
    out = VOR.signals(1000.0 + 5000.0, 2000.0 + 100.0, 500.0, np.float32(0.3))
    assert set(out) == set(VOR.output_names)
    assert {k: type(v) for k, v in out.items()} == dict.fromkeys(out, float)


@pytest.mark.parametrize("bad", [math.nan, math.inf, True, "15000"])
def test_signals_refuse_non_finite_or_non_numeric_positions(bad: object) -> None:
    with pytest.raises(ValueError, match=r"ILS\.signals: xe = .* must be a finite number"):
        ILS.signals(bad, 0.0, 0.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"VOR\.signals: psi = .* must be a finite number"):
        VOR.signals(0.0, 0.0, 0.0, bad)  # type: ignore[arg-type]


def _at(x_e: float, y_e: float, H: float) -> tuple[dict[str, float], dict[str, float]]:
    """ILS signals at a position from floats and from the CasADi nav Function (the graph)."""
    x = np.zeros(12)
    x[9:12] = (x_e, y_e, H)
    fn, names = nav_function((ILS,))
    graph = dict(zip(names, np.asarray(fn(x)[0]).ravel().tolist()))
    return sig(ILS, x_e, y_e, H), graph


def test_exactly_on_the_localiser_antenna_the_signals_are_defined() -> None:
    for values in _at(*LOC_ANTENNA, 0.0):
        assert all(math.isfinite(v) for v in values.values()), values
        assert values["R_loc"] == 0.0 and values["Gamma_loc"] == 0.0 and values["i_loc"] == 0.0
        # GS antenna 1900 m behind and 100 m left: Γ_gs = asin(100 / R_gs)
        assert values["R_gs"] == pytest.approx(math.hypot(1900.0, 100.0))
        assert values["Gamma_gs"] == pytest.approx(math.asin(100.0 / math.hypot(1900.0, 100.0)))


@pytest.mark.parametrize(("H", "eps"), [(0.0, -3 * DEG), (50.0, -3 * DEG + math.pi / 2)])
def test_exactly_on_or_above_the_glideslope_antenna_the_signals_are_defined(H: float, eps: float) -> None:
    for values in _at(*GS_ANTENNA, H):
        assert all(math.isfinite(v) for v in values.values()), values
        assert values["R_gs"] == 0.0 and values["Gamma_gs"] == 0.0
        assert values["eps_gs"] == pytest.approx(eps)  # directly above the antenna: 90° elevation
        assert values["Gamma_loc"] == pytest.approx(-math.asin(100.0 / math.hypot(1900.0, 100.0)))


def test_abeam_the_localiser_antenna_the_angle_is_a_right_angle() -> None:
    for values in _at(LOC_ANTENNA[0], LOC_ANTENNA[1] + 50.0, 100.0):
        assert values["R_loc"] == 50.0 and values["Gamma_loc"] == pytest.approx(math.pi / 2)


@given(st.floats(-60_000.0, 60_000.0), st.floats(-20_000.0, 20_000.0))
def test_the_lateral_angles_are_the_spec_asin_of_offset_over_distance(xf: float, yf: float) -> None:
    s = sig(ILS, 20000.0 + xf, -100.0 + yf, 300.0)
    R_loc, R_gs = math.hypot(yf, 2200.0 - xf), math.hypot(300.0 - xf, yf + 100.0)
    if R_loc > 1e-6:
        assert s["Gamma_loc"] == pytest.approx(math.asin(max(-1.0, min(1.0, yf / R_loc))), abs=1e-12)
    if R_gs > 1e-6:
        assert s["Gamma_gs"] == pytest.approx(math.asin(max(-1.0, min(1.0, (yf + 100.0) / R_gs))), abs=1e-12)
        assert s["eps_gs"] == pytest.approx(-3 * DEG + math.atan(300.0 / R_gs), abs=1e-12)


@pytest.mark.parametrize("nav", ["ILS", b"VOR", 3.0, {"ils": 1}])
def test_a_nav_argument_that_is_no_navaid_is_refused_whole(nav: object) -> None:
    from beaver_cas.nav import navaids

    with pytest.raises(TypeError, match=r"nav = .* is not an ILS or VOR, or a sequence of them"):
        navaids(nav)  # type: ignore[arg-type]


# -- the registry of navigation signals -------------------------------------------------------------
UNITS = {  # by the signal's definition: currents in µA, angles in rad, distances in m, flags dimensionless
    **dict.fromkeys(("i_gs", "i_loc"), "uA"),
    **dict.fromkeys(("eps_gs", "Gamma_loc", "Gamma_gs", "qdr", "Gamma_vor"), "rad"),
    **dict.fromkeys(("xf", "yf", "hf", "d_gs", "R_gs", "R_loc", "R_vor"), "m"),
    **dict.fromkeys(("loc_flag", "gs_flag", "to_from", "cone_flag", "range_flag"), "-"),
}


def test_every_nav_signal_has_a_unit_and_a_meaning_in_one_registry() -> None:
    from beaver_cas.nav import ILS_SIGNALS, NAV_SIGNALS, VOR_SIGNALS
    from beaver_cas.variables import SignalInfo

    produced = [*sig(ILS, 15000.0, -80.0, 300.0), *VOR.signals(0.0, 0.0, 500.0, 0.0)]
    assert list(NAV_SIGNALS) == produced == [*bc.ILS.output_names, *bc.VOR.output_names]
    assert [s.name for s in (*ILS_SIGNALS, *VOR_SIGNALS)] == produced
    for name, info in NAV_SIGNALS.items():
        assert isinstance(info, SignalInfo) and info.name == name
        assert info.unit == UNITS[name] and len(info.description) > 10
    assert bc.ILS.units == {n: UNITS[n] for n in bc.ILS.output_names}
    assert bc.VOR.units == {n: UNITS[n] for n in bc.VOR.output_names}
    assert f"{I_MAX:g} uA" in NAV_SIGNALS["i_gs"].description and f"{I_MAX:g} uA" in NAV_SIGNALS["i_loc"].description
    with pytest.raises(TypeError):
        NAV_SIGNALS["xf"] = NAV_SIGNALS["yf"]  # type: ignore[index]


def test_the_currents_saturate_at_the_full_scale_constant() -> None:
    # Far off the beam both currents stop at ±I_MAX, the one full-scale value (150 µA, ICAO Annex 10).
    assert I_MAX == 150.0
    far = sig(ILS, 15000.0, -100.0 + 3000.0, 2000.0)
    assert far["i_loc"] == I_MAX and far["i_gs"] == I_MAX


def test_receiver_noise_adds_before_the_current_saturates() -> None:
    """The ILS receiver's noise currents shift the currents before the ±150 µA stop and the angles by noise/S."""
    ils = bc.ILS()
    x0, y0, h0 = ils.threshold
    on_beam = ils.signals(x0 - 5000.0, y0, h0 + 5000.0 * math.tan(abs(ils.gamma_gs)))
    noisy = ils.signals(x0 - 5000.0, y0, h0 + 5000.0 * math.tan(abs(ils.gamma_gs)), noise=(3.0, -2.0))
    assert noisy["i_loc"] == pytest.approx(on_beam["i_loc"] + 3.0)
    assert noisy["i_gs"] == pytest.approx(on_beam["i_gs"] - 2.0)
    assert noisy["Gamma_loc"] == pytest.approx(on_beam["Gamma_loc"] + 3.0 / ils.S_loc)
    assert noisy["eps_gs"] == pytest.approx(on_beam["eps_gs"] - 2.0 / ils.S_gs)
    far_right = ils.signals(x0 - 5000.0, y0 + 3000.0, h0 + 300.0, noise=(-5.0, 0.0))
    assert far_right["i_loc"] == pytest.approx(150.0)  # a needle at its stop does not jitter with the noise
    assert noisy["d_gs"] == on_beam["d_gs"]  # the geometry is not noisy
