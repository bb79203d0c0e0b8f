"""A closed loop around the nonlinear model as one CasADi graph: wiring by labels, limits, environment.

`Loop` joins the model, the environment (wind, gusts, turbulence), the navaids (with optional
ILS noise) and the blocks (`beaver_cas.blocks.Controller`: controllers, actuators, sensors)
into three Functions that simulation and closed-loop linearisation share:

- ``flow(z, d, t, w, p) -> ż``: the continuous state z = [aircraft x (12), turbulence filters,
  ILS-noise filters, continuous block states] with the discrete states d held;
- ``instant(z, d, w, p) -> d⁺``: the sample-instant update of the discrete blocks whose sample
  time divides the slot's start time (flags in w), in wiring order;
- ``signals(z, d, w, p)``: the model input u, the model outputs, nav signals, every label and the
  unclipped control commands and the exogenous input signals.

Wiring rules (as ``control.interconnect``'s implicit wiring): a block input label that names a
block output reads the sum of those outputs; one that names a state, model output, model input or
nav signal reads its deviation from the operating point (value − trim value); any other label is
an exogenous signal given to `simulate` by that name. A block output label that names a model
input (``de``, ``da``, ``dr``, ``df``, ``n``, ``pz``, wind ``uw``…) is added to the trim input.
Algebraic loops (a chain of direct feedthrough that returns to where it started) are refused.

Per slot (a grid interval) w = [t, h, flags per sample time, held noise, coefficients of each
exogenous signal's local form c0 + c1 t + Σ a sin(ω t + φ)]; per run p = [u0 (12), x0 (12),
trim outputs, trim nav signals, V_ref, and the aircraft-file numbers named in ``LoopConfig.coefficients``
(only when there are such names)].
"""

from __future__ import annotations

import dataclasses
import functools
import threading
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from ._checks import names_in, require_bool, require_unique
from ._fastcall import FastFunction
from ._ops import saturate
from ._rk4 import rk4_step
from ._types import Scalar
from .blocks import Controller
from .environment import Environment
from .errors import ParameterError
from .model import DOMAIN, BeaverModel
from .nav import ILS, VOR, Navaid, ils_noise_filters, nav_function
from .variables import N_U, N_X, Parts, U, X

if TYPE_CHECKING:
    import control

SIGNALS = ("u", "y", "nav", "labels", "cmd", "exo", "active")
"""Outputs of `Loop.signals`: model input, model outputs, nav signals, labels, control commands, input signals,
and the blocks' saturation indicators (`Loop.saturation_names`)."""
MAX_STATES = 20_000
"""Most states (continuous and discrete) of one loop."""
GROUND_TOLERANCE = 1e-9
"""Round-off below H = 0 [m] that a run starting on the ground (a trim at H = 0) may show without stopping."""
WIND_LABELS = ("uw", "vw", "ww", "uw_dot", "vw_dot", "ww_dot")
"""Model inputs that no block may write: a wind needs its rate, which only the environment derives."""
ILS_NOISE_SAMPLE_TIME = 0.1
"""Hold time of the white noise that drives the ILS noise filters [s]."""


@dataclasses.dataclass(frozen=True)
class NoiseSource:
    """Held white noise of unit two-sided PSD: ``count`` channels, sample time ``sample_time`` [s].

    Attributes
    ----------
    name : what the noise drives (``'turbulence'``, ``'ils'`` or a block's name).
    """

    name: str
    count: int
    sample_time: float


@dataclasses.dataclass(frozen=True)
class LoopConfig:
    """What shapes a loop's graph (hashable, the cache key of `Loop`).

    Attributes
    ----------
    xfix : the FIXSTATE mask (12), 1.0 for a held state.
    env : the winds and turbulence (`beaver_cas.environment.Environment`).
    blocks : the controllers, actuators and sensors, in order.
    navs : the navaids (`beaver_cas.nav.navaids`).
    ils_noise : the ILS noise model, ``'nasa'`` or ``'agard'``, or None for none.
    limits : whether the aircraft's control limits saturate the model inputs.
    channels : the labels of the input signals (the exogenous inputs the run feeds).
    n_sines : the most sine terms of an input signal's local form (`beaver_cas.signals.Piece`).
    """

    xfix: tuple[float, ...]
    env: Environment
    blocks: tuple[Controller, ...]
    navs: tuple[Navaid, ...]
    ils_noise: str | None
    limits: bool
    channels: tuple[str, ...]
    n_sines: int
    stops: tuple[tuple[str, str, float], ...] = ()
    """Stop conditions (signal, ``'<='`` or ``'>='``, value): the run ends where one holds."""
    coefficients: tuple[str, ...] = ()
    """Aircraft-file numbers (names `beaver_cas.model.BeaverModel.graph` accepts) that are run parameters
    (part ``coefficients`` of p, `Loop.run_parameters` gives the aircraft's values) instead of constants."""

    def key(self) -> tuple[Any, ...]:
        """Structural identity: blocks by their `Controller.key`."""
        return (
            self.xfix,
            self.env,
            tuple(b.key for b in self.blocks),
            self.navs,
            self.ils_noise,
            self.limits,
            self.channels,
            self.n_sines,
            self.stops,
            self.coefficients,
        )


def _flag(rate: float) -> str:
    """The part of w that flags the samples of the discrete blocks of period ``rate`` [s]."""
    return f"flag:{rate!r}"


def _outside_domain(values: ca.SX, names: Sequence[str]) -> ca.SX:
    """How many of ``values`` (states or model inputs, by ``names``) lie outside `beaver_cas.model.DOMAIN`
    (NaN never counts; H may lie `GROUND_TOLERANCE` below the ground)."""
    count = ca.SX(0.0)
    for i, name in enumerate(names):
        r = DOMAIN[name]
        lo = r.lo - GROUND_TOLERANCE if name == "H" else r.lo
        below = values[i] <= lo if r.open_lo else values[i] < lo
        above = values[i] >= r.hi if r.open_hi else values[i] > r.hi
        count += ca.logic_or(below, above)
    return count


def _ils(navs: Sequence[Navaid]) -> ILS | None:
    return next((n for n in navs if isinstance(n, ILS)), None)


@functools.lru_cache(maxsize=4)
def noise_filters(kind: str) -> tuple[control.StateSpace, control.StateSpace]:
    """The ILS noise filters (localiser, glideslope) of ``kind`` as state spaces, built once."""
    import control

    filters = ils_noise_filters(kind)  # type: ignore[arg-type]
    return control.ss(filters["loc"]), control.ss(filters["gs"])


class Loop:
    """The graph of one closed-loop configuration (built once, cached by the simulator).

    Parameters
    ----------
    model : BeaverModel
        The aircraft model.
    cfg : LoopConfig
        What shapes the graph.
    """

    def __init__(self, model: BeaverModel, cfg: LoopConfig) -> None:
        self.model, self.cfg = model, cfg
        self.nav_function, self.nav_names = nav_function(cfg.navs)
        self.ils = _ils(cfg.navs)
        if cfg.ils_noise is not None and self.ils is None:
            raise ParameterError("ils_noise", cfg.ils_noise, "ils_noise needs an ILS in nav")
        self.noise_filters = noise_filters(cfg.ils_noise) if cfg.ils_noise else None
        blocks = cfg.blocks
        names = [b.name for b in blocks]
        if len(set(names)) != len(names):
            raise ParameterError(
                "controllers", names, f"controllers: block names {names} repeat a name; give each block its own name"
            )
        self.continuous = [b for b in blocks if not b.discrete]
        self.discrete = [b for b in blocks if b.discrete]
        self.rates = tuple(sorted({b.dt for b in self.discrete if b.dt is not None}))
        sources = []
        if cfg.env.turbulence is not None:
            sources.append(NoiseSource("turbulence", 3, cfg.env.turbulence.sample_time))
        if self.noise_filters is not None:
            sources.append(NoiseSource("ils", 2, ILS_NOISE_SAMPLE_TIME))
        sources += [NoiseSource(b.name, b.noise, b.noise_sample_time) for b in blocks if b.noise]  # type: ignore[arg-type]
        self.noise_sources = tuple(sources)
        self.labels = tuple(dict.fromkeys(lab for b in blocks for lab in b.outputs))
        self.saturation_names = tuple(f"{b.name}.{key}" for b in blocks for key in b.saturations)
        """Names of the blocks' saturation indicators (group ``'active'``), ``'<block>.<name>'``."""
        self._check_wiring()
        n_ils = sum(f.nstates for f in self.noise_filters) if self.noise_filters else 0
        self.z_parts = Parts(
            {
                "x": N_X,
                "turbulence": cfg.env.n_states,
                "ils_noise": n_ils,
                **{f"block:{b.name}": len(b.states) for b in self.continuous},
            }
        )
        """The continuous state z: the aircraft, the turbulence and ILS-noise filters, each continuous block."""
        self.d_parts = Parts(
            {
                f"{b.name}:{part}": size
                for b in self.discrete
                for part, size in (("state", len(b.states)), ("held", len(b.outputs)), ("time", 1))
            }
        )
        """The discrete state d: per discrete block its state, its held outputs and the time of its last sample."""
        self.nz, self.nd = self.z_parts.size, self.d_parts.size
        if self.nz + self.nd > MAX_STATES:
            big = max(blocks, key=lambda b: len(b.states))
            raise ParameterError(
                "controllers",
                big.name,
                f"controllers: the loop has {self.nz + self.nd} states, more "
                f"than {MAX_STATES} (block {big.name!r} alone has {len(big.states)}); use fewer or "
                "coarser blocks",
            )
        self._check_state_names()
        self.traj_parts = Parts({"z": self.nz, "d": self.nd, "monitor": 2})
        """A trajectory column: z, d and the two rows of `Loop.monitor` (`Loop.split`)."""
        self.n_traj = self.traj_parts.size
        self.n_coef = 2 + 3 * cfg.n_sines
        self.w_parts = Parts(
            {
                "t": 1,
                "h": 1,
                **{_flag(rate): 1 for rate in self.rates},
                **{f"noise:{src.name}": src.count for src in self.noise_sources},
                **{f"coef:{ch}": self.n_coef for ch in cfg.channels},
            }
        )
        """Per slot w: its start time and length [s], a sample flag per discrete period, the held noise of
        every source, and each input signal's local form c0 + c1 t + Σ a sin(ω t + φ) (``coef:<name>``)."""
        self.nw = self.w_parts.size
        require_unique(list(cfg.coefficients), "coefficients")  # unknown names: the model's graph refuses them
        coefficient_part = {"coefficients": len(cfg.coefficients)} if cfg.coefficients else {}
        self.p_parts = Parts(
            {
                "u0": N_U,
                "x0": N_X,
                "y0": len(model.output_names),
                "nav0": len(self.nav_names),
                "V_ref": 1,
                **coefficient_part,
            }
        )
        """Per run p: the operating point's input and state, model outputs and nav signals there, the
        airspeed that turns gust lengths into times and, with `LoopConfig.coefficients`, those aircraft-file
        numbers (part ``coefficients``)."""
        self.np = self.p_parts.size
        self._lock = threading.Lock()
        self._at_point: FastFunction | None = None
        self._jacobian: ca.Function | None = None
        self._build()

    # -- wiring -------------------------------------------------------------------------------
    def sources(self) -> dict[str, str]:
        """Every label a block input may read, with what it is."""
        m = self.model
        out = dict.fromkeys(m.state_names, "state")
        out.update(dict.fromkeys(m.input_names, "model input"))
        out.update(dict.fromkeys(m.output_names, "model output"))
        out.update(dict.fromkeys(self.nav_names, "nav signal"))
        out.update(dict.fromkeys(self.cfg.channels, "input signal"))
        out.update(dict.fromkeys(self.labels, "block output"))
        return out

    def _check_wiring(self) -> None:
        m = self.model
        available = self.sources()
        physical = set(m.state_names) | set(m.output_names) | set(self.nav_names)
        known_nav = (set(ILS.output_names) | set(VOR.output_names)) - set(self.nav_names)
        for b in self.cfg.blocks:
            for lab in b.inputs:
                if lab in known_nav and lab not in available:
                    raise ParameterError(
                        "nav",
                        None,
                        f"controller {b.name!r} reads the nav signal {lab!r}, but no "
                        "navaid that gives it was passed: pass nav=ILS(...) or nav=VOR(...)",
                    )
                if lab not in available:
                    raise ParameterError(
                        "controllers",
                        lab,
                        f"controller {b.name!r}: input label {lab!r} is not "
                        "wired: it is no block output, state, model output or nav signal, and no "
                        "input signal of that name was given; available: "
                        f"{', '.join(sorted(available))}",
                    )
            for lab in b.outputs:
                if lab in physical:
                    raise ParameterError(
                        "controllers",
                        lab,
                        f"controller {b.name!r}: output label {lab!r} names a "
                        "state, model output or nav signal; outputs drive model inputs or other "
                        "blocks",
                    )
                if lab in WIND_LABELS:
                    raise ParameterError(
                        "controllers",
                        lab,
                        f"controller {b.name!r}: output label {lab!r} would write "
                        "the wind, whose rate (the wind force) only the environment derives; give the "
                        "wind as wind= (ConstantWind, BoundaryLayerWind, Gust) or as an input signal "
                        f"inputs={{{lab[:2]!r}: ...}}",
                    )
        read = {lab for b in self.cfg.blocks for lab in b.inputs}
        for b in self.cfg.blocks:
            for lab in b.outputs:
                if lab not in read and lab not in m.input_names:
                    controls = ", ".join(U.names[U.slice("controls")])
                    raise ParameterError(
                        "controllers",
                        lab,
                        f"controller {b.name!r}: output label {lab!r} is read by "
                        f"nothing; outputs drive a model input ({controls}) or a block input; block "
                        f"inputs: {', '.join(sorted(read)) or 'none'}",
                    )
        stoppable = (*m.state_names, *m.output_names, *self.nav_names, *self.labels)
        for name, _, _ in self.cfg.stops:
            if name not in stoppable:
                raise ParameterError(
                    "stop_when",
                    name,
                    f"stop_when: {name!r} is no state, model output, nav signal or block output label of this run",
                )
        for ch in self.cfg.channels:
            if ch.endswith("_dot") and ch in m.input_names:
                raise ParameterError(
                    f"inputs[{ch!r}]",
                    ch,
                    f"inputs: {ch!r} is derived from {ch[:-4]!r} by differentiation; give {ch[:-4]!r}",
                )

    def _check_state_names(self) -> None:
        """Every state of the loop has its own name, distinct from every signal a result holds."""
        names = [*self.state_names(), *self.discrete_state_index()]
        require_unique(names, "controllers (block state names <block>_<state>)")
        m = self.model
        signals = {*m.input_names, *m.output_names, *self.nav_names, *self.labels, *self.cfg.channels}
        clash = sorted(signals.intersection(names[N_X:]))
        if clash:
            raise ParameterError(
                "controllers",
                clash,
                f"controllers: block state names {clash} are also signal names; rename the block or its states",
            )

    # -- the graph ----------------------------------------------------------------------------
    def _exogenous(self, w: dict[str, ca.SX], t: ca.SX) -> dict[str, ca.SX]:
        J = self.cfg.n_sines
        out = {}
        for name in self.cfg.channels:
            c = w[f"coef:{name}"]
            value = c[0] + c[1] * t
            for j in range(J):
                value += c[2 + 3 * j] * ca.sin(c[3 + 3 * j] * t + c[4 + 3 * j])
            out[name] = value
        return out

    def _network(self, z: ca.SX, d: ca.SX, t: ca.SX, w: ca.SX, p: ca.SX, instant: bool) -> dict[str, ca.SX]:
        m, cfg = self.model, self.cfg
        xfix = ca.DM(cfg.xfix)
        zs, ds, ws, ps = self.z_parts.unpack(z), self.d_parts.unpack(d), self.w_parts.unpack(w), self.p_parts.unpack(p)
        x, xt, xi = zs["x"], zs["turbulence"], zs["ils_noise"]
        u0, x0, y0, nav0, V_ref = ps["u0"], ps["x0"], ps["y0"], ps["nav0"], ps["V_ref"]
        noise = {src.name: ws[f"noise:{src.name}"] for src in self.noise_sources}
        exo = self._exogenous(ws, t)
        L = {lab: ca.SX.sym(f"label_{lab}") for lab in self.labels}
        u_in = ca.SX.sym("u", N_U)
        coefficients, xdot_tuned = None, None
        if cfg.coefficients:  # the named aircraft-file numbers are symbols of p
            coefficients = dict(zip(cfg.coefficients, ca.vertsplit(ps["coefficients"])))
            xdot_tuned, y_model = m.graph(x, u_in, ca.SX(xfix), coefficients=coefficients)
        else:
            y_model = m.outputs_fixed(x, u_in, xfix)
        ils_dot, receiver = ca.SX(0, 1), None
        if self.noise_filters is not None:  # the ILS receiver's noise currents, filter states in the graph
            loc, gs = self.noise_filters
            n_loc = loc.nstates
            parts = [(loc, xi[:n_loc], noise["ils"][0]), (gs, xi[n_loc:], noise["ils"][1])]
            ils_dot = ca.vertcat(*(ca.mtimes(sys.A, xs) + ca.mtimes(sys.B, wn) for sys, xs, wn in parts))
            receiver = tuple(ca.mtimes(sys.C, xs) for sys, xs, _ in parts)
        nav = {}
        for item in cfg.navs:
            nav.update(item.expressions(x, noise=receiver) if item is self.ils else item.expressions(x))
        nav_vec = ca.vertcat(*(nav[n] for n in self.nav_names)) if self.nav_names else ca.SX(0, 1)

        deviation = {}  # what a block input label reads: deviations from the operating point
        for names, value, trim_value in (
            (m.state_names, x, x0),
            (m.input_names, u_in, u0),
            (m.output_names, y_model, y0),
            (self.nav_names, nav_vec, nav0),
        ):
            deviation.update({n: value[i] - trim_value[i] for i, n in enumerate(names) if n not in deviation})
        deviation.update({n: v for n, v in exo.items() if n not in deviation})
        deviation.update(L)

        label_expr = {lab: ca.SX(0.0) for lab in self.labels}
        block_dot, d_new, active = {}, {}, []
        for b in self.cfg.blocks:
            ub = ca.vertcat(*(deviation[lab] for lab in b.inputs), noise.get(b.name, ca.SX(0, 1)))
            if b.dt is not None:
                xd, yh, tl = (ds[f"{b.name}:{part}"] for part in ("state", "held", "time"))

                def held(xs: ca.SX, ys: ca.SX, s: ca.SX, b: Controller = b) -> ca.SX:
                    return b.hold_function(xs, ys, s) if b.hold_function is not None else ys

                active.append(b.saturation_function(xd, ub))
                if instant:
                    f, g = b.function(xd, ub)
                    flag = ws[_flag(b.dt)]
                    out = flag * g + (1 - flag) * held(xd, yh, t - tl)
                    d_new.update(
                        {
                            f"{b.name}:state": flag * f + (1 - flag) * xd,
                            f"{b.name}:held": flag * g + (1 - flag) * yh,
                            f"{b.name}:time": flag * t + (1 - flag) * tl,
                        }
                    )
                else:
                    out = held(xd, yh, t - tl)
            else:
                xb = zs[f"block:{b.name}"]
                f, out = b.function(xb, ub)
                block_dot[f"block:{b.name}"] = f
                active.append(b.saturation_function(xb, ub))
            for i, lab in enumerate(b.outputs):
                label_expr[lab] = label_expr[lab] + out[i]

        du = [label_expr.get(n, 0.0) + exo.get(n, 0.0) for n in m.input_names]
        part, wind, rates = U.slice("controls"), U.slice("wind"), U.slice("wind_rates")
        cmd = u0[part] + ca.vertcat(*du[part])
        controls = cmd
        if cfg.limits:
            bounds = m.aircraft.limits.input_bounds()
            lo = ca.DM([bounds[n][0] for n in m.input_names[part]])
            hi = ca.DM([bounds[n][1] for n in m.input_names[part]])
            controls = saturate(cmd, lo, hi)
        raw_wind = u0[wind] + ca.vertcat(*du[wind])
        u_env, xt_dot = cfg.env.model_inputs(
            m, x, controls, raw_wind, t, xt, noise.get("turbulence", ca.SX(0, 1)), xfix, V_ref, coefficients
        )
        u_full = ca.vertcat(u_env[: rates.start], u_env[rates] + u0[rates])
        syms = [*L.values(), u_in]
        vals = [*(label_expr[lab] for lab in self.labels), u_full]
        sym_vec = ca.vertcat(*syms)
        # Substitute the labels' and the model input's expressions into each other: a chain of
        # direct feedthrough is resolved in at most len(syms) rounds, a loop never is.
        for _ in range(len(syms) + 1):
            if not ca.depends_on(ca.vertcat(*vals), sym_vec):
                break
            vals = ca.substitute(vals, syms, vals)
        if ca.depends_on(ca.vertcat(*vals), sym_vec):
            looped = [lab for lab, v in zip(self.labels, vals) if ca.depends_on(v, sym_vec)]
            raise ParameterError(
                "controllers",
                looped,
                f"controllers: algebraic loop through the labels "
                f"{', '.join(looped) or 'u'}: a chain of direct feedthrough (D != 0) returns to its "
                "start; add dynamics (e.g. an actuator or a sensor delay) or remove the feedthrough",
            )
        xdot = xdot_tuned if xdot_tuned is not None else m.f_fixed(x, u_in, xfix)
        exprs = {
            "zdot": self.z_parts.stack({"x": xdot, "turbulence": xt_dot, "ils_noise": ils_dot, **block_dot}),
            "d_new": self.d_parts.stack(d_new) if instant else ca.SX(0, 1),
            "u": u_in,
            "y": y_model,
            "nav": nav_vec,
            "labels": ca.vertcat(*L.values()) if L else ca.SX(0, 1),
            "cmd": cmd,
            "exo": ca.vertcat(*exo.values()) if exo else ca.SX(0, 1),
            "active": ca.vertcat(*active) if active else ca.SX(0, 1),
            "outside": self._outside(x, u_in),
            "stop": self._stop_condition(x, y_model, nav, L),
        }
        keys = list(exprs)
        resolved = ca.substitute([exprs[k] for k in keys], syms, vals)
        return dict(zip(keys, resolved))

    def _outside(self, x: ca.SX, u: ca.SX) -> ca.SX:
        """How many aircraft states, controls and wind components lie outside `beaver_cas.model.DOMAIN`.

        A control held within aircraft limits that lie inside the domain cannot leave it and is not
        counted; the wind rates are left out (their rate term is a model evaluation per slot)."""
        m = self.model
        bounds = m.aircraft.limits.input_bounds()
        controls = [
            n
            for n in m.input_names[U.slice("controls")]
            if not (self.cfg.limits and DOMAIN[n].contains(np.array(bounds[n])).all())
        ]
        names = [*controls, *m.input_names[U.slice("wind")]]
        count = _outside_domain(x, m.state_names)
        return count + _outside_domain(ca.vertcat(*(u[m.input_names.index(n)] for n in names)), names)

    def _stop_condition(self, x: ca.SX, y: ca.SX, nav: Mapping[str, Scalar], labels: Mapping[str, ca.SX]) -> ca.SX:
        """How many of the stop conditions hold (absolute values of states, outputs, nav signals, labels)."""
        m = self.model
        count = ca.SX(0.0)
        for name, op, value in self.cfg.stops:
            signal: Scalar
            if name in m.state_names:
                signal = x[m.state_names.index(name)]
            elif name in m.output_names:
                signal = y[m.output_names.index(name)]
            else:
                signal = nav[name] if name in nav else labels[name]
            count += signal <= value if op == "<=" else signal >= value
        return count

    def _build(self) -> None:
        z, d, t = ca.SX.sym("z", self.nz), ca.SX.sym("d", self.nd), ca.SX.sym("t")
        w, p = ca.SX.sym("w", self.nw), ca.SX.sym("p", self.np)
        flow = self._network(z, d, t, w, p, instant=False)
        self.flow = ca.Function("flow", [z, d, t, w, p], [flow["zdot"]], ["z", "d", "t", "w", "p"], ["zdot"])
        self.monitor = ca.Function(
            "monitor",
            [z, d, t, w, p],
            [ca.vertcat(flow["outside"], flow["stop"])],
            ["z", "d", "t", "w", "p"],
            ["monitor"],
        )
        """At the slot's start: how many aircraft states, controls and wind components lie outside
        `beaver_cas.model.DOMAIN` (`Loop._outside`) and how many stop conditions hold; part of every trajectory
        column."""
        self._flow_expressions = (z, d, t, w, p, flow["zdot"])
        inst = self._network(z, d, t, w, p, instant=True)
        d_new = ca.substitute(inst["d_new"], t, self.slot_start(w))
        self.instant = ca.Function("instant", [z, d, w, p], [d_new], ["z", "d", "w", "p"], ["d_new"])
        outs = [ca.substitute(flow[k], t, self.slot_start(w)) for k in SIGNALS]
        at = ca.Function("at", [z, d, w, p], outs)
        values = at.call([z, self.instant(z, d, w, p), w, p])
        values = ca.cse(values)
        self.signals = ca.Function("signals", [z, d, w, p], values, ["z", "d_prev", "w", "p"], list(SIGNALS))
        self.signal = {
            k: ca.Function(f"signal_{k}", [z, d, w, p], [v], ["z", "d_prev", "w", "p"], [k])
            for k, v in zip(SIGNALS, values)
        }
        """One Function per group of `SIGNALS`, so that a result evaluates only what is asked for."""

    def flow_jacobian(self) -> ca.Function:
        """``(z, d, t, w, p) -> ∂ż/∂z``, built on first use (the fastest dynamics pick the RK4 step)."""
        with self._lock:
            if self._jacobian is None:
                z, d, t, w, p, zdot = self._flow_expressions
                self._jacobian = ca.Function("flow_jacobian", [z, d, t, w, p], [ca.jacobian(zdot, z)])
            return self._jacobian

    def slot_start(self, w: Any) -> Any:
        """The start time of the slot [s] in ``w`` (a column of `slot_inputs`)."""
        return w[self.w_parts.slice("t")][0]

    def slot_length(self, w: Any) -> Any:
        """The length of the slot [s] in ``w`` (a column of `slot_inputs`)."""
        return w[self.w_parts.slice("h")][0]

    def rk4_slot(self, substeps: int = 1, signals: bool = False) -> ca.Function:
        """``slot(zd, w, p) -> zd⁺``: the instant update at the slot's start, then ``substeps`` RK4 steps over h.

        zd is a trajectory column (`Loop.split`): its monitor rows are ignored on input and set to
        `Loop.monitor` at the slot's start on output. With ``signals``, a second output: every group of
        `Loop.signals` at the slot's start, stacked in the order of `SIGNALS` (the groups share the first
        RK4 stage's evaluation of the model). Common subexpressions are evaluated once (``casadi.cse``).
        """
        if substeps != 1:
            return self._rk4_substeps(substeps, signals)
        zd, w, p = ca.SX.sym("zd", self.n_traj), ca.SX.sym("w", self.nw), ca.SX.sym("p", self.np)
        z, d, _ = self.split(zd)
        t0, h = self.slot_start(w), self.slot_length(w)
        d1 = self.instant(z, d, w, p)
        z_next = rk4_step(lambda zs, s: self.flow(zs, d1, t0 + s, w, p), z, h)
        outs: list[Any] = [ca.vertcat(z_next, d1, self.monitor(z, d1, t0, w, p))]
        if signals:
            outs.append(ca.vertcat(*self.signals(z, d, w, p)))
        return ca.Function("slot", [zd, w, p], ca.cse(outs))

    def _rk4_substeps(self, substeps: int, signals: bool) -> ca.Function:
        """`rk4_slot` of several substeps: one SX Function of a substep, called ``substeps`` times in an MX graph."""
        zs, ds, ts, ws, ps = (
            ca.SX.sym(n, k) for n, k in (("z", self.nz), ("d", self.nd), ("t0", 1), ("w", self.nw), ("p", self.np))
        )
        step = ca.Function(
            "substep",
            [zs, ds, ts, ws, ps],
            [ca.cse(rk4_step(lambda zz, s: self.flow(zz, ds, ts + s, ws, ps), zs, self.slot_length(ws) / substeps))],
        )
        zd, w, p = ca.MX.sym("zd", self.n_traj), ca.MX.sym("w", self.nw), ca.MX.sym("p", self.np)
        z, d, _ = self.split(zd)
        t0, h = self.slot_start(w), self.slot_length(w)
        d1 = self.instant(z, d, w, p)
        z_next = z
        for k in range(substeps):
            z_next = step(z_next, d1, t0 + k * h / substeps, w, p)
        outs: list[Any] = [ca.vertcat(z_next, d1, self.monitor(z, d1, t0, w, p))]
        if signals:
            outs.append(ca.vertcat(*self.signals(z, d, w, p)))
        return ca.Function("slot", [zd, w, p], outs)

    def cvodes_slot(self, rtol: float, atol: float, stiff: bool = False) -> ca.Function:
        """``slot(zd, w, p) -> zd⁺`` with CVODES over the slot (one fresh start per slot).

        Adams with functional iteration for the Beaver's non-stiff dynamics; BDF with Newton
        iterations when ``stiff`` (a block much faster than the slot). ``rtol`` and ``atol`` are CVODES's
        relative and absolute tolerances (the absolute one in the states' SI units).
        """
        z, tau = ca.SX.sym("z", self.nz), ca.SX.sym("tau")
        par = ca.SX.sym("par", self.nd + self.nw + self.np)
        d, w, p = par[: self.nd], par[self.nd : self.nd + self.nw], par[self.nd + self.nw :]
        h = self.slot_length(w)
        ode = h * self.flow(z, d, self.slot_start(w) + h * tau, w, p)
        opts = {
            "reltol": rtol,
            "abstol": atol,
            "max_num_steps": 100000,
            "disable_internal_warnings": True,
            "linear_multistep_method": "bdf" if stiff else "adams",
            "nonlinear_solver_iteration": "newton" if stiff else "functional",
        }
        integ = ca.integrator("slot_cvodes", "cvodes", {"x": z, "p": par, "t": tau, "ode": ode}, 0.0, 1.0, opts)
        zd, wm, pm = ca.MX.sym("zd", self.n_traj), ca.MX.sym("w", self.nw), ca.MX.sym("p", self.np)
        zm, dm, _ = self.split(zd)
        d1 = self.instant(zm, dm, wm, pm)
        xf = integ(x0=zm, p=ca.vertcat(d1, wm, pm))["xf"]
        return ca.Function(
            "slot", [zd, wm, pm], [ca.vertcat(xf, d1, self.monitor(zm, d1, self.slot_start(wm), wm, pm))]
        )

    def initial_state(
        self, x0: np.ndarray, turbulence: np.ndarray | None = None, ils_noise: np.ndarray | None = None
    ) -> np.ndarray:
        """A trajectory column at t = 0: the aircraft state ``x0`` (12; SI units, radians), the ``turbulence``
        and ``ils_noise`` filter states (zero if not given), the blocks' initial states, the discrete states
        and a clear monitor."""
        sizes = self.z_parts.sizes
        z = self.z_parts.pack(
            {
                "x": x0,
                "turbulence": np.zeros(sizes["turbulence"]) if turbulence is None else turbulence,
                "ils_noise": np.zeros(sizes["ils_noise"]) if ils_noise is None else ils_noise,
                **{f"block:{b.name}": b.initial for b in self.continuous},
            }
        )
        return self.traj_parts.pack({"z": z, "d": self.initial_discrete(), "monitor": np.zeros(2)})

    def split(self, traj: Any) -> tuple[Any, Any, Any]:
        """The trajectory columns ``traj`` (`n_traj`, n) as z (nz, n), d (nd, n) and the monitor (2, n): inputs
        outside the model's domain, stop conditions that hold (`Loop.monitor`, for the slot that starts at
        the column)."""
        parts = self.traj_parts.unpack(traj)
        return parts["z"], parts["d"], parts["monitor"]

    def slot_inputs(
        self,
        T: np.ndarray,
        flags: Sequence[np.ndarray],
        noise: Sequence[np.ndarray],
        coefficients: Mapping[str, np.ndarray],
    ) -> np.ndarray:
        """W (nw, len(T)): w at every grid point ``T`` [s] (the last one ends the run: h = 0), with the sample
        ``flags`` of every discrete period, the held ``noise`` of every source (rows of each, one column per
        point) and the local-form ``coefficients`` of every input signal by label (zeros for one a run
        leaves out)."""
        n = T.size
        return self.w_parts.pack(
            {
                "t": T[None, :],
                "h": np.r_[np.diff(T), 0.0][None, :],
                **{_flag(rate): row[None, :] for rate, row in zip(self.rates, flags, strict=True)},
                **{f"noise:{src.name}": rows for src, rows in zip(self.noise_sources, noise, strict=True)},
                **{f"coef:{ch}": coefficients.get(ch, np.zeros((self.n_coef, n))) for ch in self.cfg.channels},
            }
        )

    def run_parameters(self, x0: np.ndarray, u0: np.ndarray) -> np.ndarray:
        """The per-run parameters p (`p_parts`) of the operating point ``x0``, ``u0`` (12 each; SI units,
        radians, n [RPM], p_z ["Hg])."""
        with self._lock:
            if self._at_point is None:
                xs, us = ca.SX.sym("x", N_X), ca.SX.sym("u", N_U)
                self._at_point = FastFunction(
                    ca.Function("at_point", [xs, us], [self.model.outputs(xs, us), self.nav_function(xs)[0]])
                )
        y0, nav0 = self._at_point(x0, u0)
        parts: dict[str, Any] = {"u0": u0, "x0": x0, "y0": y0.ravel(), "nav0": nav0.ravel(), "V_ref": x0[X.index("V")]}
        if self.cfg.coefficients:
            ac = self.model.aircraft
            tables = {**ac.aero, **ac.prop, **ac.power}
            parts["coefficients"] = np.array([float(tables[name]) for name in self.cfg.coefficients])
        return self.p_parts.pack(parts)

    def initial_discrete(self) -> np.ndarray:
        """Discrete states before the first sample: initial states, zero held outputs, t = 0."""
        return self.d_parts.pack(
            {
                f"{b.name}:{part}": value
                for b in self.discrete
                for part, value in (("state", b.initial), ("held", np.zeros(len(b.outputs))), ("time", 0.0))
            }
        )

    def discrete_state_index(self) -> dict[str, int]:
        """Row of d of each discrete block state, by ``<block>_<state>`` (held outputs and times excluded)."""
        return {
            f"{b.name}_{name}": self.d_parts.slice(f"{b.name}:state").start + i
            for b in self.discrete
            for i, name in enumerate(b.states)
        }

    def state_names(self) -> list[str]:
        """Names of z: the aircraft states, ``turbulence_i``, ``ils_noise_i``, ``<block>_<state>``."""
        names = list(self.model.state_names)
        names += [f"turbulence_{i}" for i in range(self.z_parts.sizes["turbulence"])]
        names += [f"ils_noise_{i}" for i in range(self.z_parts.sizes["ils_noise"])]
        names += [f"{b.name}_{s}" for b in self.continuous for s in b.states]
        return names


def _names(parameter: str, values: Any, valid: Sequence[str]) -> list[str]:
    """A non-empty list of distinct names from ``valid`` (python-control would merge repeated ones)."""
    names = names_in(values, valid, parameter)
    if not names:
        raise ParameterError(
            parameter, values, f"{parameter} = {values!r} is empty; give at least one name of: {', '.join(valid)}"
        )
    require_unique(names, parameter)
    return names


ZOH_PADE_ORDER = 2
"""Order of the Padé approximation of the half-sample delay of a sampler and zero-order hold (`linear_loop`)."""


def _discrete_equivalent(b: Controller) -> Controller:
    """The continuous stand-in of the discrete block ``b`` that `linear_loop` uses.

    The block's exact Jacobians Ad, Bd, Cd, Dd (CasADi, at its initial state and zero input, which
    must be a fixed point) are converted to the continuous system whose zero-order-hold
    discretisation at the block's period T they are: ``[[A, B], [0, 0]] = logm([[Ad, Bd], [0, I]]) / T``
    (the exact inverse of python-control's ``sample_system(..., method='zoh')``), followed on each
    output by a Padé approximation (order `ZOH_PADE_ORDER`) of the sampler-and-hold's delay T/2.
    A block whose Ad has an eigenvalue on the closed negative real axis (a pure shift, a deadbeat
    filter) has no such equivalent and is refused; give it a ``linear`` stand-in instead.
    """
    import control
    from scipy.linalg import logm

    nx, nu, ny = len(b.states), len(b.inputs) + b.noise, len(b.outputs)
    x0, u0 = np.asarray(b.initial, dtype=float), np.zeros(nu)
    xs, us = ca.SX.sym("x", nx), ca.SX.sym("u", nu)
    f, g = b.function(xs, us)
    jac = ca.Function(
        "block_jacobians",
        [xs, us],
        [f, g, ca.jacobian(f, xs), ca.jacobian(f, us), ca.jacobian(g, xs), ca.jacobian(g, us)],
    )
    f0, g0, Ad, Bd, Cd, Dd = (
        np.asarray(m, dtype=float).reshape(s)
        for m, s in zip(jac(x0, u0), ((nx,), (ny,), (nx, nx), (nx, nu), (ny, nx), (ny, nu)))
    )
    period = float(b.dt)  # type: ignore[arg-type]
    if nx and np.max(np.abs(f0 - x0)) > 1e-9 * max(1.0, float(np.max(np.abs(x0)))):
        raise ParameterError(
            "controllers",
            b.name,
            f"controllers: the discrete block {b.name!r} is not at rest at its initial state (x[k+1] != x[k]); "
            "linearise it around a fixed point",
        )
    if nx:
        lam = np.linalg.eigvals(Ad)
        bad = lam[(np.abs(lam.imag) <= 1e-12) & (lam.real <= 1e-12)]
        if bad.size:
            raise ParameterError(
                "controllers",
                b.name,
                f"controllers: the discrete block {b.name!r} has the eigenvalue {bad[0].real:.3g} on the closed "
                "negative real axis (a shift or deadbeat part), which no continuous system samples to; give it "
                "a continuous stand-in (Controller(..., linear=...))",
            )
        M = np.block([[Ad, Bd[:, : len(b.inputs)]], [np.zeros((len(b.inputs), nx)), np.eye(len(b.inputs))]])
        Lg = np.real_if_close(logm(M), tol=1e6) / period
        Ac, Bc = np.asarray(Lg[:nx, :nx], dtype=float), np.asarray(Lg[:nx, nx:], dtype=float)
    else:
        Ac, Bc = np.zeros((0, 0)), np.zeros((0, len(b.inputs)))
    core = control.ss(Ac, Bc, Cd.reshape(ny, nx), Dd[:, : len(b.inputs)])
    hold = control.append(*(control.ss(control.tf(*control.pade(period / 2, ZOH_PADE_ORDER))) for _ in range(ny)))
    sys = control.series(core, hold)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    hold_names = [f"zoh_{i}" for i in range(ZOH_PADE_ORDER * ny)]
    while set(hold_names) & set(b.states):
        hold_names = [f"_{n}" for n in hold_names]
    names = [*b.states, *hold_names]  # python-control's series keeps the first system's states first
    if sys.nstates != len(names):
        raise ParameterError(
            "controllers", b.name, f"controllers: the discrete block {b.name!r} lost states in its equivalent"
        )
    return Controller(
        b.name,
        names,
        b.inputs,
        b.outputs,
        (lambda x, u: ca.mtimes(A, x) + ca.mtimes(B, u[: len(b.inputs)])) if A.size else None,
        lambda x, u: g0 + ca.mtimes(C, x) + ca.mtimes(D, u[: len(b.inputs)]),
        units=b.units,
    )


@dataclasses.dataclass(frozen=True)
class LinearLoopParts:
    """What `linear_loop` linearises: the exact Jacobian Function of a loop and how its rows and columns are named.

    Attributes
    ----------
    jacobians : ``(z, r) -> (A, B, C, D)`` of the full loop state z and the exogenous channels r.
    z0 : the loop state at the operating point. channels : the labels of r, in order.
    keep : the rows of z that the linear model keeps. index : the columns of r that are its inputs.
    state_names, input_names, output_names : the linear model's names.
    state_blocks : the block (its name as given) of each block state.
    rows, columns : the names of A's rows (``<state>_dot`` of the full z) and columns (the full z), for messages.
    """

    jacobians: ca.Function
    z0: np.ndarray
    channels: tuple[str, ...]
    keep: list[int]
    index: list[int]
    state_names: list[str]
    input_names: list[str]
    output_names: list[str]
    state_blocks: dict[str, str]
    rows: list[str]
    columns: list[str]


def linear_loop_parts(
    model: BeaverModel,
    x0: np.ndarray,
    u0: np.ndarray,
    blocks: Sequence[Controller],
    *,
    xfix: np.ndarray,
    navs: tuple[Navaid, ...],
    states: Sequence[str] | None,
    inputs: Sequence[str] | None,
    outputs: Sequence[str] | None,
    env: Environment = Environment(),
    limits: bool = True,
) -> LinearLoopParts:
    """The exact Jacobian Function of the closed loop and its naming, as `linear_loop` uses them.

    The exogenous channels r (block inputs that nothing drives, and the model inputs given in
    ``inputs``) enter as constants, so ``jacobians(z0, r)`` linearises the loop with those signals held at
    r (a tuning parameter wired as a block input, `beaver_cas.tuning`, is such a channel).

    Parameters
    ----------
    model : the aircraft model.
    x0, u0 : the operating point (12 each; SI units, radians, n [RPM], p_z ["Hg]).
    blocks : the controllers, actuators and sensors. xfix : the FIXSTATE mask (12).
    navs : the navaids (`beaver_cas.nav.navaids`).
    states, inputs, outputs : names, as in `linear_loop` (None: the default).
    env : the winds (no turbulence). limits : whether the aircraft's control limits saturate the model inputs.
    """
    lin, origin = [], {}
    for b in blocks:
        stand_in = b.linear or (_discrete_equivalent(b) if b.discrete else b)
        lin.append(stand_in)
        origin[stand_in.name] = b.name
    limits = require_bool("limits", limits)
    labels = {lab for b in lin for lab in b.outputs}
    driven = set(model.state_names) | set(model.input_names) | set(model.output_names) | labels
    driven |= {n for item in navs for n in item.output_names}
    nav_signals = set(ILS.output_names) | set(VOR.output_names)
    read = tuple(dict.fromkeys(lab for b in lin for lab in b.inputs if lab not in driven))
    free = tuple(lab for lab in read if lab not in nav_signals)
    disturbances = U.names[: U.slice("wind").stop]  # controls and wind, added as deviations
    input_list = list(free) if inputs is None else _names("inputs", inputs, (*read, *disturbances))
    channels = tuple(dict.fromkeys([*free, *input_list]))
    if env.turbulence is not None:
        raise ParameterError("env", env, "env: turbulence is noise, not part of a linearisation; linearise without it")
    cfg = LoopConfig(tuple(float(v) for v in xfix), env, tuple(lin), navs, None, limits, channels, 0)
    loop = Loop(model, cfg)
    z, r = ca.SX.sym("z", loop.nz), ca.SX.sym("r", len(channels))
    w = loop.w_parts.stack(
        {
            "t": 0.0,
            "h": 0.0,
            **{f"noise:{src.name}": ca.SX.zeros(src.count) for src in loop.noise_sources},
            **{f"coef:{ch}": ca.vertcat(r[i], 0.0) for i, ch in enumerate(channels)},
        }
    )
    p_run = loop.run_parameters(x0, u0)
    y0, nav0 = (loop.p_parts.unpack(p_run)[part] for part in ("y0", "nav0"))
    p = ca.DM(p_run)
    zdot = loop.flow(z, ca.DM.zeros(0, 1), 0.0, w, p)
    sig = dict(zip(SIGNALS, loop.signals(z, ca.DM.zeros(0, 1), w, p)))
    named = {n: z[i] - x0[i] for i, n in enumerate(model.state_names)}
    named.update({n: sig["y"][i] - y0[i] for i, n in enumerate(model.output_names)})
    named.update({n: sig["nav"][i] - nav0[i] for i, n in enumerate(loop.nav_names)})
    named.update({n: sig["labels"][i] for i, n in enumerate(loop.labels)})
    named.update({n: sig["u"][i] - u0[i] for i, n in enumerate(model.input_names) if n not in named})
    z_names = loop.state_names()
    named.update({n: z[i] for i, n in enumerate(z_names) if i >= N_X})
    blocks_at = loop.z_parts.slice("ils_noise").stop  # the block states follow the environment's
    aircraft = list(model.state_names) if states is None else _names("states", states, model.state_names)
    output_list = aircraft if outputs is None else _names("outputs", outputs, tuple(named))
    keep = [model.state_names.index(n) for n in aircraft] + list(range(blocks_at, loop.nz))
    y = ca.vertcat(*(named[n] for n in output_list))
    jac = ca.Function(
        "closed_loop_jacobians",
        [z, r],
        [ca.jacobian(zdot, z), ca.jacobian(zdot, r), ca.jacobian(y, z), ca.jacobian(y, r)],
    )
    return LinearLoopParts(
        jacobians=jac,
        z0=np.asarray(loop.split(loop.initial_state(x0))[0], dtype=float).ravel(),
        channels=channels,
        keep=keep,
        index=[channels.index(n) for n in input_list],
        state_names=[*aircraft, *z_names[N_X:]],
        input_names=input_list,
        output_names=output_list,
        state_blocks={f"{b.name}_{s}": origin[b.name] for b in loop.continuous for s in b.states},
        rows=[f"{n}_dot" for n in z_names],
        columns=z_names,
    )


def linear_loop(
    model: BeaverModel,
    x0: np.ndarray,
    u0: np.ndarray,
    blocks: Sequence[Controller],
    *,
    xfix: np.ndarray,
    navs: tuple[Navaid, ...],
    states: Sequence[str] | None,
    inputs: Sequence[str] | None,
    outputs: Sequence[str] | None,
    env: Environment = Environment(),
    limits: bool = True,
) -> control.StateSpace:
    """The closed loop linearised at (x0, u0) by exact Jacobians of the loop's graph.

    Blocks with a ``linear`` stand-in (delays as Padé, quantisers as pass-throughs) use it; other
    discrete blocks enter as their continuous equivalent: the zero-order-hold inverse of their exact
    Jacobians (matrix logarithm) followed by a Padé approximation of the hold's half-sample delay
    (`_discrete_equivalent`; its states are the block's and ``<block>_zoh_<i>``). The linear model's
    states are the aircraft states (``states``, all by default; a subset truncates as in
    `beaver_cas.linearize`) and every block state (``<block>_<state>``); its inputs are exogenous
    labels (the block inputs that nothing drives, e.g. ``theta_ref``, by default) or model inputs
    (added as deviations); its outputs any state, model output, nav signal or label (the aircraft
    states by default).

    Parameters
    ----------
    model : the aircraft model.
    x0, u0 : the operating point (12 each; SI units, radians, n [RPM], p_z ["Hg]).
    blocks : the controllers, actuators and sensors. xfix : the FIXSTATE mask (12).
    navs : the navaids (`beaver_cas.nav.navaids`).
    states, inputs, outputs : names, as above (None: the default).
    env : the winds (no turbulence: it is noise, not part of a linearisation).
    limits : whether the aircraft's control limits saturate the model inputs, as in `LoopConfig`.
    """
    parts = linear_loop_parts(
        model,
        x0,
        u0,
        blocks,
        xfix=xfix,
        navs=navs,
        states=states,
        inputs=inputs,
        outputs=outputs,
        env=env,
        limits=limits,
    )
    A, B, C, D = (np.asarray(m) for m in parts.jacobians(parts.z0, np.zeros(len(parts.channels))))
    for label, matrix, rows, cols in (
        ("A", A, parts.rows, parts.columns),
        ("B", B, parts.rows, parts.channels),
        ("C", C, parts.output_names, parts.columns),
        ("D", D, parts.output_names, parts.channels),
    ):
        bad = np.argwhere(~np.isfinite(matrix))
        if bad.size:
            i, j = bad[0]
            raise ParameterError(
                "point",
                None,
                f"the closed loop's {label} matrix is not finite at this operating "
                f"point (d {rows[i]} / d {cols[j]} = {matrix[i, j]}): a signal is singular here, e.g. "
                "the aircraft over a navaid; linearise at another point",
            )
    import control

    keep, index = parts.keep, parts.index
    sys = control.ss(
        A[np.ix_(keep, keep)],
        B[np.ix_(keep, index)],
        C[:, keep],
        D[:, index],
        states=parts.state_names,
        inputs=parts.input_names,
        outputs=parts.output_names,
        name="closed_loop",
    )
    sys.state_blocks = parts.state_blocks
    """The block (its name as the user gave it) of each block state, for `beaver_cas.modes.modes`."""
    return sys
