"""The code keeps its style: ruff's lint rules and formatter (configured in pyproject.toml) pass on the tree."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
TREES = ("src", "tests", "bench", "examples")


def _ruff() -> list[str]:
    found = shutil.which("ruff", path=str(Path(sys.executable).parent)) or shutil.which("ruff")
    if found is None:
        pytest.skip("ruff is not installed (it is in the test extra)")
    return [found]


@pytest.mark.parametrize("command", [["check"], ["format", "--check"]], ids=["lint", "format"])
def test_ruff_passes(command: list[str]) -> None:
    result = subprocess.run([*_ruff(), *command, *TREES], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr


def test_no_formatter_escapes() -> None:
    """Formatting is the formatter's: no line opts out of it."""
    marker = "fmt: " + "skip"
    escapes = [
        f"{p}:{i}"
        for tree in TREES
        for p in (ROOT / tree).rglob("*.py")
        for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
        if marker in line
    ]
    assert not escapes, escapes
