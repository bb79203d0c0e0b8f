"""The autopilot against FDC's gain table, the spec's mode logic and physics, on the nonlinear model.

Expected numbers come from outside the code under test: the gain table and schedules of the
spec (``shared/spec/autopilot.md`` §7.2), the capture conditions of §7.4, the issue's approach
limits, hand-computed beam geometry and the closed-loop structure (integral action, position
integrators). The bounds on each mode's response are the measured performance with a margin,
stated in each test.
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import control
import numpy as np
import pytest

import beaver_cas as bc
from beaver_cas import approach as apr
from beaver_cas import autopilot as apm
from beaver_cas.autopilot import Autopilot
from beaver_cas.nav import ILS, VOR

DEG = math.pi / 180.0
STATE = {name: i for i, name in enumerate(bc.BeaverModel.state_names)}
SEEDS = (0, 1, 2, 3)
"""Seeds of the turbulent approaches."""


# -- fixtures: one run per autopilot configuration, shared by the tests --------------------------
@pytest.fixture(scope="module")
def point() -> bc.TrimPoint:
    return bc.trim(bc.WingsLevel(V=45.0, H=1828.8))


def deviation(run: bc.SimResult | apr.ApproachResult, point: bc.TrimPoint, name: str) -> np.ndarray:
    return run.x[:, STATE[name]] - point.x[STATE[name]]


@pytest.fixture(scope="module")
def alh_step(point: bc.TrimPoint) -> bc.SimResult:
    return Autopilot(point, ("ALH", "HH"), references={"H_ref": 30.0}).simulate(150.0)


@pytest.fixture(scope="module")
def hh_step(point: bc.TrimPoint) -> bc.SimResult:
    return Autopilot(point, ("ALH", "HH"), references={"psi_ref": 20.0 * DEG}).simulate(120.0)


@pytest.fixture(scope="module")
def als_climb(point: bc.TrimPoint) -> bc.SimResult:
    return Autopilot(point, ("ALS", "HH"), references={"Hdot_ref": 2.0}, autothrottle=True).simulate(120.0)


@pytest.fixture(scope="module")
def pah_rah(point: bc.TrimPoint) -> bc.SimResult:
    refs = {"theta_ref": 3.0 * DEG, "phi_ref": 15.0 * DEG}
    return Autopilot(point, ("PAH", "RAH"), references=refs).simulate(60.0)


@pytest.fixture(scope="module")
def vor_run() -> apr.ApproachResult:
    return apr.vor_intercept()


@pytest.fixture(scope="module")
def calm() -> apr.ApproachResult:
    return apr.ils_approach()


@pytest.fixture(scope="module")
def turbulent() -> list[apr.ApproachResult]:
    return [apr.ils_approach(turbulence=bc.Dryden(1.0), ils_noise=True, seed=s) for s in SEEDS]


@pytest.fixture(scope="module")
def agard() -> list[apr.ApproachResult]:
    return [apr.ils_approach(ils_noise="agard", seed=s) for s in (0, 1)]


# -- gain schedules ------------------------------------------------------------------------------
TABLE_45 = {
    # gain: (value at 45 m/s from the spec's table in the module's units, half the table's last digit)
    "K_theta": (-0.500, 5e-4),
    "K_q": (-0.125, 5e-4),
    "K_d": (0.175, 5e-4),
    "K_H": (-0.125 * DEG, 5e-4 * DEG),
    "K_Hdot": (-0.0775 * DEG, 5e-5 * DEG),
    "K_phi": (-0.550, 5e-4),
    "d_rr": (-0.185, 5e-4),
    "K_psi": (1.15, 5e-3),
    "K_loc": (-0.00275, 5e-6),
    "K_vor": (-45.25, 5e-3),
    "K_tc": (0.6, 5e-4),
    "K_i_theta": (0.5, 0.0),
    "K_i_phi": (0.25, 0.0),
    "K_r": (-4.0, 0.0),
    "d_ar": (0.165, 0.0),
}


@pytest.mark.parametrize("name", sorted(TABLE_45))
def test_gains_at_45_equal_fdcs_table(name: str) -> None:
    value, tol = TABLE_45[name]
    assert apm.gains(45.0)[name] == pytest.approx(value, abs=max(tol, 1e-12))


def test_glideslope_gain_is_fdcs_degree_law_in_radians() -> None:
    # FDC: Δθ_r = K_εgs·π/180 · ε_gs[deg] · R̂ with K_εgs(45) = 0.0013; the module's K_gs multiplies ε_gs in rad.
    eps_rad, R = 0.002, 3000.0
    fdc = 0.0013 * DEG * math.degrees(eps_rad) * R
    assert apm.gains(45.0)["K_gs"] * eps_rad * R == pytest.approx(fdc, rel=1e-9)


def spec_schedules(V: float) -> dict[str, float]:
    """The schedules of the spec's §7.2 table, in rad where the table multiplies by π/180 (ε_gs in rad)."""
    return {
        "K_theta": -1.375e-3 * V**2 + 0.1575 * V - 4.8031,
        "K_q": -4.75e-4 * V**2 + 0.0540 * V - 1.5931,
        "K_d": -2.5e-3 * V + 0.2875,
        "K_H": (-1e-4 * V**2 + 0.015 * V - 0.5975) * DEG,
        "K_Hdot": (-3.875e-4 * V**2 + 0.04025 * V - 1.1041) * DEG,
        "K_gs": (0.00575 * V**2 - 0.63 * V + 18.00625) / 1000.0,
        "K_tc": 5e-4 * V**2 - 0.03 * V + 0.9375,
        "K_phi": 9.75e-4 * V**2 - 0.108 * V + 2.335625,
        "d_rr": -7.5e-5 * V**2 + 0.0095 * V - 0.4606,
        "K_psi": 0.05 * V - 1.1,
        "K_loc": (7.75e-3 * V**2 - 0.76 * V + 15.75625) / 1000.0,
        "K_vor": 5.375e-2 * V**2 - 6.825 * V + 153.03125,
    }


@pytest.mark.parametrize("V", [35.0, 45.0, 55.0])
def test_gains_follow_the_spec_schedules(V: float) -> None:
    got = apm.gains(V)
    for name, value in spec_schedules(V).items():
        assert got[name] == pytest.approx(value, rel=1e-12, abs=1e-15), name


def test_gains_take_casadi_expressions() -> None:
    V = ca.SX.sym("V")
    f = ca.Function("g", [V], [ca.vertcat(*apm.gains(V).values())])
    expected = spec_schedules(55.0)
    got = dict(zip(apm.gains(55.0), np.asarray(f(55.0)).ravel()))
    for name, value in expected.items():
        assert got[name] == pytest.approx(value, rel=1e-12, abs=1e-15), name


# -- the control laws by hand (spec §7.3), at the wings-level point (φ₀ = q₀ = r₀ = 0, V₀ = 45 m/s) --
def block(ap: Autopilot, name: str) -> bc.Controller:
    return next(b for b in ap.controllers() if b.name == name)


def evaluate(b: bc.Controller, x: dict[str, float], u: dict[str, float]) -> tuple[dict[str, float], dict[str, float]]:
    """(outputs, state derivatives) of block ``b`` at named states and inputs (unnamed ones zero)."""
    xs, us = ca.SX.sym("x", len(b.states)), ca.SX.sym("u", len(b.inputs))
    f = ca.Function("f", [xs, us], [b.output(xs, us), b.dynamics(xs, us)])
    y, dx = f([x.get(n, 0.0) for n in b.states], [u.get(n, 0.0) for n in b.inputs])
    return dict(zip(b.outputs, np.asarray(y).ravel())), dict(zip(b.states, np.asarray(dx).ravel()))


def test_pah_law_with_turn_compensation(point: bc.TrimPoint) -> None:
    k = spec_schedules(45.0)
    law = block(Autopilot(point, ("PAH", "RAH")), "ap_symmetric")
    phi, q, r, integral = 20.0 * DEG, 0.02, 0.05, 0.3 * DEG
    u = {"theta": 0.5 * DEG, "q": q, "r": r, "phi": phi, "theta_ref": 1.5 * DEG}
    y, dx = evaluate(law, {"pah_integral": integral}, u)
    u1 = k["K_theta"] * (1.5 - 0.5) * DEG
    q_tc = r * math.tan(phi) + 0.6 * (1.0 / math.cos(phi) - 1.0)
    assert y["de_ref"] == pytest.approx(u1 + integral - k["K_q"] * (q - q_tc), rel=1e-6)
    assert dx["pah_integral"] == pytest.approx(0.5 * u1, rel=1e-6)
    # θ_ref limited to 18°, u1 to ±2°
    y, _ = evaluate(law, {}, {"theta_ref": 30.0 * DEG})
    assert y["de_ref"] == pytest.approx(-2.0 * DEG, rel=1e-9)


def test_alh_law_through_the_washout(point: bc.TrimPoint) -> None:
    k = spec_schedules(45.0)
    law = block(Autopilot(point, ("ALH", "HH")), "ap_symmetric")
    x = {"pah_integral": -0.2 * DEG, "washout_lag": 0.2 * DEG}
    y, dx = evaluate(law, x, {"theta": 0.5 * DEG, "H_ref": 10.0, "H_meas": 2.0})
    theta_ref = (-0.125 * DEG * 8.0) / -0.5  # K_H ΔH / Kθ = 2°
    u1 = k["K_theta"] * (theta_ref - (0.5 - 0.2) * DEG)
    assert u1 == pytest.approx(-0.85 * DEG, rel=1e-3)
    assert y["de_ref"] == pytest.approx(u1 - 0.2 * DEG, rel=2e-3)
    assert dx["washout_lag"] == pytest.approx(0.175 * 0.3 * DEG, rel=1e-3)


def test_rah_law_and_turn_coordinator(point: bc.TrimPoint) -> None:
    k = spec_schedules(45.0)
    law = block(Autopilot(point, ("PAH", "RAH")), "ap_asymmetric")
    phi, r, integral = 5.0 * DEG, 0.05, 0.2 * DEG
    y, dx = evaluate(law, {"rah_integral": integral}, {"phi": phi, "r": r, "phi_ref": 10.0 * DEG})
    u1 = k["K_phi"] * 5.0 * DEG
    assert y["da_ref"] == pytest.approx(u1 + integral + 0.165 * r, rel=1e-6)
    assert y["dr_ref"] == pytest.approx(-4.0 * 9.80665 / 45.0 * math.sin(phi) + (k["d_rr"] + 4.0) * r, rel=1e-6)
    assert dx["rah_integral"] == pytest.approx(0.25 * u1, rel=1e-6)
    # φ_ref limited to 30°, u1 to ±3.75°
    y, _ = evaluate(law, {}, {"phi_ref": 40.0 * DEG})
    assert y["da_ref"] == pytest.approx(-3.75 * DEG, rel=1e-9)


def test_hh_law(point: bc.TrimPoint) -> None:
    law = block(Autopilot(point, ("ALH", "HH")), "ap_asymmetric")
    y, _ = evaluate(law, {}, {"psi_ref": 2.0 * DEG, "psi": 1.0 * DEG})
    assert y["da_ref"] == pytest.approx(-0.550 * 1.15 * 1.0 * DEG, rel=1e-3)


# -- each mode on the nonlinear model ------------------------------------------------------------
def test_alh_holds_a_30_m_step(alh_step: bc.SimResult, point: bc.TrimPoint) -> None:
    # Measured: peak 32.97 m at 14.7 s (9.9 % overshoot); error 0.89 m after 50 s, 0.54 m after 90 s;
    # HH meanwhile holds the heading within 2.8° (the climb's asymmetric slipstream), 0.29° after 100 s.
    t, dH = alh_step.t, deviation(alh_step, point, "H")
    assert alh_step.stopped is None
    assert dH.max() < 30.0 * 1.15
    assert np.abs(dH[t >= 50.0] - 30.0).max() < 1.0
    assert np.abs(dH[t >= 90.0] - 30.0).max() < 0.6
    dpsi = deviation(alh_step, point, "psi")
    assert np.abs(dpsi).max() < 4.0 * DEG
    assert np.abs(dpsi[t >= 100.0]).max() < 0.5 * DEG


def test_hh_captures_20_deg_without_overshoot(hh_step: bc.SimResult, point: bc.TrimPoint) -> None:
    # Measured: no overshoot (peak 19.995°), within 0.13° after 30 s, |φ| ≤ 19.3°, |ΔH| ≤ 1.5 m.
    t, dpsi = hh_step.t, deviation(hh_step, point, "psi")
    assert dpsi.max() < 25.0 * DEG
    assert np.abs(dpsi[t >= 30.0] - 20.0 * DEG).max() < 0.3 * DEG
    assert np.abs(hh_step.x[:, STATE["phi"]]).max() <= 30.0 * DEG
    assert np.abs(deviation(hh_step, point, "H")).max() < 3.0


def test_als_holds_a_commanded_climb_rate(als_climb: bc.SimResult, point: bc.TrimPoint) -> None:
    # Measured: |Ḣ − 2| ≤ 0.083 m/s after 50 s, 0.015 after 100 s; the autothrottle keeps V within 0.23 m/s.
    t, Hdot = als_climb.t, als_climb.y["Hdot"]
    assert np.abs(Hdot[t >= 50.0] - 2.0).max() < 0.1
    late = t >= 60.0
    climbed = np.ptp(als_climb.x[late, STATE["H"]]) / np.ptp(t[late])
    assert climbed == pytest.approx(2.0, abs=0.05)
    assert np.abs(deviation(als_climb, point, "V")[late]).max() < 0.5


def test_pah_holds_theta(pah_rah: bc.SimResult, point: bc.TrimPoint) -> None:
    # Measured (while rolling to 15° with turn compensation): 0.10° after 20 s, 0.012° after 40 s.
    t, dtheta = pah_rah.t, deviation(pah_rah, point, "theta")
    assert np.abs(dtheta[t >= 20.0] - 3.0 * DEG).max() < 0.2 * DEG
    assert np.abs(dtheta[t >= 40.0] - 3.0 * DEG).max() < 0.05 * DEG


def test_rah_holds_phi_coordinated(pah_rah: bc.SimResult, point: bc.TrimPoint) -> None:
    # Measured: 0.11° after 20 s, 0.05° after 40 s; |Δβ| ≤ 3.1° while rolling in, 0.77° after 10 s.
    t, dphi = pah_rah.t, deviation(pah_rah, point, "phi")
    assert np.abs(dphi[t >= 20.0] - 15.0 * DEG).max() < 0.2 * DEG
    assert np.abs(dphi[t >= 40.0] - 15.0 * DEG).max() < 0.1 * DEG
    dbeta = deviation(pah_rah, point, "beta")
    assert np.abs(dbeta).max() < 4.0 * DEG
    assert np.abs(dbeta[t >= 10.0]).max() < 1.0 * DEG


def test_nav_captures_a_vor_radial_through_the_cone_of_silence(vor_run: apr.ApproachResult) -> None:
    # The default VOR is at the origin with course 0 (north): the cross-track distance is y_e.
    # Measured: NAV coupled at 45.6 s, in the cone from 114 to 167 s, |y_e| ≤ 3.4 m after 260 s, 1.3 m after 300 s.
    names = [name for _, name in vor_run.events]
    assert names == ["NAV coupled"]
    t, ye, xe = vor_run.t, vor_run.x[:, STATE["ye"]], vor_run.x[:, STATE["xe"]]
    assert xe[0] < 0.0 < xe[-1]
    assert vor_run.y["cone_flag"].max() == 1.0
    assert np.abs(ye[t >= 260.0]).max() < 5.0
    assert np.abs(ye[t >= 300.0]).max() < 2.0
    assert np.abs(vor_run.x[:, STATE["H"]] - 1000.0).max() < 2.0


def test_gs_and_loc_capture_and_track_in_calm_air(calm: apr.ApproachResult) -> None:
    # Measured: GS coupled at 16.9 s, LOC at 26.6 s (213 m left); then |y_f| ≤ 2.2 m, |d_gs| ≤ 3.5 m after 30 s.
    times = {name: t for t, name in calm.events}
    assert sorted(times) == ["GS coupled", "LOC coupled"]
    assert [t for t, _ in calm.events] == sorted(t for t, _ in calm.events)
    t, y = calm.t, calm.y
    i_gs = int(np.searchsorted(t, times["GS coupled"]))
    assert np.abs(y["eps_gs"][i_gs - 1 : i_gs + 1]).min() < 0.005 * DEG
    i_loc = int(np.searchsorted(t, times["LOC coupled"]))
    assert y["yf"][i_loc] < 0.0 and np.all(np.diff(y["yf"][:i_loc]) > 0.0)
    assert np.abs(y["yf"][t >= times["LOC coupled"] + 30.0]).max() < 5.0
    assert np.abs(y["d_gs"][t >= times["GS coupled"] + 30.0]).max() < 5.0


# -- mode latching --------------------------------------------------------------------------------
def monotone_flags(res: apr.ApproachResult) -> bool:
    return all(set(np.unique(v)) <= {0.0, 1.0} and np.all(np.diff(v) >= 0.0) for v in res.modes.values())


def test_modes_stay_coupled_through_ils_noise(agard: list[apr.ApproachResult], calm: apr.ApproachResult) -> None:
    # With AGARD's 15 µA noise, |ε_gs| lies outside the 0.005° capture window 95 % of the time after
    # the capture (measured), so only the latch keeps GS coupled.
    for res in [calm, *agard]:
        assert set(res.modes) == {"GS coupled", "LOC coupled"}
        assert monotone_flags(res)
    for res in agard:
        coupled = res.modes["GS coupled"] > 0.5
        assert coupled[-1]
        assert np.mean(np.abs(res.y["eps_gs"][coupled]) >= 0.005 * DEG) > 0.5


def test_nav_stays_coupled_through_the_cone(vor_run: apr.ApproachResult) -> None:
    assert monotone_flags(vor_run)
    assert vor_run.modes["NAV coupled"][-1] == 1.0


# -- the approach limits ---------------------------------------------------------------------------
def deviations_at_60_m(res: apr.ApproachResult, ils: ILS) -> tuple[float, float]:
    """(lateral, vertical) deviation [m] from the beams at 60 m above the threshold, from the states by hand.

    The runway points north from the threshold; the glide path rises at 3° from the glideslope
    antenna gs_distance beyond the threshold and gs_offset to its left.
    """
    t60 = res.at(60.0)["t"]
    xe, ye, H = (np.interp(t60, res.t, res.x[:, STATE[n]]) for n in ("xe", "ye", "H"))
    x0, y0, h0 = ils.threshold
    along, lateral, height = xe - x0, ye - y0, H - h0
    R_gs = math.hypot(ils.gs_distance - along, lateral + abs(ils.gs_offset))
    vertical = (height - R_gs * math.tan(3.0 * DEG)) * math.cos(3.0 * DEG)
    return lateral, vertical


def test_calm_approach_meets_the_limits_at_60_m(calm: apr.ApproachResult) -> None:
    # Measured: y_f = 1.98 m, d_gs = −0.05 m at 60 m.
    lateral, vertical = deviations_at_60_m(calm, ILS())
    assert abs(lateral) <= 10.0
    assert abs(vertical) <= 5.0
    assert calm.at(60.0)["yf"] == pytest.approx(lateral, abs=0.05)
    assert calm.at(60.0)["d_gs"] == pytest.approx(vertical, abs=0.05)


def test_turbulent_noisy_approaches_meet_the_limits_at_60_m(turbulent: list[apr.ApproachResult]) -> None:
    # Measured over seeds 0–3: |y_f| ≤ 6.6 m, |d_gs| ≤ 4.2 m. Over 50 seeds (notebook 03) d_gs at 60 m has a
    # standard deviation of 4.8 m, mostly from the turbulence, and about one seed in 50 lies beyond 10 m.
    for res in turbulent:
        assert [name for _, name in res.events] in (["GS coupled", "LOC coupled"], ["LOC coupled", "GS coupled"])
        assert monotone_flags(res)
        lateral, vertical = deviations_at_60_m(res, ILS())
        assert abs(lateral) <= 20.0
        assert abs(vertical) <= 10.0
    at60 = [res.at(60.0)["yf"] for res in turbulent]
    assert len(set(np.round(at60, 6))) == len(SEEDS)


def test_approaches_stop_15_m_above_the_threshold(
    calm: apr.ApproachResult, turbulent: list[apr.ApproachResult]
) -> None:
    for res in [calm, *turbulent]:
        assert res.stopped == "15 m above the threshold"
        hf = res.x[:, STATE["H"]] - ILS().threshold[2]
        assert hf[-1] <= 15.0 < hf[-2]
        assert res.y["hf"].size == res.t.size


def test_at_refuses_a_height_that_is_not_crossed(calm: apr.ApproachResult) -> None:
    with pytest.raises(ValueError, match="hf"):
        calm.at(5.0)


# -- closed-loop linearisation -----------------------------------------------------------------
@pytest.fixture(scope="module")
def alh_hh_linear(point: bc.TrimPoint) -> control.StateSpace:
    return bc.linearize(point, controllers=Autopilot(point, ("ALH", "HH")).controllers(), outputs=["H", "psi", "phi"])


def without_position(sys: control.StateSpace) -> control.StateSpace:
    keep = [i for i, n in enumerate(sys.state_labels) if n not in ("xe", "ye")]
    return control.ss(sys.A[np.ix_(keep, keep)], sys.B[keep], sys.C[:, keep], sys.D)


def test_alh_hh_closed_loop_is_stable_but_for_the_position_integrators(alh_hh_linear: control.StateSpace) -> None:
    # Without navaids nothing depends on x_e, y_e: their columns of A vanish, they are pure integrators,
    # and removing them leaves the spectrum of the rest unchanged. The slowest remaining mode is the
    # speed mode (no autothrottle; measured −0.0126 1/s).
    labels = alh_hh_linear.state_labels
    for name in ("xe", "ye"):
        assert not np.any(alh_hh_linear.A[:, labels.index(name)])
    assert sum(abs(ev) < 1e-9 for ev in np.linalg.eigvals(alh_hh_linear.A)) == 2
    assert np.linalg.eigvals(without_position(alh_hh_linear).A).real.max() < -1e-3


def test_alh_hh_closed_loop_tracks_its_references_exactly(alh_hh_linear: control.StateSpace) -> None:
    # Integral action (the PAH and RAH integrators behind the washout): unit DC gain. A height step
    # changes the trim speed (measured 6 mm/s per m), hence the rudder's trim; the turn coordinator
    # has no integrator, so it needs a small bank φ, which HH's proportional law Δφ_r = Kψ(Δψ_ref − Δψ)
    # can only hold with Δψ = −Δφ/Kψ (Kψ = 1.15 at 45 m/s).
    dc = np.asarray(control.dcgain(without_position(alh_hh_linear)))
    outputs, inputs = alh_hh_linear.output_labels, alh_hh_linear.input_labels
    out, ref = outputs.index, inputs.index
    assert dc[out("H"), ref("H_ref")] == pytest.approx(1.0, abs=1e-6)
    assert dc[out("psi"), ref("psi_ref")] == pytest.approx(1.0, abs=1e-6)
    assert dc[out("phi"), ref("psi_ref")] == pytest.approx(0.0, abs=1e-9)
    assert dc[out("psi"), ref("H_ref")] == pytest.approx(-dc[out("phi"), ref("H_ref")] / 1.15, rel=1e-6)
    assert abs(dc[out("psi"), ref("H_ref")]) < 1e-4


RIGID_BODY = ("short period", "phugoid", "Dutch roll", "roll subsidence", "spiral")
AIRCRAFT_MODES = {*RIGID_BODY, "altitude", "heading", "position"}


def block_names(ap: Autopilot) -> set[str]:
    return {b.name.replace("_", " ") for b in ap.controllers()}


def test_the_modes_of_the_autopilot_loops_are_named_after_their_blocks(
    alh_hh_linear: control.StateSpace, point: bc.TrimPoint
) -> None:
    # The 0.03 s command delays are third-order Padé approximants: their poles, the roots of
    # 1 + sτ/2 + (sτ)²/10 + (sτ)³/120, are -154.8 and -122.6 ± 117.0j; the loop barely moves them
    # (measured 0.003 of their participation in the aircraft). The GS/LOC rate filters s/(s + 1)
    # have their pole at -1, in their own states only.
    pade = np.roots([0.03**3 / 120, 0.03**2 / 10, 0.03 / 2, 1.0])
    found = bc.modes(alh_hh_linear)
    for m in found:
        if np.min(np.abs(pade - m.eigenvalue)) < 0.05 * abs(m.eigenvalue):
            assert m.name in {"de cmd delay", "da cmd delay", "dr cmd delay"}
    delays = sorted(m.name for m in found if m.name.endswith("cmd delay"))
    assert delays == sorted(["de cmd delay", "da cmd delay", "dr cmd delay"] * 2)
    assert {m.name for m in found} - AIRCRAFT_MODES <= block_names(Autopilot(point, ("ALH", "HH")))
    assert sum(m.name == "short period" for m in found) == 1
    ap = Autopilot(point, ("GS", "LOC"), autothrottle=True)
    approach = bc.modes(bc.linearize(point, controllers=ap.controllers(), nav=ap.nav))
    assert [m.eigenvalue for m in approach if m.name == "ap rate filters"] == pytest.approx([-1.0, -1.0], abs=1e-9)
    assert {m.name for m in approach} - AIRCRAFT_MODES <= block_names(ap)
    assert sum(m.name == "short period" for m in approach) == 1


def linear_step(sys: control.StateSpace, t: np.ndarray, ref: str, out: str, size: float) -> np.ndarray:
    j, k = sys.input_labels.index(ref), sys.output_labels.index(out)
    siso = control.ss(sys.A, sys.B[:, [j]], sys.C[[k]], sys.D[np.ix_([k], [j])])
    return size * np.squeeze(control.forced_response(siso, t, np.ones_like(t)).outputs)


def test_linear_and_nonlinear_alh_steps_agree(
    alh_hh_linear: control.StateSpace, alh_step: bc.SimResult, point: bc.TrimPoint
) -> None:
    # 1 m: no limit is reached, the responses agree throughout (measured 4.5 mm). 30 m: u1 saturates
    # at 2° during the climb, so they agree after the transient (measured 0.7 m from 20 s on).
    small = Autopilot(point, ("ALH", "HH"), references={"H_ref": 1.0}).simulate(150.0)
    lin = linear_step(alh_hh_linear, small.t, "H_ref", "H", 1.0)
    assert np.abs(lin - deviation(small, point, "H")).max() < 0.02
    lin = linear_step(alh_hh_linear, alh_step.t, "H_ref", "H", 30.0)
    nonlinear = deviation(alh_step, point, "H")
    late = alh_step.t >= 20.0
    assert np.abs(lin[late] - nonlinear[late]).max() < 0.05 * 30.0
    early = np.searchsorted(alh_step.t, 5.0)
    assert lin[early] - nonlinear[early] > 0.05 * 30.0


# -- the public surface and bad arguments ---------------------------------------------------------
def test_inputs_and_navaids_of_a_configuration(point: bc.TrimPoint) -> None:
    ap = Autopilot(point, ("GS", "LOC"), references={"psi_ref": 0.1})
    assert ap.inputs == {"H_ref": 0.0, "psi_ref": 0.1}
    assert len(ap.nav) == 1 and isinstance(ap.nav[0], ILS)
    vor = VOR(0.0, 0.0, 0.0, 0.0)
    assert Autopilot(point, ("ALH", "NAV"), vor=vor).nav == (vor,)
    assert Autopilot(point, ("PAH", "RAH")).nav == ()
    assert Autopilot(point, ("PAH", "RAH")).inputs == {"theta_ref": 0.0, "phi_ref": 0.0}


@pytest.mark.parametrize(
    ("kwargs", "error", "words"),
    [
        ({"modes": ("XYZ", "HH")}, ValueError, ["modes", "XYZ", "ALH"]),
        ({"modes": ("ALH", "FOO")}, ValueError, ["modes", "FOO", "HH"]),
        ({"modes": ("HH", "ALH")}, ValueError, ["modes", "HH"]),
        ({"modes": "ALH"}, ValueError, ["modes", "ALH"]),
        ({"modes": ("ALH", "HH", "GS")}, ValueError, ["modes"]),
        ({"modes": ("ALH", "NAV")}, ValueError, ["NAV", "vor"]),
        ({"modes": ("ALH", "HH"), "references": {"theta_ref": 0.1}}, ValueError, ["references", "theta_ref", "H_ref"]),
        ({"modes": ("ALH", "HH"), "references": {"Href": 1.0}}, ValueError, ["references", "Href"]),
        ({"modes": ("GS", "LOC"), "ils": "ils"}, TypeError, ["ils"]),
        ({"modes": ("ALH", "NAV"), "vor": ILS()}, TypeError, ["vor"]),
    ],
)
def test_bad_arguments_are_refused(point: bc.TrimPoint, kwargs: dict, error: type, words: list[str]) -> None:
    with pytest.raises(error) as info:
        Autopilot(point, **kwargs)
    for word in words:
        assert word in str(info.value)


def test_a_point_that_is_not_a_trim_point_is_refused(point: bc.TrimPoint) -> None:
    with pytest.raises(TypeError, match="point"):
        Autopilot((point.x, point.u), ("ALH", "HH"))


def test_a_bad_altitude_filter_is_refused(point: bc.TrimPoint) -> None:
    with pytest.raises(ValueError, match="altitude_filter"):
        Autopilot(point, ("ALH", "HH"), altitude_filter="bogus").controllers()


def test_vor_intercept_refuses_a_heading_outside_0_90() -> None:
    with pytest.raises(ValueError, match="intercept_heading_deg"):
        apr.vor_intercept(intercept_heading_deg=95.0)


# -- audit class 3: arguments refused or accepted consistently ---------------------------------------
NO_PAIR = [
    (None, bc.ParameterTypeError),
    (5, bc.ParameterTypeError),
    (("ALH",), bc.ParameterError),
    ((["ALH"], "HH"), bc.ParameterError),
]


@pytest.mark.parametrize(("modes", "error"), NO_PAIR)
def test_modes_that_are_no_pair_of_names_are_refused(point: bc.TrimPoint, modes: object, error: type) -> None:
    with pytest.raises(error, match="modes") as info:
        Autopilot(point, modes)  # type: ignore[arg-type]
    assert info.value.parameter == "modes"


def test_modes_as_a_list_are_stored_as_the_tuple(point: bc.TrimPoint) -> None:
    # Audit: a list passed the check, then controllers() failed on an unhashable cache key.
    ap = Autopilot(point, ["ALH", "HH"])  # type: ignore[arg-type]
    assert ap.modes == ("ALH", "HH") and isinstance(ap.modes, tuple)
    blocks = ap.controllers()
    assert [b is c for b, c in zip(blocks, Autopilot(point, ("ALH", "HH")).controllers())] == [True] * len(blocks)


def test_an_actuator_speed_equal_to_a_stored_one_is_that_speed(point: bc.TrimPoint) -> None:
    # Audit: 45.0 passed the check, then failed on the data key 'actmod45.0.dat' in a fresh process.
    ap = Autopilot(point, ("PAH", "RAH"), actuator_speed=45.0)  # type: ignore[arg-type]
    assert ap.actuator_speed == 45 and type(ap.actuator_speed) is int
    assert ap.controllers()[-1] is Autopilot(point, ("PAH", "RAH")).controllers()[-1]
    for bad in (45.5, True, "45"):
        with pytest.raises(bc.ParameterError, match="actuator_speed") as info:
            Autopilot(point, ("PAH", "RAH"), actuator_speed=bad)  # type: ignore[arg-type]
        assert info.value.parameter == "actuator_speed"


@pytest.mark.parametrize("ils", ["ILS", VOR(0.0, 0.0, 0.0, 0.0), 5, {"runway_heading": 0}, 0, ""])
def test_an_approach_refuses_an_ils_that_is_no_ils(ils: object) -> None:
    # Only None means the default ILS: a falsy 0 or '' is refused, not replaced.
    with pytest.raises(bc.ParameterTypeError, match=r"ils = .* must be an ILS, or None") as info:
        apr.ils_approach(ils=ils)  # type: ignore[arg-type]
    assert info.value.parameter == "ils" and info.value.value is ils


@pytest.mark.parametrize("vor", ["VOR1", ILS(), 0])
def test_an_intercept_refuses_a_vor_that_is_no_vor(vor: object) -> None:
    with pytest.raises(bc.ParameterTypeError, match=r"vor = .* must be a VOR, or None") as info:
        apr.vor_intercept(vor=vor)  # type: ignore[arg-type]
    assert info.value.parameter == "vor" and info.value.value is vor


@pytest.mark.parametrize("hf", ["60", None, math.nan])
def test_at_refuses_a_height_that_is_no_number(calm: apr.ApproachResult, hf: object) -> None:
    with pytest.raises(bc.ParameterError, match="hf") as info:
        calm.at(hf)  # type: ignore[arg-type]
    assert info.value.parameter == "hf"


def test_at_on_a_vor_intercept_names_the_missing_ils(vor_run: apr.ApproachResult) -> None:
    with pytest.raises(bc.ParameterError, match="no ILS"):
        vor_run.at(60.0)


# -- issue 17: the approach's run ends at the approach's end ------------------------------------------
def test_the_approach_run_ends_where_the_approach_stops(calm: apr.ApproachResult) -> None:
    # The stop: the first output at or below 15 m above the threshold, found here from the states
    # (H minus the threshold's elevation), not from the nav signals the result cut with.
    run = calm.run
    hf = run.x[:, STATE["H"]] - ILS().threshold[2]
    assert hf[-1] <= apr.STOP_HEIGHT < hf[:-1].min()
    step = np.diff(run.t).max()
    crossing = np.interp(apr.STOP_HEIGHT, hf[::-1][:2], run.t[::-1][:2])  # between the last two outputs
    assert run.t[-1] - step <= crossing <= run.t[-1]
    assert run.stopped == calm.stopped == "15 m above the threshold"
    n = run.t.size
    assert calm.t.size == n and np.array_equal(calm.t, run.t)
    columns = {**run.y, **run.nav, **run.signals, **run.states}
    assert {k for k, v in columns.items() if v.shape[-1] != n} == set()
    assert run.u.shape == (n, 12) and len(run.to_frame()) == n
    duration = run.t[-1] - run.t[0]
    assert all(0.0 <= v <= duration for v in run.saturation.values())
    assert np.abs(run["phi"]).max() < 20 * DEG  # no climb-out at 30° bank in the run
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = run.plot()
    assert max(line.get_xdata().max() for ax in fig.axes for line in ax.get_lines()) == run.t[-1]
    plt.close(fig)


def test_approach_repr_is_one_line(calm: apr.ApproachResult) -> None:
    text = repr(calm)
    assert "\n" not in text and "GS coupled at" in text and "stopped='15 m above the threshold'" in text


def test_approach_metrics_and_plot_use_the_runs_own_ils(calm: apr.ApproachResult) -> None:
    gate = calm.at(apr.GATE_HEIGHT)
    metrics = calm.metrics()
    assert metrics["completed"] and metrics["yf_60"] == gate["yf"] and metrics["d_gs_60"] == gate["d_gs"]
    assert calm.limits() == apr.CALM_LIMITS and isinstance(calm.navaid, ILS)
    other = dataclasses.replace(calm.navaid, gs_distance=calm.navaid.gs_distance + 500.0)
    fig = dataclasses.replace(calm, navaid=other).plot()
    profile = fig.axes[1]
    glide = next(line for line in profile.get_lines() if line.get_linestyle() == "--")
    assert glide.get_xdata()[-1] == other.gs_distance  # the glide path from this ILS's GS antenna
    assert calm["V"] is calm.run["V"] or np.array_equal(calm["V"], calm.run["V"])  # signals by name, from the run
