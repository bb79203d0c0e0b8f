"""Flight conditions: common keyword-only fields, declarations, and a new condition added as one class."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pytest

import beaver_cas as bc
from beaver_cas.conditions import CONDITION_TYPES, Condition, Motion, TrimVariables, steady_motion

DEG = math.pi / 180.0
KINDS = (bc.WingsLevel, bc.SteadyTurn, bc.PullUp, bc.SteadyRoll, bc.SteadySideslip)


@dataclasses.dataclass(frozen=True, kw_only=True)
class BankedStraight(Condition):
    """Straight flight at a given roll angle ``phi`` [rad], the sideslip solved for (a test-only kind)."""

    kind: ClassVar[str] = "banked straight"
    trim_parameters: ClassVar[tuple[str, ...]] = ("phi",)

    phi: float = dataclasses.field(default=0.0, metadata={"unit": "rad", "valid": (-math.pi / 2, math.pi / 2, True)})

    def own_values(self) -> tuple[float, ...]:
        return (self.phi,)

    def motion(self, v: TrimVariables) -> Motion:
        return steady_motion(v, v.lateral, v.own["phi"])


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.__name__)
def test_only_V_and_H_are_positional(kind: type[Condition]) -> None:
    extra: dict[str, Any] = {"turn_rate": 0.05} if kind is bc.SteadyTurn else {}
    cond = kind(45.0, 1000.0, **extra)
    common = (cond.V, cond.H, cond.gamma, cond.pz, cond.df, cond.n, cond.psi)
    assert common == (45.0, 1000.0, None, None, 0.0, 1800.0, 0.0)
    with pytest.raises(TypeError, match="positional"):
        kind(45.0, 1000.0, 0.05)  # type: ignore[misc]
    assert [f.name for f in dataclasses.fields(kind)][:7] == ["V", "H", "gamma", "pz", "df", "n", "psi"]


def test_the_base_is_not_a_condition_itself() -> None:
    with pytest.raises(TypeError, match="use WingsLevel, SteadyTurn"):
        Condition(45.0, 1000.0)


def test_every_kind_registers_itself_for_saved_files() -> None:
    assert {k.__name__ for k in KINDS} <= set(CONDITION_TYPES)
    assert CONDITION_TYPES["BankedStraight"] is BankedStraight


def test_conditions_declare_their_unknowns_and_parameters() -> None:
    assert bc.WingsLevel(45.0, 0.0).unknowns() == ("alpha", "beta", "de", "da", "dr", "pz")
    assert bc.WingsLevel(45.0, 0.0, pz=20.0).unknowns() == ("alpha", "beta", "de", "da", "dr", "gamma")
    assert bc.SteadySideslip(45.0, 0.0, beta=0.1).unknowns()[1] == "phi"
    turn = bc.SteadyTurn(45.0, 100.0, radius=-500.0, gamma=0.02, psi=1.0)
    assert turn.parameter_values() == (45.0, 100.0, 1.0, 0.0, 1800.0, 0.02, 0.0, -1.0 / 500.0, 0.0)
    assert turn.turn_rate_at(0.02) == pytest.approx(45.0 * math.cos(0.02) / -500.0, rel=1e-15)
    assert bc.WingsLevel(45.0, 0.0).turn_rate_at(0.1) == 0.0
    # what shapes the equations: kind, power setting, and the kind's options
    assert bc.SteadyTurn(40.0, 0.0, turn_rate=0.1).trim_key() == bc.SteadyTurn(50.0, 9.0, radius=300.0).trim_key()
    turn = bc.SteadyTurn(40.0, 0.0, turn_rate=0.1)
    assert turn.trim_key() != bc.SteadyTurn(40.0, 0.0, turn_rate=0.1, pz=20.0).trim_key()
    assert (
        bc.SteadyTurn(40.0, 0.0, turn_rate=0.1).trim_key()
        != bc.SteadyTurn(40.0, 0.0, turn_rate=0.1, coordinated=False, phi=0.1).trim_key()
    )
    assert bc.SteadyRoll(45.0, 0.0, axis="body").trim_key() != bc.SteadyRoll(45.0, 0.0).trim_key()
    assert [f.name for f in bc.SteadyTurn.own_fields()] == ["turn_rate", "radius", "coordinated", "phi"]
    assert bc.PullUp.own_fields()[0].metadata["unit"] == "rad/s"


def test_a_new_condition_is_one_class(tmp_path: Path, model: bc.BeaverModel) -> None:
    cond = BankedStraight(45.0, 1000.0, phi=5 * DEG, gamma=1 * DEG)
    point = bc.trim(cond)
    y = model.evaluate(point.x, point.u)
    assert point.residual <= 1e-10 and point.x[8] == 5 * DEG
    assert np.all(point.x[3:6] == 0.0) and tuple(y["xdot"][6:9]) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    assert y["gamma"] == pytest.approx(1 * DEG, abs=1e-12)
    assert abs(point.x[2]) > 1e-3  # a banked straight flight needs sideslip
    np.testing.assert_allclose(bc.trim(cond, method="ipopt").x, point.x, rtol=0.0, atol=1e-12)
    path = tmp_path / "banked.json"
    point.save(path)
    assert bc.TrimPoint.load(path).condition == cond
    table = bc.trim_sweep([cond, dataclasses.replace(cond, phi=-5 * DEG)], progress=False)
    assert table["success"].all() and table.loc[1, "phi"] == -5 * DEG
    assert (table["residual"] <= 1e-10).all() and table.loc[0, "beta"] == pytest.approx(point.x[2], abs=1e-12)
    with pytest.raises(ValueError, match=r"BankedStraight\.phi = 2\.0 is outside the valid range"):
        BankedStraight(45.0, 1000.0, phi=2.0)


def test_str_and_dict_name_the_kind_and_the_fields() -> None:
    turn = bc.SteadyTurn(45.0, 1828.8, turn_rate=3 * DEG)
    assert str(turn).startswith("SteadyTurn(V=45, H=1828.8, df=0")
    data = turn.to_dict()
    assert data["kind"] == "SteadyTurn" and data["turn_rate"] == 3 * DEG and data["radius"] is None
    fields = dict(data)
    assert CONDITION_TYPES[fields.pop("kind")](**fields) == turn


def test_a_choice_field_refuses_other_values() -> None:
    with pytest.raises(ValueError, match=r"SteadyRoll\.axis = 'wing' must be one of 'stability', 'body'"):
        bc.SteadyRoll(45.0, 0.0, axis="wing")  # type: ignore[arg-type]


def test_from_options_builds_each_kind_from_the_given_fields() -> None:
    common = {"V": 45.0, "H": 100.0, "pz": 20.0}
    assert bc.PullUp.from_options(common, {"pitch_rate": 0.1}) == bc.PullUp(45.0, 100.0, pz=20.0, pitch_rate=0.1)
    assert bc.SteadyTurn.from_options(common, {"radius": 500.0}).coordinated is True
    uncoordinated = bc.SteadyTurn.from_options(common, {"turn_rate": 0.1, "phi": 0.2})
    assert uncoordinated == bc.SteadyTurn(45.0, 100.0, pz=20.0, turn_rate=0.1, coordinated=False, phi=0.2)


def test_the_fields_declare_their_command_line_options() -> None:
    options = {
        f.name: f.metadata.get("option") for kind in KINDS for f in (*dataclasses.fields(Condition), *kind.own_fields())
    }
    assert options == {
        "V": "V",
        "H": "H",
        "gamma": "gamma-deg",
        "pz": "pz",
        "df": "flaps-deg",
        "n": "n",
        "psi": "psi-deg",
        "turn_rate": "turn-rate-deg",
        "radius": "radius",
        "coordinated": None,
        "phi": "phi-deg",
        "pitch_rate": "pull-up-rate-deg",
        "roll_rate": "roll-rate-deg",
        "axis": "roll-axis",
        "beta": "sideslip-deg",
    }
    fields = {f.name: f for f in (*bc.SteadyTurn.own_fields(), *bc.SteadyRoll.own_fields())}
    assert fields["phi"].metadata["needs"] == ("turn_rate", "radius")
    assert fields["axis"].metadata["needs"] == ("roll_rate",)
    assert fields["axis"].metadata["choices"] == ("stability", "body")


# -- absurd values are refused by range when a condition is built (issue 17, audit wingslevel-V-1e308) -----------
@pytest.mark.parametrize(
    ("make", "parameter", "message"),
    [
        (lambda: bc.WingsLevel(V=1e308, H=1000.0), "WingsLevel.V", r"^WingsLevel\.V = 1e\+308 .* \[1, 200\] m/s$"),
        (lambda: bc.WingsLevel(200.001, 0.0), "WingsLevel.V", r"\[1, 200\] m/s"),
        (lambda: bc.WingsLevel(0.5, 0.0), "WingsLevel.V", r"\[1, 200\] m/s"),
        (lambda: bc.WingsLevel(45.0, 11000.5), "WingsLevel.H", r"\[0, 11000\] m"),
        (lambda: bc.WingsLevel(45.0, 0.0, gamma=1.0), "WingsLevel.gamma", r"= 1\.0 .* \[-0\.523599, 0\.523599\] rad"),
        (lambda: bc.PullUp(45.0, 0.0, gamma=-0.6), "PullUp.gamma", r"\[-0\.523599, 0\.523599\] rad"),
        (lambda: bc.WingsLevel(45.0, 0.0, df=10.0), "WingsLevel.df", r"df = 10\.0 .* \[-1\.5708, 1\.5708\] rad"),
        (lambda: bc.WingsLevel(45.0, 0.0, pz=1e9), "WingsLevel.pz", r'\(0, 60\] "Hg'),
        (lambda: bc.WingsLevel(45.0, 0.0, n=1e6), "WingsLevel.n", r"\(0, 5000\] RPM"),
        (lambda: bc.WingsLevel(45.0, 0.0, psi=1e7), "WingsLevel.psi", r"\[-1e\+06, 1e\+06\] rad"),
        (lambda: bc.SteadyTurn(45.0, 0.0, turn_rate=100.0), "SteadyTurn.turn_rate", r"\[-10, 10\] rad/s"),
        (lambda: bc.SteadyTurn(45.0, 0.0, radius=1e8), "SteadyTurn.radius", r"\[-1e\+07, 1e\+07\] m"),
        (
            lambda: bc.SteadyTurn(45.0, 0.0, radius=1e-3),
            "SteadyTurn.radius",
            r"radius = 0\.001 m is too small: at V = 45\.0 m/s it turns at 45000 rad/s.*\|radius\| must be >= 4\.5 m",
        ),
        (lambda: bc.PullUp(45.0, 0.0, pitch_rate=20.0), "PullUp.pitch_rate", r"\[-10, 10\] rad/s"),
        (lambda: bc.SteadyRoll(45.0, 0.0, roll_rate=-20.0), "SteadyRoll.roll_rate", r"\[-10, 10\] rad/s"),
        (lambda: bc.SteadySideslip(45.0, 0.0, beta=1.6), "SteadySideslip.beta", r"\(-1\.5708, 1\.5708\) rad"),
        (lambda: bc.WingsLevel(45.0, 0.0, gamma=0.0, pz=20.0), "WingsLevel.pz", "not both"),
        (lambda: bc.SteadyTurn(45.0, 0.0), "SteadyTurn.turn_rate", "exactly one"),
        (lambda: bc.SteadyTurn(45.0, 0.0, turn_rate=0.1, coordinated=False), "SteadyTurn.phi", "phi is required"),
        (lambda: bc.SteadyRoll(45.0, 0.0, axis=["body"]), "SteadyRoll.axis", "must be one of"),  # type: ignore[arg-type]
    ],
)
def test_absurd_values_are_refused_at_construction_naming_the_field(make, parameter: str, message: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(bc.errors.ParameterError, match=message) as info:
        make()
    assert info.value.parameter == parameter


def test_the_ranges_are_the_models_domain() -> None:
    """The common fields and the body rates take `model.DOMAIN`'s ranges (γ: the trim's ±30°), ends as there."""
    from beaver_cas._checks import Interval
    from beaver_cas.conditions import GAMMA_MAX, field_range
    from beaver_cas.model import DOMAIN

    fields = {f.name: f for kind in KINDS for f in dataclasses.fields(kind)}
    signals = {
        "V": "V",
        "H": "H",
        "pz": "pz",
        "df": "df",
        "n": "n",
        "psi": "psi",
        "turn_rate": "r",
        "pitch_rate": "q",
        "roll_rate": "p",
        "beta": "beta",
    }
    for name, signal in signals.items():
        assert field_range(fields[name]) == DOMAIN[signal], name
    assert math.radians(30.0) == GAMMA_MAX
    # the ends, by hand: 1 and 200 m/s are valid airspeeds, 60 "Hg and 5000 RPM too, 0 of either is not
    assert bc.WingsLevel(1.0, 0.0, pz=60.0, n=5000.0).V == 1.0 and bc.WingsLevel(200.0, 11000.0).V == 200.0
    assert bc.WingsLevel(45.0, 0.0, gamma=math.radians(30.0)).gamma == math.radians(30.0)
    assert bc.SteadyTurn(45.0, 0.0, radius=4.5).radius == 4.5  # 45 m/s on 4.5 m: 10 rad/s, the domain's end
    for bad in ({"pz": 0.0}, {"n": 0.0}, {"gamma": math.radians(30.001)}):
        with pytest.raises(bc.errors.ParameterError):
            bc.WingsLevel(45.0, 0.0, **bad)
    # a declared (lo, hi, open) tuple is a range too (a condition of one's own, as BankedStraight above)
    phi = dataclasses.fields(BankedStraight)[-1]
    assert field_range(phi) == Interval(-math.pi / 2, math.pi / 2, "rad", open_lo=True, open_hi=True)


def test_the_audits_absurd_condition_never_reaches_the_trim() -> None:
    # audit: trim(WingsLevel(V=1e308, H=1000)) failed inside IPOPT with NaN residuals
    with pytest.raises(bc.errors.ParameterError, match=r"WingsLevel\.V = 1e\+308 is outside the valid range"):
        bc.trim(bc.WingsLevel(**{"V": 1e308, "H": 1000.0}))
