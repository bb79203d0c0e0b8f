"""Closed-loop simulation of the nonlinear model: controllers, actuators, sensors, limits, environment.

`simulate` makes one run: a `beaver_cas.engine.Plan` of one run, integrated, checked and returned
as a `beaver_cas.results.SimResult`. Every control is held within the aircraft file's limits unless
``limits=False``; `SimResult.saturation` says for how long each limit was active. A run that leaves
the model's domain (or whose state becomes non-finite, or whose integrator fails) stops there with
the reason, keeps its data up to that point and warns (`beaver_cas.errors.SimulationStoppedWarning`).
Loops are built once per configuration and shared; runs may be made from several threads at once.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ._checks import require_seed
from .engine import INTEGRATORS, Plan, RunOptions
from .errors import SimulationStoppedWarning
from .model import BeaverModel, resolve_model
from .nav import Navaid
from .results import Integration, SimResult
from .signals import Signal
from .trimpoint import TrimPoint
from .wind import Dryden, Wind

__all__ = ["INTEGRATORS", "Integration", "SimResult", "simulate"]


def simulate(
    point: TrimPoint | tuple[np.ndarray, np.ndarray],
    t_final: float,
    inputs: Mapping[str, Signal | float] | None = None,
    dt: float = 0.01,
    wind: Wind | Sequence[Wind] | None = None,
    turbulence: Dryden | None = None,
    xfix: str | Sequence[str] | np.ndarray | None = None,
    seed: int | None = None,
    rtol: float = 1e-8,
    atol: float = 1e-8,
    model: BeaverModel | None = None,
    nav: Navaid | Sequence[Navaid] | None = None,
    compiled: bool | None = None,
    *,
    controllers: Sequence[Any] | None = None,
    limits: bool = True,
    method: str = "rk4",
    max_step: float = 0.01,
    ils_noise: bool | str = False,
    stop_when: tuple[Any, ...] | Sequence[tuple[Any, ...]] | None = None,
) -> SimResult:
    """Simulate the nonlinear model from an operating point, open or closed loop.

    Parameters
    ----------
    point : TrimPoint or (x, u)
        Initial state and the constant part of the input (the operating point).
    t_final : float
        End time [s].
    inputs : dict of name → Signal or number, optional
        Model-input deviations added to the point's input (e.g. ``{'de': doublet(...)}``), and
        the reference signals of the controllers by their input labels (e.g. ``'theta_ref'``).
        A raw ``uw``, ``vw`` or ``ww`` gets its body-axis rate by differentiation.
    dt : float
        Output spacing [s]. Breakpoints and noise samples between output times are added.
    wind : Wind or list of Wind, optional
        Deterministic wind (`ConstantWind`, `BoundaryLayerWind`, `Gust`), summed.
    turbulence : Dryden, optional
        Body-axis turbulence driven by seeded band-limited white noise.
    xfix : FIXSTATE spec, optional
        States held at their initial values (`xfix_vector`); the wind's rate follows the held ẋ.
    seed : int, optional
        Seed of every noise (turbulence, ILS noise, sensor noise): same seed, same run.
    rtol, atol : float
        CVODES tolerances, in (0, 1e-3] (``method='cvodes'``).
    model : BeaverModel, optional
        The bundled Beaver by default.
    nav : ILS, VOR or a sequence of them, optional
        Navaids whose signals become columns (``result.nav``) and controller input labels.
    compiled : bool, optional
        Run the RK4 horizon as generated C (built once per configuration into the cache folder,
        `beaver_cas._build.cache_dir`); by default whenever gcc is available.
    controllers : sequence of Controller or python-control systems, optional
        Blocks wired by their labels (see `beaver_cas.closedloop`): controllers, actuators
        (`beaver_cas.actuators`), sensors (`beaver_cas.sensors`). A python-control system's
        ``dt`` makes it a discrete controller sampled and held on the grid.
    limits : bool
        Hold every control within the aircraft file's limits (the default); False studies the
        model without them.
    method : ``'rk4'`` or ``'cvodes'``
        Fixed-step RK4 per slot (fast, the default) or CVODES per slot (the accurate reference).
    max_step : float
        Largest slot [s] (the RK4 step).
    ils_noise : bool, ``'nasa'`` or ``'agard'``
        Add ILS noise (filter states in the graph, seeded) to the ILS signals; needs an ILS in
        ``nav``. True is the NASA model (`beaver_cas.nav.ILS_NOISE_MODELS`).
    stop_when : (signal, '<=' or '>=', value[, reason]) or a sequence of them, optional
        End the run at the first grid point where a state, model output, nav signal or block
        label (its absolute value, in its unit) satisfies a condition, e.g. ``('hf', '<=', 15.0)``;
        ``stopped`` is then ``reason`` (or the condition and the time), `SimResult.stopped_on_request`
        is True, and no warning is given.

    Returns
    -------
    SimResult
        Its states; every other signal is evaluated on first use (all of them at once, generated C over
        the run). Truncated, with ``stopped`` set, where the run left the model's domain
        (`beaver_cas.model.DOMAIN`: the ground, |α|, |β| or |θ| ≥ 90°, a wind beyond 100 m/s, ...),
        where a state became non-finite (the block signal that did it named), where the
        integrator failed (each with a `beaver_cas.errors.SimulationStoppedWarning`), or at a
        ``stop_when`` condition.

    Raises
    ------
    ParameterError
        Among others: a loop whose fastest dynamics would need more than `MAX_SUBSTEPS` RK4
        steps per slot (``method='rk4'``), naming the block; a discrete block's period below the
        run's time resolution.
    """
    model = resolve_model(model)
    options = RunOptions.of(
        dt=dt,
        max_step=max_step,
        wind=wind,
        turbulence=turbulence,
        xfix=xfix,
        controllers=controllers,
        nav=nav,
        ils_noise=ils_noise,
        limits=limits,
        method=method,
        rtol=rtol,
        atol=atol,
        compiled=compiled,
        stop_when=stop_when,
    )
    plan = Plan.build(model, point, t_final, [inputs], [require_seed(seed)], options)
    run = plan.run([0])[0]
    if run.stopped is not None and not run.stopped_on_request:
        warnings.warn(
            SimulationStoppedWarning(f"the run stopped at t = {run.t[-1]:.4g} s of {plan.T[-1]:g} s: {run.stopped}"),
            stacklevel=2,
        )
    return run
