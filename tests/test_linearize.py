"""Exact linearisation and modal analysis against FDC's stored linear model and physics."""

from __future__ import annotations

import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from click.testing import CliRunner

import beaver_cas as bc
from beaver_cas.cli import main
from conftest import REFERENCE
from test_model import central

LIN = REFERENCE["lin"]["cr4520.lin"]
STORED_EIG = np.array([complex(re, im) for re, im in LIN["eig_Aac_re_im"]])


def sorted_eig(values: np.ndarray) -> np.ndarray:
    return np.array(sorted(values, key=lambda z: (round(z.real, 6), z.imag)))


def test_exact_A_B_agree_with_central_differences(model: bc.BeaverModel, lin_point) -> None:  # type: ignore[no-untyped-def]
    A, B = bc.jacobians(lin_point)
    Ac, Bc = central(model.f, *lin_point)
    np.testing.assert_allclose(A, Ac, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(B, Bc, rtol=1e-6, atol=1e-8)


def test_fdc_matrices_are_exact_jacobian_plus_their_forward_difference_error(model: bc.BeaverModel, lin_point) -> None:  # type: ignore[no-untyped-def]
    # A one-sided difference with step h is J + (h/2) ∂²f/∂z² + O(h²). With the exact second
    # derivatives of the graph, FDC's stored matrices are reproduced to O(h²) ≈ 1e-9; the
    # difference FDC − exact itself is up to 2.25e-4 (the ẋe/α and ẋe/θ artefacts).
    x0, u0 = lin_point
    A, B = bc.jacobians(lin_point)
    x, u = ca.SX.sym("x", 12), ca.SX.sym("u", 12)
    xdot = model.f(x, u)
    second = ca.Function("second", [x, u], [
        ca.horzcat(*[ca.jacobian(ca.jacobian(xdot, x[i]), x[i]) for i in range(12)]),
        ca.horzcat(*[ca.jacobian(ca.jacobian(xdot, u[i]), u[i]) for i in range(12)]),
    ])  # fmt: skip
    Hx, Hu = (np.asarray(m) for m in second(x0, u0))
    hx = 1e-5 * (1 + 1e-3 * np.abs(x0))
    hu = 1e-5 * (1 + 1e-3 * np.abs(u0))
    A_fdc, B_fdc = np.array(LIN["Aac"]), np.array(LIN["Bac"])
    np.testing.assert_allclose(A_fdc, A + Hx * hx / 2, rtol=0, atol=1e-8)
    np.testing.assert_allclose(B_fdc, B + Hu * hu / 2, rtol=0, atol=1e-8)
    assert np.max(np.abs(A_fdc - A)) == pytest.approx(2.25e-4, rel=0.01)
    assert A[4, 3] == 0.0 and A_fdc[4, 3] == pytest.approx(-1.698e-7, rel=1e-3)  # q̇/p artefact


def test_eigenvalues_match_the_stored_ones(lin_point) -> None:  # type: ignore[no-untyped-def]
    full = bc.linearize(lin_point)
    np.testing.assert_allclose(sorted_eig(np.linalg.eigvals(full.A)), sorted_eig(STORED_EIG), atol=5e-5)
    A_fdc = np.array(LIN["Aac"])
    for name, idx in (("symmetric", [0, 1, 4, 7]), ("asymmetric", [2, 3, 5, 8])):
        sub = bc.linearize(lin_point, name)
        expected = np.linalg.eigvals(A_fdc[np.ix_(idx, idx)])
        np.testing.assert_allclose(sorted_eig(np.linalg.eigvals(sub.A)), sorted_eig(expected), atol=5e-5)
        assert sub.A.shape == (4, 4)


def test_named_signals_and_subsystems(lin_point) -> None:  # type: ignore[no-untyped-def]
    sym = bc.linearize(lin_point, "symmetric")
    assert sym.state_labels == ["V", "alpha", "q", "theta"] and sym.input_labels == ["de", "df", "n", "pz"]
    asym = bc.linearize(lin_point, "asymmetric+psi")
    assert asym.state_labels == ["beta", "p", "r", "phi", "psi"] and asym.input_labels == ["da", "dr"]
    custom = bc.linearize(lin_point, states=["V", "alpha"], inputs=["de"], outputs=["qdyn", "nz", "alpha"])
    assert custom.output_labels == ["qdyn", "nz", "alpha"] and custom.C.shape == (3, 2) and custom.D.shape == (3, 1)
    # ∂qdyn/∂V = ρV
    rho = bc.default_model().evaluate(*lin_point)["rho"]
    assert custom.C[0, 0] == pytest.approx(rho * 45.0, rel=1e-12)
    np.testing.assert_array_equal(custom.C[2], [0.0, 1.0])


def test_fdc_output_set_and_hdot_row(lin_point) -> None:  # type: ignore[no-untyped-def]
    sys = bc.linearize(lin_point, outputs="fdc")
    assert sys.output_labels == list(bc.FDC_OUTPUTS) and sys.C.shape == (16, 12)
    np.testing.assert_array_equal(sys.C[12], sys.A[11])  # Ḣ row of C is the H row of A
    np.testing.assert_array_equal(sys.D[12], sys.B[11])
    # C entries of the dimensionless rates: b/2V, c/V, b/2V (0.162556, 0.0352778, 0.162556 at 45 m/s)
    assert (sys.C[13, 3], sys.C[14, 4], sys.C[15, 5]) == pytest.approx((14.63 / 90, 1.5875 / 45, 14.63 / 90))
    np.testing.assert_allclose(sys.C[13:], np.array(LIN["Cac"])[13:], atol=1e-9)


def test_state_fixing_zeroes_rows(lin_point) -> None:  # type: ignore[no-untyped-def]
    free = bc.linearize(lin_point)
    held = bc.linearize(lin_point, xfix="V")
    np.testing.assert_array_equal(held.A[0], 0.0)
    np.testing.assert_array_equal(held.A[1:], free.A[1:])
    sym_only = bc.linearize(lin_point, xfix="symmetric")
    for i in (2, 3, 5, 6, 8, 10):
        assert not sym_only.A[i].any()


def test_bad_names_raise(lin_point) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match="states: unknown name 'vel'"):
        bc.linearize(lin_point, states=["vel"])
    with pytest.raises(ValueError, match="outputs: unknown name 'lift'"):
        bc.linearize(lin_point, outputs=["lift"])
    with pytest.raises(ValueError, match="inputs: unknown name 'throttle'"):
        bc.linearize(lin_point, inputs=["throttle"])
    with pytest.raises(ValueError, match="without repeats"):
        bc.linearize(lin_point, states=["V", "V"])
    with pytest.raises(TypeError, match="TrimPoint or an"):
        bc.linearize(42)  # type: ignore[arg-type]
    x, u = lin_point
    with pytest.raises(bc.ModelInputError, match="^V = -1"):
        bc.linearize((np.r_[-1.0, x[1:]], u))


EXPECTED = {"short period", "phugoid", "Dutch roll", "roll subsidence", "spiral", "altitude", "heading", "position"}


@pytest.mark.parametrize(
    "condition",
    [bc.WingsLevel(45.0, 609.6), bc.WingsLevel(35.0, 0.0, df=0.5), bc.WingsLevel(55.0, 3000.0, gamma=0.03),
     bc.SteadyTurn(45.0, 1000.0, turn_rate=0.08)],
    ids=str,
)  # fmt: skip
def test_mode_names_come_from_eigenvectors(condition: bc.Condition) -> None:
    found = bc.modes(bc.linearize(bc.trim(condition)))
    names = [m.name for m in found]
    assert set(names) == EXPECTED and names.count("position") == 2
    by_name = {m.name: m for m in found}
    sp, ph = by_name["short period"], by_name["phugoid"]
    assert sp.oscillatory and ph.oscillatory and sp.natural_frequency > 5 * ph.natural_frequency
    assert by_name["Dutch roll"].oscillatory
    assert by_name["roll subsidence"].eigenvalue.real < by_name["spiral"].eigenvalue.real
    for m in found:
        if m.oscillatory:
            assert m.period == pytest.approx(2 * math.pi / m.eigenvalue.imag)
            assert m.damping == pytest.approx(-m.eigenvalue.real / abs(m.eigenvalue))
        if m.eigenvalue.real < 0:
            assert m.time_to_half == pytest.approx(math.log(2) / -m.eigenvalue.real)


def test_modes_of_subsystems_and_thesis_values(lin_point) -> None:  # type: ignore[no-untyped-def]
    sym = {m.name: m for m in bc.modes(bc.linearize(lin_point, "symmetric"))}
    asym = {m.name: m for m in bc.modes(bc.linearize(lin_point, "asymmetric"))}
    assert set(sym) == {"short period", "phugoid"} and set(asym) == {"Dutch roll", "roll subsidence", "spiral"}
    # Stored full-model eigenvalues at this point: short period −2.4356 ± 2.4528j, phugoid −0.0178 ± 0.2580j.
    full = {m.name: m for m in bc.modes(bc.linearize(lin_point))}
    assert full["short period"].eigenvalue == pytest.approx(complex(-2.4355507630691564, 2.452788250883539), abs=5e-5)
    assert full["phugoid"].eigenvalue == pytest.approx(complex(-0.017843616433149193, 0.25798600061085986), abs=5e-5)
    assert full["altitude"].time_to_double > 1000.0
    table = bc.modes(bc.linearize(lin_point)).to_frame()
    assert list(table["mode"]).count("Dutch roll") == 1 and "omega_n [rad/s]" in table


def test_save_and_load_linear_model(tmp_path: Path) -> None:
    point = bc.trim(bc.WingsLevel(45.0, 1000.0))
    sys = bc.linearize(point, "symmetric", outputs=["V", "Hdot"])
    path = tmp_path / "lin.npz"
    bc.save_linear(sys, path, point)
    back, meta = bc.load_linear(path)
    for k in "ABCD":
        np.testing.assert_array_equal(getattr(back, k), getattr(sys, k))
    assert back.state_labels == sys.state_labels and back.output_labels == ["V", "Hdot"]
    np.testing.assert_array_equal(meta["trim"]["x"], point.x)
    (tmp_path / "bad.npz").write_bytes(b"junk")
    with pytest.raises(ValueError, match="not a beaver_cas linear model"):
        bc.load_linear(tmp_path / "bad.npz")


def test_cli_linearize(tmp_path: Path) -> None:
    trim_file, lin_file, png = tmp_path / "t.json", tmp_path / "l.npz", tmp_path / "p.png"
    assert CliRunner().invoke(main, ["trim", "--V", "45", "--H", "1000", "--out", str(trim_file)]).exit_code == 0
    result = CliRunner().invoke(main, ["linearize", "--trim", str(trim_file), "--states", "asymmetric",
                                       "--out", str(lin_file), "--plot", str(png)])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "A (4, 4), B (4, 2)" in result.output and "Dutch roll" in result.output
    assert lin_file.exists() and png.stat().st_size > 1000
    bad = CliRunner().invoke(main, ["linearize", "--V", "45", "--outputs", "nope"])
    assert bad.exit_code == 2 and "unknown name 'nope'" in bad.output
