"""The type checker over src/: the package type-checks and stays so (mypy, configured in pyproject.toml)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

api = pytest.importorskip("mypy.api")

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "beaver_cas"
PENDING: tuple[str, ...] = ()
"""Top-level modules or subpackages of beaver_cas left out of the check while they are being restructured (none now:
batch joined when its restructuring landed)."""


def checked_files() -> list[Path]:
    """Every module of the package but those of `PENDING` (a module or a subpackage of that name)."""
    return sorted(p for p in PACKAGE.rglob("*.py") if _top(p.relative_to(PACKAGE).as_posix()) not in PENDING)


def _top(relative: str) -> str:
    """The top-level module or subpackage of beaver_cas that a file (path relative to the package) belongs to."""
    return relative.split("/")[0].removesuffix(".py")


@pytest.fixture(scope="module")
def mypy(tmp_path_factory: pytest.TempPathFactory) -> Callable[..., tuple[str, int]]:
    """Run mypy on files with the project's configuration and one cache for the module: (report, exit status).

    Imported modules are analysed for their types but their errors are not reported (``--follow-imports=silent``),
    so that a module of `PENDING` that the checked ones import does not fail the check.
    """
    cache = str(tmp_path_factory.mktemp("mypy_cache"))

    def run(*files: str) -> tuple[str, int]:
        args = ["--config-file", str(ROOT / "pyproject.toml"), "--cache-dir", cache, "--follow-imports=silent", *files]
        report, errors, status = api.run(args)
        return report + errors, status

    return run


def test_the_checked_files_are_the_package_but_the_pending_ones() -> None:
    files = {p.relative_to(PACKAGE).as_posix() for p in checked_files()}
    some = {"__init__.py", "_build.py", "model.py", "blocks.py", "batch/__init__.py", "cli/commands/linearize.py"}
    assert some <= files, files
    assert not any(_top(f) in PENDING for f in files), files
    assert all((PACKAGE / name).exists() or (PACKAGE / f"{name}.py").exists() for name in PENDING), PENDING


def test_the_package_type_checks(mypy: Callable[..., tuple[str, int]]) -> None:
    report, status = mypy(*(str(p) for p in checked_files()))
    assert status == 0, report


def test_checker_finds_a_wrong_argument(mypy: Callable[..., tuple[str, int]], tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("from beaver_cas.kinematics import body_velocity\n\nbody_velocity('45', 0.1, 0.0)\n")
    report, status = mypy(str(bad))
    assert status == 1 and "bad.py:3: error" in report and "[arg-type]" in report, report


def test_checker_finds_a_wrong_label_type(mypy: Callable[..., tuple[str, int]], tmp_path: Path) -> None:
    """A Controller takes any sequence of labels (a list is fine) but not a sequence of numbers."""
    bad = tmp_path / "labels.py"
    bad.write_text(
        "from beaver_cas.blocks import Controller\n\n"
        "Controller('k', [], ['a'], ['b'], None, lambda x, u: u)\n"
        "Controller('k', [], [1], ['b'], None, lambda x, u: u)\n"
    )
    report, status = mypy(str(bad))
    assert status == 1 and "labels.py:4: error" in report and "labels.py:3:" not in report, report
