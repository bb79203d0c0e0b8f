"""Aircraft data (FDC's MODBUILD): geometry, mass, inertia, aerodynamic and engine coefficients.

The bundled DHC-2 Beaver data live in ``beaver_cas/data/beaver.toml``; `Aircraft.beaver()` loads
them and `Aircraft.from_toml` loads any file of the same layout.  Every field is validated when an
`Aircraft` is built (also by `dataclasses.replace`), so a model is never assembled from bad data.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from .errors import AircraftDataError

AERO_COEFFICIENTS: tuple[str, ...] = (
    "CX0", "CXa", "CXa2", "CXa3", "CXq", "CXdr", "CXdf", "CXadf",
    "CY0", "CYb", "CYp", "CYr", "CYda", "CYdr", "CYdra", "CYbdot",
    "CZ0", "CZa", "CZa3", "CZq", "CZde", "CZdeb2", "CZdf", "CZadf",
    "Cl0", "Clb", "Clp", "Clr", "Clda", "Cldr", "Cldaa",
    "Cm0", "Cma", "Cma2", "Cmb2", "Cmq", "Cmr", "Cmde", "Cmdf",
    "Cn0", "Cnb", "Cnb3", "Cnp", "Cnq", "Cnr", "Cnda", "Cndr",
)  # fmt: skip
"""Names of the Tjee & Mulder aerodynamic coefficients (dimensionless)."""

PROP_COEFFICIENTS: tuple[str, ...] = (
    "CXdpt", "CXadpt2", "CZdpt", "Cla2dpt", "Cmdpt", "Cndpt3", "C1", "C2",
)  # fmt: skip
"""Names of the engine force/moment coefficients and the dpt constants C1, C2."""

POWER_CONSTANTS: tuple[str, ...] = ("kW_per_hp", "P0", "Ppn", "pz0", "n0", "Pr0", "Prn", "rho_ref")
"""Names of the constants of the engine power formula (see `propulsion.engine_power`)."""


def _number(section: str, key: str, value: Any) -> float:
    """Return ``value`` as a finite float or raise naming ``section.key``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise AircraftDataError(f"{section}.{key} = {value!r} is not a number")
    if not math.isfinite(value):
        raise AircraftDataError(f"{section}.{key} = {value!r} is not finite")
    return float(value)


def _coefficients(section: str, table: Mapping[str, Any], names: tuple[str, ...]) -> Mapping[str, float]:
    """Validate a coefficient table: every name present and numeric, no unknown names."""
    missing = [k for k in names if k not in table]
    if missing:
        raise AircraftDataError(f"{section}: missing coefficient(s) {', '.join(missing)}")
    unknown = sorted(set(table) - set(names))
    if unknown:
        raise AircraftDataError(f"{section}: unknown coefficient(s) {', '.join(unknown)}; valid: {', '.join(names)}")
    return MappingProxyType({k: _number(section, k, table[k]) for k in names})


@dataclasses.dataclass(frozen=True)
class Limits:
    """Control and engine limits, used as bounds by trim.

    Attributes
    ----------
    de_max, da_max, dr_max : float
        Largest |elevator|, |aileron|, |rudder| deflection [rad].
    df_min, df_max : float
        Flap deflection range [rad].
    n_min, n_max : float
        Engine speed range [RPM].
    pz_min, pz_max : float
        Manifold pressure range ["Hg].
    """

    de_max: float
    da_max: float
    dr_max: float
    df_min: float
    df_max: float
    n_min: float
    n_max: float
    pz_min: float
    pz_max: float

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            _number("limits", f.name, getattr(self, f.name))
        for name in ("de_max", "da_max", "dr_max"):
            if getattr(self, name) <= 0.0:
                raise AircraftDataError(f"limits.{name} = {getattr(self, name)!r} must be > 0")
        for lo, hi in (("df_min", "df_max"), ("n_min", "n_max"), ("pz_min", "pz_max")):
            if getattr(self, lo) >= getattr(self, hi):
                raise AircraftDataError(
                    f"limits.{lo} = {getattr(self, lo)!r} must be below limits.{hi} = {getattr(self, hi)!r}"
                )

    def input_bounds(self) -> dict[str, tuple[float, float]]:
        """Bounds of the control and engine inputs by input name (rad, RPM, "Hg)."""
        return {
            "de": (-self.de_max, self.de_max),
            "da": (-self.da_max, self.da_max),
            "dr": (-self.dr_max, self.dr_max),
            "df": (self.df_min, self.df_max),
            "n": (self.n_min, self.n_max),
            "pz": (self.pz_min, self.pz_max),
        }


@dataclasses.dataclass(frozen=True)
class Aircraft:
    """Frozen, validated aircraft data in SI units.

    Attributes
    ----------
    name : str
        Free-text name of the aircraft.
    cbar, b, S : float
        Mean aerodynamic chord [m], span [m], wing area [m²].
    m : float
        Mass [kg].
    Ix, Iy, Iz, Jxy, Jxz, Jyz : float
        Moments and products of inertia [kg·m²]; the tensor is
        [[Ix, −Jxy, −Jxz], [−Jxy, Iy, −Jyz], [−Jxz, −Jyz, Iz]].
    aero : Mapping[str, float]
        Aerodynamic coefficients by name (`AERO_COEFFICIENTS`), dimensionless.
    prop : Mapping[str, float]
        Engine coefficients by name (`PROP_COEFFICIENTS`), dimensionless.
    power : Mapping[str, float]
        Engine power constants by name (`POWER_CONSTANTS`).
    V_min, V_max : float
        True airspeed range in which the data are valid [m/s].
    limits : Limits
        Control and engine limits.
    """

    name: str
    cbar: float
    b: float
    S: float
    m: float
    Ix: float
    Iy: float
    Iz: float
    Jxy: float
    Jxz: float
    Jyz: float
    aero: Mapping[str, float]
    prop: Mapping[str, float]
    power: Mapping[str, float]
    V_min: float
    V_max: float
    limits: Limits

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for section, names in (("geometry", ("cbar", "b", "S")), ("mass", ("m", "Ix", "Iy", "Iz"))):
            for key in names:
                value = _number(section, key, getattr(self, key))
                if value <= 0.0:
                    raise AircraftDataError(f"{section}.{key} = {value!r} must be > 0")
                set_(self, key, value)
        for key in ("Jxy", "Jxz", "Jyz"):
            set_(self, key, _number("mass", key, getattr(self, key)))
        set_(self, "aero", _coefficients("aerodynamics", self.aero, AERO_COEFFICIENTS))
        set_(self, "prop", _coefficients("propulsion", self.prop, PROP_COEFFICIENTS))
        set_(self, "power", _coefficients("propulsion.power", self.power, POWER_CONSTANTS))
        v_min = _number("envelope", "V_min", self.V_min)
        v_max = _number("envelope", "V_max", self.V_max)
        if not 0.0 < v_min < v_max:
            raise AircraftDataError(f"envelope: need 0 < V_min < V_max, got V_min = {v_min!r}, V_max = {v_max!r}")
        if not isinstance(self.limits, Limits):
            raise AircraftDataError(f"limits = {self.limits!r} is not a Limits instance")
        self._check_inertia()

    def _check_inertia(self) -> None:
        """Refuse a tensor that is not positive definite or violates the triangle inequality."""
        fields = f"(Ix, Iy, Iz, Jxy, Jxz, Jyz) = {(self.Ix, self.Iy, self.Iz, self.Jxy, self.Jxz, self.Jyz)}"
        principal = np.linalg.eigvalsh(self.inertia_tensor)
        if principal[0] <= 0.0:
            raise AircraftDataError(f"mass: inertia tensor {fields} is not positive definite")
        if principal[0] + principal[1] < principal[2] * (1.0 - 1e-12):
            raise AircraftDataError(
                f"mass: inertia tensor {fields} is non-physical: principal moments {principal.tolist()} "
                "violate the triangle inequality I1 + I2 >= I3"
            )

    @property
    def inertia_tensor(self) -> np.ndarray:
        """Inertia tensor about the body axes [kg·m²], 3×3."""
        return np.array(
            [
                [self.Ix, -self.Jxy, -self.Jxz],
                [-self.Jxy, self.Iy, -self.Jyz],
                [-self.Jxz, -self.Jyz, self.Iz],
            ]
        )

    @property
    def inertia_parameters(self) -> np.ndarray:
        """NASA TP 2768 inertia parameters (FDC's GM2), 3×9, derived from the inertias.

        Rows give ṗ, q̇, ṙ; columns multiply [L, M, N, p², pq, pr, q², qr, r²]
        (moments in N·m, rates in rad/s).
        """
        Ix, Iy, Iz, Jxy, Jxz, Jyz = self.Ix, self.Iy, self.Iz, self.Jxy, self.Jxz, self.Jyz
        det = Ix * Iy * Iz - 2 * Jxy * Jxz * Jyz - Ix * Jyz**2 - Iy * Jxz**2 - Iz * Jxy**2
        I1 = Iy * Iz - Jyz**2
        I2 = Jxy * Iz + Jyz * Jxz
        I3 = Jxy * Jyz + Iy * Jxz
        I4 = Ix * Iz - Jxz**2
        I5 = Ix * Jyz + Jxy * Jxz
        I6 = Ix * Iy - Jxy**2

        def row(a: float, b: float, c: float) -> list[float]:
            return [
                a,
                b,
                c,
                -(Jxz * b - Jxy * c),
                Jxz * a - Jyz * b - (Iy - Ix) * c,
                -(Jxy * a + (Ix - Iz) * b - Jyz * c),
                Jyz * a - Jxy * c,
                -((Iz - Iy) * a - Jxy * b + Jxz * c),
                -(Jyz * a - Jxz * b),
            ]

        return np.array([row(I1, I2, I3), row(I2, I4, I5), row(I3, I5, I6)]) / det

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form of every field (limits in SI units)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for key in ("aero", "prop", "power"):
            out[key] = dict(out[key])
        out["limits"] = dataclasses.asdict(self.limits)
        return out

    @property
    def fingerprint(self) -> str:
        """SHA-256 of the numerical data (not the name), to tie saved results to their aircraft."""
        data = self.to_dict()
        del data["name"]
        return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()

    @classmethod
    def from_toml(cls, path: str | Path) -> Aircraft:
        """Load and validate an aircraft data file (layout of ``data/beaver.toml``)."""
        text = Path(path).read_text(encoding="utf-8")
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise AircraftDataError(f"{path}: not valid TOML: {exc}") from exc
        return cls._from_mapping(data, str(path))

    @classmethod
    def beaver(cls) -> Aircraft:
        """The bundled DHC-2 Beaver data (Tjee & Mulder 1988 via FDC 1.3)."""
        text = resources.files("beaver_cas").joinpath("data/beaver.toml").read_text(encoding="utf-8")
        return cls._from_mapping(tomllib.loads(text), "beaver.toml")

    @classmethod
    def _from_mapping(cls, data: Mapping[str, Any], origin: str) -> Aircraft:
        def section(name: str) -> Mapping[str, Any]:
            node: Any = data
            for part in name.split("."):
                if not isinstance(node, Mapping) or part not in node:
                    raise AircraftDataError(f"{origin}: missing section [{name}]")
                node = node[part]
            if not isinstance(node, Mapping):
                raise AircraftDataError(f"{origin}: [{name}] is not a table")
            return node

        def value(sec: str, key: str) -> float:
            table = section(sec)
            if key not in table:
                raise AircraftDataError(f"{origin}: missing field {sec}.{key}")
            return _number(sec, key, table[key])

        prop = {k: v for k, v in section("propulsion").items() if k != "power"}
        lim = section("limits")
        deg = math.radians
        limits = Limits(
            de_max=deg(value("limits", "de_max_deg")),
            da_max=deg(value("limits", "da_max_deg")),
            dr_max=deg(value("limits", "dr_max_deg")),
            df_min=deg(value("limits", "df_min_deg")),
            df_max=deg(value("limits", "df_max_deg")),
            n_min=value("limits", "n_min"),
            n_max=value("limits", "n_max"),
            pz_min=value("limits", "pz_min"),
            pz_max=value("limits", "pz_max"),
        )
        known_limits = {"de_max_deg", "da_max_deg", "dr_max_deg", "df_min_deg", "df_max_deg"} | {
            "n_min", "n_max", "pz_min", "pz_max"
        }  # fmt: skip
        unknown = sorted(set(lim) - known_limits)
        if unknown:
            raise AircraftDataError(f"{origin}: unknown field(s) in [limits]: {', '.join(unknown)}")
        return cls(
            name=str(data.get("name", origin)),
            **{k: value("geometry", k) for k in ("cbar", "b", "S")},
            **{k: value("mass", k) for k in ("m", "Ix", "Iy", "Iz", "Jxy", "Jxz", "Jyz")},
            aero=section("aerodynamics"),
            prop=prop,
            power=section("propulsion.power"),
            V_min=value("envelope", "V_min"),
            V_max=value("envelope", "V_max"),
            limits=limits,
        )
