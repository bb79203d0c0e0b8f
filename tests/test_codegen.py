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
from beaver_cas.cli import main
from beaver_cas.codegen import compile_library

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("export")
    bc.export(out)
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
    assert "#define STEP_SZ_W" in sizes and "#define F_SZ_ARG 2" in sizes
    readme = (exported / "README.md").read_text()
    assert "gcc -O2 *.c -lm" in readme and "| `jac_f` |" in readme


def test_compiled_functions_match_the_python_model(library: Path, model: bc.BeaverModel) -> None:
    X, U = random_points(1000)
    for name, reference in (("f", model.f), ("outputs", model.outputs)):
        ext = ca.external(name, str(library))
        got, want = np.asarray(ext(X.T, U.T)), np.asarray(reference(X.T, U.T))
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    jac = ca.external("jac_f", str(library))
    x, u = ca.SX.sym("x", 12), ca.SX.sym("u", 12)
    exact = ca.Function("exact", [x, u], [ca.jacobian(model.f(x, u), x), ca.jacobian(model.f(x, u), u)])
    for k in range(0, 1000, 10):
        for got, want in zip(jac(X[k], U[k]), exact(X[k], U[k])):
            got, want = np.asarray(got), np.asarray(want)
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(want).max()))
    step = ca.external("step", str(library))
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
    kwargs = {"inputs": {"de": bc.signals.doublet(0.03, 1.0, 2.0)}, "wind": bc.BoundaryLayerWind(5.0, 90.0),
              "turbulence": bc.Dryden(), "seed": 4, "dt": 0.05}  # fmt: skip
    vm = bc.simulate(point, 10.0, **kwargs)  # type: ignore[arg-type]
    compiled = bc.simulate(point, 10.0, compiled=True, **kwargs)  # type: ignore[arg-type]
    np.testing.assert_allclose(compiled.x, vm.x, rtol=1e-9, atol=1e-9)
    assert any(p.name.startswith("libbeaver_sim_") for p in (tmp_path / "cache").iterdir())
