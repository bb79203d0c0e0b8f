"""Each physical sub-model on its own, against hand calculations and independent physics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import beaver_cas as bc
from beaver_cas import aerodynamics, atmosphere, eom, forces, kinematics, propulsion

AC = bc.Aircraft.beaver()
angle = st.floats(-1.2, 1.2)
rate = st.floats(-1.0, 1.0)
speed = st.floats(-20.0, 20.0)


def rotation_body_to_earth(psi: float, theta: float, phi: float) -> np.ndarray:
    """C_nb for Z-Y-X Euler angles, built from elementary rotations (independent of the model)."""

    def rx(a: float) -> np.ndarray:
        return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])

    def ry(a: float) -> np.ndarray:
        return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])

    def rz(a: float) -> np.ndarray:
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    return rz(psi) @ ry(theta) @ rx(phi)


def test_engine_power_and_dpt_at_cr4560() -> None:
    # model.md §2.6 example: 45 m/s, 6000 ft, pz = 21.0716 "Hg, n = 1800 RPM.
    rho = atmosphere.atmosphere(1828.8).rho
    P = propulsion.engine_power(1800.0, 21.0716, rho, AC.power)
    # pz is quoted to 5e-5 "Hg, which moves P by 6e-4 kW and dpt by 2.4e-6.
    assert pytest.approx(116.840, abs=1e-3) == P
    assert propulsion.total_pressure_rise(P, rho, 45.0, AC.prop) == pytest.approx(0.565703, abs=3e-6)


def test_engine_power_at_sea_level_has_no_density_term() -> None:
    # At rho = 1.225 the (408 − 0.0965 n) term vanishes: P = 0.7355 (−326.5 + 0.00412 (pz+7.4)(n+2010)).
    P = propulsion.engine_power(2000.0, 30.0, 1.225, AC.power)
    assert pytest.approx(0.7355 * (-326.5 + 0.00412 * 37.4 * 4010.0), rel=1e-14) == P


def test_prop_coefficients_by_hand() -> None:
    c = propulsion.prop_coefficients(0.1, 0.5, AC.prop)
    assert pytest.approx(0.1161 * 0.5 + 0.1453 * 0.1 * 0.25) == c.CX
    assert (c.CY, c.CZ, c.Cm) == (0.0, pytest.approx(-0.1563 * 0.5), pytest.approx(-0.07895 * 0.5))
    assert c.Cl == pytest.approx(-0.01406 * 0.01 * 0.5)
    assert c.Cn == pytest.approx(-0.003026 * 0.125)


def test_dimensionless_rates_by_hand() -> None:
    r = aerodynamics.dimensionless_rates(45.0, 0.1, 0.2, -0.3, 14.63, 1.5875)
    assert r == pytest.approx((0.1 * 14.63 / 90.0, 0.2 * 1.5875 / 45.0, -0.3 * 14.63 / 90.0))


# (argument changed, value, {coefficient: expected contribution per unit})
SINGLE_REGRESSOR = [
    (
        "alpha",
        0.1,
        {
            "CX": 0.002920 * 0.1 + 5.459 * 0.01 - 5.162 * 0.001,
            "CZ": -5.578 * 0.1 + 3.442 * 0.001,
            "Cm": -0.6028 * 0.1 - 2.140 * 0.01,
        },
    ),
    (
        "beta",
        0.2,
        {"CY": -0.7678 * 0.2, "Cl": -0.06180 * 0.2, "Cm": 0.6921 * 0.04, "Cn": 0.006719 * 0.2 + 0.1373 * 0.008},
    ),
    ("de", 0.1, {"CZ": -0.3980 * 0.1, "Cm": -1.921 * 0.1}),
    ("da", 0.1, {"CY": -0.02956 * 0.1, "Cl": -0.09917 * 0.1, "Cn": -0.003872 * 0.1}),
    ("dr", 0.1, {"CX": 0.03412 * 0.1, "CY": 0.1158 * 0.1, "Cl": 0.006934 * 0.1, "Cn": -0.08265 * 0.1}),
    ("df", 0.2, {"CX": -0.09447 * 0.2, "CZ": -1.377 * 0.2, "Cm": 0.4072 * 0.2}),
]


@pytest.mark.parametrize(("arg", "value", "expected"), SINGLE_REGRESSOR)
def test_aero_coefficients_one_regressor_at_a_time(arg: str, value: float, expected: dict[str, float]) -> None:
    zero = aerodynamics.Rates(0.0, 0.0, 0.0)
    args = {"alpha": 0.0, "beta": 0.0, "rates": zero, "de": 0.0, "da": 0.0, "dr": 0.0, "df": 0.0}
    base = aerodynamics.aero_coefficients(**args, c=AC.aero)
    assert base == pytest.approx((-0.03554, -0.002226, -0.05504, 0.0005910, 0.09448, -0.003117))
    args[arg] = value
    got = aerodynamics.aero_coefficients(**args, c=AC.aero)
    for name in aerodynamics.Coefficients._fields:
        assert getattr(got, name) - getattr(base, name) == pytest.approx(expected.get(name, 0.0), abs=1e-15), name


def test_aero_cross_terms_and_rates() -> None:
    r = aerodynamics.Rates(0.01, 0.02, 0.03)
    c = aerodynamics.aero_coefficients(0.1, 0.0, r, 0.0, 0.0, 0.0, 0.0, AC.aero)
    c0 = aerodynamics.aero_coefficients(0.1, 0.0, aerodynamics.Rates(0.0, 0.0, 0.0), 0.0, 0.0, 0.0, 0.0, AC.aero)
    assert c.Cm - c0.Cm == pytest.approx(-15.56 * 0.02 - 0.3118 * 0.03)
    assert c.Cn - c0.Cn == pytest.approx(-0.1585 * 0.01 + 0.1595 * 0.02 - 0.1112 * 0.03)
    both = aerodynamics.aero_coefficients(0.1, 0.2, aerodynamics.Rates(0.0, 0.0, 0.0), 0.1, 0.1, 0.1, 0.2, AC.aero)
    lone = [
        aerodynamics.aero_coefficients(0.1, 0.2, aerodynamics.Rates(0.0, 0.0, 0.0), *d, AC.aero)
        for d in ((0.1, 0, 0, 0), (0, 0.1, 0, 0), (0, 0, 0.1, 0), (0, 0, 0, 0.2))
    ]
    plain = aerodynamics.aero_coefficients(0.1, 0.2, aerodynamics.Rates(0.0, 0.0, 0.0), 0, 0, 0, 0, AC.aero)
    # Controls enter linearly, so contributions add up: only the listed cross terms depend on α, β.
    for name in aerodynamics.Coefficients._fields:
        assert getattr(both, name) == pytest.approx(
            sum(getattr(c, name) - getattr(plain, name) for c in lone) + getattr(plain, name)
        )
    assert pytest.approx(-0.3980 * 0.1 - 15.93 * 0.1 * 0.04) == lone[0].CZ - plain.CZ
    assert lone[1].Cl - plain.Cl == pytest.approx(-0.09917 * 0.1 - 0.08269 * 0.1 * 0.1)
    assert pytest.approx(0.1158 * 0.1 + 0.5238 * 0.1 * 0.1) == lone[2].CY - plain.CY
    assert pytest.approx(-0.09447 * 0.2 + 1.106 * 0.1 * 0.2) == lone[3].CX - plain.CX


def test_dimensional_forces_by_hand() -> None:
    w = forces.dimensional(aerodynamics.Coefficients(1.0, 2.0, 3.0, 4.0, 5.0, 6.0), 1000.0, 23.23, 14.63, 1.5875)
    qS = 1000.0 * 23.23
    assert w == pytest.approx((qS, 2 * qS, 3 * qS, 4 * qS * 14.63, 5 * qS * 1.5875, 6 * qS * 14.63))


@given(theta=angle, phi=st.floats(-3.1, 3.1))
def test_gravity_is_the_weight_rotated_into_body_axes(theta: float, phi: float) -> None:
    got = np.array(forces.gravity(2000.0, 9.8, theta, phi))
    expected = rotation_body_to_earth(0.3, theta, phi).T @ np.array([0.0, 0.0, 2000.0 * 9.8])
    np.testing.assert_allclose(got, expected, atol=1e-9)


@given(pqr=st.tuples(rate, rate, rate), vw=st.tuples(speed, speed, speed), dvw=st.tuples(speed, speed, speed))
def test_wind_force_is_minus_m_times_vdot_plus_omega_cross_v(pqr, vw, dvw) -> None:  # type: ignore[no-untyped-def]
    got = np.array(forces.wind_forces(1500.0, *pqr, *vw, *dvw))
    np.testing.assert_allclose(got, -1500.0 * (np.array(dvw) + np.cross(pqr, vw)), atol=1e-9)


@given(pqr=st.tuples(rate, rate, rate), L=st.floats(-5e3, 5e3), M=st.floats(-5e3, 5e3), N=st.floats(-5e3, 5e3))
def test_angular_accelerations_solve_euler_rigid_body_equation(pqr, L, M, N) -> None:  # type: ignore[no-untyped-def]
    w = forces.Wrench(0.0, 0.0, 0.0, L, M, N)
    got = np.array(eom.angular_accelerations(AC.inertia_parameters, w, *pqr), dtype=float)
    inertia, omega = AC.inertia_tensor, np.array(pqr)
    expected = np.linalg.solve(inertia, np.array([L, M, N]) - np.cross(omega, inertia @ omega))
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12)


def test_beta_dot_correction_factor_at_6000_ft() -> None:
    # model.md §2.10.1: at 6000 ft k ≈ −0.006083, the divisor 1 − k is about 1.00608.
    rho = atmosphere.atmosphere(1828.8).rho
    corrected = eom.beta_dot_correction(1.0, rho, 0.0, AC.b, AC.S, AC.aero["CYbdot"], AC.m)
    assert 1.0 / corrected - 1.0 == pytest.approx(0.006083, abs=1e-6)


@given(V=st.floats(30.0, 60.0), alpha=angle, beta=angle)
def test_air_relative_rates_with_force_along_velocity(V: float, alpha: float, beta: float) -> None:
    # A force along the air-relative velocity only accelerates: V̇ = F/m, α̇ = q, β̇ = p sinα − r cosα.
    direction = np.array(kinematics.body_velocity(1.0, alpha, beta))
    F = forces.Force(*(300.0 * direction))
    r = eom.air_relative_rates(V, alpha, beta, 0.1, 0.2, 0.3, F, 100.0)
    assert float(r.V_dot) == pytest.approx(3.0, rel=1e-12)
    assert float(r.alpha_dot) == pytest.approx(
        0.2 - math.tan(beta) * (0.1 * math.cos(alpha) + 0.3 * math.sin(alpha)), abs=1e-12
    )
    assert float(r.beta_dot) == pytest.approx(0.1 * math.sin(alpha) - 0.3 * math.cos(alpha), abs=1e-12)


@given(pqr=st.tuples(rate, rate, rate), theta=angle, phi=st.floats(-3.1, 3.1))
def test_euler_rates_invert_the_body_rate_relation(pqr, theta: float, phi: float) -> None:  # type: ignore[no-untyped-def]
    psi_d, theta_d, phi_d = kinematics.euler_rates(*pqr, theta, phi)
    # p = φ̇ − ψ̇ sinθ, q = θ̇ cosφ + ψ̇ cosθ sinφ, r = −θ̇ sinφ + ψ̇ cosθ cosφ (Etkin)
    p = phi_d - psi_d * math.sin(theta)
    q = theta_d * math.cos(phi) + psi_d * math.cos(theta) * math.sin(phi)
    r = -theta_d * math.sin(phi) + psi_d * math.cos(theta) * math.cos(phi)
    assert (p, q, r) == pytest.approx(pqr, abs=1e-9)


@given(uvw=st.tuples(speed, speed, speed), psi=st.floats(-3.1, 3.1), theta=angle, phi=st.floats(-3.1, 3.1))
def test_ground_velocity_is_body_velocity_rotated_to_north_east_up(uvw, psi: float, theta: float, phi: float) -> None:  # type: ignore[no-untyped-def]
    got = kinematics.ground_velocity(kinematics.BodyVelocity(*uvw), psi, theta, phi)
    ned = rotation_body_to_earth(psi, theta, phi) @ np.array(uvw)
    assert (got.xe_dot, got.ye_dot, -got.H_dot) == pytest.approx(tuple(ned), abs=1e-9)


def test_flight_path_angles_by_hand() -> None:
    gamma, chi = kinematics.flight_path(kinematics.GroundVelocity(0.0, 10.0, 10.0))
    assert (gamma, chi) == pytest.approx((math.pi / 4, math.pi / 2))
    gamma, chi = kinematics.flight_path(kinematics.GroundVelocity(-3.0, -3.0, -6.0 / math.sqrt(3.0) * math.sqrt(2.0)))
    assert chi == pytest.approx(-3 * math.pi / 4)
    assert gamma == pytest.approx(-math.atan(2.0 / math.sqrt(3.0)))


@given(theta=angle, phi=st.floats(-3.1, 3.1))
def test_wind_axis_bank_equals_roll_angle_without_incidence(theta: float, phi: float) -> None:
    assert float(kinematics.wind_axis_bank(0.0, 0.0, theta, phi)) == pytest.approx(phi, abs=1e-9)


def test_wind_axis_bank_is_zero_wings_level() -> None:
    assert float(kinematics.wind_axis_bank(0.12, 0.0, 0.05, 0.0)) == 0.0


@given(ned=st.tuples(speed, speed, speed), psi=st.floats(-3.1, 3.1), theta=angle, phi=st.floats(-3.1, 3.1))
def test_earth_to_body_is_the_transpose_rotation(ned, psi: float, theta: float, phi: float) -> None:  # type: ignore[no-untyped-def]
    got = kinematics.earth_to_body(*ned, psi, theta, phi)
    expected = rotation_body_to_earth(psi, theta, phi).T @ np.array(ned)
    assert tuple(got) == pytest.approx(tuple(expected), abs=1e-9)


@given(rates=st.tuples(rate, rate, rate), theta=angle, phi=st.floats(-3.1, 3.1))
def test_body_rates_and_euler_rates_are_inverses(rates, theta: float, phi: float) -> None:  # type: ignore[no-untyped-def]
    pqr = kinematics.body_rates(*rates, theta, phi)
    assert tuple(map(float, kinematics.euler_rates(*pqr, theta, phi))) == pytest.approx(rates, abs=1e-9)
    back = kinematics.body_rates(*kinematics.euler_rates(*rates, theta, phi), theta, phi)
    assert tuple(map(float, back)) == pytest.approx(rates, abs=1e-9)


incidence = st.floats(-0.15, 0.35)
sideslip = st.floats(-0.3, 0.3)
path_angle = st.floats(-0.3, 0.3)


@given(alpha=incidence, beta=sideslip, phi=st.floats(-1.2, 1.2), gamma=path_angle, psi=st.floats(-3.1, 3.1))
def test_pitch_for_climb_inverts_the_flight_path_angle(
    alpha: float, beta: float, phi: float, gamma: float, psi: float
) -> None:
    theta = float(kinematics.pitch_for_climb(alpha, beta, phi, gamma))
    assert abs(theta) < math.pi / 2
    # forward: the air-relative velocity rotated to north, east, up with the elementary rotations
    ned = rotation_body_to_earth(psi, theta, phi) @ np.array(kinematics.body_velocity(1.0, alpha, beta), dtype=float)
    assert math.atan2(-ned[2], math.hypot(ned[0], ned[1])) == pytest.approx(gamma, abs=1e-12)


@given(alpha=incidence, beta=st.floats(-0.2, 0.2), G=st.floats(-0.9, 0.9), gamma=st.floats(-0.2, 0.2))
def test_coordinated_bank_zeroes_the_side_force_of_the_turn(alpha: float, beta: float, G: float, gamma: float) -> None:
    V, g = 45.0, 9.80665
    psi_dot = G * g / V
    phi = float(kinematics.coordinated_bank(alpha, beta, G, gamma))
    theta = float(kinematics.pitch_for_climb(alpha, beta, phi, gamma))
    p, _, r = map(float, kinematics.body_rates(psi_dot, 0.0, 0.0, theta, phi))
    u, _, w = map(float, kinematics.body_velocity(V, alpha, beta))
    # Steady turn, no side force: the body-y equation m (v_dot + r u - p w) = Y + m g cos(theta) sin(phi)
    # with v_dot = 0 and Y = 0 leaves r u - p w = g cos(theta) sin(phi).
    assert r * u - p * w == pytest.approx(g * math.cos(theta) * math.sin(phi), abs=1e-9)
    assert math.copysign(1.0, phi) == math.copysign(1.0, G) or G == 0.0  # banked into the turn
