"""Shared type aliases."""

from __future__ import annotations

from typing import TypeAlias

import casadi as ca

Scalar: TypeAlias = float | ca.SX | ca.MX | ca.DM
"""A float or a scalar CasADi expression; the sub-models accept and return either."""
