"""The one classic Runge–Kutta step that the simulator, trajectory optimisation and C export share."""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca


def rk4_step(rate: Callable[[ca.SX, ca.SX | float], ca.SX], z: ca.SX, h: ca.SX) -> ca.SX:
    """``z`` after one classic RK4 step of ż = rate(z, s) over ``h`` [s], s the time since the step began."""
    k1 = rate(z, 0.0)
    k2 = rate(z + h / 2 * k1, h / 2)
    k3 = rate(z + h / 2 * k2, h / 2)
    k4 = rate(z + h * k3, h)
    return z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
