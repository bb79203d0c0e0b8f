"""Exact linearisation and modal analysis against FDC's stored linear model and physics."""

from __future__ import annotations

import contextlib
import io
import json
import math
import zipfile
from pathlib import Path

import casadi as ca
import control
import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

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
    second = ca.Function(
        "second",
        [x, u],
        [
            ca.horzcat(*[ca.jacobian(ca.jacobian(xdot, x[i]), x[i]) for i in range(12)]),
            ca.horzcat(*[ca.jacobian(ca.jacobian(xdot, u[i]), u[i]) for i in range(12)]),
        ],
    )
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
    [
        bc.WingsLevel(45.0, 609.6),
        bc.WingsLevel(35.0, 0.0, df=0.5),
        bc.WingsLevel(55.0, 3000.0, gamma=0.03),
        bc.SteadyTurn(45.0, 1000.0, turn_rate=0.08),
    ],
    ids=str,
)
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
    result = CliRunner().invoke(
        main,
        ["linearize", "--trim", str(trim_file), "--states", "asymmetric", "--out", str(lin_file), "--plot", str(png)],
    )
    assert result.exit_code == 0, result.output
    assert "A (4, 4), B (4, 2)" in result.output and "Dutch roll" in result.output
    assert lin_file.exists() and png.stat().st_size > 1000
    bad = CliRunner().invoke(main, ["linearize", "--V", "45", "--outputs", "nope"])
    assert bad.exit_code == 2 and "unknown name 'nope'" in bad.output


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> dict[str, np.ndarray]:
    """The arrays of a valid saved linear model (2 states, 1 input, 3 outputs), to corrupt."""
    point = bc.trim(bc.WingsLevel(45.0, 1000.0))
    path = tmp_path_factory.mktemp("lin") / "lin.npz"
    bc.save_linear(bc.linearize(point, states=["V", "alpha"], inputs=["de"], outputs=["V", "alpha", "nz"]), path, point)
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def _meta(arrays: dict[str, np.ndarray], **changes: object) -> np.ndarray:
    meta = json.loads(str(arrays["meta"]))
    meta.update(changes)
    return np.array(json.dumps(meta))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda a: a.update(A=np.r_[a["A"][:1], [[np.nan, 0.0]]]), "A holds NaN or inf"),
        (lambda a: a.update(D=np.full_like(a["D"], np.inf)), "D holds NaN or inf"),
        (lambda a: a.update(x=np.r_[a["x"][:11], np.nan]), "x holds NaN or inf"),
        (
            lambda a: a.update(B=np.zeros((3, 1))),
            r"B has shape \(3, 1\); 2 states, 1 inputs and 3 outputs need \(2, 1\)",
        ),
        (lambda a: a.update(C=np.zeros((3, 3))), r"C has shape \(3, 3\).*need \(3, 2\)"),
        (lambda a: a.update(A=np.zeros(4)), r"A has shape \(4,\)"),
        (lambda a: a.update(A=np.zeros((2, 2), dtype=int)), "A must hold real floating-point numbers, got dtype int64"),
        (lambda a: a.update(A=np.zeros((2, 2), dtype=complex)), "dtype complex128"),
        (lambda a: a.update(C=np.array([["a", "b"]] * 3)), "C must hold real floating-point numbers"),
        (lambda a: a.pop("D"), r"arrays \['A', 'B', 'C', 'meta', 'u', 'x'\], expected A, B, C, D, meta"),
        (lambda a: a.pop("meta"), "expected A, B, C, D, meta"),
        (lambda a: a.update(extra=np.zeros(1)), "expected A, B, C, D, meta"),
        (lambda a: a.pop("u"), "needs both x and u, found only x"),
        (lambda a: a.update(meta=np.array("{not json")), "meta is not valid JSON"),
        (lambda a: a.update(meta=np.array("[1, 2]")), "meta must be a JSON object, got list"),
        (
            lambda a: a.update(meta=np.array(["{}", "{}"])),
            r"meta must be one JSON string, got a <U2 array of shape \(2,\)",
        ),
        (lambda a: a.update(meta=np.array(3.0)), "meta must be one JSON string"),
        (
            lambda a: a.update(meta=_meta(a, schema="other")),
            "schema 'other', version 1; expected 'beaver_cas.linear', 1",
        ),
        (lambda a: a.update(meta=_meta(a, schema_version=2)), "version 2"),
        (lambda a: a.update(meta=_meta(a, states="V alpha")), r"meta\['states'\] = 'V alpha' must be a non-empty list"),
        (lambda a: a.update(meta=_meta(a, inputs=[])), r"meta\['inputs'\] = \[\]"),
        (lambda a: a.update(meta=_meta(a, outputs=["V", "V", "nz"])), "distinct names"),
        (lambda a: a.update(meta=_meta(a, outputs=["V", 1, "nz"])), r"meta\['outputs'\]"),
        (lambda a: a.update(meta=_meta(a, trim=[1])), r"meta\['trim'\] must be a JSON object, got list"),
    ],
)
def test_inconsistent_linear_files_are_refused(
    saved: dict[str, np.ndarray], tmp_path: Path, change, message: str
) -> None:  # type: ignore[no-untyped-def]
    arrays = dict(saved)
    change(arrays)
    path = tmp_path / "lin.npz"
    np.savez(path, **arrays)
    with pytest.raises(ValueError, match=message):
        bc.load_linear(path)


def test_foreign_and_damaged_linear_files_are_refused(saved: dict[str, np.ndarray], tmp_path: Path) -> None:
    import pickle

    good = tmp_path / "good.npz"
    np.savez(good, **saved)
    sys, meta = bc.load_linear(good)  # the unchanged arrays load
    assert sys.state_labels == ["V", "alpha"] and meta["schema"] == "beaver_cas.linear"
    files = {
        "text.npz": b"A B C D\n1 2 3 4\n",
        "empty.npz": b"",
        "pickle.npz": pickle.dumps({"A": 1}),
        "truncated.npz": good.read_bytes()[: good.stat().st_size // 2],
    }
    for name, content in files.items():
        (tmp_path / name).write_bytes(content)
    np.save(tmp_path / "array.npy", np.zeros(3))
    np.savez(tmp_path / "other.npz", weights=np.zeros(3))
    np.savez(tmp_path / "objects.npz", **{**saved, "A": np.array([{"evil": 1}, None], dtype=object)})
    expected = {
        "text.npz": "not a beaver_cas linear model",
        "empty.npz": "not a beaver_cas linear model",
        "pickle.npz": "pickled",
        "truncated.npz": "not a beaver_cas linear model",
        "array.npy": "not an .npz archive",
        "other.npz": r"arrays \['weights'\]",
        "objects.npz": "Object arrays cannot be loaded",
        "missing.npz": "No such file",
    }
    for name, message in expected.items():
        with pytest.raises(ValueError, match=message):
            bc.load_linear(tmp_path / name)


@settings(max_examples=60)
@given(cut=st.floats(0.0, 1.0, exclude_max=True), flip=st.integers(0, 10**9), bit=st.integers(0, 7))
def test_any_damage_is_refused_or_harmless(
    saved: dict[str, np.ndarray], tmp_path_factory: pytest.TempPathFactory, cut: float, flip: int, bit: int
) -> None:
    folder = tmp_path_factory.mktemp("damage")
    good = folder / "good.npz"
    np.savez(good, **saved)
    data = good.read_bytes()
    truncated = folder / "cut.npz"
    truncated.write_bytes(data[: int(cut * len(data))])
    with pytest.raises(ValueError):
        bc.load_linear(truncated)
    flipped = bytearray(data)
    flipped[flip % len(data)] ^= 1 << bit
    damaged = folder / "flip.npz"
    damaged.write_bytes(bytes(flipped))
    try:
        sys, _ = bc.load_linear(damaged)
    except ValueError:
        return
    for k in "ABCD":  # a flip the zip checksums cannot see (e.g. in a header field) changes nothing
        np.testing.assert_array_equal(getattr(sys, k), saved[k])


def test_save_linear_writes_through_symlinks_and_keeps_permissions(tmp_path: Path) -> None:
    import os
    import stat

    point = bc.trim(bc.WingsLevel(45.0, 1000.0))
    target = tmp_path / "real" / "lin.npz"
    target.parent.mkdir()
    bc.save_linear(bc.linearize(point, "symmetric"), target)
    os.chmod(target, 0o604)
    link = tmp_path / "lin.npz"
    link.symlink_to(target)
    bc.save_linear(bc.linearize(point, "asymmetric"), link)
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert stat.S_IMODE(target.stat().st_mode) == 0o604
    assert bc.load_linear(target)[0].state_labels == ["beta", "p", "r", "phi"]
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["lin.npz", "lin.npz", "real"]


def test_failed_save_linear_leaves_no_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import os

    point = bc.trim(bc.WingsLevel(45.0, 1000.0))
    sys = bc.linearize(point, "symmetric")
    with pytest.raises(FileNotFoundError, match=r"cannot write the linear model file.*missing/lin\.npz"):
        bc.save_linear(sys, tmp_path / "missing" / "lin.npz")
    path = tmp_path / "lin.npz"
    bc.save_linear(sys, path)
    before = path.read_bytes()

    def fail(src: str, dst: str) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match=r"No space left on device: '.*lin\.npz'"):
        bc.save_linear(bc.linearize(point, "asymmetric"), path, point)
    monkeypatch.undo()
    assert path.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == ["lin.npz"]
    with pytest.raises(TypeError, match="sys must be a control.StateSpace"):
        bc.save_linear(sys.A, path)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="point must be a TrimPoint"):
        bc.save_linear(sys, path, (point.x, point.u))  # type: ignore[arg-type]
    broken = control.ss(np.array([[np.nan]]), [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(ValueError, match=r"sys\.A holds NaN or inf"):
        bc.save_linear(broken, path)
    assert path.read_bytes() == before


def test_jacobians_and_linearize_from_threads_give_the_serial_results() -> None:
    import threading
    from concurrent.futures import ThreadPoolExecutor

    points = [bc.trim(bc.WingsLevel(36.0 + k, 300.0 * k)) for k in range(12)]
    serial = [bc.jacobians(p) for p in points]
    serial_sys = [bc.linearize(p, "symmetric", outputs=["V", "nz"]) for p in points]
    barrier = threading.Barrier(4)

    def work(offset: int) -> bool:
        barrier.wait()
        ok = True
        for _ in range(20):
            for i in (*range(offset, 12), *range(offset)):
                A, B = bc.jacobians(points[i])
                ok &= np.array_equal(A, serial[i][0]) and np.array_equal(B, serial[i][1])
            sys = bc.linearize(points[offset], "symmetric", outputs=["V", "nz"])
            ok &= all(np.array_equal(getattr(sys, k), getattr(serial_sys[offset], k)) for k in "ABCD")
        return ok

    with ThreadPoolExecutor(4) as pool:
        assert all(pool.map(work, (0, 3, 6, 9)))


def test_a_point_of_other_aircraft_is_refused(lin_point) -> None:  # type: ignore[no-untyped-def]
    import dataclasses

    from beaver_cas.trim import AircraftMismatchError

    heavy = bc.BeaverModel(dataclasses.replace(bc.Aircraft.beaver(), m=2600.0))
    point = bc.trim(bc.WingsLevel(45.0, 1000.0), heavy)
    default = bc.default_model().aircraft.fingerprint[:12]
    theirs = heavy.aircraft.fingerprint[:12]
    assert default != theirs
    for call in (
        lambda: bc.linearize(point),
        lambda: bc.jacobians(point),
        lambda: bc.linearize(point, model=bc.BeaverModel()),
    ):
        with pytest.raises(
            AircraftMismatchError, match=rf"trimmed for aircraft data {theirs}.* {default}.*model=BeaverModel"
        ):
            call()
    assert issubclass(AircraftMismatchError, ValueError)
    A, _ = bc.jacobians(point, heavy)  # the right model: Z_alpha per unit mass is smaller for the heavier aircraft
    A_light, _ = bc.jacobians(bc.trim(bc.WingsLevel(45.0, 1000.0)))
    assert 0 > A[1, 1] > A_light[1, 1]
    np.testing.assert_array_equal(bc.linearize(point, model=heavy).A, A)
    with pytest.raises(TypeError, match=r"^model = 'beaver' must be a BeaverModel"):
        bc.linearize(lin_point, model="beaver")  # type: ignore[arg-type]


# -- bounded reading of linear model files (issue 17, audit lin-zip-bomb*, lin-text) -----------------------------
def _npy_header(shape: tuple[int, ...], descr: str = "<f8") -> bytes:
    """The .npy header of an array of ``shape``, as numpy writes it (format 1.0)."""
    out = io.BytesIO()
    np.lib.format.write_array_header_1_0(out, {"descr": descr, "fortran_order": False, "shape": shape})
    return out.getvalue()


def _archive(path: Path, members: dict[str, bytes], compression: int = zipfile.ZIP_STORED) -> Path:
    with zipfile.ZipFile(path, "w", compression=compression) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return path


def _encrypted(path: Path) -> Path:
    """``path`` with the "encrypted" flag set on every member in the archive's central directory."""
    data = bytearray(path.read_bytes())
    at = data.find(b"PK\x01\x02")
    while at >= 0:
        data[at + 8] |= 0x1
        at = data.find(b"PK\x01\x02", at + 4)
    path.write_bytes(bytes(data))
    return path


def _peak_bytes(call) -> int:  # type: ignore[no-untyped-def]
    """Peak of the memory Python and numpy allocate during ``call()`` (tracemalloc)."""
    import tracemalloc

    tracemalloc.start()
    with contextlib.suppress(bc.errors.LinearModelFileError):
        call()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak


def test_a_zip_bomb_is_refused_before_anything_is_inflated(saved: dict[str, np.ndarray], tmp_path: Path) -> None:
    from beaver_cas.linearize import MAX_ARRAY_BYTES, MAX_FILE_BYTES

    assert MAX_FILE_BYTES == MAX_ARRAY_BYTES == 64 << 20
    # a header declaring A as 20000 x 20000 float64 (3.2 GB) over a few bytes of data (the audit's file was 3 MB)
    bomb = _archive(tmp_path / "bomb.npz", {"A.npy": _npy_header((20000, 20000)) + bytes(64)})
    declared = r"A declares shape \(20000, 20000\) of float64 \(3200000000 bytes \(2\.98 GiB\)\), beyond"
    with pytest.raises(bc.errors.LinearModelFileError, match=declared):
        bc.load_linear(bomb)
    # a deflated member that would inflate to 100 MiB from 100 KiB: its declared size is refused first
    inflated = {"A.npy": _npy_header((100 << 17,)) + bytes(100 << 20)}
    deflated = _archive(tmp_path / "deflated.npz", inflated, zipfile.ZIP_DEFLATED)
    assert deflated.stat().st_size < 1 << 20
    declared = r"its arrays declare 104857728 bytes \(100 MiB\) in all, more than the limit of 67108864 bytes"
    with pytest.raises(bc.errors.LinearModelFileError, match=declared):
        bc.load_linear(deflated)
    # the audit's bomb-extra: a valid model plus a huge array 'evil'; the unknown member is refused unread
    members = {f"{k}.npy": _npy_bytes(v) for k, v in saved.items()}
    extra = _archive(tmp_path / "extra.npz", {**members, "evil.npy": _npy_header((20000, 20000)) + bytes(64)})
    listed = r"arrays \['A', 'B', 'C', 'D', 'evil', 'meta', 'u', 'x'\], expected A, B, C, D, meta \(and x, u\)"
    with pytest.raises(bc.errors.LinearModelFileError, match=listed):
        bc.load_linear(extra)
    for path in (bomb, deflated, extra):  # nothing near the declared sizes is ever allocated
        assert _peak_bytes(lambda p=path: bc.load_linear(p)) < 4 << 20


def _npy_bytes(array: np.ndarray) -> bytes:
    out = io.BytesIO()
    np.save(out, array)
    return out.getvalue()


def test_damaged_or_foreign_archives_are_linear_model_file_errors(saved: dict[str, np.ndarray], tmp_path: Path) -> None:
    members = {f"{k}.npy": _npy_bytes(v) for k, v in saved.items()}
    good = _archive(tmp_path / "good.npz", members)
    assert bc.load_linear(good)[0].state_labels == ["V", "alpha"]
    squeezed = tmp_path / "squeezed.npz"
    np.savez_compressed(squeezed, **saved)  # a deflated archive is read too
    assert bc.load_linear(squeezed)[0].output_labels == ["V", "alpha", "nz"]
    garbled = {**members, "A.npy": b"\x93NUMPY\x01\x00" + (16).to_bytes(2, "little") + b"{'descr': '<f8', ("}
    cases = {
        "encrypted": (_encrypted(_archive(tmp_path / "enc.npz", members)), r"A\.npy is encrypted"),
        "bzip2": (_archive(tmp_path / "bz2.npz", members, zipfile.ZIP_BZIP2), r"uses compression method 12; only"),
        "garbled header": (_archive(tmp_path / "garbled.npz", garbled), r"file .*: A has no readable \.npy header"),
        "format 3.0": (
            _archive(tmp_path / "v3.npz", {**members, "A.npy": b"\x93NUMPY\x03\x00" + bytes(64)}),
            r"A is an \.npy array of format \(3, 0\); formats 1\.0 and 2\.0 are read",
        ),
        "short data": (
            _archive(tmp_path / "short.npz", {**members, "A.npy": _npy_header((2, 2)) + bytes(8)}),
            r"A holds 8 bytes of data where its header declares 32",
        ),
        "long data": (
            _archive(tmp_path / "long.npz", {**members, "A.npy": _npy_bytes(saved["A"]) + bytes(8)}),
            r"A holds 33 bytes of data where its header declares 32",
        ),
        "structured": (
            _archive(tmp_path / "rec.npz", {**members, "A.npy": _npy_bytes(np.zeros(2, "f8,f8"))}),
            r"A has the structured dtype",
        ),
        "not .npy": (_archive(tmp_path / "name.npz", {**members, "readme.txt": b"hello"}), r"'readme\.txt'"),
    }
    for path, message in cases.values():
        with pytest.raises(bc.errors.LinearModelFileError, match=message):
            bc.load_linear(path)


def test_a_text_file_is_not_called_pickled_data(tmp_path: Path) -> None:
    text = tmp_path / "lin_text.npz"
    text.write_text("A B C D\n1 2 3 4\n")
    with pytest.raises(bc.errors.LinearModelFileError) as info:
        bc.load_linear(text)
    reason = "not a beaver_cas linear model file (an .npz of save_linear): a text file, not an .npz archive"
    assert str(info.value) == f"{text}: {reason}"
    assert "pickle" not in str(info.value)
