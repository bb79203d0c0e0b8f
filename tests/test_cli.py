"""The command-line interface: its results, and that a user's mistake is one line and an exit status."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner, Result
from hypothesis import given
from hypothesis import strategies as st

import beaver_cas as bc
from beaver_cas import cli
from beaver_cas.cli import main

TRIM_OPTIONS = {"--V": "50", "--H": "100", "--gamma-deg": "1", "--pz": "20", "--turn-rate-deg": "3",
                "--radius": "800", "--phi-deg": "10", "--pull-up-rate-deg": "2", "--roll-rate-deg": "5",
                "--roll-axis": "body", "--sideslip-deg": "3", "--flaps-deg": "10", "--n": "1800",
                "--psi-deg": "0"}  # fmt: skip
"""Every trim-condition option with a valid value (--n and --psi-deg at their defaults, given explicitly)."""


@pytest.fixture(scope="module")
def trim_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("trim") / "t.json"
    bc.trim(bc.WingsLevel(V=45.0, H=1000.0)).save(path)
    return path


def invoke(*args: object) -> Result:
    return CliRunner().invoke(main, [str(a) for a in args])


def error_line(result: Result, exit_code: int) -> str:
    """The one "Error:" line of a refused command, after checking that no exception escaped."""
    assert isinstance(result.exception, SystemExit), result.exception
    assert result.exit_code == exit_code, result.output
    assert "Traceback" not in result.output
    errors = [line for line in result.output.splitlines() if line.startswith("Error:")]
    assert len(errors) == 1, result.output
    return errors[0]


def test_model_json_lists_data_and_signals() -> None:
    result = invoke("model", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert [s["name"] for s in data["states"]] == list(bc.BeaverModel.state_names)
    assert len(data["inputs"]) == 12 and len(data["outputs"]) == len(bc.OUTPUTS)
    assert data["aircraft"]["m"] == 2288.231 and data["aircraft"]["aero"]["CYbdot"] == -0.16
    assert data["aircraft"]["fingerprint"] == bc.Aircraft.beaver().fingerprint


def test_model_tables_and_tour(tmp_path: Path) -> None:
    result = invoke("model")
    assert result.exit_code == 0 and "P_kW" in result.output and "Cmq" in result.output
    png = tmp_path / "tour.png"
    tour = invoke("tour", "--plot", png)
    assert tour.exit_code == 0, tour.output
    assert "short period" in tour.output and "Elevator doublet" in tour.output and png.stat().st_size > 10_000
    assert "Trim: WingsLevel(V=45, H=609.6" in tour.output and "qdyn" in tour.output


def test_python_dash_m_entry_point() -> None:
    out = subprocess.run([sys.executable, "-m", "beaver_cas", "--help"], capture_output=True, text=True, check=True)
    assert "tour" in out.stdout and "model" in out.stdout


@pytest.mark.parametrize(
    ("args", "option", "value"),
    [
        (["--flaps-deg", "80"], "--flaps-deg", "80"),  # beyond the 40 deg flap limit
        (["--pz", "99"], "--pz", "99"),  # beyond the 36 "Hg manifold pressure limit
        (["--n", "-5"], "--n", "-5"),  # a negative engine speed
        (["--V", "-1"], "--V", "-1"),
        (["--H", "nan"], "--H", "nan"),
        (["--radius", "0"], "--radius", "0"),
        (["--roll-rate-deg", "5", "--roll-axis", "body", "--H", "inf"], "--H", "inf"),
    ],
)
def test_trim_limits_are_usage_errors_naming_the_option(args: list[str], option: str, value: str) -> None:
    line = error_line(invoke("trim", *args), 2)
    assert line.startswith(f"Error: Invalid value for '{option}':") and value in line


def test_an_impossible_trim_is_refused_with_exit_1() -> None:
    # A 90 deg/s coordinated turn at 45 m/s needs a bank of atan(V psidot / g) = 76 deg and n = 4.1 g:
    # far beyond the elevator and the engine.
    line = error_line(invoke("trim", "--H", "1000", "--turn-rate-deg", "90"), 1)
    assert line.startswith("Error: TrimError: cannot trim SteadyTurn(")


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["--t-final", "0"], "--t-final"),
        (["--t-final", "-1"], "--t-final"),
        (["--t-final", "nan"], "--t-final"),
        (["--t-final", "inf"], "--t-final"),
        (["--t-final", "1e-12"], "--dt"),  # the default dt = 0.01 s is longer than the run
        (["--dt", "0"], "--dt"),
        (["--dt", "-0.1"], "--dt"),
        (["--t-final", "1", "--dt", "2"], "--dt"),
    ],
)
def test_simulate_times_are_checked_first(trim_file: Path, args: list[str], option: str,
                                          monkeypatch: pytest.MonkeyPatch) -> None:  # fmt: skip
    monkeypatch.setattr(cli, "simulate", _must_not_run)
    line = error_line(invoke("simulate", "--trim", trim_file, *args), 2)
    assert line.startswith(f"Error: Invalid value for '{option}':"), line


def test_too_many_steps_are_a_usage_error(trim_file: Path) -> None:
    line = error_line(invoke("simulate", "--trim", trim_file, "--t-final", "1", "--dt", "1e-12"), 2)
    assert line.startswith("Error: Invalid value for '--t-final':") and "dt = 1e-12" in line, line


def _must_not_run(*args: object, **kwargs: object) -> None:
    raise AssertionError("the computation ran before the options were checked")


def _bad_trim_files(folder: Path) -> dict[str, Path]:
    files = {"binary": folder / "binary.json", "empty": folder / "empty.json", "nested": folder / "nested.json",
             "not a trim": folder / "list.json", "edited": folder / "edited.json"}  # fmt: skip
    files["binary"].write_bytes(bytes(range(256)) * 4)
    files["empty"].write_text("")
    files["nested"].write_text("[" * 100_000)
    files["not a trim"].write_text("[1, 2, 3]")
    return files


@pytest.mark.parametrize("kind", ["binary", "empty", "nested", "not a trim", "edited"])
def test_a_bad_trim_file_is_a_usage_error_naming_trim(kind: str, trim_file: Path, tmp_path: Path) -> None:
    files = _bad_trim_files(tmp_path)
    files["edited"].write_text(trim_file.read_text().replace('"V": 45.0', '"V": 46.0'))
    for command in ("simulate", "linearize"):
        line = error_line(invoke(command, "--trim", files[kind]), 2)
        assert line.startswith("Error: Invalid value for '--trim':") and files[kind].name in line, line


@pytest.mark.parametrize("kind", ["folder", "missing"])
def test_a_trim_path_that_is_no_file_is_a_usage_error(kind: str, tmp_path: Path) -> None:
    path = tmp_path if kind == "folder" else tmp_path / "missing.json"
    line = error_line(invoke("simulate", "--trim", path), 2)
    assert line.startswith("Error: Invalid value for '--trim':") and str(path) in line


@pytest.mark.parametrize(("content", "reason"), [(b"\xff\xfe\x00binary", "UTF-8"), (b"name = 'x'\n", "missing")])
def test_a_bad_aircraft_file_is_a_usage_error_naming_aircraft(tmp_path: Path, content: bytes, reason: str) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_bytes(content)
    line = error_line(invoke("model", "--aircraft", bad), 2)
    assert line.startswith("Error: Invalid value for '--aircraft':") and "bad.toml" in line and reason in line


@pytest.mark.parametrize(
    ("command", "option"),
    [("trim", "--out"), ("linearize", "--out"), ("linearize", "--plot"), ("simulate", "--plot"),
     ("simulate", "--csv"), ("tour", "--plot")],  # fmt: skip
)
@pytest.mark.parametrize("where", ["missing folder", "under a file"])
def test_output_paths_are_checked_before_the_computation(command: str, option: str, where: str, tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:  # fmt: skip
    monkeypatch.setattr(cli, "trim", _must_not_run)
    (tmp_path / "a_file").write_text("")
    folder = tmp_path / ("no_such_folder" if where == "missing folder" else "a_file")
    path = folder / "out.png"
    line = error_line(invoke(command, option, path), 2)
    assert line.startswith(f"Error: Invalid value for '{option}':") and f"'{path}'" in line and str(folder) in line
    assert not folder.is_dir()


def test_codegen_folder_under_a_file_is_refused(tmp_path: Path) -> None:
    (tmp_path / "a_file").write_text("")
    line = error_line(invoke("codegen", "--out", tmp_path / "a_file" / "c"), 2)
    assert line.startswith("Error: Invalid value for '--out':") and "is a file, not a folder" in line


def test_a_plot_needs_a_plot_file_type(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(cli, "trim", _must_not_run)
    line = error_line(invoke("linearize", "--plot", tmp_path / "poles.txt"), 2)
    assert line.startswith("Error: Invalid value for '--plot':") and "'.txt'" in line and ".png" in line


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into a read-only folder")
def test_an_unwritable_folder_is_refused(tmp_path: Path) -> None:
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    line = error_line(invoke("trim", "--out", locked / "t.json"), 2)
    assert line.startswith("Error: Invalid value for '--out':") and "not writable" in line


@given(st.sets(st.sampled_from(sorted(TRIM_OPTIONS)), min_size=1))
def test_trim_options_with_a_trim_file_are_refused_and_named(trim_file: Path, options: set[str]) -> None:
    args = [a for name in sorted(options) for a in (name, TRIM_OPTIONS[name])]
    line = error_line(invoke("simulate", "--trim", trim_file, *args), 2)
    named = line.split(", so ")[1].split(" would be ignored")[0].split(", ")
    assert set(named) == options


def test_a_trim_file_alone_is_accepted(trim_file: Path) -> None:
    result = invoke("linearize", "--trim", trim_file, "--states", "symmetric")
    assert result.exit_code == 0, result.output
    assert "states:  V, alpha, q, theta" in result.output


@pytest.mark.parametrize(
    ("args", "option", "needed"),
    [(["trim", "--roll-axis", "body"], "--roll-axis", "--roll-rate-deg"),
     (["trim", "--roll-axis", "stability"], "--roll-axis", "--roll-rate-deg"),  # the default, given explicitly
     (["simulate", "--seed", "3"], "--seed", "--turbulence")],  # fmt: skip
)
def test_an_option_without_the_one_it_needs_is_refused(args: list[str], option: str, needed: str,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:  # fmt: skip
    monkeypatch.setattr(cli, "trim", _must_not_run)
    line = error_line(invoke(*args), 2)
    assert line.startswith("Error:") and f"{option} only acts together with {needed}" in line


@pytest.mark.parametrize(
    ("args", "option"),
    [(["--input", "xx=step:1:0"], "--input"), (["--input", "de=step:2x:1"], "--input"),
     (["--xfix", "foo"], "--xfix"), (["--wind", "10@x"], "--wind"), (["--shear", "-10@270"], "--shear"),
     (["--turbulence", "-1"], "--turbulence")],  # fmt: skip
)
def test_bad_simulate_values_name_the_option(trim_file: Path, args: list[str], option: str) -> None:
    line = error_line(invoke("simulate", "--trim", trim_file, "--t-final", "1", *args), 2)
    assert line.startswith(f"Error: Invalid value for '{option}':"), line


@pytest.mark.parametrize(
    ("args", "option"),
    [(["linearize", "--states", "V,foo"], "--states"), (["linearize", "--outputs", "nope"], "--outputs"),
     (["codegen", "--functions", "foo"], "--functions")],  # fmt: skip
)
def test_bad_names_are_usage_errors_naming_the_option(tmp_path: Path, args: list[str], option: str) -> None:
    extra = ["--out", tmp_path / "c"] if args[0] == "codegen" else ["--H", "1000"]
    line = error_line(invoke(*args, *extra), 2)
    assert line.startswith(f"Error: Invalid value for '{option}':") and ("foo" in line or "nope" in line)


def test_a_run_that_stops_early_writes_its_outputs_and_exits_1(tmp_path: Path) -> None:
    # A 10 deg trailing-edge-down elevator step from 20 m dives the aircraft into the ground well within 20 s.
    csv = tmp_path / "run.csv"
    line = error_line(invoke("simulate", "--H", "20", "--t-final", "20", "--input", "de=step:10deg:0.5",
                             "--csv", csv), 1)  # fmt: skip
    assert line.startswith("Error: the run stopped early: H") and f"{csv} holds the run up to there" in line
    stop = float(re.search(r"at t = ([0-9.]+) s", line)[1])  # type: ignore[index]
    frame = pd.read_csv(csv, index_col=0)
    # Falling 20 m takes at least 0.5 s after the step at 0.5 s even at 45 m/s straight down.
    assert 0.9 < stop < 20.0 and 0.0 <= stop - frame.index[-1] <= 0.0101  # the last point before the ground
    assert frame["H [m]"].iloc[0] == pytest.approx(20.0) and abs(frame["H [m]"].iloc[-1]) < 1.0


def test_an_error_from_outside_beaver_cas_is_not_disguised(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(*args: object, **kwargs: object) -> None:
        raise TypeError("a bug, not a user's value")

    monkeypatch.setattr(cli, "trim", broken)
    result = invoke("trim", "--H", "1000")
    assert isinstance(result.exception, TypeError) and result.exit_code == 1


def test_a_numpy_error_inside_beaver_cas_code_is_not_disguised(monkeypatch: pytest.MonkeyPatch) -> None:
    namespace = {"__name__": "beaver_cas.broken", "np": np}
    exec("def broken(*args, **kwargs):\n    np.zeros(2)[:] = np.ones(3)\n", namespace)  # a bug, not a check
    monkeypatch.setattr(cli, "trim", namespace["broken"])
    result = invoke("trim", "--H", "1000")
    assert isinstance(result.exception, ValueError) and "broadcast" in str(result.exception)


@pytest.mark.filterwarnings("default::beaver_cas.errors.ValidityWarning")
def test_a_validity_warning_is_one_line() -> None:
    result = CliRunner().invoke(main, ["trim", "--V", "60", "--H", "1000"])
    assert result.exit_code == 0, result.output
    warned = [line for line in result.stderr.splitlines() if "ValidityWarning" in line]
    assert len(warned) == 1 and warned[0].startswith("Warning: ValidityWarning: V = 60")
    assert "trim.py" not in result.stderr


@pytest.mark.parametrize(
    ("args", "option"),
    [(["trim", "--flaps-deg", "80"], "--flaps-deg"), (["simulate", "--trim", "NESTED"], "--trim"),
     (["model", "--aircraft", "BINARY"], "--aircraft"), (["simulate", "--t-final", "-1"], "--t-final")],  # fmt: skip
)
def test_a_real_process_prints_no_traceback(tmp_path: Path, args: list[str], option: str) -> None:
    (tmp_path / "nested.json").write_text("[" * 100_000)
    (tmp_path / "binary.toml").write_bytes(bytes(range(256)))
    argv = [{"NESTED": "nested.json", "BINARY": "binary.toml"}.get(a, a) for a in args]
    out = subprocess.run([sys.executable, "-m", "beaver_cas", *argv], capture_output=True, text=True, cwd=tmp_path,
                         timeout=120)  # fmt: skip
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert out.stderr.splitlines()[-1].startswith(f"Error: Invalid value for '{option}':")
