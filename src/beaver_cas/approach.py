"""Scenarios flown by the Beaver autopilot: the automatic ILS approach and the VOR intercept.

`ils_approach` arms LOC and GS on an `beaver_cas.nav.ILS` and flies them down to `STOP_HEIGHT`
above the threshold (the run stops there, `beaver_cas.simulate.simulate`'s ``stop_when``);
`vor_intercept` arms NAV on a `beaver_cas.nav.VOR` radial and tracks it through the cone of
silence. Both return an `ApproachResult`: the run, the latched mode flags and their events, the
navaid it was flown on, `ApproachResult.metrics` (the deviations at `GATE_HEIGHT`) and
`ApproachResult.plot` (ground track, vertical profile and deviations, drawn with the run's own ILS).
The control laws and their mode logic are `beaver_cas.autopilot`'s.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, ClassVar, TypeVar

import numpy as np

from ._checks import require_finite, require_range, require_seed
from .autopilot import Autopilot
from .conditions import WingsLevel
from .engine import Plan, RunOptions
from .errors import ParameterError, ParameterTypeError, SimulationStoppedWarning
from .model import BeaverModel, resolve_model
from .nav import ILS, VOR
from .results import SimResult
from .timeresponse import TimeResponse
from .trim import trim
from .trimpoint import TrimPoint
from .variables import X
from .wind import Dryden

if TYPE_CHECKING:
    from matplotlib.figure import Figure

APPROACH_SPEED = 45.0
"""Approach airspeed [m/s]."""
STOP_HEIGHT = 15.0
"""Height above the threshold [m] where `ils_approach` ends."""
GATE_HEIGHT = 60.0
"""Height above the runway threshold [m] at which an approach's deviations are taken (`ApproachResult.metrics`)."""
CALM_LIMITS = (10.0, 5.0)
"""Largest |yf| (off the centreline) and |d_gs| (off the glide path) [m] at `GATE_HEIGHT`, calm air."""
DISTURBED_LIMITS = (20.0, 10.0)
"""Largest |yf| and |d_gs| [m] at `GATE_HEIGHT` with turbulence or ILS noise."""
ILS_FLAGS = {"gs_coupled": "GS coupled", "loc_coupled": "LOC coupled"}
"""The latched mode flags of an ILS approach (the autopilot's ``ap_mode_<flag>`` states) and their event names."""
VOR_FLAGS = {"nav_coupled": "NAV coupled"}
"""The latched mode flag of a VOR intercept and its event name."""
_STOPPED_AT_THRESHOLD = f"{STOP_HEIGHT:g} m above the threshold"
"""The reason of an approach run stopped at `STOP_HEIGHT`."""

_Navaid = TypeVar("_Navaid", ILS, VOR)


@dataclasses.dataclass(frozen=True, eq=False)
class ApproachResult(TimeResponse):
    """An automatic approach or VOR intercept (a `beaver_cas.timeresponse.TimeResponse` of its run).

    Attributes
    ----------
    t : numpy.ndarray
        Times [s] (N,).
    x : numpy.ndarray
        Aircraft states (N, 12).
    y : dict[str, numpy.ndarray]
        Navigation signals (``hf``, ``yf``, ``d_gs``, ``eps_gs``, ``Gamma_loc``, ... for an ILS;
        ``Gamma_vor``, ``qdr``, ... for a VOR); every model output is in ``run.y``.
    modes : dict[str, numpy.ndarray]
        The latched mode flags over time (``'GS coupled'``, ``'LOC coupled'``, ``'NAV coupled'``), 0 or 1.
    events : list of (float, str)
        Time [s] and name of each mode change, in order.
    run : SimResult
        The simulation up to the approach's end: an ILS approach's run (its signals, plots and
        ``saturation``) ends at the first grid point at or below `STOP_HEIGHT` (the simulator's
        ``stop_when``), where its ``stopped`` is the approach's.
    stopped : str or None
        Why the run ended (``'15 m above the threshold'``, or the simulator's reason; None when it
        ran to ``t_final``).
    navaid : ILS or VOR
        The navaid the approach was flown on.
    """

    t: np.ndarray
    x: np.ndarray
    y: dict[str, np.ndarray]
    modes: dict[str, np.ndarray]
    events: list[tuple[float, str]]
    run: SimResult
    stopped: str | None
    navaid: ILS | VOR
    _what: ClassVar[str] = "a signal of this approach's run"

    def __repr__(self) -> str:
        events = ", ".join(f"{name} at {t:.4g} s" for t, name in self.events) or "no mode change"
        return f"ApproachResult(t = 0 … {self.t[-1]:.4g} s, {events}, stopped={self.stopped!r})"

    def units(self) -> dict[str, str]:
        """Unit of every signal of the run."""
        return self.run.units()

    def _signal(self, name: str) -> np.ndarray | None:
        return self.run._signal(name)

    @property
    def completed(self) -> bool:
        """Whether the approach came down to `STOP_HEIGHT` above the threshold."""
        return self.stopped == _STOPPED_AT_THRESHOLD

    def at(self, hf: float) -> dict[str, float]:
        """Every signal of ``y`` where the height above the threshold first comes down to ``hf`` [m] (interpolated).

        Raises `ParameterError` if ``hf`` is not a finite number or is not crossed from above in this run.
        """
        hf = require_finite("hf", hf)
        if "hf" not in self.y:
            raise ParameterError("hf", hf, "hf: this run has no ILS, hence no height above the threshold")
        h = self.y["hf"]
        below = np.flatnonzero(h <= hf)
        if below.size == 0 or below[0] == 0:
            message = f"hf = {hf!r} m is not crossed from above in this run (hf from {h[0]:.1f} to {h.min():.1f} m)"
            raise ParameterError("hf", hf, message)
        i = int(below[0])
        w = (h[i - 1] - hf) / (h[i - 1] - h[i])
        return {k: float(v[i - 1] + w * (v[i] - v[i - 1])) for k, v in self.y.items()} | {
            "t": float(self.t[i - 1] + w * (self.t[i] - self.t[i - 1]))
        }

    def metrics(self) -> dict[str, Any]:
        """The outcome of an ILS approach, as the columns it adds to a run table.

        ``completed``: the run came down to the end of the approach (15 m above the threshold);
        ``t_gs_coupled``, ``t_loc_coupled``: when each mode coupled [s] (NaN if it never did); ``t_60``,
        ``yf_60``, ``d_gs_60``: where the height above the threshold first comes down to `GATE_HEIGHT`,
        the time [s], the distance right of the centreline [m] and the distance above the glide path
        [m] (NaN if the run never came down to it).
        """
        events = {name: t for t, name in self.events}
        row: dict[str, Any] = {"completed": self.completed}
        row.update({f"t_{flag}": events.get(name, math.nan) for flag, name in ILS_FLAGS.items()})
        try:
            gate = self.at(GATE_HEIGHT)
        except ParameterError:  # never came down to the gate
            gate = {}
        row.update(t_60=gate.get("t", math.nan), yf_60=gate.get("yf", math.nan), d_gs_60=gate.get("d_gs", math.nan))
        return row

    def limits(self) -> tuple[float, float]:
        """The largest |yf| and |d_gs| [m] at `GATE_HEIGHT` for this approach's air: `CALM_LIMITS` or
        `DISTURBED_LIMITS` (with turbulence or ILS noise)."""
        cfg = self.run._derived.loop.cfg
        return DISTURBED_LIMITS if cfg.env.turbulence is not None or cfg.ils_noise else CALM_LIMITS

    def plot(self, path: str | None = None) -> Figure:
        """Ground track, vertical profile with the glide path and the deviations against the distance along the
        runway, drawn with the approach's own ILS, its limits at `GATE_HEIGHT` as bands. Saves a PNG when
        ``path`` is given; returns the matplotlib Figure."""
        if not isinstance(self.navaid, ILS):
            raise ParameterTypeError("navaid", self.navaid, "plot: this run was not flown on an ILS; use run.plot()")
        import matplotlib

        if path is not None:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        ils, limits, t_gate = self.navaid, self.limits(), self.metrics()["t_60"]
        xf, yf, hf, d_gs = (self.y[n] for n in ("xf", "yf", "hf", "d_gs"))
        fig, (track, profile, deviation) = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
        track.plot(xf, yf, lw=1.3, label="aircraft")
        track.axhline(0.0, color="k", lw=0.8, ls="--", label="runway centreline")
        for t, name in self.events:
            track.plot(np.interp(t, self.t, xf), np.interp(t, self.t, yf), "o", ms=5, label=f"{name} at {t:.0f} s")
        track.set_ylabel("yf, right of the centreline [m]")
        track.set_title("Ground track", fontsize=10)
        gs_line = np.array([xf.min(), ils.gs_distance])
        profile.plot(xf, hf, lw=1.3, label="aircraft")
        profile.plot(
            gs_line,
            (ils.gs_distance - gs_line) * math.tan(abs(ils.gamma_gs)),
            "k--",
            lw=0.8,
            label=f"glide path ({math.degrees(abs(ils.gamma_gs)):.3g}°, from the GS antenna)",
        )
        profile.axhline(GATE_HEIGHT, color="tab:red", lw=0.8, ls=":", label=f"{GATE_HEIGHT:g} m gate")
        profile.set_ylabel("hf, above the threshold [m]")
        profile.set_title("Vertical profile", fontsize=10)
        deviation.plot(xf, yf, lw=1.3, label="yf, right of the centreline")
        deviation.plot(xf, d_gs, lw=1.3, label="d_gs, above the glide path")
        for limit, color in zip(limits, ("tab:blue", "tab:orange")):
            deviation.axhspan(-limit, limit, color=color, alpha=0.08)
        if math.isfinite(t_gate):
            deviation.axvline(
                np.interp(t_gate, self.t, xf), color="tab:red", lw=0.8, ls=":", label=f"{GATE_HEIGHT:g} m gate"
            )
        deviation.set_ylim(-3 * max(limits), 3 * max(limits))
        deviation.set_ylabel("deviation [m]")
        deviation.set_xlabel("xf, along the runway from the threshold [m]")
        deviation.set_title(
            f"Deviations (bands: the limits ±{limits[0]:g} m, ±{limits[1]:g} m at the gate)", fontsize=10
        )
        for ax in (track, profile, deviation):
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8, loc="best")
        fig.tight_layout()
        if path is not None:
            fig.savefig(str(path), dpi=110)
        return fig


def approach_metrics(result: ApproachResult) -> dict[str, Any]:
    """`ApproachResult.metrics` of ``result`` (the columns an approach adds to a run table)."""
    return result.metrics()


def _result(run: SimResult, flags: Mapping[str, str], navaid: ILS | VOR) -> ApproachResult:
    states = run.states
    modes = {name: states[f"ap_mode_{flag}"] for flag, name in flags.items() if f"ap_mode_{flag}" in states}
    events = []
    for name, values in modes.items():
        on = np.flatnonzero(values > 0.5)
        if on.size:
            events.append((float(run.t[on[0]]), name))
    return ApproachResult(run.t, run.x, run.nav, modes, sorted(events), run, run.stopped, navaid)


def _check_intercept(heading_deg: float) -> None:
    require_range("intercept_heading_deg", heading_deg, 0.0, 90.0, "deg", open_lo=True, open_hi=True)


def _navaid(name: str, value: object, default: _Navaid) -> _Navaid:
    """``value`` if of the type of ``default``, ``default`` if None, else a `ParameterTypeError` naming ``name``."""
    if value is None:
        return default
    if not isinstance(value, type(default)):
        kind = "an ILS" if isinstance(default, ILS) else "a VOR"
        message = f"{name} = {value!r} must be {kind}, or None for the default one"
        raise ParameterTypeError(name, value, message)
    return value


def _start(condition: WingsLevel, xe: float, ye: float, model: BeaverModel) -> TrimPoint:
    """The trim of ``condition`` at the position (x_e, y_e) [m] (a trim does not depend on x_e, y_e)."""
    start = trim(condition, model=model)
    x = start.x.copy()
    x[X.index("xe")], x[X.index("ye")] = xe, ye
    return dataclasses.replace(start, x=x)


def ils_approach(
    intercept_heading_deg: float = 30.0,
    turbulence: Dryden | None = None,
    ils_noise: bool | str = False,
    seed: int = 0,
    ils: ILS | None = None,
    point: TrimPoint | None = None,
    t_final: float | None = None,
    model: BeaverModel | None = None,
) -> ApproachResult:
    """An automatic ILS approach: LOC and GS armed, captured, tracked down to 15 m above the threshold.

    The autothrottle holds 45 m/s (FDC's approach has none and leaves the model's validity range).
    ``ils_noise=True`` is the NASA CR-2022 noise model (1.4 µA localiser, 5.6 µA glideslope
    standard deviation); ``'agard'`` is AGARD R-632's 15 µA on both, against which FDC's LOC law,
    with its 10 s lead on the noisy beam, commands bank angles at the ±30° limit.

    The Beaver starts trimmed at 45 m/s, 8 km before the threshold along the runway, 400 m above
    it (below the glideslope) and 800 m left of the centreline, flying ``intercept_heading_deg``
    [deg] to the right of the runway heading. The asymmetric channel flies LOC (armed as heading
    hold on the intercept heading), the symmetric one GS (armed as altitude hold). ``point``
    replaces that start; ``t_final`` [s] ends the run earlier or later than the default
    (enough to reach the threshold); ``model`` flies other aircraft data (its actuators too).

    Parameters
    ----------
    intercept_heading_deg : the intercept heading to the right of the runway heading [deg].
    turbulence : Dryden or None
        Atmospheric turbulence; none by default.
    ils_noise : False, True (NASA), ``'nasa'`` or ``'agard'``
        The ILS receiver noise, as above.
    seed : int
        The random seed of the turbulence and the ILS noise (an int >= 0).
    ils : ILS or None
        The ILS flown; the default `ILS` (runway heading north, threshold at (20 km, -100 m, 0)) by default.
    point : TrimPoint or None
        The start, as above.
    t_final : float or None
        The end time [s], as above.
    model : BeaverModel or None
        The aircraft; the bundled Beaver by default.
    """
    return ils_approaches([seed], intercept_heading_deg, turbulence, ils_noise, ils, point, t_final, model)[0]


def ils_approaches(
    seeds: Sequence[int],
    intercept_heading_deg: float = 30.0,
    turbulence: Dryden | None = None,
    ils_noise: bool | str = False,
    ils: ILS | None = None,
    point: TrimPoint | None = None,
    t_final: float | None = None,
    model: BeaverModel | None = None,
    *,
    own: bool = True,
) -> list[ApproachResult]:
    """`ils_approach` for every one of ``seeds``, flown side by side through one plan of runs (the compiled
    horizon maps them on two threads); approach k equals ``ils_approach(..., seed=seeds[k])`` bit for bit.

    Parameters
    ----------
    seeds : sequence of int
        The random seeds (ints >= 0), one approach each.
    intercept_heading_deg, turbulence, ils_noise, ils, point, t_final, model
        As for `ils_approach` [deg, -, -, -, -, s, -].
    own : bool
        Each approach's signals in arrays of its own (an approach kept alone keeps only its own); False: views
        of one buffer of all the approaches, for a caller that copies them out (a batch).
    """
    plan, ils = approach_plan(seeds, intercept_heading_deg, turbulence, ils_noise, ils, point, t_final, model)
    runs = plan.run(range(len(plan.W)), signals=True, own=own)
    for run in runs:
        if run.stopped is not None and not run.stopped_on_request:
            warnings.warn(
                SimulationStoppedWarning(
                    f"the run stopped at t = {run.t[-1]:.4g} s of {plan.T[-1]:g} s: {run.stopped}"
                ),
                stacklevel=2,
            )
    return [_result(run, ILS_FLAGS, ils) for run in runs]


def approach_plan(
    seeds: Sequence[int],
    intercept_heading_deg: float = 30.0,
    turbulence: Dryden | None = None,
    ils_noise: bool | str = False,
    ils: ILS | None = None,
    point: TrimPoint | None = None,
    t_final: float | None = None,
    model: BeaverModel | None = None,
) -> tuple[Plan, ILS]:
    """The plan of the approaches of `ils_approaches` (one run per seed; nothing integrated yet) and the ILS flown.

    Parameters
    ----------
    seeds : sequence of int
        The random seeds (ints >= 0), one run each.
    intercept_heading_deg, turbulence, ils_noise, ils, point, t_final, model
        As for `ils_approach` [deg, -, -, -, -, s, -].
    """
    _check_intercept(intercept_heading_deg)
    ils = _navaid("ils", ils, ILS())
    model = resolve_model(model)
    checked = [require_seed(seed) for seed in seeds]
    if point is None:
        heading = ils.runway_heading + math.radians(intercept_heading_deg)
        c, s = math.cos(ils.runway_heading), math.sin(ils.runway_heading)
        along, left = -8000.0, -800.0
        x0, y0, h0 = ils.threshold
        point = _start(
            WingsLevel(V=APPROACH_SPEED, H=h0 + 400.0, psi=heading),
            x0 + along * c - left * s,
            y0 + along * s + left * c,
            model,
        )
    if t_final is None:
        t_final = 8500.0 / APPROACH_SPEED + 60.0
    ap = Autopilot(point, ("GS", "LOC"), ils=ils, autothrottle=True, model=model)
    options = RunOptions.of(
        turbulence=turbulence,
        controllers=ap.controllers(),
        nav=ap.nav,
        ils_noise=ils_noise,
        stop_when=("hf", "<=", STOP_HEIGHT, _STOPPED_AT_THRESHOLD),
    )
    return Plan.build(model, point, t_final, [ap.inputs] * len(checked), checked, options), ils


def vor_intercept(
    vor: VOR | None = None,
    intercept_heading_deg: float = 30.0,
    turbulence: Dryden | None = None,
    seed: int = 0,
    point: TrimPoint | None = None,
    t_final: float = 400.0,
    model: BeaverModel | None = None,
) -> ApproachResult:
    """NAV armed → coupled on a VOR radial, then tracking it through the cone of silence.

    By default the VOR is at the origin with course 0 (north); the Beaver starts at 1000 m
    above it, 6 km south and 1 km west, heading ``intercept_heading_deg`` east of the course.

    Parameters
    ----------
    vor : VOR or None
        The station and course flown; ``VOR(0, 0, 0, 0)`` by default.
    intercept_heading_deg : the intercept heading to the right of the course [deg].
    turbulence : Dryden or None
        Atmospheric turbulence; none by default.
    seed : int
        The random seed of the turbulence (an int >= 0).
    point : TrimPoint or None
        The start; the default one above when None.
    t_final : float
        The end time [s].
    model : BeaverModel or None
        The aircraft; the bundled Beaver by default.
    """
    _check_intercept(intercept_heading_deg)
    vor = _navaid("vor", vor, VOR(0.0, 0.0, 0.0, 0.0))
    model = resolve_model(model)
    if point is None:
        c, s = math.cos(vor.course), math.sin(vor.course)
        condition = WingsLevel(V=APPROACH_SPEED, H=vor.H + 1000.0, psi=vor.course + math.radians(intercept_heading_deg))
        point = _start(condition, vor.x - 6000.0 * c + 1000.0 * s, vor.y - 6000.0 * s - 1000.0 * c, model)
    ap = Autopilot(point, ("ALH", "NAV"), vor=vor, autothrottle=True, model=model)
    run = ap.simulate(t_final, turbulence=turbulence, seed=seed)
    return _result(run, VOR_FLAGS, vor)
