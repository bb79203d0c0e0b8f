"""The Beaver autopilot (FDC's APILOT1–3, design by P.N.H. Wever) built from closed-loop blocks.

`Autopilot` returns `beaver_cas.blocks.Controller` blocks for `beaver_cas.simulate.simulate`:
the control laws of the symmetric channel (pitch attitude hold PAH; altitude hold ALH, altitude
select ALS, glideslope GS as outer loops) and the asymmetric channel (roll attitude hold RAH with
the turn coordinator; heading hold HH, VOR navigation NAV, localiser LOC as outer loops), their
gain schedules in the measured airspeed, their limits, the armed → coupled switching of GS, LOC
and NAV as latching discrete logic, the 0.03 s command delays, FDC's actuator-and-cable models
and FDC's sensor delays (H 0.4 s, Ḣ 0.8 s, V 0.4 s). Every signal is a deviation from the
operating point, as in FDC; the laws read absolute values (V for the gains, φ, q, r, the ILS
angles) by adding the operating point's value.

Units: radians throughout (the glideslope sensitivity is per radian). FDC's GS gain
K_εgs·π/180 multiplies ε_gs in degrees; with ε_gs in radians the same law reads
(0.00575 V² − 0.63 V + 18.00625)/1000 · ε_gs · R̂_gs. The GS capture threshold |ε_gs| < 0.005
is in FDC's degrees (8.7e-5 rad).

This module holds the laws and the mode logic; the scenarios that fly them (the automatic ILS
approach, the VOR intercept, their results and metrics) are in `beaver_cas.approach`.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca

from . import actuators, sensors
from ._checks import require_bool
from ._ops import saturate, wrap
from ._types import Scalar
from .atmosphere import G0
from .blocks import Controller
from .errors import ParameterError, ParameterTypeError
from .model import BeaverModel, resolve_model
from .nav import I_MAX, ILS, VOR
from .signals import Signal
from .trimpoint import TrimPoint, operating_point

if TYPE_CHECKING:
    from .results import SimResult

DEG = math.pi / 180.0
SYMMETRIC_MODES = ("PAH", "ALH", "ALS", "GS")
"""Symmetric modes: pitch attitude hold, altitude hold, altitude select (climb rate), glideslope (armed as ALH)."""
ASYMMETRIC_MODES = ("RAH", "HH", "NAV", "LOC")
"""Asymmetric modes: roll attitude hold, heading hold/select, VOR navigation and localiser (both armed as HH)."""
REFERENCES = {"PAH": "theta_ref", "ALH": "H_ref", "ALS": "Hdot_ref", "RAH": "phi_ref", "HH": "psi_ref"}
"""The reference label of each mode (a deviation from the operating point: rad, m, m/s)."""
THETA_REF_RANGE = (-8.0 * DEG, 18.0 * DEG)
"""Limits of the pitch-attitude reference [rad]."""
PHI_REF_MAX = 30.0 * DEG
"""Limit of the roll-attitude reference [rad]."""
COMMAND_MAX = 10.0 * DEG
"""Limit of the δe, δa, δr commands [rad]."""
GS_CAPTURE = 0.005 * DEG
"""GS armed → coupled when |ε_gs| is below this [rad]."""
LOC_CAPTURE = 1e-4
"""LOC armed → coupled when Γ_loc + 10 dΓ_loc/dt has crossed zero by this [rad]."""
NAV_RANGE = 20000.0
"""Range [m] beyond which FDC's NAV gain applies as is; closer in it shrinks in proportion.

Not in FDC, whose constant K_ΓVOR on the angular deviation raises the loop gain as 1/range and
makes the Beaver circle at the bank limit within a few kilometres of the station; scaling with
range makes the law act on the cross-track distance there, as LOC's R̂_loc does."""
LOC_ON_SCALE = 0.5
"""LOC couples only while the localiser current is on scale, below this fraction of full scale (`beaver_cas.nav.I_MAX`).

Not in FDC: with ILS noise and turbulence, FDC's lead condition alone fires far off the beam (the
needle at its stop), and the LOC law then settles into a limit cycle at the bank limit."""
NAV_CAPTURE = 1e-4
"""NAV armed → coupled when |Γ_VOR| is below this [rad]."""
LOGIC_SAMPLE_TIME = 0.01
"""Sample time of the mode logic [s]."""
AUTOTHROTTLE_GAINS = (2.2, 0.22)
"""Autothrottle K_p ["Hg/(m/s)] and K_i ["Hg/m]: about an 8 s speed loop at 45 m/s (∂V̇/∂p_z = 0.057 m/s² per "Hg)."""


_BLOCKS: dict[tuple[Any, ...], tuple[Controller, ...]] = {}
_BLOCKS_LOCK = threading.Lock()


def gains(V: Any) -> dict[str, Any]:
    """FDC's gain schedules at true airspeed ``V`` [m/s] (floats or CasADi expressions), in SI units and radians.

    K_theta [-], K_q [s], K_i_theta [1/s], K_d [1/s], K_H [rad/m], K_Hdot [rad/(m/s)],
    K_gs [1/m] (on ε_gs in rad times R̂_gs in m), K_tc [rad/s], K_phi [-], K_i_phi [1/s], K_r [-],
    d_ar [s], d_rr [s], K_psi [-], K_loc [1/m], K_vor [-].
    """
    return {
        "K_theta": -1.375e-3 * V**2 + 0.1575 * V - 4.8031,
        "K_q": -4.75e-4 * V**2 + 0.0540 * V - 1.5931,
        "K_i_theta": 0.5,
        "K_d": -2.5e-3 * V + 0.2875,
        "K_H": (-1e-4 * V**2 + 0.015 * V - 0.5975) * DEG,
        "K_Hdot": (-3.875e-4 * V**2 + 0.04025 * V - 1.1041) * DEG,
        "K_gs": (0.00575 * V**2 - 0.63 * V + 18.00625) / 1000.0,
        "K_tc": 5e-4 * V**2 - 0.03 * V + 0.9375,
        "K_phi": 9.75e-4 * V**2 - 0.108 * V + 2.335625,
        "K_i_phi": 0.25,
        "K_r": -4.0,
        "d_ar": 0.165,
        "d_rr": -7.5e-5 * V**2 + 0.0095 * V - 0.4606,
        "K_psi": 0.05 * V - 1.1,
        "K_loc": (7.75e-3 * V**2 - 0.76 * V + 15.75625) / 1000.0,
        "K_vor": 5.375e-2 * V**2 - 6.825 * V + 153.03125,
    }


class _Limits(dict[str, Any]):
    """The limits a control law applies, by name, each with the expression that is 1 while it acts
    (the block's `beaver_cas.blocks.Controller.saturations`)."""

    def clip(self, name: str, value: Any, lo: float, hi: float) -> Any:
        """``value`` held within [lo, hi] (`beaver_cas._ops.saturate`), recorded as ``name``."""
        self[name] = ca.logic_or(value < lo, value > hi)
        return saturate(value, lo, hi)

    def integrator(self, name: str, x: Any, rate: Any, limit: float) -> Any:
        """ẋ of an integrator whose state stays within ±limit (it stops there: FDC's limited integrator)."""
        held = ca.logic_or(ca.logic_and(x >= limit, rate > 0), ca.logic_and(x <= -limit, rate < 0))
        self[name] = held
        return ca.if_else(held, 0.0, rate)


def _saturations(
    law: Callable[[ca.SX, ca.SX], tuple[Any, Any, _Limits]], n_states: int, n_inputs: int
) -> dict[str, Callable[[ca.SX, ca.SX], Any]]:
    """`Controller.saturations` of a law that returns (ẋ, y, limits)."""
    names = list(law(ca.SX.sym("x", n_states), ca.SX.sym("u", n_inputs))[2])

    def active(name: str) -> Callable[[ca.SX, ca.SX], Any]:
        return lambda x, u: law(x, u)[2][name]

    return {name: active(name) for name in names}


def course_deviation(qdr: Any, course: float) -> Any:
    """Course deviation [rad] a VOR receiver shows for the selected ``course``, TO or FROM, saturated ±10°.

    Positive when the aircraft is right of the course line (fly left), as FDC's Γ_VOR on an
    inbound course and as Γ_loc: FROM the station (the aircraft ahead of it along the course) it
    is QDR − course, TO the station course + π − QDR. FDC's CD − atan(Δy/Δx) has that sign
    inbound only (atan folds the bearing) and the opposite one outbound.

    Parameters
    ----------
    qdr : float or CasADi expression
        The bearing of the aircraft from the station, QDR [rad].
    course : float
        The selected course [rad].
    """
    from_ = wrap(qdr - course)
    to = wrap(course + math.pi - qdr)
    return saturate(ca.if_else(ca.fabs(from_) <= 0.5 * math.pi, from_, to), -VOR.GAMMA_MAX, VOR.GAMMA_MAX)


def _actuator_speed(value: float, model: BeaverModel) -> float:
    """``value`` as the speed of one of the model's actuator models (45.0 is the int 45), else a `ParameterError`."""
    speed = actuators.stored_speed(value, model, "actuator_speed")
    return int(speed) if speed.is_integer() else speed


class _Signals:
    """Named inputs of a block: ``s['theta']`` is the SX element of that input label."""

    def __init__(self, names: Sequence[str], u: ca.SX) -> None:
        self._index = {n: i for i, n in enumerate(names)}
        self._u = u

    def __getitem__(self, name: str) -> ca.SX:
        return self._u[self._index[name]]


@dataclasses.dataclass(frozen=True)
class Autopilot:
    """FDC's Beaver autopilot around an operating point, as blocks for `simulate`.

    Parameters
    ----------
    point : TrimPoint
        The operating point (signals are deviations from it; the gains are scheduled on the
        measured airspeed).
    modes : (symmetric, asymmetric)
        One of `SYMMETRIC_MODES` and one of `ASYMMETRIC_MODES`, e.g. ``("ALH", "HH")`` (a list of
        two is stored as a tuple); ``"GS"`` flies ALH until the glideslope is captured, ``"LOC"``
        and ``"NAV"`` fly HH until the beam or radial is captured (armed → coupled, latched).
    references : mapping, optional
        Reference deviations of the modes by label (`REFERENCES`: ``theta_ref`` [rad], ``H_ref``
        [m], ``Hdot_ref`` [m/s], ``phi_ref`` [rad], ``psi_ref`` [rad]), numbers or Signals; zero
        by default.
    ils : ILS, optional
        The ILS of GS and LOC (`ILS()` by default).
    vor : VOR, optional
        The VOR of NAV (required for NAV); its ``course`` is the course datum.
    altitude_filter : None, ``'quantizer'`` or ``'moving_average'``
        After the H sensor delay (FDC's APILOT3 options).
    actuator_speed : float
        The airspeed [m/s] of the aircraft's actuator models to use (``model.aircraft.actuators``;
        the bundled Beaver's are FDC's at 35, 45 and 55 m/s; 45 by default); a whole number (45.0)
        is stored as that int.
    autothrottle : bool
        Hold the airspeed of the operating point with the manifold pressure (a PI law,
        `AUTOTHROTTLE_GAINS`; not in FDC, whose approach flies at constant throttle and speeds up
        beyond the model's validity on the glideslope).
    model : BeaverModel, optional
        The model ``point`` was trimmed with (the bundled Beaver's by default; stored resolved): its
        aircraft's actuator models are the loop's, and `simulate` runs it. A point of other
        aircraft data is a `beaver_cas.errors.AircraftMismatchError`.
    """

    point: TrimPoint
    modes: tuple[str, str] = ("PAH", "RAH")
    references: Mapping[str, Signal | float] = dataclasses.field(default_factory=dict)
    ils: ILS | None = None
    vor: VOR | None = None
    altitude_filter: str | None = None
    actuator_speed: float = 45
    autothrottle: bool = False
    model: BeaverModel | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.point, TrimPoint):
            raise ParameterTypeError("point", self.point, f"point = {self.point!r} is not a TrimPoint")
        model = resolve_model(self.model)
        object.__setattr__(self, "model", model)
        operating_point(self.point, model)
        modes = self.modes
        pair = f"modes = {modes!r} must be a pair (symmetric, asymmetric), e.g. ('ALH', 'HH')"
        if not isinstance(modes, (str, tuple, list)):
            raise ParameterTypeError("modes", modes, pair)
        if isinstance(modes, str) or len(modes) != 2:
            raise ParameterError("modes", modes, pair)
        sym, asym = modes
        if not isinstance(sym, str) or sym not in SYMMETRIC_MODES:
            message = f"modes[0] = {sym!r}; valid symmetric modes: {', '.join(SYMMETRIC_MODES)}"
            raise ParameterError("modes", modes, message)
        if not isinstance(asym, str) or asym not in ASYMMETRIC_MODES:
            message = f"modes[1] = {asym!r}; valid asymmetric modes: {', '.join(ASYMMETRIC_MODES)}"
            raise ParameterError("modes", modes, message)
        object.__setattr__(self, "modes", (str(sym), str(asym)))
        if self.ils is not None and not isinstance(self.ils, ILS):
            raise ParameterTypeError("ils", self.ils, f"ils = {self.ils!r} is not an ILS")
        if self.vor is not None and not isinstance(self.vor, VOR):
            raise ParameterTypeError("vor", self.vor, f"vor = {self.vor!r} is not a VOR")
        if asym == "NAV" and self.vor is None:
            raise ParameterError("vor", None, "modes: NAV needs a vor")
        object.__setattr__(self, "actuator_speed", _actuator_speed(self.actuator_speed, model))
        if self.altitude_filter not in (None, "quantizer", "moving_average"):
            message = f"altitude_filter = {self.altitude_filter!r} must be None, 'quantizer' or 'moving_average'"
            raise ParameterError("altitude_filter", self.altitude_filter, message)
        object.__setattr__(self, "autothrottle", require_bool("autothrottle", self.autothrottle))
        if not isinstance(self.references, Mapping):
            message = f"references = {self.references!r} must be a mapping of reference label to a number or Signal"
            raise ParameterTypeError("references", self.references, message)
        if (sym == "GS" or asym == "LOC") and self.ils is None:
            object.__setattr__(self, "ils", ILS())
        valid = set(self._reference_labels())
        for name in self.references:
            if name not in valid:
                message = (
                    f"references: {name!r} is not a reference of modes {self.modes}; "
                    f"valid: {', '.join(sorted(valid)) or 'none'}"
                )
                raise ParameterError("references", name, message)

    # -- public -------------------------------------------------------------------------------
    @property
    def nav(self) -> tuple[ILS | VOR, ...]:
        """The navaids the laws read (pass them to `simulate` as ``nav``)."""
        return tuple(
            n
            for n in (self.ils if self._uses_ils else None, self.vor if self.modes[1] == "NAV" else None)
            if n is not None
        )

    @property
    def inputs(self) -> dict[str, Signal | float]:
        """The reference signals for `simulate`'s ``inputs`` (zero where not given)."""
        return {label: self.references.get(label, 0.0) for label in self._reference_labels()}

    def controllers(self) -> list[Controller]:
        """Every block: sensors, rate filters, mode logic, the two channels' laws, delays, actuators.

        Built once per operating point and configuration (the references are inputs, not part of
        the blocks) and shared; building them costs about 20 ms.
        """
        key = (
            self.point.x.tobytes(),
            self.point.u.tobytes(),
            self.modes,
            self.ils,
            self.vor,
            self.altitude_filter,
            self.actuator_speed,
            self.autothrottle,
            resolve_model(self.model).aircraft.fingerprint,
        )
        with _BLOCKS_LOCK:
            if key not in _BLOCKS:
                if len(_BLOCKS) >= 64:
                    _BLOCKS.pop(next(iter(_BLOCKS)))
                _BLOCKS[key] = tuple(self._build())
            return list(_BLOCKS[key])

    def _build(self) -> list[Controller]:
        blocks: list[Controller] = [*self._sensors()]
        if self._uses_ils:
            blocks.append(self._rate_filters())
        logic = self._logic()
        if logic is not None:
            blocks.append(logic)
        blocks += [self._symmetric(), self._asymmetric()]
        if self.autothrottle:
            blocks.append(self._autothrottle())
        blocks += actuators.fdc_delays()
        blocks += actuators.fdc(self.actuator_speed, aircraft=self.model)
        return blocks

    def simulate(self, t_final: float, **kwargs: Any) -> SimResult:
        """`beaver_cas.simulate.simulate` the point with this autopilot (``inputs``, ``controllers``, ``nav``
        and ``model`` filled in); the laws themselves do not depend on the simulator.

        Parameters
        ----------
        t_final : float
            The end time [s].
        **kwargs
            Further arguments of `beaver_cas.simulate.simulate` (``dt``, ``wind``, ``turbulence``, ...);
            ``inputs`` are added to the autopilot's, ``model`` replaces the autopilot's model. An unknown
            keyword, ``controllers`` or ``nav`` is a ``TypeError``.
        """
        from .simulate import simulate

        inputs = {**self.inputs, **kwargs.pop("inputs", {})}
        kwargs.setdefault("model", self.model)
        return simulate(self.point, t_final, inputs, controllers=self.controllers(), nav=self.nav, **kwargs)

    # -- structure ----------------------------------------------------------------------------
    @property
    def _uses_ils(self) -> bool:
        return self.modes[0] == "GS" or self.modes[1] == "LOC"

    def _reference_labels(self) -> list[str]:
        sym, asym = self.modes
        out = [REFERENCES[m] for m in (sym, asym) if m in REFERENCES]
        if sym == "GS":
            out.append("H_ref")
        if asym in ("LOC", "NAV"):
            out.append("psi_ref")
        return out

    def _trim_value(self, name: str) -> float:
        return self.point.values()[name]

    def _nav_at_point(self) -> dict[str, Scalar]:
        out: dict[str, Scalar] = {}
        if self._uses_ils and self.ils is not None:
            out.update(self.ils.expressions(self.point.x))
        if self.modes[1] == "NAV" and self.vor is not None:
            out.update(self.vor.expressions(self.point.x))
        return out

    def _sensors(self) -> list[Controller]:
        sym = self.modes[0]
        measured = ["V"] + (["H"] if sym in ("ALH", "GS") else []) + (["Hdot"] if sym == "ALS" else [])
        return sensors.fdc(measured, altitude_filter=self.altitude_filter if "H" in measured else None)

    def _rate_filters(self) -> Controller:
        """Filtered derivatives s/(s + 1) of ε_gs and Γ_loc (absolute values)."""
        names = [n for n, used in (("eps_gs", self.modes[0] == "GS"), ("Gamma_loc", self.modes[1] == "LOC")) if used]
        at = self._nav_at_point()
        absolute = [float(at[n]) for n in names]
        return Controller(
            "ap_rate_filters",
            [f"{n}_lag" for n in names],
            names,
            [f"{n}_rate" for n in names],
            dynamics=lambda x, u: ca.vertcat(*(u[i] + absolute[i] - x[i] for i in range(len(names)))),
            output=lambda x, u: ca.vertcat(*(u[i] + absolute[i] - x[i] for i in range(len(names)))),
            initial=absolute,
        )

    def _logic(self) -> Controller | None:
        """Latching armed → coupled switches, sampled every `LOGIC_SAMPLE_TIME`."""
        sym, asym = self.modes
        at = self._nav_at_point()
        flags, inputs = [], []
        if sym == "GS":
            flags.append("gs_coupled")
            inputs.append("eps_gs")
        if asym == "LOC":
            flags.append("loc_coupled")
            inputs += ["Gamma_loc", "Gamma_loc_rate", "i_loc"]
        if asym == "NAV":
            flags.append("nav_coupled")
            inputs.append("qdr")
        if not flags:
            return None

        def conditions(u: ca.SX) -> list[ca.SX]:
            s = _Signals(inputs, u)
            out = []
            if sym == "GS":
                out.append(ca.fabs(s["eps_gs"] + at["eps_gs"]) < GS_CAPTURE)
            if asym == "LOC":
                gamma = s["Gamma_loc"] + at["Gamma_loc"]
                lead = gamma + 10.0 * s["Gamma_loc_rate"]
                crossing = ca.logic_or(
                    ca.logic_and(lead > LOC_CAPTURE, gamma < 0), ca.logic_and(lead < -LOC_CAPTURE, gamma > 0)
                )
                on_scale = ca.fabs(s["i_loc"] + at["i_loc"]) < LOC_ON_SCALE * I_MAX
                out.append(ca.logic_and(crossing, on_scale))
            if asym == "NAV" and self.vor is not None:
                out.append(ca.fabs(course_deviation(s["qdr"] + at["qdr"], self.vor.course)) < NAV_CAPTURE)
            return out

        armed = Controller("ap_mode_linear", [], inputs, flags, None, lambda x, u: ca.SX.zeros(len(flags)))
        return Controller(
            "ap_mode",
            flags,
            inputs,
            flags,
            dynamics=lambda x, u: ca.vertcat(
                *(ca.fmax(x[i], ca.if_else(c, 1.0, 0.0)) for i, c in enumerate(conditions(u)))
            ),
            output=lambda x, u: x,
            dt=LOGIC_SAMPLE_TIME,
            linear=armed,
        )

    def _autothrottle(self) -> Controller:
        """Δp_z = −K_p ΔV_meas − K_i ∫ΔV_meas dt, the integral limited to ±15 "Hg."""
        kp, ki = AUTOTHROTTLE_GAINS

        def law(x: ca.SX, u: ca.SX) -> tuple[Any, Any, _Limits]:
            limits = _Limits()
            return limits.integrator("integral", ki * x[0], -ki * u[0], 15.0) / ki, -kp * u[0] + ki * x[0], limits

        return Controller(
            "ap_autothrottle",
            ["speed_integral"],
            ["V_meas"],
            ["pz"],
            lambda x, u: law(x, u)[0],
            lambda x, u: law(x, u)[1],
            units={"pz": '"Hg'},
            saturations=_saturations(law, 1, 1),
        )

    def _symmetric(self) -> Controller:
        """PAH with the outer loop of the symmetric mode; output the elevator command ``de_ref``."""
        sym = self.modes[0]
        at = self._nav_at_point()
        V0, q0, r0, ph0 = (self._trim_value(n) for n in ("V", "q", "r", "phi"))
        H0 = self._trim_value("H")
        names = ["theta", "q", "r", "phi", "V_meas"]
        states = ["pah_integral"]
        if sym != "PAH":
            states.append("washout_lag")
            names += {
                "ALH": ["H_meas", "H_ref"],
                "ALS": ["Hdot_meas", "Hdot_ref"],
                "GS": ["H_meas", "H_ref", "eps_gs", "eps_gs_rate", "H", "gs_coupled"],
            }[sym]
        else:
            names.append("theta_ref")
        if sym == "ALS":
            states.append("als_lag")
        ils = self.ils

        def law(x: ca.SX, u: ca.SX) -> tuple[ca.SX, ca.SX, _Limits]:
            s = _Signals(names, u)
            limits = _Limits()
            k = gains(V0 + s["V_meas"])
            dtheta = s["theta"]
            derivs: list[ca.SX] = []
            if sym == "PAH":
                theta_ref, feedback = s["theta_ref"], dtheta
            else:
                lag = x[1]
                derivs.append(k["K_d"] * (dtheta - lag))
                feedback = dtheta - limits.clip("washout", lag, -20 * DEG, 20 * DEG)
                if sym == "ALS":
                    derivs.append(-0.15 * x[2] + s["Hdot_ref"] - s["Hdot_meas"])
                    outer = k["K_Hdot"] * x[2]
                else:
                    outer = k["K_H"] * (s["H_ref"] - s["H_meas"])
                if sym == "GS" and ils is not None:
                    R = (s["H"] + H0 - ils.threshold[2]) / math.sin(abs(ils.gamma_gs)) + ils.gs_distance
                    gs = k["K_gs"] * (s["eps_gs"] + at["eps_gs"] + s["eps_gs_rate"]) * R
                    outer = (1 - s["gs_coupled"]) * outer + s["gs_coupled"] * gs
                theta_ref = outer / k["K_theta"]
            error = limits.clip("theta_ref", theta_ref, *THETA_REF_RANGE) - feedback
            u1 = limits.clip("pitch_error", k["K_theta"] * error, -2 * DEG, 2 * DEG)
            integral = limits.integrator("pah_integral", x[0], k["K_i_theta"] * u1, 10 * DEG)
            phi, q, r = s["phi"] + ph0, s["q"] + q0, s["r"] + r0
            q_tc = r * ca.tan(phi) + k["K_tc"] * (1 / ca.cos(phi) - 1)
            de = u1 + x[0] - k["K_q"] * (q - q_tc)
            return ca.vertcat(integral, *derivs), limits.clip("de_ref", de, -COMMAND_MAX, COMMAND_MAX), limits

        return Controller(
            "ap_symmetric",
            states,
            names,
            ["de_ref"],
            lambda x, u: law(x, u)[0],
            lambda x, u: law(x, u)[1],
            units={"de_ref": "rad"},
            saturations=_saturations(law, len(states), len(names)),
        )

    def _asymmetric(self) -> Controller:
        """RAH with the turn coordinator and the outer loop of the asymmetric mode; outputs ``da_ref``, ``dr_ref``."""
        asym = self.modes[1]
        at = self._nav_at_point()
        V0, r0, ph0, psi0, H0 = (self._trim_value(n) for n in ("V", "r", "phi", "psi", "H"))
        names = ["phi", "r", "V_meas"]
        states = ["rah_integral"]
        if asym == "RAH":
            names.append("phi_ref")
        else:
            names += ["psi", "psi_ref"]
        if asym == "LOC":
            names += ["Gamma_loc", "Gamma_loc_rate", "H", "loc_coupled"]
        if asym == "NAV":
            names += ["qdr", "R_vor", "cone_flag", "nav_coupled"]
            states += ["nav_lag", "nav_washout"]
        ils, vor = self.ils, self.vor

        def law(x: ca.SX, u: ca.SX) -> tuple[ca.SX, ca.SX, _Limits]:
            s = _Signals(names, u)
            limits = _Limits()
            k = gains(V0 + s["V_meas"])
            derivs: list[ca.SX] = []
            if asym == "RAH":
                phi_ref = s["phi_ref"]
            else:
                phi_ref = k["K_psi"] * wrap(s["psi_ref"] - s["psi"])
                if asym == "LOC" and ils is not None:
                    R = (s["H"] + H0 - ils.threshold[2]) / math.sin(abs(ils.gamma_gs)) + abs(ils.loc_distance)
                    loc = k["K_loc"] * (s["Gamma_loc"] + at["Gamma_loc"] + 10.0 * s["Gamma_loc_rate"]) * R
                    phi_ref = (1 - s["loc_coupled"]) * phi_ref + s["loc_coupled"] * loc
                if asym == "NAV" and vor is not None:
                    in_cone = s["cone_flag"] + at["cone_flag"]
                    scale = ca.fmin(s["R_vor"] + at["R_vor"], NAV_RANGE) / NAV_RANGE
                    gamma = course_deviation(s["qdr"] + at["qdr"], vor.course) * scale * (1 - in_cone)
                    heading = k["K_psi"] * wrap(vor.course - psi0 - s["psi"])
                    derivs += [-x[1] + k["K_vor"] * gamma, (heading - x[2]) / 15.0]
                    nav = x[1] + heading - x[2]
                    phi_ref = (1 - s["nav_coupled"]) * phi_ref + s["nav_coupled"] * nav
            error = limits.clip("phi_ref", phi_ref, -PHI_REF_MAX, PHI_REF_MAX) - s["phi"]
            u1 = limits.clip("roll_error", k["K_phi"] * error, -3.75 * DEG, 3.75 * DEG)
            integral = limits.integrator("rah_integral", x[0], k["K_i_phi"] * u1, 1 * DEG)
            phi, r = s["phi"] + ph0, s["r"] + r0
            da = u1 + x[0] + k["d_ar"] * r
            dr = k["K_r"] * (G0 / (V0 + s["V_meas"])) * ca.sin(phi) + (k["d_rr"] - k["K_r"]) * r
            commands = ca.vertcat(
                limits.clip("da_ref", da, -COMMAND_MAX, COMMAND_MAX),
                limits.clip("dr_ref", dr, -COMMAND_MAX, COMMAND_MAX),
            )
            return ca.vertcat(integral, *derivs), commands, limits

        return Controller(
            "ap_asymmetric",
            states,
            names,
            ["da_ref", "dr_ref"],
            lambda x, u: law(x, u)[0],
            lambda x, u: law(x, u)[1],
            units={"da_ref": "rad", "dr_ref": "rad"},
            saturations=_saturations(law, len(states), len(names)),
        )
