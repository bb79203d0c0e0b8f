"""Trim: every condition kind to 1e-10, kinematics, FDC's stored trim, failures, files, sweeps."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

import beaver_cas as bc
from beaver_cas.cli import main
from conftest import REFERENCE

DEG = math.pi / 180.0
CONDITIONS = [
    bc.WingsLevel(45.0, 609.6),
    bc.WingsLevel(40.0, 2000.0, gamma=3 * DEG),
    bc.WingsLevel(50.0, 500.0, pz=18.0, df=10 * DEG, n=2000.0),
    bc.SteadyTurn(45.0, 1828.8, turn_rate=3 * DEG),
    bc.SteadyTurn(45.0, 1828.8, turn_rate=-6 * DEG, gamma=-2 * DEG),
    bc.SteadyTurn(45.0, 1000.0, radius=800.0, pz=24.0),
    bc.SteadyTurn(45.0, 1000.0, turn_rate=4 * DEG, coordinated=False, phi=10 * DEG),
    bc.PullUp(45.0, 1000.0, pitch_rate=3 * DEG),
    bc.PullUp(45.0, 1000.0, pitch_rate=2 * DEG, gamma=2 * DEG),
    bc.SteadyRoll(45.0, 1000.0, roll_rate=10 * DEG),
    bc.SteadyRoll(45.0, 1000.0, roll_rate=-10 * DEG, axis="body", pz=22.0),
    bc.SteadySideslip(45.0, 300.0, beta=5 * DEG, gamma=-3 * DEG),
]


@pytest.fixture(scope="module", params=CONDITIONS, ids=lambda c: str(c))
def trimmed(request: pytest.FixtureRequest) -> bc.TrimPoint:
    return bc.trim(request.param)


def test_residual_of_every_kind(trimmed: bc.TrimPoint, model: bc.BeaverModel) -> None:
    xdot = np.asarray(model.f(trimmed.x, trimmed.u)).ravel()
    assert np.max(np.abs(xdot[:6])) <= 1e-10
    assert trimmed.residual <= 1e-10 and trimmed.status == "Newton_Converged" and trimmed.iterations == 0
    np.testing.assert_array_equal(trimmed.xdot, xdot)
    assert np.all(trimmed.u[6:] == 0.0) and trimmed.x[9] == trimmed.x[10] == 0.0


def test_requested_quantities_hold_at_the_trim(trimmed: bc.TrimPoint, model: bc.BeaverModel) -> None:
    c = trimmed.condition
    x, u = trimmed.x, trimmed.u
    y = model.evaluate(x, u)
    psi_dot, theta_dot, phi_dot = y["xdot"][6:9]
    V, alpha = x[0], x[1]
    assert x[0] == c.V and x[11] == c.H and x[6] == c.psi and u[3] == c.df and u[4] == c.n
    if c.pz is not None:
        assert u[5] == c.pz
    else:
        assert y["gamma"] == pytest.approx(c.gamma or 0.0, abs=1e-12)
    # Still air: Ḣ = V sin γ, and the exact ground γ equals the air-relative one.
    assert y["Hdot"] == pytest.approx(V * math.sin(y["gamma"]), abs=1e-10)
    assert y["gamma"] == pytest.approx(y["gamma_air"], abs=1e-12)
    if isinstance(c, bc.SteadyTurn):
        rate = c.turn_rate if c.turn_rate is not None else V * math.cos(y["gamma"]) / c.radius
        assert psi_dot == pytest.approx(rate, abs=1e-12) and theta_dot == pytest.approx(0.0, abs=1e-12)
        assert phi_dot == pytest.approx(0.0, abs=1e-12)
        if c.coordinated:
            assert y["ny"] == pytest.approx(0.0, abs=1e-10)  # no lateral load factor
        else:
            assert x[8] == c.phi
    elif isinstance(c, bc.PullUp):
        assert theta_dot == pytest.approx(c.pitch_rate, abs=1e-12)
        assert psi_dot == pytest.approx(0.0, abs=1e-12) and x[8] == 0.0
    elif isinstance(c, bc.SteadyRoll):
        p, r = x[3], x[5]
        if c.axis == "body":
            assert phi_dot == pytest.approx(c.roll_rate, abs=1e-12) and psi_dot == pytest.approx(0.0, abs=1e-12)
        else:  # the rate about the stability x axis
            assert p * math.cos(alpha) + r * math.sin(alpha) == pytest.approx(c.roll_rate, abs=1e-12)
            assert -p * math.sin(alpha) + r * math.cos(alpha) == pytest.approx(0.0, abs=1e-12)
    else:
        assert (psi_dot, theta_dot, phi_dot) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
        assert np.all(x[3:6] == 0.0)
        if isinstance(c, bc.SteadySideslip):
            assert x[2] == c.beta
        else:
            assert x[8] == pytest.approx(0.0, abs=1e-15)


def _fdc_conditions() -> list[bc.WingsLevel]:
    """FDC's stored wings-level trims (pz given) and the operating point of cr4520.lin (gamma = 0)."""
    out = [
        bc.WingsLevel(t["xinco"][0], t["xinco"][11], pz=t["uprop0"][1], n=t["uprop0"][0], df=t["uaero0"][3])
        for t in REFERENCE["tri"].values()
    ]
    return [*out, bc.WingsLevel(45.0, 609.6, gamma=0.0, n=1800.0)]


@pytest.mark.parametrize("condition", _fdc_conditions() + CONDITIONS, ids=str)
def test_newton_and_ipopt_reach_the_same_trim(condition: bc.Condition, model: bc.BeaverModel) -> None:
    by_newton = bc.trim(condition, method="newton")
    by_ipopt = bc.trim(condition, method="ipopt")
    assert by_newton.status == "Newton_Converged" and by_ipopt.status == "Solve_Succeeded"
    assert by_ipopt.iterations > 0
    np.testing.assert_allclose(by_newton.x, by_ipopt.x, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(by_newton.u, by_ipopt.u, rtol=0.0, atol=1e-12)
    for point in (by_newton, by_ipopt):
        assert np.max(np.abs(np.asarray(model.f(point.x, point.u)).ravel()[:6])) <= 1e-10


def test_unknown_method_is_refused() -> None:
    with pytest.raises(ValueError, match=r"method = 'scipy' must be 'auto', 'newton' or 'ipopt'"):
        bc.trim(bc.WingsLevel(45.0, 1000.0), method="scipy")  # type: ignore[arg-type]


def test_reproduces_fdc_cr4520_operating_point() -> None:
    lin = REFERENCE["lin"]["cr4520.lin"]
    point = bc.trim(bc.WingsLevel(45.0, 609.6, gamma=0.0, n=1800.0))
    # FDC's trim left |xdot| ~ 1e-6; the exact one differs from it by a few 1e-6 rad.
    np.testing.assert_allclose(point.x[:9], lin["xinco"][:9], atol=1e-5)
    np.testing.assert_allclose(point.u[:4], lin["uaero0"], atol=1e-5)
    assert point.u[5] == pytest.approx(lin["uprop0"][1], abs=2e-4)


def test_radius_and_rate_give_the_same_turn() -> None:
    by_rate = bc.trim(bc.SteadyTurn(45.0, 1000.0, turn_rate=4 * DEG, gamma=2 * DEG))
    radius = 45.0 * math.cos(2 * DEG) / (4 * DEG)
    by_radius = bc.trim(bc.SteadyTurn(45.0, 1000.0, radius=radius, gamma=2 * DEG))
    np.testing.assert_allclose(by_radius.x, by_rate.x, atol=1e-11)
    np.testing.assert_allclose(by_radius.u, by_rate.u, atol=1e-9)


def test_coordinated_turn_balances_centripetal_and_lateral_gravity() -> None:
    # No side force: the body-y centripetal acceleration (ω × V)_y equals g cosθ sinφ, i.e.
    # sin φ = G cos β (cos α cos φ + sin α tan θ) with G = ψ̇ V / g.
    point = bc.trim(bc.SteadyTurn(45.0, 1000.0, turn_rate=5 * DEG, gamma=3 * DEG))
    g = bc.default_model().evaluate(point.x, point.u)["g"]
    _, alpha, beta, *_ = point.x
    theta, phi = point.x[7], point.x[8]
    G = 5 * DEG * 45.0 / g
    rhs = G * math.cos(beta) * (math.cos(alpha) * math.cos(phi) + math.sin(alpha) * math.tan(theta))
    assert math.sin(phi) == pytest.approx(rhs, abs=1e-12)
    assert math.tan(phi) == pytest.approx(G, rel=0.03)  # the textbook tan φ = V ψ̇ / g, roughly


@pytest.mark.parametrize(
    ("condition", "active"),
    [
        (bc.WingsLevel(35.0, 1000.0, gamma=20 * DEG), "pz <= 36"),
        (bc.SteadyTurn(45.0, 1000.0, turn_rate=60 * DEG), None),
        (bc.SteadyRoll(45.0, 1000.0, roll_rate=100 * DEG), "da >= -30 deg"),
    ],
)
def test_infeasible_requests_raise_trim_error(condition: bc.Condition, active: str | None) -> None:
    with pytest.raises(bc.TrimError) as info:
        bc.trim(condition)
    err = info.value
    assert err.condition is condition and err.status not in ("Solve_Succeeded", "Newton_Converged")
    assert set(err.residuals) == {"V", "alpha", "beta", "p", "q", "r"}
    assert max(abs(v) for v in err.residuals.values()) > 1e-10
    if active:
        assert active in err.active_bounds and active in str(err)
    with pytest.raises(bc.TrimError):  # IPOPT alone refuses it too
        bc.trim(condition, method="ipopt")


def test_a_root_beyond_the_limits_is_refused_with_the_limit_it_needs() -> None:
    # A 10 deg climb at 40 m/s needs more than 36 "Hg; Newton finds that root, trim refuses it.
    cond = bc.WingsLevel(40.0, 1000.0, gamma=10 * DEG)
    with pytest.raises(bc.TrimError) as info:
        bc.trim(cond)
    assert info.value.status == "Root_Outside_Bounds" and info.value.active_bounds == ("pz <= 36",)
    assert max(abs(v) for v in info.value.residuals.values()) > 1e-10  # at the root moved onto the bound
    with pytest.raises(bc.TrimError, match="pz <= 36"):
        bc.trim(cond, method="ipopt")
    with pytest.raises(bc.TrimError, match="Newton_Failed|Root_Outside_Bounds"):
        bc.trim(bc.SteadyTurn(45.0, 1000.0, turn_rate=60 * DEG), method="newton")


def test_settings_outside_the_aircraft_limits_are_refused() -> None:
    with pytest.raises(ValueError, match=r"WingsLevel\.df = 0\.87.* outside the aircraft's limits \[0, 0\.69"):
        bc.trim(bc.WingsLevel(45.0, 1000.0, df=50 * DEG))
    with pytest.raises(ValueError, match=r"WingsLevel\.n = 2500\.0 is outside .* \[1500, 2300\] RPM"):
        bc.trim(bc.WingsLevel(45.0, 1000.0, n=2500.0))
    with pytest.raises(ValueError, match=r'pz = 40\.0 is outside .* \[10, 36\] "Hg'):
        bc.trim(bc.WingsLevel(45.0, 1000.0, pz=40.0))
    with pytest.raises(TypeError, match="not a flight condition"):
        bc.trim((45.0, 1000.0))  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: bc.WingsLevel(45.0, 1000.0, gamma=0.0, pz=20.0), "not both"),
        (lambda: bc.WingsLevel(0.0, 1000.0), r"WingsLevel\.V = 0\.0 is outside the valid range \[1, 200\] m/s"),
        (lambda: bc.WingsLevel(45.0, 12000.0), r"WingsLevel\.H = 12000\.0 is outside the valid range \[0, 11000\] m"),
        (lambda: bc.WingsLevel(45.0, math.nan), r"WingsLevel\.H = nan must be a finite number"),
        (lambda: bc.WingsLevel(45.0, 1000.0, gamma=2.0), r"gamma = 2\.0 is outside"),
        (lambda: bc.SteadyTurn(45.0, 1000.0), "give turn_rate or radius, exactly one"),
        (lambda: bc.SteadyTurn(45.0, 1000.0, turn_rate=0.1, radius=500.0), "exactly one"),
        (lambda: bc.SteadyTurn(45.0, 1000.0, radius=0.0), r"radius = 0\.0 is invalid"),
        (lambda: bc.SteadyTurn(45.0, 1000.0, turn_rate=0.1, phi=0.2), "only for coordinated=False"),
        (lambda: bc.SteadyTurn(45.0, 1000.0, turn_rate=0.1, coordinated=False), "phi is required"),
        (lambda: bc.SteadyRoll(45.0, 1000.0, roll_rate=0.1, axis="wind"), "axis = 'wind'"),  # type: ignore[arg-type]
        (lambda: bc.SteadySideslip(45.0, 1000.0, beta=2.0), r"beta = 2\.0 is outside"),
        (lambda: bc.PullUp(45.0, 1000.0, pitch_rate="fast"), r"pitch_rate = 'fast' must be a finite number"),  # type: ignore[arg-type]
    ],
)
def test_invalid_conditions_raise_at_construction(make, message: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match=message):
        make()


def test_leaving_the_validity_range_warns() -> None:
    with pytest.warns(bc.ValidityWarning, match="outside the model's validity range"):
        point = bc.trim(bc.WingsLevel(33.0, 1000.0))
    assert point.residual <= 1e-10


def test_save_load_roundtrip_is_exact(tmp_path: Path) -> None:
    point = bc.trim(bc.SteadyTurn(45.0, 1828.8, radius=-700.0, pz=23.0))
    path = tmp_path / "turn.json"
    point.save(path)
    back = bc.TrimPoint.load(path)
    assert back.condition == point.condition
    for name in ("x", "u", "xdot"):
        np.testing.assert_array_equal(getattr(back, name), getattr(point, name))
    assert (back.residual, back.iterations, back.status) == (point.residual, point.iterations, point.status)
    assert not list(tmp_path.glob(".turn.json.*"))  # no temporary file left behind


def _corrupt(path: Path, edit) -> None:  # type: ignore[no-untyped-def]
    data = json.loads(path.read_text())
    edit(data)
    path.write_text(json.dumps(data))


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d["x"].__setitem__(1, 0.2), "checksum mismatch"),
        (lambda d: d.__setitem__("schema_version", 99), "schema_version 99"),
        (lambda d: d.__setitem__("schema", "other"), "not a beaver_cas.trim file"),
        (lambda d: d.pop("sha256"), "checksum mismatch"),
    ],
)
def test_corrupted_files_are_refused(tmp_path: Path, edit, message: str) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "t.json"
    bc.trim(bc.WingsLevel(45.0, 1000.0)).save(path)
    _corrupt(path, edit)
    with pytest.raises(bc.TrimFileError, match=message):
        bc.TrimPoint.load(path)


def test_truncated_file_and_other_aircraft_are_refused(tmp_path: Path) -> None:
    import dataclasses

    path = tmp_path / "t.json"
    bc.trim(bc.WingsLevel(45.0, 1000.0)).save(path)
    heavy = bc.BeaverModel(dataclasses.replace(bc.Aircraft.beaver(), m=2500.0))
    with pytest.raises(bc.TrimFileError, match="trimmed for aircraft data"):
        bc.TrimPoint.load(path, model=heavy)
    path.write_text(path.read_text()[:100])
    with pytest.raises(bc.TrimFileError, match="cannot read a trim file"):
        bc.TrimPoint.load(path)
    with pytest.raises(bc.TrimFileError, match="cannot read"):
        bc.TrimPoint.load(tmp_path / "missing.json")


def test_sweep_marks_failures_and_continues() -> None:
    conditions = [bc.WingsLevel(V, 1000.0, gamma=g * DEG) for V in (40.0, 45.0, 50.0) for g in (-3.0, 0.0, 3.0)]
    conditions.insert(4, bc.WingsLevel(35.0, 1000.0, gamma=25 * DEG))
    table = bc.trim_sweep(conditions, progress=False)
    assert len(table) == 10 and table["success"].sum() == 9
    failed = table.loc[~table["success"]].iloc[0]
    assert "pz <= 36" in failed["message"] and math.isnan(failed["alpha"])
    ok = table[table["success"]]
    assert (ok["residual"] <= 1e-10).all()
    np.testing.assert_allclose(ok["gamma"], [c.gamma for c in ok["condition"]], atol=1e-12)
    single = bc.trim(conditions[5])
    assert table.loc[5, "alpha"] == pytest.approx(single.x[1], abs=1e-12)


def _envelope() -> list[bc.SteadyTurn]:
    """The 500-point envelope of bench/bench_trim.py: V 35-55 m/s, H 0-3000 m, gamma +-5 deg, turn rate 0..+-6 deg/s."""
    return [
        bc.SteadyTurn(V, H, turn_rate=r * DEG, gamma=g * DEG)
        for V in (35.0, 40.0, 45.0, 50.0, 55.0)
        for H in (0.0, 1000.0, 2000.0, 3000.0)
        for g in (-5.0, -2.5, 0.0, 2.5, 5.0)
        for r in (-6.0, -3.0, 0.0, 3.0, 6.0)
    ]


def test_sweep_succeeds_exactly_where_ipopt_alone_does() -> None:
    conditions = _envelope()
    table = bc.trim_sweep(conditions, progress=False)
    alone = []
    for cond in conditions:
        try:
            alone.append(bc.trim(cond, method="ipopt"))
        except bc.TrimError:
            alone.append(None)
    assert list(table["success"]) == [p is not None for p in alone]
    assert 0 < table["success"].sum() < len(conditions)  # both outcomes occur in the envelope
    ok = table[table["success"]]
    ipopt = np.array([[*p.x[:3], *p.x[7:9], *p.u[:3], p.u[5]] for p in alone if p is not None])
    np.testing.assert_allclose(
        ok[["V", "alpha", "beta", "theta", "phi", "de", "da", "dr", "pz"]].to_numpy(), ipopt, rtol=0.0, atol=1e-9
    )
    assert (ok["residual"] <= 1e-10).all()


def test_min_power_speed_is_a_minimum() -> None:
    model = bc.default_model()
    with pytest.warns(bc.ValidityWarning):  # the Beaver's optimum lies just below 35 m/s
        best = bc.min_power_speed(1000.0, V_range=(25.0, 55.0))
        V = best.x[0]
        around = [bc.trim(bc.WingsLevel(v, 1000.0)) for v in (V - 1.0, V + 1.0)]
        p_best = model.evaluate(best.x, best.u)["P_kW"]
        assert all(model.evaluate(p.x, p.u)["P_kW"] > p_best for p in around)
    assert best.active_bounds == () and 25.0 < V < 35.0
    edge = bc.min_power_speed(1000.0)  # inside the validity range the optimum is at its lower edge
    assert edge.active_bounds == ("V >= 35",) and edge.x[0] == pytest.approx(35.0)


@pytest.mark.parametrize(("objective", "output"), [("rate", "Hdot"), ("angle", "gamma")])
def test_best_climb_is_a_maximum(objective: str, output: str) -> None:
    model = bc.default_model()
    best = bc.best_climb(1500.0, pz=26.0, n=2000.0, objective=objective, V_range=(35.0, 55.0))  # type: ignore[arg-type]
    V = best.x[0]
    assert best.u[5] == 26.0
    value = model.evaluate(best.x, best.u)[output]
    for v in (V - 0.5, V + 0.5):
        if 35.0 <= v <= 55.0:
            p = bc.trim(bc.WingsLevel(v, 1500.0, pz=26.0, n=2000.0))
            assert model.evaluate(p.x, p.u)[output] < value + 1e-12
    with pytest.raises(ValueError, match="V_range"):
        bc.best_climb(1500.0, pz=26.0, V_range=(50.0, 40.0))


def test_cli_trim_writes_a_loadable_file(tmp_path: Path) -> None:
    out = tmp_path / "trim.json"
    result = CliRunner().invoke(main, ["trim", "--V", "45", "--H", "1828.8", "--turn-rate-deg", "3", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "alpha" in result.output and "deg" in result.output
    point = bc.TrimPoint.load(out)
    assert point.condition == bc.SteadyTurn(45.0, 1828.8, turn_rate=3 * DEG)


def test_cli_trim_errors_are_clear() -> None:
    both = CliRunner().invoke(main, ["trim", "--gamma-deg", "1", "--pz", "20"])
    assert both.exit_code == 2 and "not both" in both.output
    two_kinds = CliRunner().invoke(main, ["trim", "--turn-rate-deg", "3", "--roll-rate-deg", "5"])
    assert two_kinds.exit_code == 2 and "choose one kind" in two_kinds.output
    infeasible = CliRunner().invoke(main, ["trim", "--V", "35", "--gamma-deg", "20"])
    assert infeasible.exit_code == 1 and "TrimError" in infeasible.output


def test_saved_file_has_ordinary_permissions(tmp_path: Path) -> None:
    import os
    import stat

    path = tmp_path / "t.json"
    bc.trim(bc.WingsLevel(45.0, 1000.0)).save(path)
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask


def test_save_keeps_permissions_and_writes_through_a_symlink(tmp_path: Path) -> None:
    import os
    import stat

    first, second = bc.trim(bc.WingsLevel(45.0, 1000.0)), bc.trim(bc.WingsLevel(50.0, 1000.0))
    target = tmp_path / "data" / "t.json"
    target.parent.mkdir()
    first.save(target)
    os.chmod(target, 0o640)
    link = tmp_path / "link.json"
    link.symlink_to(target)
    second.save(link)
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert stat.S_IMODE(target.stat().st_mode) == 0o640
    assert bc.TrimPoint.load(target).condition == second.condition
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["data", "link.json", "t.json"]


def test_failed_save_names_the_path_and_leaves_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import os

    point = bc.trim(bc.WingsLevel(45.0, 1000.0))
    missing = tmp_path / "no" / "such" / "t.json"
    with pytest.raises(FileNotFoundError, match=r"cannot write the trim file.*no/such/t\.json"):
        point.save(missing)
    (tmp_path / "file").write_text("")
    with pytest.raises(NotADirectoryError, match=r"file/t\.json"):
        point.save(tmp_path / "file" / "t.json")
    path = tmp_path / "t.json"
    bc.trim(bc.WingsLevel(40.0, 1000.0)).save(path)
    before = path.read_bytes()

    def fail(src: str, dst: str) -> None:
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(PermissionError, match=r"cannot write the trim file: Permission denied: '.*t\.json'"):
        point.save(path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "t.json"]  # no temporary file


@pytest.mark.skipif(
    not hasattr(__import__("os"), "geteuid") or __import__("os").geteuid() == 0,
    reason="root may write into a read-only folder",
)
def test_save_into_a_read_only_folder_is_refused(tmp_path: Path) -> None:
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        with pytest.raises(PermissionError, match=r"ro/t\.json"):
            bc.trim(bc.WingsLevel(45.0, 1000.0)).save(folder / "t.json")
        assert not list(folder.iterdir())
    finally:
        folder.chmod(0o700)


def test_sweep_keeps_bad_elements_as_failed_rows() -> None:
    conditions = [
        bc.WingsLevel(45.0, 1000.0),
        "not a condition",
        bc.WingsLevel(45.0, 1200.0, n=2500.0),  # outside the engine's limits
        bc.SteadyTurn(45.0, 1000.0, turn_rate=60 * DEG),  # too tight to fly
        bc.SteadyTurn(42.0, 800.0, radius=600.0, gamma=2 * DEG, n=2600.0),
        bc.WingsLevel(33.0, 1000.0, pz=20.0),  # trims, below the 35 m/s validity range
        bc.SteadyTurn(56.0, 900.0, turn_rate=3 * DEG),  # trims, above 55 m/s
    ]
    with pytest.warns(bc.ValidityWarning):
        table = bc.trim_sweep(conditions, progress=False)
    assert list(table["success"]) == [True, False, False, False, False, True, True]
    assert list(table["outside_validity"]) == [False, False, False, False, False, True, True]
    assert table["outside_validity"].dtype == bool
    assert list(table["kind"][[0, 2, 3, 5]]) == ["wings level", "wings level", "steady turn", "wings level"]
    assert pd.isna(table.loc[1, "kind"]) and "is not a flight condition" in table.loc[1, "message"]
    assert "n = 2500.0 is outside the aircraft's limits" in table.loc[2, "message"]
    assert "cannot trim" in table.loc[3, "message"] and "status " in table.loc[3, "message"]
    for i in (2, 3, 4):
        c = conditions[i]
        assert (table.loc[i, "V"], table.loc[i, "H"]) == (c.V, c.H)  # type: ignore[union-attr]
        assert math.isnan(table.loc[i, "alpha"]) and math.isnan(table.loc[i, "residual"])
    assert table.loc[2, "gamma"] == 0.0 and table.loc[2, "turn_rate"] == 0.0
    assert table.loc[3, "turn_rate"] == 60 * DEG
    assert table.loc[4, "gamma"] == 2 * DEG
    assert table.loc[4, "turn_rate"] == pytest.approx(42.0 * math.cos(2 * DEG) / 600.0, rel=1e-15)
    assert math.isnan(table.loc[1, "V"]) and math.isnan(table.loc[1, "turn_rate"])
    assert table.loc[6, "turn_rate"] == pytest.approx(3 * DEG, abs=1e-12)  # the trim's psi_dot
    assert table.loc[0, "turn_rate"] == pytest.approx(0.0, abs=1e-12) and table.loc[0, "gamma"] == pytest.approx(
        0.0, abs=1e-12
    )


@pytest.mark.parametrize("bad", ["x", 3, bc.Aircraft.beaver()], ids=type)
def test_a_model_that_is_not_a_beaver_model_is_refused(bad: object) -> None:
    cond = bc.WingsLevel(45.0, 1000.0)
    calls = [
        lambda: bc.trim(cond, model=bad),
        lambda: bc.trim_sweep([cond], model=bad),
        lambda: bc.min_power_speed(1000.0, model=bad),
        lambda: bc.best_climb(1000.0, 25.0, model=bad),
        lambda: bc.TrimPoint.load("t.json", model=bad),
    ]
    for call in calls:
        with pytest.raises(TypeError, match=r"^model = .* must be a BeaverModel"):
            call()  # type: ignore[no-untyped-call]


def _signature(point: bc.TrimPoint) -> tuple:  # type: ignore[type-arg]
    return (point.x.tobytes(), point.u.tobytes(), point.iterations, point.status)


def test_trims_from_several_threads_give_the_serial_results() -> None:
    import threading
    from concurrent.futures import ThreadPoolExecutor

    conditions = [
        c
        for k in range(8)
        for c in (
            bc.WingsLevel(38.0 + 2 * k, 500.0 + 100 * k),
            bc.SteadyTurn(45.0, 1000.0, turn_rate=(k - 4) * DEG),
            bc.WingsLevel(42.0 + k, 1500.0, pz=20.0 + k),
            bc.PullUp(45.0, 1000.0, pitch_rate=k * DEG),
        )
    ]
    serial = [_signature(bc.trim(c)) for c in conditions]
    serial_sweep = bc.trim_sweep(conditions, progress=False)
    best = _signature(bc.min_power_speed(1000.0))
    barrier = threading.Barrier(4)

    def work(offset: int) -> list[tuple]:  # type: ignore[type-arg]
        barrier.wait()
        order = conditions[offset:] + conditions[:offset]  # the threads trim different conditions at once
        got = [_signature(bc.trim(c)) for c in order]
        return got[-offset:] + got[:-offset] if offset else got

    for _ in range(3):
        with ThreadPoolExecutor(4) as pool:
            results = list(pool.map(work, (0, 5, 11, 19)))
        assert all(r == serial for r in results)
    with ThreadPoolExecutor(2) as pool:
        sweeps = list(pool.map(lambda _: bc.trim_sweep(conditions, progress=False), range(2)))
        optima = list(pool.map(lambda _: _signature(bc.min_power_speed(1000.0)), range(4)))
    cols = ["success", "residual", "iterations", *bc.BeaverModel.state_names, "de", "da", "dr", "pz"]
    for sweep in sweeps:
        assert sweep[cols].equals(serial_sweep[cols])
    assert optima == [best] * 4


def test_threads_build_a_problem_once(monkeypatch: pytest.MonkeyPatch) -> None:
    import sys
    import threading
    from concurrent.futures import ThreadPoolExecutor

    trim_module = sys.modules["beaver_cas.trim"]
    built = []

    class Counted(trim_module._Problem):  # type: ignore[name-defined, misc]
        def __init__(self, *args, **kwargs) -> None:  # type: ignore[no-untyped-def]
            built.append(args[1])
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(trim_module, "_Problem", Counted)
    model = bc.BeaverModel()
    barrier = threading.Barrier(4)
    cond = bc.SteadyRoll(45.0, 1000.0, roll_rate=5 * DEG)

    def work(_: int) -> tuple:  # type: ignore[type-arg]
        barrier.wait()
        return _signature(bc.trim(cond, model))

    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(work, range(4)))
    assert len(built) == 1 and len(set(results)) == 1
    assert results[0] == _signature(bc.trim(cond, model))


def _forge(path: Path, edit) -> None:  # type: ignore[no-untyped-def]
    """Edit a saved trim and recompute its checksum, as anyone can."""
    import hashlib

    data = json.loads(path.read_text())
    del data["sha256"]
    edit(data)
    data["sha256"] = hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()
    path.write_text(json.dumps(data))


def _set(data: dict, where: str, index: int, value: float) -> None:  # type: ignore[type-arg]
    data[where][index] = value


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        # The issue's forgery: V = 80 m/s and pz = 99 "Hg, residual left at 8e-16.
        (
            lambda d: (_set(d, "x", 0, 80.0), _set(d, "u", 5, 99.0), d["condition"].__setitem__("V", 80.0)),
            r"does not trim: pz = 99\.0 is invalid: outside the valid range",
        ),
        (lambda d: _set(d, "u", 5, 40.0), r"pz = 40\.0 is outside the trim bounds \[10, 36\] of this aircraft"),
        # Inside every limit, and the state is the condition's, but the elevator does not trim it.
        (
            lambda d: _set(d, "u", 0, d["u"][0] + 0.01),
            r"the model gives \w+_dot = .* a trim has max \|xdot_1\.\.6\| <= 1e-10",
        ),
        # The stored state is not the flight state of the stored condition (another airspeed).
        (lambda d: d["condition"].__setitem__("V", 46.0), r"V = 45\.0 is not the flight state of WingsLevel\(V=46"),
        # A pitch angle that is not the one of the flight-path angle asked for.
        (lambda d: _set(d, "x", 7, d["x"][7] + 0.01), r"theta = .* is not the flight state"),
        (lambda d: _set(d, "x", 1, 1.0), r"alpha = 1\.0 is outside the trim bounds \[-10 deg, 30 deg\]"),
        (lambda d: _set(d, "x", 0, float("nan")), r"does not trim: V = nan is invalid: must be finite"),
    ],
)
def test_a_forged_trim_file_is_refused(tmp_path: Path, edit, message: str) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "t.json"
    bc.trim(bc.WingsLevel(45.0, 1000.0)).save(path)
    _forge(path, edit)
    with pytest.raises(bc.TrimFileError, match=message):
        bc.TrimPoint.load(path)


def test_a_loaded_trim_carries_the_models_residual_not_the_files(tmp_path: Path, model: bc.BeaverModel) -> None:
    path = tmp_path / "t.json"
    point = bc.trim(bc.SteadyTurn(45.0, 1000.0, turn_rate=3 * DEG, pz=22.0))
    point.save(path)
    _forge(path, lambda d: (d.__setitem__("residual", 0.0), d.__setitem__("xdot", [0.0] * 12)))
    back = bc.TrimPoint.load(path)
    xdot = np.asarray(model.f(point.x, point.u)).ravel()
    np.testing.assert_array_equal(back.xdot, xdot)
    assert back.residual == float(np.max(np.abs(xdot[:6]))) and back.xdot[6] == pytest.approx(3 * DEG, abs=1e-12)


def test_a_foreign_aircraft_trim_is_refused(tmp_path: Path) -> None:
    import dataclasses

    from beaver_cas.trim import operating_point

    heavy = bc.BeaverModel(dataclasses.replace(bc.Aircraft.beaver(), m=2500.0))
    heavy_point = bc.trim(bc.WingsLevel(45.0, 1000.0), heavy)
    with pytest.raises(bc.AircraftMismatchError, match="trimmed for aircraft data"):
        operating_point(heavy_point, bc.default_model())
    path = tmp_path / "heavy.json"
    heavy_point.save(path)
    with pytest.raises(bc.TrimFileError, match="trimmed for aircraft data"):
        bc.TrimPoint.load(path)
    assert bc.TrimPoint.load(path, model=heavy).condition == heavy_point.condition


# -- every field of a trim file is checked; bounded reading (issue 17, audit class 6) ---------------------------
@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.pop("aircraft_fingerprint"), r"missing key\(s\) 'aircraft_fingerprint'; a trim file has the"),
        (lambda d: d.__setitem__("aircraft_fingerprint", 123), r"aircraft_fingerprint = 123 must be a string of 64"),
        (lambda d: d.__setitem__("aircraft_fingerprint", None), r"aircraft_fingerprint = None must be a string"),
        (lambda d: d.__setitem__("iterations", math.inf), r"iterations = inf must be an int >= 0"),
        (lambda d: d.__setitem__("iterations", 3.0), r"iterations = 3\.0 must be an int >= 0"),
        (lambda d: d.__setitem__("iterations", True), r"iterations = True must be an int >= 0"),
        (lambda d: d.__setitem__("active_bounds", "abc"), r"active_bounds = 'abc' must be a list of strings"),
        (lambda d: d.pop("status"), r"missing key\(s\) 'status'"),
        (lambda d: d.__setitem__("status", 7), r"status = 7 must be a non-empty string"),
        (lambda d: d.__setitem__("solve_time", -1.0), r"solve_time = -1\.0 must be a finite number >= 0 \[s\]"),
        (lambda d: d.__setitem__("residual", "small"), r"residual = 'small' must be a finite number >= 0"),
        (lambda d: d.__setitem__("schema_version", True), r"schema_version True, expected 1"),
        (lambda d: d.__setitem__("padding", "x" * 1000), r"unknown key\(s\) 'padding'; a trim file has the keys"),
        (
            lambda d: d["condition"].__setitem__("kind", "Nope"),
            r"unknown condition kind 'Nope'; valid: WingsLevel, SteadyTurn, PullUp, SteadyRoll, SteadySideslip",
        ),
        (lambda d: d["condition"].pop("kind"), r"unknown condition kind None; valid: WingsLevel"),
        (lambda d: d.__setitem__("condition", 5), r"condition = 5 must be a JSON object of a kind and its fields"),
        (lambda d: d["condition"].__setitem__("foo", 1), r"condition WingsLevel: unknown field\(s\) 'foo'; its fields"),
        (lambda d: d["condition"].pop("V"), r"condition WingsLevel: missing field\(s\) 'V'"),
        (lambda d: d["condition"].__setitem__("V", 1e308), r"condition: WingsLevel\.V = 1e\+308 is outside the valid"),
        (lambda d: d["condition"].__setitem__("V", "45"), r"condition: WingsLevel\.V = '45' must be a finite number"),
        (lambda d: _set(d, "x", 0, "45"), r"x\[0\] = '45' is not a number \(x is 12 numbers\)"),
        (lambda d: _set(d, "u", 3, True), r"u\[3\] = True is not a number"),
        (lambda d: d["xdot"].pop(), r"xdot = \[.*\] must be a list of 12 numbers"),
        (lambda d: d.__setitem__("x", {"V": 45.0}), r"x = \{'V': 45\.0\} must be a list of 12 numbers"),
    ],
)
def test_every_field_of_a_forged_trim_file_is_checked(tmp_path: Path, edit, message: str) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "forged.json"
    bc.trim(bc.WingsLevel(45.0, 1000.0)).save(path)
    _forge(path, edit)
    with pytest.raises(bc.TrimFileError, match=rf"^{re.escape(str(path))}: {message}") as info:
        bc.TrimPoint.load(path)
    assert "\n" not in str(info.value) and len(str(info.value)) < 400  # one line, the value shown briefly


def test_a_trim_file_above_the_size_limit_is_refused_before_it_is_parsed(tmp_path: Path) -> None:
    from beaver_cas.trimpoint import MAX_FILE_BYTES

    assert MAX_FILE_BYTES == 1 << 20
    big = tmp_path / "big.json"
    big.write_bytes(b"{" + b" " * MAX_FILE_BYTES)  # not valid JSON: a parse would say so, the size check comes first
    limit = r"its 1048577 bytes .* exceed the limit of 1048576 bytes \(1 MiB\) for a trim file"
    with pytest.raises(bc.TrimFileError, match=rf"big\.json: cannot read a trim file: {limit}"):
        bc.TrimPoint.load(big)
    # the audit's padded file, checksum recomputed: refused by its size (the unknown key would be refused too)
    padded = tmp_path / "padded.json"
    bc.trim(bc.WingsLevel(45.0, 1000.0)).save(padded)
    _forge(padded, lambda d: d.__setitem__("padding", "x" * (2 << 20)))
    with pytest.raises(bc.TrimFileError, match="exceed the limit"):
        bc.TrimPoint.load(padded)


def test_a_deeply_nested_trim_file_is_a_trim_file_error(tmp_path: Path) -> None:
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 200_000 + "]" * 200_000)
    with pytest.raises(bc.TrimFileError, match=r"deep\.json: cannot read a trim file: nested too deeply to parse"):
        bc.TrimPoint.load(deep)


def test_loading_leaves_no_file_open(tmp_path: Path) -> None:
    import gc
    import warnings

    good, bad = tmp_path / "good.json", tmp_path / "bad.json"
    bc.trim(bc.WingsLevel(45.0, 1000.0)).save(good)
    bad.write_text('{"schema": "beaver_cas.trim"}')
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        bc.TrimPoint.load(good)
        for path in (bad, tmp_path / "missing.json", tmp_path):
            with pytest.raises(bc.TrimFileError):
                bc.TrimPoint.load(path)
        gc.collect()
    assert not [w for w in caught if issubclass(w.category, ResourceWarning)]


def test_a_path_that_is_not_a_path_is_a_parameter_type_error() -> None:
    with pytest.raises(bc.errors.ParameterTypeError, match=r"^path = 5 must be a str or a path") as info:
        bc.TrimPoint.load(5)  # type: ignore[arg-type]
    assert info.value.parameter == "path"


_NON_REGULAR_CHILD = """
import json, os, sys
import beaver_cas as bc
fifo = sys.argv[1]
out = {}
for name, load in (("trim", bc.TrimPoint.load), ("toml", bc.Aircraft.from_toml), ("lin", bc.load_linear)):
    for label, path in (("fifo", fifo), ("zero", "/dev/zero"), ("folder", os.path.dirname(fifo))):
        try:
            load(path)
            out[name + "-" + label] = "accepted"
        except Exception as exc:
            out[name + "-" + label] = type(exc).__name__ + ": " + str(exc)
print(json.dumps(out))
"""


def test_fifos_devices_and_folders_are_refused_before_they_are_read(tmp_path: Path) -> None:
    """The audit's trim-fifo, trim-dev-zero, toml-dev-zero: a FIFO with no writer hung, /dev/zero ran out of memory."""
    import os
    import subprocess
    import sys

    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    child = [sys.executable, "-c", _NON_REGULAR_CHILD, str(fifo)]
    done = subprocess.run(child, capture_output=True, text=True, timeout=120, check=True)
    found = json.loads(done.stdout)
    kinds = {"fifo": "a FIFO (named pipe)", "zero": "a character device", "folder": "a directory"}
    errors = {
        "trim": ("TrimFileError", "a trim file"),
        "toml": ("AircraftDataError", "the aircraft data file"),
        "lin": ("LinearModelFileError", "a linear model file"),
    }
    for name, (error, what) in errors.items():
        for label, path in (("fifo", str(fifo)), ("zero", "/dev/zero"), ("folder", str(tmp_path))):
            expected = f"{error}: {path}: cannot read {what}: it is {kinds[label]}, not a regular file"
            assert found[f"{name}-{label}"] == expected


# -- operating_point: a point given as (x, u) (audit class 9, x-* and point-dict) -------------------------------
@pytest.fixture(scope="module")
def level() -> bc.TrimPoint:
    return bc.trim(bc.WingsLevel(45.0, 1000.0))


@pytest.mark.parametrize(
    ("make", "parameter", "message"),
    [
        (lambda p: (["a"] * 12, p.u), "x", r"^x = \['a', 'a', .*\] must be 12 real numbers \(states.*holds strings$"),
        (lambda p: (["45"] * 12, p.u), "x", r"it holds strings"),  # numeric strings too
        (lambda p: ([True] * 12, p.u), "x", r"^x = \[True, True, .* it holds booleans$"),
        (lambda p: (np.ones(12, dtype=bool), p.u), "x", r"x = array of dtype bool and shape \(12,\) .* booleans"),
        (lambda p: ([True, *p.x[1:]], p.u), "x", r"it holds True \(bool\)$"),  # numpy would read it as 1.0
        (lambda p: ([np.True_, *p.x[1:]], p.u), "x", r"it holds True \(bool\)$"),
        (lambda p: (p.x, [False] * 12), "u", r"^u = \[False, .* must be 12 real numbers \(inputs.*booleans$"),
        (lambda p: (p.x.astype(complex), p.u), "x", r"complex128 .* it holds complex numbers$"),
        (lambda p: ([complex(v) for v in p.x], p.u), "x", r"it holds complex numbers$"),
        (lambda p: ("abcdefghijkl", p.u), "x", r"^x = 'abcdefghijkl' must be 12 real numbers .*, got str$"),
        (lambda p: ([[1.0, 2.0], [3.0]], p.u), "x", r"got list$"),
        (lambda p: (None, p.u), "x", r"^x = None must be 12 real numbers"),
        (lambda p: (np.array(["a"] * 12, dtype=object), p.u), "x", r"it holds 'a' \(str\)$"),
        (
            lambda p: {"x": p.x, "u": p.u},
            "point",
            r"^point = \{.*\} must be a TrimPoint or an \(x, u\) pair .*, got dict \(a mapping is not unpacked: give "
            r"\(point\['x'\], point\['u'\]\)\)$",
        ),
        (lambda p: (p.x, p.u, p.u), "point", r"got tuple$"),
        (lambda p: 5, "point", r"^point = 5 must be a TrimPoint or an \(x, u\) pair"),
        (lambda p: "xu", "point", r"got str$"),
    ],
)
def test_a_point_that_is_not_real_numbers_is_refused_naming_it(  # type: ignore[no-untyped-def]
    level: bc.TrimPoint, model: bc.BeaverModel, make, parameter: str, message: str
) -> None:
    from beaver_cas.trimpoint import operating_point

    point = make(level)
    with pytest.raises(bc.errors.ParameterTypeError, match=message) as info:
        operating_point(point, model)
    assert info.value.parameter == parameter and "\n" not in str(info.value)


def test_a_point_of_the_wrong_size_is_a_parameter_error(level: bc.TrimPoint, model: bc.BeaverModel) -> None:
    from beaver_cas.trimpoint import operating_point

    with pytest.raises(bc.errors.ParameterError, match=r"x = .* \(shape \(12,\), got shape \(11,\)\)") as info:
        operating_point((level.x[:11], level.u), model)
    assert info.value.parameter == "x"
    # what a pair may be: lists, arrays, one row of shape (1, 12), or the two rows of one array
    for pair in ((list(level.x), list(level.u)), (level.x[None], level.u), np.stack([level.x, level.u])):
        x, u = operating_point(pair, model)  # type: ignore[arg-type]
        np.testing.assert_array_equal(x, level.x)
        np.testing.assert_array_equal(u, level.u)


def test_simulate_and_linearize_refuse_the_audits_points(level: bc.TrimPoint) -> None:
    with pytest.raises(bc.errors.ParameterTypeError, match=r"^x = \[True"):
        bc.simulate(([True] * 12, level.u), 2.0)
    with pytest.raises(bc.errors.ParameterTypeError, match=r"^x = \['45'"):
        bc.simulate((["45"] * 12, level.u), 2.0)
    with pytest.raises(bc.errors.ParameterTypeError, match=r"^point = \{"):
        bc.linearize({"x": level.x, "u": level.u})  # type: ignore[arg-type]
    with pytest.raises(bc.errors.ParameterTypeError, match=r"complex"):
        bc.linearize((level.x + 0j, level.u))
