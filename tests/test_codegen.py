"""Exported C code: compiles with plain gcc, loads with casadi.external, matches the Python model."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from click.testing import CliRunner

import beaver_cas as bc
from beaver_cas._build import build_library, compile_library, load_external
from beaver_cas.cli import main
from beaver_cas.codegen import EXAMPLE_CONDITION, EXAMPLE_POINT_FILE

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("export")
    bc.export(out, point=bc.trim(EXAMPLE_CONDITION))
    return out


@pytest.fixture(scope="module")
def library(exported: Path) -> Path:
    return compile_library(exported, exported / "libbeaver.so")


def random_points(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    lo = np.array([35, -0.1, -0.3, -1, -1, -1, -3, -0.5, -1, -1e4, -1e4, 0])
    hi = np.array([55, 0.3, 0.3, 1, 1, 1, 3, 0.5, 1, 1e4, 1e4, 3000])
    ulo = np.array([-0.3, -0.3, -0.3, 0, 1500, 10, -10, -10, -5, -2, -2, -2])
    uhi = np.array([0.3, 0.3, 0.3, 0.6, 2300, 36, 10, 10, 5, 2, 2, 2])
    return lo + (hi - lo) * rng.random((n, 12)), ulo + (uhi - ulo) * rng.random((n, 12))


def rk4_step(model: bc.BeaverModel, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    """Classic RK4 of model.f, written in the test (batched over columns)."""
    f = lambda z: np.asarray(model.f(z, u))  # noqa: E731
    k1 = f(x)
    k2 = f(x + dt / 2 * k1)
    k3 = f(x + dt / 2 * k2)
    k4 = f(x + dt * k3)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def test_generated_code_has_no_dynamic_allocation(exported: Path) -> None:
    source = (exported / "beaver.c").read_text()
    assert "malloc" not in source and "calloc" not in source and "new " not in source
    sizes = (exported / "beaver_sizes.h").read_text()
    assert "#define BEAVER_STEP_SZ_W" in sizes and "#define BEAVER_F_SZ_ARG 2" in sizes
    readme = (exported / "README.md").read_text()
    assert "gcc -O2 *.c -lm" in readme and "| `beaver_jac_f` |" in readme
    assert "beaver_step(arg, res, iw, w, 0)" in (exported / "main.c").read_text()


def test_compiled_functions_match_the_python_model(library: Path, model: bc.BeaverModel) -> None:
    X, U = random_points(1000)
    for name, reference in (("f", model.f), ("outputs", model.outputs)):
        ext = ca.external("beaver_" + name, str(library))
        got, want = np.asarray(ext(X.T, U.T)), np.asarray(reference(X.T, U.T))
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    jac = ca.external("beaver_jac_f", str(library))
    x, u = ca.SX.sym("x", 12), ca.SX.sym("u", 12)
    exact = ca.Function("exact", [x, u], [ca.jacobian(model.f(x, u), x), ca.jacobian(model.f(x, u), u)])
    for k in range(0, 1000, 10):
        for got, want in zip(jac(X[k], U[k]), exact(X[k], U[k])):
            got, want = np.asarray(got), np.asarray(want)
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(want).max()))
    step = ca.external("beaver_step", str(library))
    for dt in (0.01, 0.05):
        got = np.asarray(step(X.T, U.T, dt))
        want = rk4_step(model, X.T, U.T, dt)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-10)


def test_example_builds_and_runs(exported: Path, model: bc.BeaverModel, tmp_path: Path) -> None:
    exe = tmp_path / "beaver"
    subprocess.run(["gcc", "-O2", *map(str, exported.glob("*.c")), "-lm", "-o", str(exe)], check=True)
    lines = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.splitlines()
    assert len(lines) == 6 and lines[0].startswith("t=0.00")
    printed = np.array([[float(v) for v in line.split()[1:]] for line in lines])
    point = bc.trim(bc.codegen.EXAMPLE_CONDITION)
    np.testing.assert_array_equal(printed[0], point.x)
    x = point.x.copy()
    for k in range(1, 501):
        x = rk4_step(model, x[:, None], point.u[:, None], 0.01)[:, 0]
        if k % 100 == 0:
            np.testing.assert_allclose(printed[k // 100], x, rtol=1e-11, atol=1e-9)


def test_compiled_model_is_cached(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, model: bc.BeaverModel) -> None:
    monkeypatch.setenv("BEAVER_CAS_CACHE", str(tmp_path / "cache"))
    first = bc.compiled_model()
    stamp = first.library.stat().st_mtime_ns
    second = bc.compiled_model()
    assert second.library == first.library and second.library.stat().st_mtime_ns == stamp
    x, u = random_points(5, 3)
    np.testing.assert_allclose(np.asarray(second.f(x.T, u.T)), np.asarray(model.f(x.T, u.T)), rtol=1e-12)
    assert len(list((tmp_path / "cache").iterdir())) == 1  # no temporary folder left behind


def test_cli_codegen(tmp_path: Path) -> None:
    result = CliRunner().invoke(main, ["codegen", "--out", str(tmp_path / "c"), "--functions", "f,outputs"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "c" / "beaver.c").exists() and not (tmp_path / "c" / "main.c").exists()
    bad = CliRunner().invoke(main, ["codegen", "--out", str(tmp_path / "d"), "--functions", "g"])
    assert bad.exit_code == 2 and "unknown function 'g'" in bad.output


def test_compiled_simulation_matches_the_vm(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("BEAVER_CAS_CACHE", str(tmp_path / "cache"))
    point = bc.trim(bc.WingsLevel(45.0, 1000.0))
    kwargs = {
        "inputs": {"de": bc.signals.doublet(0.03, 1.0, 2.0)},
        "wind": bc.BoundaryLayerWind(5.0, 90.0),
        "turbulence": bc.Dryden(),
        "seed": 4,
        "dt": 0.05,
    }
    vm = bc.simulate(point, 10.0, **kwargs)  # type: ignore[arg-type]
    compiled = bc.simulate(point, 10.0, compiled=True, **kwargs)  # type: ignore[arg-type]
    np.testing.assert_allclose(compiled.x, vm.x, rtol=1e-9, atol=1e-9)
    assert any(p.suffix == ".so" for p in (tmp_path / "cache").iterdir())  # the compiled run used the cache


def _square(name: str) -> ca.Function:
    x = ca.SX.sym("x")
    return ca.Function(name, [x], [x**2 + 1.0])


def test_prefixed_symbols_and_one_function_name(tmp_path: Path, model: bc.BeaverModel) -> None:
    out = tmp_path / "c"
    paths = bc.export(out, functions="jac_f", prefix="ac1_")  # a str is one function name
    assert set(paths) == {"source", "header", "sizes", "readme"} and not (out / "main.c").exists()
    sizes = (out / "beaver_sizes.h").read_text()
    assert "#define AC1_JAC_F_SZ_W" in sizes and "BEAVER" not in sizes and "STEP" not in sizes
    assert "| `ac1_jac_f` |" in (out / "README.md").read_text()
    lib = compile_library(out, tmp_path / "libac1.so")
    table = subprocess.run(["nm", "-D", "--defined-only", str(lib)], capture_output=True, text=True, check=True)
    symbols = [line.split()[-1] for line in table.stdout.splitlines() if line.strip()]
    assert "ac1_jac_f" in symbols and all(s.startswith("ac1_") for s in symbols), symbols
    jac = ca.external("ac1_jac_f", str(lib))
    x, u = ca.SX.sym("x", 12), ca.SX.sym("u", 12)
    exact = ca.Function("exact", [x, u], [ca.jacobian(model.f(x, u), x), ca.jacobian(model.f(x, u), u)])
    X, U = random_points(3, 7)
    for k in range(3):
        for got, want in zip(jac(X[k], U[k]), exact(X[k], U[k])):
            np.testing.assert_allclose(np.asarray(got), np.asarray(want), rtol=1e-12, atol=1e-12)


def test_export_arguments_are_validated(tmp_path: Path) -> None:
    import dataclasses

    from beaver_cas.trim import AircraftMismatchError

    out = tmp_path / "never"
    for prefix in ("1a", "a-b", "a b", "é_"):
        with pytest.raises(ValueError, match=rf"prefix = '{prefix}' is not the start of a C identifier"):
            bc.export(out, prefix=prefix)
    with pytest.raises(TypeError, match="prefix = 3 must be a str"):
        bc.export(out, prefix=3)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="functions = 42 must be a function name"):
        bc.export(out, functions=42)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="unknown function 'j'"):
        bc.export(out, functions=list("jac_f"))
    with pytest.raises(ValueError, match="names a function more than once"):
        bc.export(out, functions=["f", "f"])
    with pytest.raises(ValueError, match="at least one"):
        bc.export(out, functions=[])
    with pytest.raises(TypeError, match="model = 'beaver' must be a BeaverModel"):
        bc.export(out, model="beaver")  # type: ignore[arg-type]
    point = bc.trim(bc.WingsLevel(45.0, 1000.0))
    with pytest.raises(ValueError, match="point is the start of the example main.c, which needs 'step'"):
        bc.export(out, functions="f", point=point)
    heavy = bc.BeaverModel(dataclasses.replace(bc.Aircraft.beaver(), m=2600.0))
    with pytest.raises(AircraftMismatchError):
        bc.export(out, heavy, point=point)
    # The bundled example point is the Beaver's: another aircraft's export needs its own point.
    with pytest.raises(AircraftMismatchError, match=r"example_point\.json is the trim of WingsLevel\(V=45.* point="):
        bc.export(out, heavy)
    assert not out.exists()  # nothing written by a refused export


def test_example_starts_from_the_given_point(tmp_path: Path) -> None:
    point = bc.trim(bc.SteadyTurn(40.0, 1500.0, turn_rate=0.05))
    paths = bc.export(tmp_path, functions=["step"], prefix="", point=point)
    main_c = paths["example"].read_text()
    arrays = {}
    for name in ("x0", "u0"):
        body = main_c.split(f"{name}[12] = {{")[1].split("}")[0]
        arrays[name] = np.array([float(v) for v in body.split(",")])
    np.testing.assert_array_equal(arrays["x0"], point.x)
    np.testing.assert_array_equal(arrays["u0"], point.u)
    assert "(step(arg, res, iw, w, 0)" in main_c and "STEP_SZ_W" in main_c and "SteadyTurn(V=40" in main_c
    x, u = point.x.copy(), point.u.copy()
    x[0] = 38.0
    bc.export(tmp_path, functions=["step"], point=(x, u))
    assert (
        "38.0, " in (tmp_path / "main.c").read_text()
        and "the given state and input" in (tmp_path / "main.c").read_text()
    )


def _carries_its_digest(library: Path) -> bool:
    """The cached-library format: the bytes, b'\\0beaver_cas-sha256:', then the SHA-256 of the bytes."""
    import hashlib

    data = library.read_bytes()
    return data[-51:-32] == b"\0beaver_cas-sha256:" and hashlib.sha256(data[:-51]).digest() == data[-32:]


def test_damaged_cached_libraries_are_rebuilt(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import hashlib
    import os

    # Damage is done only to files this process has not loaded: rewriting a loaded library in place
    # kills its users with SIGBUS (build_library itself always replaces files, never rewrites them).
    cache = tmp_path / "cache"
    monkeypatch.setenv("BEAVER_CAS_CACHE", str(cache))
    fns = [_square("bc_test_sq")]
    library = build_library(fns, "bc_test")
    good = library.read_bytes()
    assert _carries_its_digest(library)
    for damage in (good[: len(good) // 3], os.urandom(len(good)), good[:-1] + bytes([good[-1] ^ 1])):
        library.write_bytes(damage)  # truncated, overwritten, one bit of the digest flipped
        assert build_library(fns, "bc_test") == library and _carries_its_digest(library)
    library.write_bytes(good[: len(good) // 2])  # truncated: loading it would raise SIGBUS
    loaded, again = load_external(["bc_test_sq"], fns, "bc_test")
    assert again == library and float(loaded["bc_test_sq"](3.0)) == 10.0
    # Intact by its digest but not loadable: deleted and rebuilt once by load_external.
    other = [_square("bc_test_sq2")]
    library = build_library(other, "bc_test2")
    junk = os.urandom(4000)
    library.write_bytes(junk + b"\0beaver_cas-sha256:" + hashlib.sha256(junk).digest())
    assert build_library(other, "bc_test2") == library and library.stat().st_size == 4000 + 19 + 32
    loaded, again = load_external(["bc_test_sq2"], other, "bc_test2")
    assert again == library and float(loaded["bc_test_sq2"](2.0)) == 5.0 and _carries_its_digest(library)
    assert sorted(p.name for p in cache.iterdir()) == sorted({again.name, build_library(fns, "bc_test").name})


def test_concurrent_builds_of_one_library(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import threading
    from concurrent.futures import ThreadPoolExecutor

    cache = tmp_path / "cache"
    monkeypatch.setenv("BEAVER_CAS_CACHE", str(cache))
    barrier = threading.Barrier(3)

    def build(_: int) -> float:
        barrier.wait()
        loaded, _library = load_external(["bc_test_cube"], [_square("bc_test_cube")], "bc_cube")
        return float(loaded["bc_test_cube"](5.0))

    with ThreadPoolExecutor(3) as pool:
        assert list(pool.map(build, range(3))) == [26.0] * 3
    names = [p.name for p in cache.iterdir()]
    assert len(names) == 1 and names[0].startswith("libbc_cube_")  # no temporary file or folder left


def _bundled_example_file() -> dict:
    import json
    from importlib import resources

    return json.loads(resources.files("beaver_cas").joinpath(EXAMPLE_POINT_FILE).read_text(encoding="utf-8"))


def test_the_bundled_example_point_trims_the_model(model: bc.BeaverModel) -> None:
    # The file's numbers against the model itself, not against the file's own residual.
    data = _bundled_example_file()
    x, u = np.array(data["x"]), np.array(data["u"])
    assert data["aircraft_fingerprint"] == model.aircraft.fingerprint
    xdot = np.asarray(model.f(x, u)).ravel()
    assert np.max(np.abs(xdot[:6])) <= 1e-10
    # The condition it documents: wings level at 45 m/s and 609.6 m, flaps 0, 1800 RPM, no wind, steady and level.
    assert data["condition"]["kind"] == "WingsLevel" and bc.WingsLevel(45.0, 609.6) == EXAMPLE_CONDITION
    assert (x[0], x[11], u[3], u[4]) == (45.0, 609.6, 0.0, 1800.0)
    assert np.all(x[[3, 4, 5, 6, 8, 9, 10]] == 0.0) and np.all(u[6:] == 0.0)
    y = model.evaluate(x, u)
    assert abs(y["Hdot"]) <= 1e-9 and abs(y["gamma"]) <= 1e-10
    point = bc.codegen.example_point(model)
    np.testing.assert_array_equal(point.x, x)
    np.testing.assert_array_equal(point.u, u)
    assert point.condition == EXAMPLE_CONDITION and bc.codegen.example_point() is point  # loaded once per model


def test_export_with_its_defaults_builds_and_runs(model: bc.BeaverModel, tmp_path: Path) -> None:
    paths = bc.export(tmp_path / "c")  # no point: the bundled one, no trim at export time
    assert set(paths) == {"source", "header", "sizes", "readme", "example"}
    main_c = paths["example"].read_text()
    assert "example_point.json" in main_c and "WingsLevel(V=45" in main_c
    exe = tmp_path / "beaver"
    subprocess.run(["gcc", "-O2", *map(str, (tmp_path / "c").glob("*.c")), "-lm", "-o", str(exe)], check=True)
    lines = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.splitlines()
    assert len(lines) == 6 and lines[0].startswith("t=0.00")
    printed = np.array([[float(v) for v in line.split()[1:]] for line in lines])
    data = _bundled_example_file()
    x, u = np.array(data["x"]), np.array(data["u"])
    np.testing.assert_array_equal(printed[0], x)
    for k in range(1, 501):
        x = rk4_step(model, x[:, None], u[:, None], 0.01)[:, 0]
        if k % 100 == 0:
            np.testing.assert_allclose(printed[k // 100], x, rtol=1e-11, atol=1e-9)
    # A trim stays put: 5 s later the aircraft flies at 45 m/s, 609.6 m, 225 m further along its track.
    np.testing.assert_allclose(printed[-1][[0, 11]], [45.0, 609.6], atol=1e-9)
    assert np.hypot(printed[-1][9], printed[-1][10]) == pytest.approx(225.0, rel=1e-9)


def test_a_damaged_or_foreign_example_point_is_refused(model: bc.BeaverModel, tmp_path: Path) -> None:
    import dataclasses

    from beaver_cas.codegen import _verified_example

    good = bc.codegen.example_point(model)
    off = dataclasses.replace(good, u=good.u + np.r_[1e-3, np.zeros(11)])
    off.save(tmp_path / "off.json")  # elevator 1e-3 rad away from the trim: the model's q_dot is not 0
    with pytest.raises(bc.TrimFileError, match=r"off\.json: does not trim: the model gives q_dot"):
        _verified_example(tmp_path / "off.json", model)
    bc.trim(bc.WingsLevel(40.0, 1000.0), model).save(tmp_path / "other.json")
    with pytest.raises(bc.TrimFileError, match=r"other\.json: the example point is the trim of WingsLevel\(V=40"):
        _verified_example(tmp_path / "other.json", model)
