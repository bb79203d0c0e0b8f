"""Radio navigation: ILS (localiser, glideslope, ICAO steady errors, noise) and VOR (FDC's NAVLIB).

The signals are CasADi expressions of the aircraft's position (and heading), so they can be
outputs of `linearize` and columns of a simulation; called with numbers they return Python floats.
Every angle is in radians: the glideslope sensitivity S_gs = 625/|γ_gs| is per radian.

Departures from FDC: the VOR bearing uses atan2 (FDC's atan is quadrant-ambiguous); the ILS
coverage flags convert metres to nautical miles with 1/1852 and compare absolute angles (FDC uses
1.852e-3 and signed angles); the ILS rate signals use the filtered derivative s/(s + 1) (FDC's
block is the lag 1/(s + 1)); the steady errors and VOR error scale the deviation before the
±150 µA / ±10° saturation, as a receiver would. The lateral ILS angles are computed as
atan2(offset, |distance along the runway|), which equals FDC's asin(offset/R) and is defined (0)
at the antenna itself, where the asin form divides 0 by 0.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import TYPE_CHECKING, Literal

import casadi as ca
import numpy as np

from ._checks import require_finite, require_range, require_seed
from ._ops import saturate, wrap
from ._types import Scalar
from .errors import ParameterError, ParameterTypeError
from .variables import N_X, SignalInfo, X

if TYPE_CHECKING:
    import control

M_PER_NM = 1852.0
"""Metres per nautical mile."""
I_MAX = 150.0
"""Full-scale deviation current [µA]."""

_CURRENT = f"(steady errors and any ILS noise included), saturated at ±{I_MAX:g} uA"
ILS_SIGNALS: tuple[SignalInfo, ...] = (
    SignalInfo("i_gs", "uA", f"glideslope current S_gs * eps_gs, positive above the glide path {_CURRENT}"),
    SignalInfo("i_loc", "uA", f"localiser current S_loc * Gamma_loc, positive right of the centreline {_CURRENT}"),
    SignalInfo("eps_gs", "rad", "angle above the glide path, seen from the glideslope antenna"),
    SignalInfo("Gamma_loc", "rad", "angle right of the runway centreline, seen from the localiser antenna"),
    SignalInfo("Gamma_gs", "rad", "angle right of the glideslope antenna's course line, seen from that antenna"),
    SignalInfo("xf", "m", "distance along the runway from the threshold, positive past it (runway frame x)"),
    SignalInfo("yf", "m", "distance right of the runway centreline (runway frame y)"),
    SignalInfo("hf", "m", "height above the runway threshold"),
    SignalInfo("d_gs", "m", "distance above the glide path, perpendicular to it"),
    SignalInfo("R_gs", "m", "horizontal distance to the glideslope antenna"),
    SignalInfo("R_loc", "m", "horizontal distance to the localiser antenna"),
    SignalInfo(
        "loc_flag",
        "-",
        "localiser flag: 1 outside its coverage (beyond 10 NM more than 35 deg off the centreline, "
        "beyond 17 NM more than 10 deg off, or beyond 25 NM), else 0",
    ),
    SignalInfo("gs_flag", "-", "glideslope flag: 1 outside its coverage (over 8 deg off its course line, or 10 NM)"),
)
"""The signals of an `ILS`, in the order of ``ILS.output_names``."""

VOR_SIGNALS: tuple[SignalInfo, ...] = (
    SignalInfo("qdr", "rad", "bearing of the aircraft from the VOR station (QDR), in [0, 2 pi), 0 = north"),
    SignalInfo("Gamma_vor", "rad", "course deviation: course - QDR wrapped, times the error factor, within ±10 deg"),
    SignalInfo("R_vor", "m", "horizontal distance to the VOR station"),
    SignalInfo("to_from", "-", "TO/FROM indicator: 1 (TO) when the heading is more than 90 deg off the QDR, else 0"),
    SignalInfo("cone_flag", "-", "1 inside the cone of silence (more than 40 deg elevation above the station), else 0"),
    SignalInfo("range_flag", "-", "1 beyond the VOR's reception range at the height above the station, else 0"),
)
"""The signals of a `VOR`, in the order of ``VOR.output_names``."""

NAV_SIGNALS: Mapping[str, SignalInfo] = MappingProxyType({s.name: s for s in (*ILS_SIGNALS, *VOR_SIGNALS)})
"""Unit and meaning of every navigation signal by name (the one home of the navaids' ``units``)."""


def _flag(condition: Scalar) -> Scalar:
    """1.0 where a CasADi/boolean condition holds, else 0.0."""
    return ca.if_else(condition, 1.0, 0.0)


def _position(owner: str, **values: Scalar) -> dict[str, Scalar] | None:
    """``values`` as finite Python floats if none is a CasADi value, else None (build expressions).

    Numbers (numpy scalars and 0-d arrays included) are checked, so a float call never yields NaN.
    """
    if any(isinstance(v, (ca.SX, ca.MX, ca.DM)) for v in values.values()):
        return None
    return {name: require_finite(f"{owner}: {name}", v) for name, v in values.items()}


@dataclasses.dataclass(frozen=True)
class ILSErrors:
    """ICAO steady ILS errors (FDC's LOCERR/GSERR): i_actual = K_S (i_nominal + Δi).

    Parameters
    ----------
    category : 1, 2 or 3
        ICAO performance category (FDC's default 2): an int (numpy integers accepted); bool and
        float values such as 2.0 are refused, as a category is a label, not a quantity.
    sensitivity_percent : float
        Percentage of the maximum allowable sensitivity error applied [%], within [−100, 100]:
        the sensitivity factor 1 + k·(percent/100) then stays within 1 ± 0.25, so the error
        never nulls or reverses the signal; a negative value lowers the sensitivity.
    misalignment_percent : float
        Percentage of the maximum allowable misalignment applied [%], within [−100, 100]; a
        negative value misaligns to the other side.
    """

    category: Literal[1, 2, 3] = 2
    sensitivity_percent: float = 100.0
    misalignment_percent: float = 100.0

    _TABLE = {1: (10.5, 0.17, 0.075, 0.25), 2: (7.5, 0.17, 0.075, 0.20), 3: (3.0, 0.10, 0.04, 0.15)}

    def __post_init__(self) -> None:
        category = self.category
        if isinstance(category, (bool, np.bool_)) or not isinstance(category, (int, np.integer)):
            raise ParameterTypeError(
                "ILSErrors.category",
                category,
                f"ILSErrors.category = {category!r} must be the int 1, 2 or 3 (the ICAO category)",
            )
        if category not in self._TABLE:
            raise ParameterError(
                "ILSErrors.category",
                category,
                f"ILSErrors.category = {category!r} must be 1, 2 or 3 (the ICAO category)",
            )
        object.__setattr__(self, "category", int(category))
        for name in ("sensitivity_percent", "misalignment_percent"):
            object.__setattr__(self, name, require_range(f"ILSErrors.{name}", getattr(self, name), -100.0, 100.0, "%"))

    def localiser(self, ils: ILS) -> tuple[float, float]:
        """(Δi_loc [µA], K_S,loc [-]) for the localiser of ``ils``: offset of the threshold displacement,
        sensitivity factor."""
        offset_m, k_loc, _, _ = self._TABLE[self.category]
        delta = ils.S_loc * math.atan(offset_m / ils.loc_distance) * self.misalignment_percent / 100.0
        return delta, 1.0 + k_loc * self.sensitivity_percent / 100.0

    def glideslope(self, ils: ILS) -> tuple[float, float]:
        """(Δi_gs [µA], K_S,gs [-]) for the glideslope of ``ils``: offset from a misaligned glide-path angle,
        sensitivity factor."""
        _, _, frac, k_gs = self._TABLE[self.category]
        delta = ils.S_gs * frac * ils.gamma_gs * self.misalignment_percent / 100.0
        return delta, 1.0 + k_gs * self.sensitivity_percent / 100.0


@dataclasses.dataclass(frozen=True)
class ILS:
    """An ILS: localiser and glideslope transmitters of one runway (FDC's block ILS).

    Parameters
    ----------
    runway_heading : runway direction ψ_RW [rad] (0 = north).
    threshold : runway threshold (x_e north, y_e east, H) [m]; the runway frame's origin.
    loc_distance : threshold to localiser antenna, along the runway [m], within (0, 20 000]
        (FDC takes |x_loc| and uses S_loc = 1 at x_loc = 0; here zero and negative are refused).
    gs_distance : threshold to glideslope antenna, along the runway [m], within [0, 3000].
    gs_offset : centreline to glideslope antenna [m] (the antenna is on the left side; its
        magnitude is used), within [−1000, 1000].
    glideslope : nominal glide-path angle [rad] (its magnitude is used), 0 < |glideslope| < 20°.
    errors : optional ICAO steady errors applied to the currents (None or `ILSErrors`).

    Numbers may be Python or numpy scalars; they are stored as Python floats.
    """

    runway_heading: float = 0.0
    threshold: tuple[float, float, float] = (20000.0, -100.0, 0.0)
    loc_distance: float = 2200.0
    gs_distance: float = 300.0
    gs_offset: float = 100.0
    glideslope: float = math.radians(3.0)
    errors: ILSErrors | None = None

    output_names = tuple(s.name for s in ILS_SIGNALS)
    units = {s.name: s.unit for s in ILS_SIGNALS}

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.errors is not None and not isinstance(self.errors, ILSErrors):
            raise ParameterTypeError(
                "ILS.errors", self.errors, f"ILS.errors = {self.errors!r} must be None or an ILSErrors"
            )
        try:
            thr = () if isinstance(self.threshold, (str, bytes)) else tuple(self.threshold)
        except TypeError:
            raise ParameterTypeError(
                "ILS.threshold",
                self.threshold,
                f"ILS.threshold = {self.threshold!r} must be a sequence (x_e, y_e, H) [m]",
            ) from None
        if len(thr) != 3:
            raise ParameterError(
                "ILS.threshold",
                self.threshold,
                f"ILS.threshold = {self.threshold!r} must be (x_e, y_e, H) [m], 3 numbers",
            )
        set_(self, "threshold", tuple(require_finite(f"ILS.threshold[{i}]", v) for i, v in enumerate(thr)))
        set_(self, "runway_heading", require_finite("ILS.runway_heading", self.runway_heading))
        loc_distance = require_range("ILS.loc_distance", self.loc_distance, 0.0, 20_000.0, "m", open_lo=True)
        set_(self, "loc_distance", loc_distance)
        set_(self, "gs_distance", require_range("ILS.gs_distance", self.gs_distance, 0.0, 3000.0, "m"))
        set_(self, "gs_offset", require_range("ILS.gs_offset", self.gs_offset, -1000.0, 1000.0, "m"))
        glideslope = require_finite("ILS.glideslope", self.glideslope)
        if not 0.0 < abs(glideslope) < math.radians(20.0):
            raise ParameterError(
                "ILS.glideslope",
                self.glideslope,
                f"ILS.glideslope = {glideslope!r} rad must be within (0, 20 deg) in magnitude",
            )
        set_(self, "glideslope", glideslope)

    @property
    def gamma_gs(self) -> float:
        """Glide-path angle as FDC uses it, −|glideslope| [rad]."""
        return -abs(self.glideslope)

    @property
    def S_gs(self) -> float:
        """Glideslope sensitivity 625/|γ_gs| [µA/rad]."""
        return 625.0 / abs(self.gamma_gs)

    @property
    def S_loc(self) -> float:
        """Localiser sensitivity 1.4 x_loc [µA/rad]."""
        return 1.4 * self.loc_distance

    def signals(
        self, xe: Scalar, ye: Scalar, H: Scalar, noise: tuple[Scalar, Scalar] | None = None
    ) -> dict[str, Scalar]:
        """ILS signals at position (``xe``, ``ye``, ``H``) [m]: north, east, altitude.

        Numbers (Python or numpy scalars, finite) give Python floats; CasADi values (SX, MX, DM)
        give CasADi expressions of them. ``noise`` are the receiver's noise currents (localiser,
        glideslope) [µA] (`ils_noise_filters`): they add to the currents before their saturation and,
        through the sensitivities, to the angles the receiver reports (Gamma_loc, eps_gs).

        Returns i_gs, i_loc [µA, ±150], eps_gs (positive above the glide path), Gamma_loc
        (positive right of the centreline), Gamma_gs [rad], xf, yf, hf, d_gs, R_gs, R_loc [m],
        loc_flag and gs_flag (1 = outside coverage). Exactly on an antenna (R_loc = 0 or
        R_gs = 0) the lateral angle is 0 and eps_gs = γ_gs + atan2(h_f, 0); the derivatives of
        the distances and angles do not exist at that point.
        """
        given = _position("ILS.signals", xe=xe, ye=ye, H=H)
        if given is not None:
            xe, ye, H = given["xe"], given["ye"], given["H"]
        x0, y0, h0 = self.threshold
        dx, dy = xe - x0, ye - y0
        c, s = math.cos(self.runway_heading), math.sin(self.runway_heading)
        xf = dx * c + dy * s
        yf = -dx * s + dy * c
        hf = H - h0
        x_loc, y_gs = self.loc_distance, -abs(self.gs_offset)
        R_loc = ca.sqrt(yf**2 + (x_loc - xf) ** 2)
        R_gs = ca.sqrt((self.gs_distance - xf) ** 2 + (yf - y_gs) ** 2)
        gamma_loc = ca.atan2(yf, ca.fabs(x_loc - xf))
        gamma_gs_lat = ca.atan2(yf - y_gs, ca.fabs(self.gs_distance - xf))
        eps = self.gamma_gs + ca.atan2(hf, R_gs)
        d_gs = (R_gs * math.tan(self.gamma_gs) + hf) * math.cos(self.gamma_gs)
        i_gs, i_loc = self.S_gs * eps, self.S_loc * gamma_loc
        if self.errors is not None:
            d_loc, k_loc = self.errors.localiser(self)
            d_g, k_g = self.errors.glideslope(self)
            i_loc, i_gs = k_loc * (i_loc + d_loc), k_g * (i_gs + d_g)
        if noise is not None:
            noise_loc, noise_gs = noise
            i_loc, i_gs = i_loc + noise_loc, i_gs + noise_gs
            gamma_loc, eps = gamma_loc + noise_loc / self.S_loc, eps + noise_gs / self.S_gs
        deg, nm_loc, nm_gs = math.pi / 180.0, R_loc / M_PER_NM, R_gs / M_PER_NM
        loc_flag = _flag(
            ca.logic_or(
                ca.logic_or(
                    ca.logic_and(ca.fabs(gamma_loc) > 35 * deg, nm_loc > 10),
                    ca.logic_and(ca.fabs(gamma_loc) > 10 * deg, nm_loc > 17),
                ),
                nm_loc > 25,
            )
        )
        gs_flag = _flag(ca.logic_or(ca.fabs(gamma_gs_lat) > 8 * deg, nm_gs > 10))
        out = {
            "i_gs": saturate(i_gs, -I_MAX, I_MAX),
            "i_loc": saturate(i_loc, -I_MAX, I_MAX),
            "eps_gs": eps,
            "Gamma_loc": gamma_loc,
            "Gamma_gs": gamma_gs_lat,
            "xf": xf,
            "yf": yf,
            "hf": hf,
            "d_gs": d_gs,
            "R_gs": R_gs,
            "R_loc": R_loc,
            "loc_flag": loc_flag,
            "gs_flag": gs_flag,
        }
        return out if given is None else {k: float(v) for k, v in out.items()}

    def expressions(self, x: ca.SX | np.ndarray, noise: tuple[Scalar, Scalar] | None = None) -> dict[str, Scalar]:
        """The signals at the aircraft state ``x`` (12), with the receiver's ``noise`` currents if given
        (see `signals`): expressions of a CasADi x, floats for numbers."""
        xe, ye, H = (x[X.index(name)] for name in ("xe", "ye", "H"))
        return self.signals(xe, ye, H, noise=noise)

    @staticmethod
    def rate_filter() -> control.TransferFunction:
        """Filtered derivative s/(s + 1) of the ILS angle signals (FDC's block is the lag 1/(s + 1))."""
        import control

        return control.tf([1.0, 0.0], [1.0, 1.0])


@dataclasses.dataclass(frozen=True)
class VOR:
    """A VOR station (FDC's block VOR and VORERR).

    Parameters
    ----------
    x, y, H : station position north, east and elevation [m].
    course : selected course (course datum) [rad], 0 = north.
    error_percent : VORERR, the course deviation is scaled by 1 + error_percent/100 [%], within
        [−50, 50] (FDC's default 5), so the error never nulls or reverses the deviation.

    Numbers may be Python or numpy scalars; they are stored as Python floats.
    """

    x: float
    y: float
    H: float
    course: float
    error_percent: float = 0.0

    output_names = tuple(s.name for s in VOR_SIGNALS)
    units = {s.name: s.unit for s in VOR_SIGNALS}
    GAMMA_MAX = math.radians(10.0)
    """Saturation of the course deviation [rad]."""

    def __post_init__(self) -> None:
        for name in ("x", "y", "H", "course"):
            object.__setattr__(self, name, require_finite(f"VOR.{name}", getattr(self, name)))
        error = require_range("VOR.error_percent", self.error_percent, -50.0, 50.0, "%")
        object.__setattr__(self, "error_percent", error)

    def range_limit(self, h: Scalar) -> Scalar:
        """Reception range [m] at height ``h`` [m] above the station (FDC's quadratic fit)."""
        return 1000.0 * (-2.3570e-6 * h**2 + 5.7087e-2 * h + 80.8612)

    def signals(self, xe: Scalar, ye: Scalar, H: Scalar, psi: Scalar) -> dict[str, Scalar]:
        """VOR signals at position (``xe``, ``ye``, ``H``) [m] (north, east, altitude) with heading ``psi`` [rad].

        Numbers (Python or numpy scalars, finite) give Python floats; CasADi values (SX, MX, DM)
        give CasADi expressions of them.

        Returns qdr (bearing from the station, [0, 2π); 0 at the station itself), Gamma_vor
        (course − QDR wrapped, scaled by the error, saturated ±10°), R_vor [m], to_from (1 = to),
        cone_flag (above 40° elevation), range_flag (beyond the reception range).
        """
        given = _position("VOR.signals", xe=xe, ye=ye, H=H, psi=psi)
        if given is not None:
            xe, ye, H, psi = given["xe"], given["ye"], given["H"], given["psi"]
        dx, dy = xe - self.x, ye - self.y
        qdr = ca.fmod(ca.atan2(dy, dx) + 2 * math.pi, 2 * math.pi)
        deviation = (1.0 + self.error_percent / 100.0) * wrap(self.course - qdr)
        R = ca.sqrt(dx**2 + dy**2)
        h = H - self.H
        out = {
            "qdr": qdr,
            "Gamma_vor": saturate(deviation, -self.GAMMA_MAX, self.GAMMA_MAX),
            "R_vor": R,
            "to_from": _flag(ca.fabs(wrap(psi - qdr)) > 0.5 * math.pi),
            "cone_flag": _flag(ca.atan2(h, R) > math.radians(40.0)),
            "range_flag": _flag(self.range_limit(h) < R),
        }
        return out if given is None else {k: float(v) for k, v in out.items()}

    def expressions(self, x: ca.SX | np.ndarray) -> dict[str, Scalar]:
        """The signals at the aircraft state ``x`` (12): expressions of a CasADi x, floats for numbers."""
        return self.signals(*(x[X.index(name)] for name in ("xe", "ye", "H", "psi")))


def ils_noise_filters(
    kind: Literal["agard", "nasa"] = "agard",
    V: float = 40.0,
    loc_sigma: float = 15.0,
    loc_L: float = 130.0,
    gs_sigma: float = 15.0,
    gs_L: float = 85.0,
) -> dict[str, control.TransferFunction]:
    """ILS noise filters, driven by white noise of unit two-sided PSD; outputs in µA.

    ``'agard'`` (AGARD R-632, FDC's LOCNOISE1/GSNOISE1): K/(τs + 1), K = σ√(2L/V), τ = L/V, so
    the output standard deviation is σ [µA] at approach speed ``V`` [m/s], scale length L [m].
    ``'nasa'`` (NASA CR-2022, LOCNOISE2/GSNOISE2): 5(s + 1.5)/((s + 0.35)(s + 10)) and
    3.9875/(s + 0.25), without parameters.

    Parameters
    ----------
    kind : ``'agard'`` or ``'nasa'``. V : approach speed [m/s] (AGARD only).
    loc_sigma, gs_sigma : standard deviation σ of the localiser and glideslope noise [µA] (AGARD only).
    loc_L, gs_L : their scale lengths L [m] (AGARD only).

    Returns
    -------
    dict
        The ``'loc'`` and ``'gs'`` filters (python-control transfer functions).
    """
    import control

    if kind == "nasa":
        return {
            "loc": control.tf([5.0, 7.5], np.polymul([1.0, 0.35], [1.0, 10.0])),
            "gs": control.tf([3.9875], [1.0, 0.25]),
        }
    if kind != "agard":
        raise ParameterError("kind", kind, f"kind = {kind!r} must be 'agard' or 'nasa'")
    for name, v in (("V", V), ("loc_sigma", loc_sigma), ("loc_L", loc_L), ("gs_sigma", gs_sigma), ("gs_L", gs_L)):
        if not math.isfinite(v) or v <= 0.0:
            raise ParameterError(name, v, f"{name} = {v!r} must be > 0")

    def first_order(sigma: float, L: float) -> control.TransferFunction:
        return control.tf([sigma * math.sqrt(2 * L / V)], [L / V, 1.0])

    return {"loc": first_order(loc_sigma, loc_L), "gs": first_order(gs_sigma, gs_L)}


def ils_noise(
    t_final: float,
    sample_time: float = 0.1,
    seed: int | None = None,
    filters: dict[str, control.TransferFunction] | None = None,
) -> dict[str, np.ndarray]:
    """Seeded band-limited ILS noise sequences [µA].

    White noise of unit two-sided PSD is held over ``sample_time`` (variance 1/Ts) and passed
    through the filters (`ils_noise_filters`, AGARD by default) by their exact zero-order-hold
    discretisation; a run-in of 20 time constants is discarded, so the sequence is stationary
    from t = 0. Returns ``t`` [s] and the ``loc`` and ``gs`` noise at the sample times.

    Parameters
    ----------
    t_final : the last time [s], > 0. sample_time : the hold period Ts [s], > 0.
    seed : the random seed (an int >= 0), or None for fresh noise.
    filters : the ``'loc'`` and ``'gs'`` filters (as `ils_noise_filters` returns them); AGARD's by default.
    """
    from scipy.signal import cont2discrete, lfilter

    for name, value in (("t_final", t_final), ("sample_time", sample_time)):
        if not (math.isfinite(value) and value > 0):
            raise ParameterError(name, value, f"t_final = {t_final!r} and sample_time = {sample_time!r} must be > 0")
    filters = ils_noise_filters() if filters is None else filters
    valid = "None or a mapping of the filters 'loc' and 'gs'"
    if not isinstance(filters, Mapping):
        raise ParameterTypeError("filters", filters, f"filters = {filters!r} must be {valid}")
    if not {"loc", "gs"} <= set(filters):
        raise ParameterError("filters", filters, f"filters = {filters!r} must be {valid}")
    rng = np.random.default_rng(require_seed(seed))
    n = int(math.floor(t_final / sample_time)) + 1
    out: dict[str, np.ndarray] = {"t": np.arange(n) * sample_time}
    for name in ("loc", "gs"):
        tf = filters[name]
        slowest = min(abs(np.real(p)) for p in tf.poles())
        run_in = int(math.ceil(20.0 / slowest / sample_time))
        b, a, _ = cont2discrete((tf.num[0][0], tf.den[0][0]), sample_time, method="zoh")
        w = rng.standard_normal(n + run_in) / math.sqrt(sample_time)
        out[name] = lfilter(np.ravel(b), a, w)[run_in:]
    return out


ILS_NOISE_MODELS = ("nasa", "agard")
"""ILS noise models; ``True`` means the first, NASA CR-2022 (1.4 µA localiser, 5.6 µA glideslope
standard deviation), as an ILS in service; AGARD R-632's 15 µA on both is a severe case."""


def ils_noise_model(value: bool | str) -> str | None:
    """The ILS noise model an ``ils_noise`` argument asks for: None, ``'nasa'`` or ``'agard'``.

    Parameters
    ----------
    value : False (none), True (NASA), ``'nasa'`` or ``'agard'``; anything else is a `ParameterError`.
    """
    if value is False:
        return None
    if value is True:
        return ILS_NOISE_MODELS[0]
    if value in ILS_NOISE_MODELS:
        return str(value)
    raise ParameterError("ils_noise", value, f"ils_noise = {value!r} must be False, True (NASA), 'nasa' or 'agard'")


Navaid = ILS | VOR


def navaids(nav: Navaid | Sequence[Navaid] | None) -> tuple[Navaid, ...]:
    """Normalise a ``nav`` argument (None, an `ILS` or `VOR`, or a sequence of them) to a tuple, refusing
    non-navaids and repeated signal names."""
    if nav is not None and not isinstance(nav, (ILS, VOR, Sequence)) or isinstance(nav, (str, bytes)):
        raise ParameterTypeError("nav", nav, f"nav = {nav!r} is not an ILS or VOR, or a sequence of them")
    items = () if nav is None else ((nav,) if isinstance(nav, (ILS, VOR)) else tuple(nav))
    names: list[str] = []
    for item in items:
        if not isinstance(item, (ILS, VOR)):
            raise ParameterTypeError("nav", item, f"nav = {item!r} is not an ILS or VOR")
        names += item.output_names
    if len(set(names)) != len(names):
        raise ParameterError(
            "nav", nav, "nav: two navaids of the same kind would give the same signal names; use one of each"
        )
    return items


@functools.lru_cache(maxsize=32)
def nav_function(items: tuple[Navaid, ...]) -> tuple[ca.Function, tuple[str, ...]]:
    """Function x (12) → (signals, their exact Jacobian), and the names; built once per set of navaids.

    Parameters
    ----------
    items : tuple of ILS and VOR
        The navaids, as `navaids` returns them.
    """
    x = ca.SX.sym("x", N_X)
    exprs: dict[str, Scalar] = {}
    for item in items:
        exprs.update(item.expressions(x))
    names = tuple(exprs)
    y = ca.vertcat(*exprs.values()) if exprs else ca.SX(0, 1)
    return ca.Function("nav", [x], [y, ca.jacobian(y, x)], ["x"], ["y", "C"]), names
