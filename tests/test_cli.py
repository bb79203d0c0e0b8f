"""The command-line interface."""

from __future__ import annotations

import json
import subprocess
import sys

from click.testing import CliRunner

import beaver_cas as bc
from beaver_cas.cli import main


def test_model_json_lists_data_and_signals() -> None:
    result = CliRunner().invoke(main, ["model", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert [s["name"] for s in data["states"]] == list(bc.BeaverModel.state_names)
    assert len(data["inputs"]) == 12 and len(data["outputs"]) == len(bc.OUTPUTS)
    assert data["aircraft"]["m"] == 2288.231 and data["aircraft"]["aero"]["CYbdot"] == -0.16
    assert data["aircraft"]["fingerprint"] == bc.Aircraft.beaver().fingerprint


def test_model_tables_and_tour(tmp_path) -> None:  # type: ignore[no-untyped-def]
    result = CliRunner().invoke(main, ["model"])
    assert result.exit_code == 0 and "P_kW" in result.output and "Cmq" in result.output
    png = tmp_path / "tour.png"
    tour = CliRunner().invoke(main, ["tour", "--plot", str(png)])
    assert tour.exit_code == 0, tour.output
    assert "short period" in tour.output and "Elevator doublet" in tour.output and png.stat().st_size > 10_000
    assert "Trim: WingsLevel(V=45, H=609.6" in tour.output and "qdyn" in tour.output


def test_bad_aircraft_file_is_a_clear_cli_error(tmp_path) -> None:  # type: ignore[no-untyped-def]
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n")
    result = CliRunner().invoke(main, ["model", "--aircraft", str(bad)])
    assert result.exit_code == 1 and "AircraftDataError" in result.output and "missing section" in result.output


def test_python_dash_m_entry_point() -> None:
    out = subprocess.run([sys.executable, "-m", "beaver_cas", "--help"], capture_output=True, text=True, check=True)
    assert "tour" in out.stdout and "model" in out.stdout
