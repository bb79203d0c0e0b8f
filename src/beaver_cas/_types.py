"""Shared type aliases."""

from __future__ import annotations

from typing import TypeAlias

import casadi as ca

Scalar: TypeAlias = float | ca.SX | ca.DM
"""A float, a numeric ``DM`` or a scalar ``SX`` expression; the sub-models accept any mix and return one of them.

The union is closed under arithmetic and CasADi's math functions (float with SX gives SX, DM with SX gives
SX), so a type checker follows the sub-models' equations. ``MX`` is left out on purpose: SX and MX do not
mix in one expression (``SX + MX`` is a ``TypeError``), and the model's one graph is SX; an MX graph uses
the model through its Functions (``model.f(x_mx, u_mx)``).
"""
