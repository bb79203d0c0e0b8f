"""Aircraft data (FDC's MODBUILD): geometry, mass, inertia, aerodynamic and engine coefficients.

The bundled DHC-2 Beaver data live in ``beaver_cas/data/beaver.toml``; `Aircraft.beaver()` loads
them and `Aircraft.from_toml` loads any file of the same layout (`SCHEMA_VERSION`).  Every field is
validated when an `Aircraft` or `Limits` is built (also by `dataclasses.replace`), against the one
table of physical ranges `VALID_RANGES`, so a model is never assembled from bad data.

The ranges are generous enough for any light aircraft variant, from a 10 kg model to a 100 t
transport: geometry cbar 0.05–20 m, b 0.2–100 m, S 0.01–1000 m²; mass 10–100 000 kg; moments of
inertia 0.01–1e8 kg·m², products of inertia within ±1e8 kg·m²; airspeed envelope 1–300 m/s;
control limits 0.1–90° (|de|, |da|, |dr|), flaps −90…90°, engine speed 10–30 000 RPM, manifold
pressure 1–100 "Hg; validity range of α within ±90° and of |β| 0.1–90°; aerodynamic and engine
coefficients within ±1e4 (the Beaver's largest is |C2| = 191); engine power constants as listed in
`VALID_RANGES` (e.g. ρ_ref 0.01–2 kg/m³, and P_pn > 0 so that power rises with manifold pressure and
engine speed).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import numbers
import tomllib
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from ._files import decode_text, parse_toml, read_regular_file
from .errors import AircraftDataError

SCHEMA_VERSION = 1
"""Version of the aircraft data file layout read by `Aircraft.from_toml` (the file's ``schema_version``)."""
MAX_FILE_BYTES = 1 << 20
"""Largest aircraft data file read by `Aircraft.from_toml` [bytes] (1 MiB; the Beaver's takes about 4 KiB)."""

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

VALIDITY_FIELDS: tuple[str, ...] = ("alpha_min", "alpha_max", "beta_max")
"""`Aircraft` fields of the α and β range the aerodynamic model is valid in (section ``[validity]``, in degrees)."""

DEFAULT_VALIDITY: Mapping[str, float] = MappingProxyType({
    "alpha_min": math.radians(-5.0), "alpha_max": math.radians(20.0), "beta_max": math.radians(15.0),
})  # fmt: skip
"""Validity range of a data file without ``[validity]`` [rad]: α −5…+20°, |β| ≤ 15°.

Neither LR-556 nor FDC states an α or β range for the Tjee & Mulder polynomials (only
35–55 m/s TAS, attached flow); these bounds are beaver_cas's own choice of the attached-flow,
small-sideslip region of the flight tests, where the polynomials are fitted.
"""

COEFFICIENT_MAX = 1e4
"""Largest magnitude accepted for an aerodynamic or engine coefficient."""

_SCALAR_SECTIONS: Mapping[str, tuple[str, ...]] = MappingProxyType({
    "geometry": ("cbar", "b", "S"),
    "mass": ("m", "Ix", "Iy", "Iz", "Jxy", "Jxz", "Jyz"),
    "envelope": ("V_min", "V_max"),
})  # fmt: skip
"""The scalar `Aircraft` fields by the file section that holds them."""

VALID_RANGES: Mapping[str, tuple[float, float, str]] = MappingProxyType({
    "geometry.cbar": (0.05, 20.0, "m"),
    "geometry.b": (0.2, 100.0, "m"),
    "geometry.S": (0.01, 1000.0, "m^2"),
    "mass.m": (10.0, 100_000.0, "kg"),
    **{f"mass.{k}": (0.01, 1e8, "kg m^2") for k in ("Ix", "Iy", "Iz")},
    **{f"mass.{k}": (-1e8, 1e8, "kg m^2") for k in ("Jxy", "Jxz", "Jyz")},
    **{f"aerodynamics.{k}": (-COEFFICIENT_MAX, COEFFICIENT_MAX, "") for k in AERO_COEFFICIENTS},
    **{f"propulsion.{k}": (-COEFFICIENT_MAX, COEFFICIENT_MAX, "") for k in PROP_COEFFICIENTS},
    "propulsion.power.kW_per_hp": (0.7, 1.0, "kW/hp"),
    "propulsion.power.P0": (-1e5, 1e5, "hp"),
    "propulsion.power.Ppn": (1e-7, 10.0, 'hp/("Hg RPM)'),
    "propulsion.power.pz0": (-100.0, 100.0, '"Hg'),
    "propulsion.power.n0": (-30_000.0, 30_000.0, "RPM"),
    "propulsion.power.Pr0": (-1e5, 1e5, "hp"),
    "propulsion.power.Prn": (-100.0, 100.0, "hp/RPM"),
    "propulsion.power.rho_ref": (0.01, 2.0, "kg/m^3"),
    "envelope.V_min": (1.0, 300.0, "m/s"),
    "envelope.V_max": (1.0, 300.0, "m/s"),
    "validity.alpha_min": (-math.pi / 2, math.pi / 2, "rad"),
    "validity.alpha_max": (-math.pi / 2, math.pi / 2, "rad"),
    "validity.beta_max": (math.radians(0.1), math.pi / 2, "rad"),
    **{f"limits.{k}": (math.radians(0.1), math.pi / 2, "rad") for k in ("de_max", "da_max", "dr_max")},
    **{f"limits.{k}": (-math.pi / 2, math.pi / 2, "rad") for k in ("df_min", "df_max")},
    **{f"limits.{k}": (10.0, 30_000.0, "RPM") for k in ("n_min", "n_max")},
    **{f"limits.{k}": (1.0, 100.0, '"Hg') for k in ("pz_min", "pz_max")},
})  # fmt: skip
"""Valid closed range (lo, hi, unit) of every number, by ``section.key`` (angles in rad; kW_per_hp is
0.7355 for metric and 0.7457 for mechanical horsepower, 1 if the power constants are in kW)."""


def _checked(key: str, value: Any) -> float:
    """``value`` as a float within ``VALID_RANGES[key]``, or an `AircraftDataError` naming key, value and range.

    A key ending in ``_deg`` (a file's angle) is checked in degrees against the range of the radian key.
    """
    if key.endswith("_deg"):
        lo, hi, _ = VALID_RANGES[key.removesuffix("_deg")]
        lo, hi, unit = math.degrees(lo), math.degrees(hi), "deg"
    else:
        lo, hi, unit = VALID_RANGES[key]
    valid = f"the valid range [{lo:g}, {hi:g}]{' ' + unit if unit else ''}"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise AircraftDataError(f"{key} = {value!r} is not a number; expected one in {valid}")
    try:
        number = float(value)
    except OverflowError:  # an int beyond the float range
        number = math.inf
    if not math.isfinite(number):
        raise AircraftDataError(f"{key} = {value!r} is not finite; expected a number in {valid}")
    if not lo <= number <= hi:
        raise AircraftDataError(f"{key} = {value!r} is outside {valid}")
    return number


def _check_keys(where: str, table: Mapping[Any, Any], required: Sequence[str], optional: Sequence[str] = ()) -> None:
    """Refuse unknown and missing keys of ``table``, naming them, ``where`` and the valid keys."""
    valid = (*required, *optional)
    unknown = [str(k) for k in table if k not in valid]
    missing = [k for k in required if k not in table]
    problems = []
    if unknown:
        problems.append(f"unknown key(s) {', '.join(unknown)}")
    if missing:
        problems.append(f"missing key(s) {', '.join(missing)}")
    if problems:
        raise AircraftDataError(f"{where}: {'; '.join(problems)}; valid keys: {', '.join(valid)}")


def _coefficients(section: str, table: Any, names: tuple[str, ...]) -> Mapping[str, float]:
    """Validate a coefficient table: a mapping with exactly ``names``, each a number in its valid range."""
    if not isinstance(table, Mapping):
        raise AircraftDataError(f"{section} = {table!r} is not a mapping of {', '.join(names)}")
    _check_keys(section, table, names)
    return MappingProxyType({k: _checked(f"{section}.{k}", table[k]) for k in names})


def _limit_file_key(name: str) -> str:
    """Key of `Limits` field ``name`` in a data file: angles are given in degrees there (``de_max_deg``)."""
    return f"{name}_deg" if VALID_RANGES[f"limits.{name}"][2] == "rad" else name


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

    Every field must lie in its `VALID_RANGES` entry (``limits.<field>``) and each minimum below its maximum.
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
            object.__setattr__(self, f.name, _checked(f"limits.{f.name}", getattr(self, f.name)))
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
    alpha_min, alpha_max, beta_max : float
        Range of α and largest |β| in which the aerodynamic data are valid [rad] (`DEFAULT_VALIDITY`
        unless given; trajectory optimisation keeps to them).

    Every number must lie in its `VALID_RANGES` entry, V_min below V_max, alpha_min below alpha_max,
    and the inertia tensor must
    be positive definite with principal moments that satisfy the triangle inequality.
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
    alpha_min: float = DEFAULT_VALIDITY["alpha_min"]
    alpha_max: float = DEFAULT_VALIDITY["alpha_max"]
    beta_max: float = DEFAULT_VALIDITY["beta_max"]

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.name, str):
            raise AircraftDataError(f"name = {self.name!r} is not a string")
        for section, keys in _SCALAR_SECTIONS.items():
            for key in keys:
                set_(self, key, _checked(f"{section}.{key}", getattr(self, key)))
        set_(self, "aero", _coefficients("aerodynamics", self.aero, AERO_COEFFICIENTS))
        set_(self, "prop", _coefficients("propulsion", self.prop, PROP_COEFFICIENTS))
        set_(self, "power", _coefficients("propulsion.power", self.power, POWER_CONSTANTS))
        if self.V_min >= self.V_max:
            raise AircraftDataError(f"envelope.V_min = {self.V_min!r} must be below envelope.V_max = {self.V_max!r}")
        for key in VALIDITY_FIELDS:
            set_(self, key, _checked(f"validity.{key}", getattr(self, key)))
        if self.alpha_min >= self.alpha_max:
            raise AircraftDataError(
                f"validity.alpha_min = {self.alpha_min!r} rad must be below validity.alpha_max = {self.alpha_max!r} rad"
            )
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
    def alpha_range(self) -> tuple[float, float]:
        """(alpha_min, alpha_max): the angles of attack the aerodynamic data are valid for [rad]."""
        return (self.alpha_min, self.alpha_max)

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
        """Plain-data form of every field (limits in SI units); `Aircraft.from_dict` is its inverse."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for key in ("aero", "prop", "power"):
            out[key] = dict(out[key])
        out["limits"] = dataclasses.asdict(self.limits)
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Aircraft:
        """The `Aircraft` of a `to_dict` form (limits as a mapping of `Limits` fields), validated.

        Raises `AircraftDataError` for a value outside `VALID_RANGES`, `TypeError` for missing or unknown fields.
        """
        fields = dict(data)
        if isinstance(fields.get("limits"), Mapping):
            fields["limits"] = Limits(**fields["limits"])
        return cls(**fields)

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle and copy as the `to_dict` form (pickle refuses the read-only mappings of the coefficients)."""
        return (type(self).from_dict, (self.to_dict(),))

    @functools.cached_property
    def fingerprint(self) -> str:
        """SHA-256 of the numerical data, to tie saved results to their aircraft.

        Not of the name, nor of the validity range (``alpha_min``, ``alpha_max``, ``beta_max``): these
        change neither the model's equations nor its trims, so files saved before the data gained
        them stay valid. Computed on first use and kept: the instance is frozen
        (`dataclasses.replace` builds a new one).
        """
        data = self.to_dict()
        for key in ("name", *VALIDITY_FIELDS):
            del data[key]
        return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()

    @classmethod
    def from_toml(cls, path: str | Path) -> Aircraft:
        """Load and validate an aircraft data file (layout of ``data/beaver.toml``, `SCHEMA_VERSION`).

        Only a regular file of at most `MAX_FILE_BYTES` is read (a FIFO or a device such as
        ``/dev/zero`` is refused before it is opened).

        Raises `AircraftDataError` naming the file for a file that cannot be read, is not a regular
        file, is too large, is not UTF-8 text, is not valid TOML (or is nested too deeply to parse),
        or holds data that are missing, unknown or outside `VALID_RANGES`; `ParameterTypeError` if
        ``path`` is not a str or path.
        """
        raw = read_regular_file(path, "the aircraft data file", MAX_FILE_BYTES, AircraftDataError)
        data = parse_toml(decode_text(raw, path, AircraftDataError), path, AircraftDataError)
        return cls._from_mapping(data, str(path))

    @classmethod
    def beaver(cls) -> Aircraft:
        """The bundled DHC-2 Beaver data (Tjee & Mulder 1988 via FDC 1.3)."""
        text = resources.files("beaver_cas").joinpath("data/beaver.toml").read_text(encoding="utf-8")
        return cls._from_mapping(tomllib.loads(text), "beaver.toml")

    @classmethod
    def _from_mapping(cls, data: Mapping[str, Any], origin: str) -> Aircraft:
        """Build an `Aircraft` from a parsed data file; every error is prefixed with ``origin``."""
        try:
            return cls._parse(data, origin)
        except AircraftDataError as exc:
            raise AircraftDataError(f"{origin}: {exc}") from exc

    @classmethod
    def _parse(cls, data: Mapping[str, Any], origin: str) -> Aircraft:
        """Check the layout of a parsed data file (version, sections, keys) and build the `Aircraft`.

        The aircraft's name defaults to ``origin``.
        """
        version = data.get("schema_version")
        if version is not None and (type(version) is not int or version != SCHEMA_VERSION):
            raise AircraftDataError(
                f"schema_version = {version!r} is not supported; the supported version is {SCHEMA_VERSION}"
            )
        sections = (*_SCALAR_SECTIONS, "aerodynamics", "propulsion", "limits")
        valid = ("schema_version", "name", *sections, "validity")
        unknown = [str(k) for k in data if k not in valid]
        if unknown:
            raise AircraftDataError(f"unknown top-level key(s) {', '.join(unknown)}; valid keys: {', '.join(valid)}")
        missing = [f"section [{name}]" for name in sections if name not in data]
        if version is None:
            missing.append(f"schema_version (the supported version is {SCHEMA_VERSION})")
        if missing:
            raise AircraftDataError(f"missing {', '.join(missing)}")
        name = data.get("name", origin)
        if not isinstance(name, str):
            raise AircraftDataError(f"name = {name!r} is not a string")

        def table(path: str, required: Sequence[str], optional: Sequence[str] = ()) -> Mapping[str, Any]:
            node: Any = data
            for part in path.split("."):
                if part not in node:
                    raise AircraftDataError(f"missing section [{path}]")
                node = node[part]
                if not isinstance(node, Mapping):
                    raise AircraftDataError(f"[{path}] is not a table")
            _check_keys(f"[{path}]", node, required, optional)
            return node

        scalars = {key: value for sec, keys in _SCALAR_SECTIONS.items() for key, value in table(sec, keys).items()}
        prop = {k: v for k, v in table("propulsion", PROP_COEFFICIENTS, ("power",)).items() if k != "power"}
        file_keys = {f.name: _limit_file_key(f.name) for f in dataclasses.fields(Limits)}
        lim = table("limits", tuple(file_keys.values()))
        limits = Limits(**{
            field: math.radians(_checked(f"limits.{key}", lim[key])) if key.endswith("_deg") else lim[key]
            for field, key in file_keys.items()
        })  # fmt: skip
        validity = {}
        if "validity" in data:
            table_ = table("validity", tuple(f"{k}_deg" for k in VALIDITY_FIELDS))
            validity = {k: math.radians(_checked(f"validity.{k}_deg", table_[f"{k}_deg"])) for k in VALIDITY_FIELDS}
        return cls(
            name=name,
            **scalars,
            **validity,
            aero=table("aerodynamics", AERO_COEFFICIENTS),
            prop=prop,
            power=table("propulsion.power", POWER_CONSTANTS),
            limits=limits,
        )

