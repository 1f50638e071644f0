"""The fault spec language (sitl/faults/spec.py): what each good spec means, in integer us of
sim time, its canonical text reading back the same, and one clear error for every bad one."""

from __future__ import annotations

import pytest

from sitl.faults.spec import (MAX_SPEC_CHARS, Clear, FaultSpec, FaultSpecError, GpsJam, GpsSpoof,
                              Gust, MotorStop, PropDamage, parse_fault_spec)

N_ROTORS = 4

GOOD = [
    ("motor:2@t=30", FaultSpec(MotorStop(2), 30_000_000, None)),
    ("prop:0:0.3@t=20", FaultSpec(PropDamage(0, 0.3), 20_000_000, None)),
    ("gps-jam@t=40+15", FaultSpec(GpsJam(), 40_000_000, 15_000_000)),
    ("gps-spoof:5,0,0@t=40", FaultSpec(GpsSpoof((5.0, 0.0, 0.0)), 40_000_000, None)),
    ("gust:8,0,0@t=10+3", FaultSpec(Gust((8.0, 0.0, 0.0)), 10_000_000, 3_000_000)),
    ("gust:8,-2,0.5:rise=1.5@t=10+3", FaultSpec(Gust((8.0, -2.0, 0.5), 1.5), 10_000_000, 3_000_000)),
    ("gps-spoof:5,0,-2:vel=0.5,0,0:ramp=10@t=40.25",
     FaultSpec(GpsSpoof((5.0, 0.0, -2.0), (0.5, 0.0, 0.0), 10.0), 40_250_000, None)),
    ("gps-spoof:1,1,1:ramp=2:vel=0,1,0", FaultSpec(GpsSpoof((1.0, 1.0, 1.0), (0.0, 1.0, 0.0), 2.0))),
    ("gps-spoof:0,0,0:vel=100,-100,0", FaultSpec(GpsSpoof((0.0, 0.0, 0.0), (100.0, -100.0, 0.0)))),
    ("gust:113.2,0,-113.2", FaultSpec(Gust((113.2, 0.0, -113.2)))),
    ("motor:3", FaultSpec(MotorStop(3))),
    ("gps-jam@+15", FaultSpec(GpsJam(), None, 15_000_000)),
    ("prop:1:1@t=0", FaultSpec(PropDamage(1, 1.0), 0, None)),
    ("clear", FaultSpec(Clear())),
    ("clear@t=50", FaultSpec(Clear(), 50_000_000)),
    ("  motor:1@t=0.000001  ", FaultSpec(MotorStop(1), 1, None)),     # outer spaces trimmed; 1 us
]


@pytest.mark.parametrize("text, expected", GOOD, ids=[t for t, _ in GOOD])
def test_good_specs_mean_what_they_say_and_read_back(text, expected):
    spec = parse_fault_spec(text, N_ROTORS)
    assert spec == expected, f"{text!r} -> {spec!r}"
    assert parse_fault_spec(spec.text, N_ROTORS) == spec, f"{spec.text!r} does not read back"


def test_canonical_text_is_the_shortest_form():
    texts = {t: parse_fault_spec(t).text for t in
             ("motor:2@t=30.0", "gust:8.0,0,0:rise=0@t=10+3", "gps-spoof:5,0,0:vel=0,0,0:ramp=0",
              "prop:0:0.30@t=20.500000")}
    assert texts == {"motor:2@t=30.0": "motor:2@t=30", "gust:8.0,0,0:rise=0@t=10+3": "gust:8,0,0@t=10+3",
                     "gps-spoof:5,0,0:vel=0,0,0:ramp=0": "gps-spoof:5,0,0",
                     "prop:0:0.30@t=20.500000": "prop:0:0.3@t=20.5"}, texts


def test_without_a_rotor_count_any_index_passes():
    assert parse_fault_spec("motor:11").effect == MotorStop(11)


BAD = [
    ("", "empty fault spec"),
    ("   ", "empty fault spec"),
    ("x" * (MAX_SPEC_CHARS + 1), f"at most {MAX_SPEC_CHARS}"),
    ("motor:1 @t=1", "no spaces"),
    ("motor:1\x00", "no spaces or control characters"),
    ("foo", "unknown fault 'foo'"),
    ("Motor:1", "unknown fault 'Motor'"),
    ("motor", "expected motor:I"),
    ("motor:4", "rotor 4 does not exist: this airframe has rotors 0..3"),
    ("motor:-1", "expected an integer >= 0, got '-1'"),
    ("motor:1.0", "expected an integer >= 0"),
    ("motor:x", "expected an integer >= 0"),
    ("motor:\u0661", "expected an integer >= 0"),          # a non-ASCII digit
    ("motor:1:2", "too many fields: expected motor:I"),
    ("motor:1:rise=1", "too many fields: expected motor:I"),
    ("prop:0:0.3:0.1", "too many fields: expected prop:I:F"),
    ("prop:0", "expected prop:I:F"),
    ("prop:0:0", "0 < F <= 1"),
    ("prop:0:1.5", "0 < F <= 1"),
    ("prop:0:-0.3", "0 < F <= 1"),
    ("prop:0:nan", "expected a finite number, got 'nan'"),
    ("prop:0:30%", "expected a number, got '30%'"),
    ("prop:9:0.3", "rotor 9 does not exist"),
    ("gps-jam:1", "gps-jam takes no fields"),
    ("gps-spoof", "expected gps-spoof:N,E,D"),
    ("gps-spoof:5,0", "expected N,E,D (3 numbers)"),
    ("gps-spoof:5,0,0,0", "expected N,E,D (3 numbers)"),
    ("gps-spoof:1e6,0,0", "within +-100000"),
    ("gps-spoof:5,0,0:vel=1,2", "expected N,E,D"),
    ("gps-spoof:5,0,0:vel=500,0,0", "vel (m/s): each component within +-100, got '500,0,0'"),
    ("gps-spoof:5,0,0:vel=0,0,-100.5", "within +-100,"),      # HIL_GPS int16 cm/s headroom
    ("gps-spoof:5,0,0:ramp=-1", "ramp must be >= 0 s"),
    ("gps-spoof:5,0,0:ramp", "expected name=value"),
    ("gps-spoof:5,0,0:=3", "expected name=value"),
    ("gps-spoof:5,0,0:ramp=", "expected name=value"),
    ("gps-spoof:vel=1,0,0", "expected gps-spoof:N,E,D"),
    ("gust:1,2,3:rise=2@t=1+3", "do not fit in 3 s"),
    ("gust:1,2,3:foo=1", "unknown option 'foo': expected gust:N,E,D[:rise=S]"),
    ("gps-spoof:1,2,3:rise=1", "unknown option 'rise': expected gps-spoof"),
    ("gust:1,2,3:rise=1:rise=2", "option 'rise' given twice"),
    ("gust:inf,0,0", "expected a finite number, got 'inf'"),
    ("gust:200,0,0", "within +-113.2"),
    ("gust:113.3,0,0", "within +-113.2"),
    ("gust:a,b,c", "expected a number, got 'a'"),
    ("clear:all", "clear takes no fields"),
    ("clear@t=1+2", "a clear has a time but no duration"),
    ("motor:1@", "nothing after '@'"),
    ("motor:1@t=", "start (s): expected a number, got ''"),
    ("motor:1@t=-1", "start must be >= 0 s"),
    ("motor:1@t=1+0", "duration must be > 0 s"),
    ("motor:1@t=1+1e-9", "below 1 us"),
    ("motor:1@t=1+", "nothing after '+'"),
    ("motor:1@x=1", "expected t=START after '@'"),
    ("motor:1@30", "expected t=START after '@'"),
    ("motor:1@t=1@t=2", "expected a number"),
    ("motor:1@t=nan", "expected a finite number"),
]


@pytest.mark.parametrize("text, message", BAD, ids=[repr(t[:30]) for t, _ in BAD])
def test_bad_specs_are_one_clear_line(text, message):
    with pytest.raises(FaultSpecError) as caught:
        parse_fault_spec(text, N_ROTORS)
    error = str(caught.value)
    assert message in error, f"{text!r}: {error!r} does not say {message!r}"
    assert "\n" not in error, f"{text!r}: more than one line: {error!r}"


def test_a_spec_that_is_not_text_is_refused():
    with pytest.raises(FaultSpecError, match="a fault spec is text, got bytes"):
        parse_fault_spec(b"motor:1")
