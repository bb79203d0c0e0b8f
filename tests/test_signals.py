"""Command-line signals (signals.parse) and the argument checks of the signal constructors."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from beaver_cas import signals as sig

DEG = math.pi / 180.0


@pytest.mark.parametrize("name", ["de", "da", "dr", "df"])
def test_an_angle_amplitude_without_unit_is_refused(name: str) -> None:
    # 2 bare would be 2 rad = 115 deg of elevator: the message asks for the unit.
    with pytest.raises(ValueError, match=rf"{name} is an angle.*needs a unit: 2deg or 0\.035rad") as info:
        sig.parse(f"{name}=doublet:2:1:2")
    assert "114.6 deg" in str(info.value)


@given(amplitude=st.floats(-90.0, 90.0), start=st.floats(0.0, 100.0))
def test_degrees_are_converted_and_radians_kept(amplitude: float, start: float) -> None:
    name, step = sig.parse(f"da=step:{amplitude!r}deg:{start!r}")
    assert name == "da"
    assert step.value([start + 1.0])[0] == pytest.approx(amplitude * math.pi / 180.0, rel=1e-15, abs=1e-300)
    assert step.value([start - 1.0])[0] == 0.0
    rad = amplitude * DEG
    assert sig.parse(f"dr=step:{rad!r}rad:{start!r}")[1].value([start + 1.0])[0] == rad


def test_parsed_kinds_match_the_constructors() -> None:
    assert sig.parse("de=doublet:2deg:1:2") == ("de", sig.doublet(2 * DEG, 1.0, 2.0))
    assert sig.parse(" df = ramp : 10deg : 1 : 4 ") == ("df", sig.ramp(10 * DEG, 1.0, 4.0))
    # 3-2-1-1 of 1 deg, steps of 0.5 s: +, +, +, −, −, +, −, then 0.
    levels = sig.parse("de=3211:1deg:0:0.5")[1].value([0.25 + 0.5 * k for k in range(8)])
    assert levels.tolist() == [DEG, DEG, DEG, -DEG, -DEG, DEG, -DEG, 0.0]
    # sine:A:frequency_hz:start — a quarter period of 0.5 Hz after the start is the crest.
    assert sig.parse("da=sine:1deg:0.5:2")[1].value([2.5])[0] == pytest.approx(DEG, rel=1e-15)


@pytest.mark.parametrize(
    ("text", "value"),
    [("n=step:100:1", 100.0), ("pz=step:1.5:3", 1.5), ("uw=pulse:-3:1:5", -3.0), ("theta_ref=step:0.1:0", 0.1)],
)
def test_other_inputs_and_names_take_a_bare_number(text: str, value: float) -> None:
    assert sig.parse(text)[1].value([3.5])[0] == value


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("n=step:100deg:1", r"n is not an angle input \(de, da, dr, df\).*takes no deg; give a bare number in RPM"),
        ("pz=step:2rad:1", r'takes no rad; give a bare number in "Hg'),
        ("ww=step:1deg:0", r"takes no deg; give a bare number in m/s"),
        ("de=wobble:1:2", r"unknown kind 'wobble'; valid: step, pulse, doublet, ramp, sine, 3211"),
        ("de=step:twodeg:1", r"amplitude 'twodeg' is not a number"),
        ("de step:1deg:1", r"expected name=kind:amplitude:start"),
        ("de=doublet:1deg:1", r"doublet takes 3 numbers"),
        ("de=3211:1deg:1", r"3211 takes amplitude:start:step_duration"),
        ("de=pulse:1deg:1:-2", r"duration = -2\.0 must be a finite number > 0"),
        ("de=step:1deg:x", r"could not convert"),
    ],
)
def test_bad_command_line_signals_are_refused(text: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        sig.parse(text)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: sig.step(math.inf), r"^amplitude = inf must be a finite number$"),
        (lambda: sig.step(1.0, start=True), r"^start = True must be a finite number$"),
        (lambda: sig.pulse(1.0, 0.0, 0.0), r"^duration = 0\.0 must be a finite number > 0$"),
        (lambda: sig.ramp(1.0, 0.0, math.nan), r"^duration = nan must be a finite number > 0$"),
        (lambda: sig.sine(1.0, -2.0), r"^frequency_hz = -2\.0 must be a finite number > 0$"),
        (lambda: sig.multistep([1.0, "x"], 0.0, 1.0), r"^amplitudes\[1\] = 'x' must be a finite number$"),
        (lambda: sig.multistep([1.0], 0.0, -1.0), r"^step_duration = -1\.0 must be a finite number > 0$"),
    ],
)
def test_constructors_refuse_bad_numbers_by_name(call, message: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match=message):
        call()
