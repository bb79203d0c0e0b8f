"""The README's Python examples run as written."""

from __future__ import annotations

import re
import runpy
from pathlib import Path

import matplotlib
import pytest

README = Path(__file__).parent.parent / "README.md"


def test_readme_python_examples_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    matplotlib.use("Agg")
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert len(blocks) >= 3  # the tour of the API, closing a loop, the batch recipe (in this process)
    script = tmp_path / "examples.py"
    script.write_text("\n".join(blocks), encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    namespace = runpy.run_path(str(script), run_name="__main__")  # as a script: the Dask recipe's main guard runs
    assert (tmp_path / "turn.json").exists() and (tmp_path / "turn.png").stat().st_size > 10_000
    assert namespace["point"].residual <= 1e-10 and namespace["run"].stopped is None
    assert [name for _, name in namespace["approach"].events] == ["GS coupled", "LOC coupled"]
    assert len(namespace["runs"]) == 1000 and (tmp_path / "runs.parquet").exists()
