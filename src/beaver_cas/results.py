"""The result of a simulation: `SimResult`, with how it was integrated (`Integration`).

A run holds its times and aircraft states; everything else (the model's inputs and outputs, nav
signals, block labels and states, saturation) is evaluated from the loop's graph on first use.
"""

from __future__ import annotations

import dataclasses
import threading
import weakref
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from .timeresponse import MOTION, TimeResponse
from .variables import N_X

if TYPE_CHECKING:
    from matplotlib.figure import Figure


@dataclasses.dataclass(frozen=True)
class Integration:
    """How a run was integrated: the method and the step chosen from the loop's fastest dynamics.

    Attributes
    ----------
    method : str
        ``'rk4'`` or ``'cvodes'``.
    step : float
        Longest internal RK4 step [s] (a slot of the grid divided into ``substeps``); for
        CVODES, the longest slot between restarts.
    substeps : int
        RK4 steps per slot (1 unless a fast block or input needs more).
    fastest : float
        |λ| of the loop's fastest mode at the operating point, or the fastest input sine ω [1/s].
    fastest_in : str
        What carries it: ``'aircraft'``, ``'turbulence'``, ``'ILS noise'``, a block name, or an input
        signal (``"inputs['de']"``).
    stiff : bool
        CVODES used BDF with Newton iterations (the loop is much faster than the slot).
    """

    method: str
    step: float
    substeps: int
    fastest: float
    fastest_in: str
    stiff: bool


@dataclasses.dataclass(frozen=True, eq=False)
class SimResult(TimeResponse):
    """A simulation run (a `beaver_cas.timeresponse.TimeResponse`: ``run["alpha"]``, ``to_frame()``, ``plot()``).

    Attributes
    ----------
    t : numpy.ndarray
        Output times (N,) [s].
    x : numpy.ndarray
        Aircraft states (N, 12), SI units and radians.
    stopped : str or None
        Why the run ended before ``t_final`` (it left the model's domain, or the integrator
        failed); None for a complete run.
    u : numpy.ndarray
        Inputs the model saw (N, 12): limited controls, wind and turbulence (evaluated on first use).
    y : dict[str, numpy.ndarray]
        Every model output by name, (N,) each.
    nav : dict[str, numpy.ndarray]
        Signals of the navaids given to `simulate` (with ILS noise when it was on).
    signals : dict[str, numpy.ndarray]
        Every block output label (controller commands, actuator positions, measured signals) and
        every exogenous input signal, by name.
    states : dict[str, numpy.ndarray]
        Environment and block states by name (``turbulence_0``, ``<block>_<state>``); a discrete
        block's state is the one its output holds at each time (before that instant's update).
    saturation : dict[str, float]
        The time [s] each limit acted, sampled at the output points: per control input (``'de'``
        …), its command outside the aircraft's limits (all zeros with ``limits=False``); per
        block limit (``'<block>.<name>'``: rate limits, actuator stops, a block's own output
        limits, see `beaver_cas.blocks.Controller`), the time it was active.
    integration : Integration
        The method and the internal step the run used.
    """

    t: np.ndarray
    x: np.ndarray
    stopped: str | None
    _derived: Derived = dataclasses.field(repr=False)
    _what: ClassVar[str] = "a state, input, output, nav signal, label or block state of this run"

    def __repr__(self) -> str:
        span = f"t = {self.t[0]:g} … {self.t[-1]:g} s" if self.t.size else "no samples"
        return f"SimResult({span}, {self.t.size} samples, stopped={self.stopped!r})"

    @property
    def integration(self) -> Integration:
        return self._derived.integration

    @property
    def stopped_on_request(self) -> bool:
        """True when the run ended at one of its ``stop_when`` conditions (``stopped`` gives which)."""
        return self._derived.requested

    @property
    def u(self) -> np.ndarray:
        return self._derived.value("u").T

    @property
    def y(self) -> dict[str, np.ndarray]:
        return self._derived.named("y", self._derived.loop.model.output_names)

    @property
    def nav(self) -> dict[str, np.ndarray]:
        return self._derived.named("nav", self._derived.loop.nav_names)

    @property
    def signals(self) -> dict[str, np.ndarray]:
        d = self._derived
        return {**d.named("labels", d.loop.labels), **d.named("exo", d.loop.cfg.channels)}

    @property
    def states(self) -> dict[str, np.ndarray]:
        d = self._derived
        continuous = {n: d.z[N_X + i].copy() for i, n in enumerate(d.loop.state_names()[N_X:])}  # not the whole z
        d_prev = d.d_prev
        return {**continuous, **{n: d_prev[i] for n, i in d.loop.discrete_state_index().items()}}

    @property
    def saturation(self) -> dict[str, float]:
        return self._derived.saturation(self.t)

    def _signal(self, name: str) -> np.ndarray | None:
        model = self._derived.loop.model
        if name in model.state_names:
            return self.x[:, model.state_names.index(name)]
        return self._derived.lookup(self).get(name)

    def units(self) -> dict[str, str]:
        """Unit of every column of `to_frame` ('' where a block did not declare one)."""
        return loop_units(self._derived.loop)

    def plot(
        self, path: str | None = None, inputs: Sequence[str] = ("de", "da", "dr", "pz"), signals: Sequence[str] = ()
    ) -> Figure:
        """FDC RESULTS-style panels (V, α, β, p, q, r, ψ, θ, φ, H, the ``inputs``, then ``signals``).

        Angles in degrees. Saves a PNG when ``path`` is given; returns the matplotlib Figure.
        """
        return self._panels(
            [*MOTION, *inputs, *signals],
            path,
            title=f"stopped early: {self.stopped}" if self.stopped else None,
            alarm=True,
        )


class Derived:
    """Everything of a run beyond t and x, each group evaluated in mapped calls on first use.

    ``sim`` is the run's simulator (`beaver_cas.engine.Simulator`): its loop and its ``evaluate``.

    Parameters
    ----------
    z : the loop's continuous state at the output times (nz, N). d_prev : its discrete state there, before
    the update at that instant (nd, N). W : the slot inputs w at the output times (nw, N). p : the run's
    parameters (np,). integration : how the run was integrated. requested : whether the run ended at one of
    its ``stop_when`` conditions. values : every group, already computed with the run (else evaluated on first use).
    """

    def __init__(
        self,
        sim: Any,
        z: np.ndarray,
        d_prev: np.ndarray,
        W: np.ndarray,
        p: np.ndarray,
        integration: Integration,
        requested: bool = False,
        values: dict[str, np.ndarray] | None = None,
    ) -> None:
        self.sim, self.loop, self.integration, self.requested = sim, sim.loop, integration, requested
        self.z, self.d_prev, self._args = z, d_prev, (z, d_prev, W, p)
        self._values: dict[str, np.ndarray] = values or {}
        self._named: dict[str, dict[str, np.ndarray]] = {}
        self._lock = threading.Lock()

    def value(self, key: str) -> np.ndarray:
        """The group ``key`` of `beaver_cas.closedloop.SIGNALS` at every point (all groups are evaluated together,
        in one pass of generated C over the run, on the first use of any)."""
        with self._lock:
            if not self._values:
                self._values = self.sim.evaluate(*self._args)
            return self._values[key]

    def named(self, key: str, names: Sequence[str]) -> dict[str, np.ndarray]:
        """The rows of the group ``key`` (`value`) by ``names``, one name per row in order (built once)."""
        with self._lock:
            found = self._named.get(key)
        if found is None:
            values = self.value(key)
            found = {name: values[i] for i, name in enumerate(names)}
            with self._lock:
                self._named[key] = found
        return dict(found)

    def lookup(self, run: SimResult) -> dict[str, np.ndarray]:
        """Every signal of ``run`` but its states by name (inputs, outputs, nav signals, labels, block states; a
        name in two groups as `group_rows` reads it, a block state's only where no group has it), built once."""
        with self._lock:
            found = self._named.get("*")
        if found is None:
            found = {**run.states, **{n: self.value(key)[i] for n, (key, i) in group_rows(self.loop).items()}}
            with self._lock:
                self._named["*"] = found
        return found

    def saturation(self, t: np.ndarray) -> dict[str, float]:
        """Time [s] each control spent beyond the aircraft's limits and each block's saturation acted, over the
        output times ``t`` [s] (`SimResult.saturation`)."""
        model = self.loop.model
        cmd = self.value("cmd")
        h = np.diff(t)
        out = {}
        for i, (name, (lo, hi)) in enumerate(model.aircraft.limits.input_bounds().items()):
            active = (cmd[i, :-1] < lo) | (cmd[i, :-1] > hi) if self.loop.cfg.limits else np.zeros(h.size, bool)
            out[name] = float(np.sum(h[active]))
        if self.loop.saturation_names:
            blocks = self.value("active")[:, :-1] != 0.0
            out.update({name: float(np.sum(h[blocks[i]])) for i, name in enumerate(self.loop.saturation_names)})
        return out


_UNITS: weakref.WeakKeyDictionary[Any, dict[str, str]] = weakref.WeakKeyDictionary()
"""`loop_units` of each loop, made on first use."""


def loop_units(loop: Any) -> dict[str, str]:
    """The unit of every signal of a run, by name, in the order of `SimResult.to_frame` ('' where a block did not
    declare one).

    Parameters
    ----------
    loop : beaver_cas.closedloop.Loop
        The run's loop; nothing is evaluated.
    """
    found = _UNITS.get(loop)
    if found is None:
        found = _UNITS[loop] = _units_of(loop)
    return dict(found)


def _units_of(loop: Any) -> dict[str, str]:
    """`loop_units`, made anew."""
    model = loop.model
    out = {n: model.signal(n).unit for n in (*model.state_names, *model.input_names, *model.output_names)}
    for item in loop.cfg.navs:
        out.update(item.units)
    block_units = {k: v for b in loop.cfg.blocks for k, v in b.units.items()}
    for name in (*loop.labels, *loop.cfg.channels):
        out[name] = block_units.get(name, model.signal(name).unit if name in model.input_names else "")
    out.update(dict.fromkeys((*loop.state_names()[N_X:], *loop.discrete_state_index()), ""))
    return out


_ROWS: weakref.WeakKeyDictionary[Any, dict[str, tuple[str, int]]] = weakref.WeakKeyDictionary()
"""`group_rows` of each loop, made on first use."""


def group_rows(loop: Any) -> dict[str, tuple[str, int]]:
    """Where a run reads each of its signals but the states: the group of `beaver_cas.closedloop.SIGNALS` and the
    row in it, by name; a name in two groups is read from the later of labels, input signals, nav signals, model
    outputs, model inputs (an aircraft state is read from the states, never from a group).

    Parameters
    ----------
    loop : beaver_cas.closedloop.Loop
        The run's loop; nothing is evaluated.
    """
    found = _ROWS.get(loop)
    if found is None:
        model = loop.model
        names = {
            "labels": loop.labels,
            "exo": loop.cfg.channels,
            "nav": loop.nav_names,
            "y": model.output_names,
            "u": model.input_names,
        }
        rows = {name: (key, i) for key, group in names.items() for i, name in enumerate(group)}  # later groups win
        found = _ROWS[loop] = {name: row for name, row in rows.items() if name not in model.state_names}
    return found


def signal_rows(loop: Any) -> dict[str, int]:
    """The row of every signal of `group_rows` in the loop's stacked signal groups (`beaver_cas.closedloop.SIGNALS`
    in order, as the integration computes them), by name.

    Parameters
    ----------
    loop : beaver_cas.closedloop.Loop
        The run's loop; nothing is evaluated.
    """
    from .closedloop import SIGNALS

    sizes = [loop.signals.size1_out(i) for i in range(len(SIGNALS))]
    start = dict(zip(SIGNALS, np.cumsum([0, *sizes]).tolist()))
    return {name: start[key] + i for name, (key, i) in group_rows(loop).items()}


def loop_groups(loop: Any) -> dict[str, tuple[str, ...]]:
    """The names of a run's signals by group (``'x'``, ``'u'``, ``'y'``, ``'nav'``, ``'signals'``, ``'states'``).

    Parameters
    ----------
    loop : beaver_cas.closedloop.Loop
        The run's loop; nothing is evaluated.
    """
    model = loop.model
    return {
        "x": tuple(model.state_names),
        "u": tuple(model.input_names),
        "y": tuple(model.output_names),
        "nav": tuple(loop.nav_names),
        "signals": tuple(dict.fromkeys((*loop.labels, *loop.cfg.channels))),
        "states": (*loop.state_names()[N_X:], *loop.discrete_state_index()),
    }
