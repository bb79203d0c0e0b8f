"""The nonlinear DHC-2 Beaver model, assembled once per aircraft as one CasADi graph.

`BeaverModel` joins the sub-models (atmosphere, air data, aerodynamics, propulsion, forces,
equations of motion, kinematics) into CasADi Functions: ``f`` (x, u) → ẋ, ``outputs``
(x, u) → y, and their state-fixed variants (FDC's FIXSTATE, ẋ ⊙ xfix).  Trim, linearisation,
simulation and code generation all use these Functions; no equation of the model exists twice.
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Iterable, Mapping

import casadi as ca
import numpy as np

from . import aerodynamics, atmosphere, eom, forces, kinematics, propulsion
from .aircraft import Aircraft
from .errors import ModelInputError, ValidityWarning
from .variables import INPUTS, STATES, SignalInfo

XFIX_PRESETS: Mapping[str, tuple[str, ...]] = {
    "symmetric": ("beta", "p", "r", "psi", "phi", "ye"),
    "asymmetric": ("V", "alpha", "q", "theta", "xe", "H"),
    "V": ("V",),
}
"""FIXSTATE presets by name → the states they hold.

``'symmetric'`` keeps only the symmetric motion (FDC's "fix asymmetrical states"),
``'asymmetric'`` keeps only the asymmetric motion ("fix symmetrical states"), ``'V'`` holds the
airspeed (an ideal autothrottle).
"""

_OUTPUTS: tuple[tuple[str, str, str], ...] = (
    ("u", "m/s", "air-relative velocity along body x"),
    ("v", "m/s", "air-relative velocity along body y"),
    ("w", "m/s", "air-relative velocity along body z"),
    ("u_dot", "m/s^2", "rate of change of u (from the state-fixed xdot)"),
    ("v_dot", "m/s^2", "rate of change of v (from the state-fixed xdot)"),
    ("w_dot", "m/s^2", "rate of change of w (from the state-fixed xdot)"),
    ("pb2V", "-", "dimensionless roll rate p b / 2V"),
    ("qcV", "-", "dimensionless pitch rate q cbar / V (full chord)"),
    ("rb2V", "-", "dimensionless yaw rate r b / 2V"),
    ("gamma", "rad", "flight-path angle over the ground, exact atan2(Hdot, horizontal ground speed)"),
    ("gamma_air", "rad", "flight-path angle relative to the air mass, exact"),
    ("fpa", "g", "along-path acceleration Vdot / g0 (FDC's fpa)"),
    ("chi", "rad", "ground track, exact atan2(ye_dot, xe_dot); FDC approximates psi + beta"),
    ("Phi", "rad", "bank angle of the air-relative velocity axes, exact; FDC approximates phi cos(theta - alpha0)"),
    ("Vg", "m/s", "ground speed (three-dimensional)"),
    ("Hdot", "m/s", "rate of climb over the ground"),
    ("dpt", "-", "total-pressure increase across the propeller over qdyn"),
    ("P_kW", "kW", "engine power"),
    ("Ax", "g", "specific force along body x incl. wind forces, (Fx - X_gr)/(m g0) (FDC)"),
    ("Ay", "g", "specific force along body y incl. wind forces, (Fy - Y_gr)/(m g0) (FDC)"),
    ("Az", "g", "specific force along body z incl. wind forces, (Fz - Z_gr)/(m g0) (FDC)"),
    ("axk", "g", "kinematic acceleration along body x, Fx/(m g0)"),
    ("ayk", "g", "kinematic acceleration along body y, Fy/(m g0)"),
    ("azk", "g", "kinematic acceleration along body z, Fz/(m g0)"),
    ("nx", "g", "load factor along body x, aerodynamic + engine force / (m g0)"),
    ("ny", "g", "load factor along body y, aerodynamic + engine force / (m g0)"),
    ("nz", "g", "load factor, positive up: -(Z_a + Z_p)/(m g0), 1 in level flight"),
    ("CX_a", "-", "aerodynamic force coefficient along body x"),
    ("CY_a", "-", "aerodynamic force coefficient along body y (without the beta-dot term)"),
    ("CZ_a", "-", "aerodynamic force coefficient along body z"),
    ("Cl_a", "-", "aerodynamic rolling-moment coefficient"),
    ("Cm_a", "-", "aerodynamic pitching-moment coefficient"),
    ("Cn_a", "-", "aerodynamic yawing-moment coefficient"),
    ("CX_p", "-", "engine force coefficient along body x"),
    ("CY_p", "-", "engine force coefficient along body y (zero)"),
    ("CZ_p", "-", "engine force coefficient along body z"),
    ("Cl_p", "-", "engine rolling-moment coefficient"),
    ("Cm_p", "-", "engine pitching-moment coefficient"),
    ("Cn_p", "-", "engine yawing-moment coefficient"),
    ("X_a", "N", "aerodynamic force along body x"),
    ("Y_a", "N", "aerodynamic force along body y"),
    ("Z_a", "N", "aerodynamic force along body z"),
    ("L_a", "N m", "aerodynamic rolling moment"),
    ("M_a", "N m", "aerodynamic pitching moment"),
    ("N_a", "N m", "aerodynamic yawing moment"),
    ("X_p", "N", "engine force along body x"),
    ("Y_p", "N", "engine force along body y"),
    ("Z_p", "N", "engine force along body z"),
    ("L_p", "N m", "engine rolling moment"),
    ("M_p", "N m", "engine pitching moment"),
    ("N_p", "N m", "engine yawing moment"),
    ("X_gr", "N", "weight along body x"),
    ("Y_gr", "N", "weight along body y"),
    ("Z_gr", "N", "weight along body z"),
    ("X_w", "N", "apparent wind force along body x"),
    ("Y_w", "N", "apparent wind force along body y"),
    ("Z_w", "N", "apparent wind force along body z"),
    ("rho", "kg/m^3", "air density"),
    ("ps", "Pa", "static pressure"),
    ("T", "K", "static temperature"),
    ("mu", "kg/(m s)", "dynamic viscosity"),
    ("g", "m/s^2", "gravitational acceleration at altitude"),
    ("a", "m/s", "speed of sound"),
    ("Mach", "-", "Mach number"),
    ("qdyn", "Pa", "dynamic pressure"),
    ("qc", "Pa", "impact pressure"),
    ("Ve", "m/s", "equivalent airspeed"),
    ("Vc", "m/s", "calibrated airspeed"),
    ("Tt", "K", "total temperature"),
    ("Re", "1/m", "unit Reynolds number"),
    ("Rc", "-", "Reynolds number based on the mean aerodynamic chord"),
)
OUTPUTS: tuple[SignalInfo, ...] = tuple(SignalInfo(*row) for row in _OUTPUTS)
"""The model's outputs beyond x and ẋ (every column of FDC's ``Out``, D15 exact variants)."""

_INDEX = {s.name: i for i, s in enumerate(STATES)}


def _name_list(values: Iterable[str], valid: tuple[str, ...], parameter: str) -> list[str]:
    names = [values] if isinstance(values, str) else list(values)
    for name in names:
        if name not in valid:
            raise ValueError(f"{parameter}: unknown name {name!r}; valid: {', '.join(valid)}")
    return names


def xfix_vector(spec: str | Iterable[str] | np.ndarray | None) -> np.ndarray:
    """FIXSTATE mask (12,) with 1 for a free state and 0 for a held one.

    Parameters
    ----------
    spec : None, preset name, state names, or array
        ``None`` frees every state; a name of `XFIX_PRESETS` (``'symmetric'``, ``'asymmetric'``,
        ``'V'``); an iterable of state names to hold; or a length-12 array of 0s and 1s.
    """
    mask = np.ones(len(STATES))
    if spec is None:
        return mask
    if isinstance(spec, str) and spec in XFIX_PRESETS:
        spec = XFIX_PRESETS[spec]
    if isinstance(spec, np.ndarray) or (not isinstance(spec, str) and all(isinstance(v, (int, float)) for v in spec)):
        arr = np.asarray(spec, dtype=float)
        if arr.shape != mask.shape or not np.all((arr == 0.0) | (arr == 1.0)):
            raise ValueError(f"xfix = {arr!r} must be 12 values of 0 (held) or 1 (free)")
        return arr
    names = _name_list(spec, tuple(s.name for s in STATES), "xfix")
    mask[[_INDEX[n] for n in names]] = 0.0
    return mask


class BeaverModel:
    """The nonlinear 12-state Beaver model as CasADi Functions.

    Parameters
    ----------
    aircraft : Aircraft, optional
        Aircraft data; the bundled Beaver (`Aircraft.beaver`) by default.

    Attributes
    ----------
    f : casadi.Function
        ``f(x, u) -> xdot``, all 12×1; units as in `states` / `inputs`.
    f_fixed : casadi.Function
        ``f_fixed(x, u, xfix) -> xdot ⊙ xfix`` (FIXSTATE).
    outputs : casadi.Function
        ``outputs(x, u) -> y``, y ordered as `output_names`.
    outputs_fixed : casadi.Function
        ``outputs_fixed(x, u, xfix) -> y``; only u̇, v̇, ẇ depend on xfix.
    """

    states: tuple[SignalInfo, ...] = STATES
    inputs: tuple[SignalInfo, ...] = INPUTS
    output_signals: tuple[SignalInfo, ...] = OUTPUTS
    state_names: tuple[str, ...] = tuple(s.name for s in STATES)
    input_names: tuple[str, ...] = tuple(s.name for s in INPUTS)
    output_names: tuple[str, ...] = tuple(s.name for s in OUTPUTS)

    def __init__(self, aircraft: Aircraft | None = None) -> None:
        self.aircraft = aircraft if aircraft is not None else Aircraft.beaver()
        x = ca.SX.sym("x", 12)
        u = ca.SX.sym("u", 12)
        xfix = ca.SX.sym("xfix", 12)
        xdot, y = self._graph(x, u, xfix)
        self.f_fixed = ca.Function("f_fixed", [x, u, xfix], [xdot], ["x", "u", "xfix"], ["xdot"])
        self.outputs_fixed = ca.Function("outputs_fixed", [x, u, xfix], [y], ["x", "u", "xfix"], ["y"])
        free = ca.DM.ones(12)
        self.f = ca.Function("f", [x, u], [self.f_fixed(x, u, free)], ["x", "u"], ["xdot"])
        self.outputs = ca.Function("outputs", [x, u], [self.outputs_fixed(x, u, free)], ["x", "u"], ["y"])

    def _graph(self, x: ca.SX, u: ca.SX, xfix: ca.SX) -> tuple[ca.SX, ca.SX]:
        """Assemble ẋ ⊙ xfix and the output vector from the sub-models."""
        ac = self.aircraft
        V, alpha, beta, p, q, r, psi, theta, phi, _xe, _ye, H = ca.vertsplit(x)
        de, da, dr, df, n, pz, uw, vw, ww, uw_dot, vw_dot, ww_dot = ca.vertsplit(u)

        atm = atmosphere.atmosphere(H)
        air = atmosphere.air_data(V, atm, ac.cbar)
        rates = aerodynamics.dimensionless_rates(V, p, q, r, ac.b, ac.cbar)
        c_aero = aerodynamics.aero_coefficients(alpha, beta, rates, de, da, dr, df, ac.aero)
        power = propulsion.engine_power(n, pz, atm.rho, ac.power)
        dpt = propulsion.total_pressure_rise(power, atm.rho, V, ac.prop)
        c_prop = propulsion.prop_coefficients(alpha, dpt, ac.prop)
        f_aero = forces.dimensional(c_aero, air.qdyn, ac.S, ac.b, ac.cbar)
        f_prop = forces.dimensional(c_prop, air.qdyn, ac.S, ac.b, ac.cbar)
        f_grav = forces.gravity(ac.m, atm.g, theta, phi)
        f_wind = forces.wind_forces(ac.m, p, q, r, uw, vw, ww, uw_dot, vw_dot, ww_dot)
        total = forces.Force(*(sum(parts) for parts in zip(f_aero[:3], f_prop[:3], f_grav, f_wind)))
        moment = forces.Wrench(0.0, 0.0, 0.0, *(a + b for a, b in zip(f_aero[3:], f_prop[3:])))

        V_dot, alpha_dot, beta_dot_u = eom.air_relative_rates(V, alpha, beta, p, q, r, total, ac.m)
        beta_dot = eom.beta_dot_correction(beta_dot_u, atm.rho, beta, ac.b, ac.S, ac.aero["CYbdot"], ac.m)
        p_dot, q_dot, r_dot = eom.angular_accelerations(ac.inertia_parameters, moment, p, q, r)
        euler = kinematics.euler_rates(p, q, r, theta, phi)
        air_velocity = kinematics.body_velocity(V, alpha, beta)
        ground_body = kinematics.BodyVelocity(air_velocity.u + uw, air_velocity.v + vw, air_velocity.w + ww)
        nav = kinematics.ground_velocity(ground_body, psi, theta, phi)
        xdot = xfix * ca.vertcat(V_dot, alpha_dot, beta_dot, p_dot, q_dot, r_dot, *euler, *nav)

        # u̇, v̇, ẇ: the time derivative of the body velocity along the (state-fixed) ẋ, by AD
        body_acc = ca.vertsplit(ca.jtimes(ca.vertcat(*air_velocity), x, xdot))
        gamma, chi = kinematics.flight_path(nav)
        gamma_air, _ = kinematics.flight_path(kinematics.ground_velocity(air_velocity, psi, theta, phi))
        mg0 = ac.m * atmosphere.G0
        specific = [(F - G) / mg0 for F, G in zip(total, f_grav)]
        kinematic = [F / mg0 for F in total]
        load = [(a + b) / mg0 for a, b in zip(f_aero[:3], f_prop[:3])]
        values = {
            **air_velocity._asdict(),
            "u_dot": body_acc[0], "v_dot": body_acc[1], "w_dot": body_acc[2],
            **rates._asdict(),
            "gamma": gamma, "gamma_air": gamma_air, "fpa": xdot[0] / atmosphere.G0, "chi": chi,
            "Phi": kinematics.wind_axis_bank(alpha, beta, theta, phi),
            "Vg": ca.sqrt(nav.xe_dot**2 + nav.ye_dot**2 + nav.H_dot**2), "Hdot": xdot[11],
            "dpt": dpt, "P_kW": power,
            "Ax": specific[0], "Ay": specific[1], "Az": specific[2],
            "axk": kinematic[0], "ayk": kinematic[1], "azk": kinematic[2],
            "nx": load[0], "ny": load[1], "nz": -load[2],
            **{f"{k}_a": v for k, v in c_aero._asdict().items()},
            **{f"{k}_p": v for k, v in c_prop._asdict().items()},
            **{f"{k}_a": v for k, v in f_aero._asdict().items()},
            **{f"{k}_p": v for k, v in f_prop._asdict().items()},
            **{f"{k}_gr": v for k, v in f_grav._asdict().items()},
            **{f"{k}_w": v for k, v in f_wind._asdict().items()},
            **atm._asdict(),
            **air._asdict(),
        }  # fmt: skip
        assert tuple(values) == self.output_names, "output table and graph disagree"
        return xdot, ca.vertcat(*values.values())

    @classmethod
    def signal(cls, name: str) -> SignalInfo:
        """Unit and description of a state, input or output by name."""
        for info in (*STATES, *INPUTS, *OUTPUTS):
            if info.name == name:
                return info
        raise ValueError(f"name: unknown signal {name!r}; see state_names, input_names and output_names")

    def check(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Validate states and inputs, shape (12,) or (N, 12); return them as float arrays.

        Raises `ModelInputError` (a ``ValueError``) naming the signal for non-finite values,
        V ≤ 0, |θ| ≥ 90°, |β| ≥ 90° or H outside 0–11 000 m, and warns with `ValidityWarning`
        outside the aircraft's validity range of airspeed.
        """
        x = _as_points(x, "x")
        u = _as_points(u, "u")
        if x.shape[0] != u.shape[0] and u.shape[0] != 1 and x.shape[0] != 1:
            raise ValueError(f"x has {x.shape[0]} points but u has {u.shape[0]}; give one u or as many as x")
        for arr, infos in ((x, STATES), (u, INPUTS)):
            bad = ~np.isfinite(arr)
            if bad.any():
                i, j = np.argwhere(bad)[0]
                raise ModelInputError(infos[j].name, float(arr[i, j]), "must be finite")
        _check_range(x[:, 0], "V", lambda v: v > 0.0, "must be > 0 m/s")
        for j, name in ((2, "beta"), (7, "theta")):
            _check_range(x[:, j], name, lambda v: np.abs(v) < 0.5 * math.pi, "|value| must be < pi/2 rad (90 deg)")
        _check_range(x[:, 11], "H", lambda h: (h >= 0.0) & (h <= atmosphere.H_MAX), "must be within 0-11000 m")
        V = x[:, 0]
        lo, hi = self.aircraft.V_min, self.aircraft.V_max
        outside = (V < lo) | (V > hi)
        if outside.any():
            warnings.warn(
                f"V = {float(V[outside][0])!r} m/s is outside the model's validity range {lo}-{hi} m/s TAS",
                ValidityWarning,
                stacklevel=3,
            )
        return x, u

    def evaluate(
        self, x: np.ndarray, u: np.ndarray, xfix: str | Iterable[str] | np.ndarray | None = None
    ) -> dict[str, np.ndarray | float]:
        """Evaluate the model at one point (x, u of shape (12,)) or many ((N, 12)).

        Returns a dict with ``'xdot'`` (shape like ``x``) and every output of `output_names`
        (a float per output for one point, an (N,) array for many).  ``xfix`` selects held
        states as in `xfix_vector`.
        """
        single = np.ndim(x) == 1 and np.ndim(u) == 1
        xs, us = self.check(x, u)
        mask = xfix_vector(xfix)
        N = max(xs.shape[0], us.shape[0])
        xs, us = np.broadcast_to(xs, (N, 12)), np.broadcast_to(us, (N, 12))
        xdot = np.asarray(self.f_fixed(xs.T, us.T, mask)).T
        y = np.asarray(self.outputs_fixed(xs.T, us.T, mask)).T
        if single:
            return {"xdot": xdot[0], **{k: float(y[0, i]) for i, k in enumerate(self.output_names)}}
        return {"xdot": xdot, **{k: y[:, i] for i, k in enumerate(self.output_names)}}


def _as_points(a: np.ndarray, name: str) -> np.ndarray:
    arr = np.atleast_2d(np.asarray(a, dtype=float))
    if arr.ndim != 2 or arr.shape[1] != 12:
        raise ValueError(f"{name} must have shape (12,) or (N, 12), got {np.shape(a)}")
    return arr


def _check_range(values: np.ndarray, name: str, ok, valid: str) -> None:  # type: ignore[no-untyped-def]
    good = ok(values)
    if not np.all(good):
        raise ModelInputError(name, float(values[~good][0]), valid)


@functools.lru_cache(maxsize=1)
def default_model() -> BeaverModel:
    """The model of the bundled Beaver, built once per process and shared."""
    return BeaverModel()
