"""The type checker over src/: the modules that type-check stay so (mypy, configured in pyproject.toml)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

api = pytest.importorskip("mypy.api")

ROOT = Path(__file__).resolve().parents[1]
CLEAN = (
    "_build",
    "_fastcall",
    "_ops",
    "_rk4",
    "_types",
    "aerodynamics",
    "atmosphere",
    "environment",
    "eom",
    "forces",
    "kinematics",
    "model",
    "propulsion",
    "variables",
)
"""Modules that mypy passes; add a module once it is clean, until the list is the whole package."""


@pytest.fixture(scope="module")
def mypy(tmp_path_factory: pytest.TempPathFactory) -> Callable[..., tuple[str, int]]:
    """Run mypy on files with the project's configuration and one cache for the module: (report, exit status)."""
    cache = str(tmp_path_factory.mktemp("mypy_cache"))

    def run(*files: str) -> tuple[str, int]:
        report, errors, status = api.run(["--config-file", str(ROOT / "pyproject.toml"), "--cache-dir", cache, *files])
        return report + errors, status

    return run


def test_clean_modules_type_check(mypy: Callable[..., tuple[str, int]]) -> None:
    report, status = mypy(*(str(ROOT / "src" / "beaver_cas" / f"{name}.py") for name in CLEAN))
    assert status == 0, report


def test_checker_finds_a_wrong_argument(mypy: Callable[..., tuple[str, int]], tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("from beaver_cas.kinematics import body_velocity\n\nbody_velocity('45', 0.1, 0.0)\n")
    report, status = mypy(str(bad))
    assert status == 1 and "bad.py:3: error" in report and "[arg-type]" in report, report
