"""What every time history of beaver_cas shares: signals by name, their units, a DataFrame and panel plots.

One small base, as python-control's ``TimeResponseData`` is for its responses, serves a simulation
(`beaver_cas.results.SimResult`), an optimal trajectory (`beaver_cas.optimize.Trajectory`), a run
of a batch (`beaver_cas.batch.BatchRun`) and an approach (`beaver_cas.autopilot.ApproachResult`).
A subclass says which signals it has (`TimeResponse.units`) and where each one is
(`TimeResponse._signal`); lookup by name, `TimeResponse.to_frame` and the panels come from here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from .errors import UnknownNameError
from .variables import DISPLAY_DEGREES, DISPLAY_DEGREES_PER_S

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

MOTION = ("V", "alpha", "beta", "p", "q", "r", "psi", "theta", "phi", "H")
"""The first panels of every plot: the aircraft's states but the position, in FDC RESULTS' order."""


class TimeResponse:
    """A time history with named signals (a base class).

    Attributes
    ----------
    t : numpy.ndarray
        Times (N,) [s].
    """

    t: np.ndarray
    _what: ClassVar[str] = "a signal of this time response"
    """How a missing name is reported: ``'<name>' is not <_what>``."""

    def units(self) -> dict[str, str]:
        """Unit of every signal, in the order of `to_frame`'s columns ('' where none is declared)."""
        raise NotImplementedError

    def _signal(self, name: str) -> np.ndarray | None:
        """The values (N,) of the signal ``name``, or None if this response has none of that name."""
        raise NotImplementedError

    def __getitem__(self, name: str) -> np.ndarray:
        """A signal by name, (N,); an absent name is an `UnknownNameError` (a ``KeyError``) listing the signals."""
        values = self._signal(name)
        if values is None:
            names = tuple(self.units())
            raise UnknownNameError("name", name, f"{name!r} is not {self._what}; signals: {', '.join(names)}", names)
        return values

    def to_frame(self, units: bool = True) -> pd.DataFrame:
        """Every signal as a DataFrame indexed by time; columns ``'V [m/s]'`` (or ``'V'`` when ``units`` is
        False), units in ``attrs``."""
        import pandas as pd

        unit = self.units()
        columns = [f"{n} [{u}]" if units and u else n for n, u in unit.items()]
        values = [self[n] for n in unit]
        index = pd.Index(self.t, name="t [s]" if units else "t")
        if all(v.dtype == np.float64 for v in values):  # one block, each column copied once
            block = np.empty((len(values), self.t.size))
            for row, v in zip(block, values):
                row[:] = v
            frame = pd.DataFrame(block.T, index=index, columns=columns, copy=False)
        else:
            frame = pd.DataFrame(dict(zip(columns, values)), index=index)
        frame.attrs["units"] = unit
        return frame

    def _panels(
        self,
        names: Sequence[str],
        path: str | None,
        *,
        steps: Sequence[str] = (),
        markers: bool = False,
        title: str | None = None,
        alarm: bool = False,
    ) -> Figure:
        """`panels` of the signals ``names`` of this response."""
        unit = self.units()
        return panels(
            self.t,
            names,
            self.__getitem__,
            lambda n: unit.get(n, ""),
            path,
            steps=steps,
            markers=markers,
            title=title,
            alarm=alarm,
        )


def panels(
    t: np.ndarray,
    names: Sequence[str],
    value: Callable[[str], np.ndarray],
    unit: Callable[[str], str],
    path: str | None = None,
    *,
    steps: Sequence[str] = (),
    markers: bool = False,
    title: str | None = None,
    alarm: bool = False,
) -> Figure:
    """FDC RESULTS-style panels of ``names``, four to a row, angles and rates in degrees.

    Parameters
    ----------
    t : times [s]. names : signals, one panel each.
    value : a signal's values (N,) by name. unit : a signal's unit by name.
    path : saves a PNG there when given. steps : signals drawn as steps (piecewise-constant controls).
    markers : mark every point (a coarse grid). title : above the panels, in red when ``alarm``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    if path is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = 4
    rows = math.ceil(len(names) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.4 * rows), sharex=True, squeeze=False)
    for ax, name in zip(axes.flat, names):
        values, shown = value(name), unit(name)
        if name in DISPLAY_DEGREES or shown == "rad":
            values, shown = np.degrees(values), "deg"
        elif name in DISPLAY_DEGREES_PER_S or shown == "rad/s":
            values, shown = np.degrees(values), "deg/s"
        style: dict[str, Any] = {"marker": ".", "ms": 3} if markers else {}
        if name in steps:
            ax.step(t, values, where="post", lw=1.2)
        else:
            ax.plot(t, values, lw=1.2, **style)
        ax.set_title(f"{name} [{shown}]" if shown and shown != "-" else name, fontsize=10)
        ax.grid(True, alpha=0.3)
    for ax in axes.flat[len(names) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    if title:
        fig.suptitle(title, color="red" if alarm else "black")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
