"""The fault spec language: one fault (or a clear) per spec, as `sitl run --fault SPEC` and the
Zenoh key `sitl/{i}/fault` take it (docs/faults.md).

    SPEC  := KIND [":" FIELD]* ["@" WHEN]
    WHEN  := "t=" START_S ["+" DURATION_S] | "+" DURATION_S      seconds of sim time
    motor:I                                         rotor I stops (its motor delivers no speed)
    prop:I:F                                        rotor I loses fraction F of thrust and torque
    gps-jam                                         the receiver has no fix
    gps-spoof:N,E,D[:vel=VN,VE,VD][:ramp=S]         position offset (m NED), velocity offset (m/s)
    gust:N,E,D[:rise=S]                             wind added to the mean (m/s NED)
    clear                                           every fault known so far ends

Without `@`, a fault starts at the next step and lasts until cleared; `@t=30` starts it at
30 s of sim time, `@t=30+5` ends it 5 s later, `@+5` starts it at the next step for 5 s. Parsing is pure Python (no numba): the `sitl
fault` command checks a spec before sending it. `parse_fault_spec` raises FaultSpecError, one
line naming the spec and what is wrong, for anything it does not accept.
"""

from __future__ import annotations

from dataclasses import dataclass

from contract.cli_support import finite_number

US_PER_S = 1_000_000
MAX_SPEC_CHARS = 200          # longest spec accepted (the longest valid one is ~120 characters)
MAX_OFFSET_M = 100_000.0      # m per axis: a spoofed position within 100 km keeps lat/lon valid
# m/s per axis, gusts: the highest surface gust measured, 113.2 m/s (World Meteorological
# Organization, Barrow Island, Australia, 10 April 1996)
MAX_WIND_M_S = 113.2
# m/s per axis, spoofed velocity offsets: HIL_GPS vn, ve, vd are int16 cm/s and saturate at
# +-327.67 m/s (sitl/hil_messages.py m_s_to_cm_s_i16); an offset within +-100 m/s keeps the
# reported velocity (truth + offset) inside that range for any vehicle slower than 227 m/s
MAX_SPOOF_VEL_M_S = 100.0


class FaultSpecError(ValueError):
    """A spec the parser does not accept; the message is one line."""


@dataclass(frozen=True)
class MotorStop:
    """Rotor `rotor` stops: its motor delivers no speed whatever the command, so the rotor spins
    down with the airframe's tau_down and then gives no thrust, drag torque or momentum."""
    rotor: int
    kind = "motor"

    def fields(self) -> str:
        return str(self.rotor)


@dataclass(frozen=True)
class PropDamage:
    """Rotor `rotor` loses `thrust_loss` (0 < f <= 1) of its thrust kF w^2 and, in the same
    proportion, of its drag torque kM w^2 (assumption: a damaged blade loses lift and induced
    drag together); its speed, inertia and in-plane drag stay."""
    rotor: int
    thrust_loss: float
    kind = "prop"

    def fields(self) -> str:
        return f"{self.rotor}:{number_text(self.thrust_loss)}"


@dataclass(frozen=True)
class GpsJam:
    """The GPS receiver has no fix: HIL_GPS goes on at its rate with fix type NO_FIX."""
    kind = "gps-jam"

    def fields(self) -> str:
        return ""


@dataclass(frozen=True)
class GpsSpoof:
    """The GPS reports a position offset by `offset_ned_m` (m NED; lat, lon and alt moved
    together) and a velocity offset by `vel_offset_ned_m_s`; with `ramp_s` > 0 the position
    offset grows linearly from 0 over ramp_s (a drag-off) and its rate is added to the
    velocity, as a spoofer keeping both consistent would."""
    offset_ned_m: tuple[float, float, float]
    vel_offset_ned_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ramp_s: float = 0.0
    kind = "gps-spoof"

    def fields(self) -> str:
        text = vector_text(self.offset_ned_m)
        if any(self.vel_offset_ned_m_s):
            text += f":vel={vector_text(self.vel_offset_ned_m_s)}"
        if self.ramp_s > 0.0:
            text += f":ramp={number_text(self.ramp_s)}"
        return text


@dataclass(frozen=True)
class Gust:
    """`wind_ned_m_s` (m/s NED) added to the mean wind, rising over `rise_s` with the
    1 - cosine shape of MIL-F-8785C's discrete gust, and falling the same way before its end."""
    wind_ned_m_s: tuple[float, float, float]
    rise_s: float = 0.0
    kind = "gust"

    def fields(self) -> str:
        text = vector_text(self.wind_ned_m_s)
        if self.rise_s > 0.0:
            text += f":rise={number_text(self.rise_s)}"
        return text


@dataclass(frozen=True)
class Clear:
    """Every fault known before this one (active or scheduled) ends."""
    kind = "clear"

    def fields(self) -> str:
        return ""


Effect = MotorStop | PropDamage | GpsJam | GpsSpoof | Gust | Clear


@dataclass(frozen=True)
class FaultSpec:
    """One parsed spec: what happens, from when (None: the next step), for how long (None:
    until cleared), sim time in integer microseconds."""
    effect: Effect
    start_us: int | None = None
    duration_us: int | None = None

    @property
    def kind(self) -> str:
        return self.effect.kind

    @property
    def text(self) -> str:
        """The canonical spec: parse_fault_spec(spec.text) == spec."""
        fields = self.effect.fields()
        text = self.kind + (f":{fields}" if fields else "")
        if self.start_us is not None:
            text += f"@t={seconds_text(self.start_us)}"
            if self.duration_us is not None:
                text += f"+{seconds_text(self.duration_us)}"
        elif self.duration_us is not None:
            text += f"@+{seconds_text(self.duration_us)}"
        return text

    def window(self, now_us: int) -> tuple[int, int | None]:
        """(start_us, end_us) of this spec scheduled at sim time now_us: no start, or one before
        now, is now; the end stays the spec's start + duration (so a past start shortens the
        fault, and an end at or before now means it never acts); end None: until a clear."""
        start_us = now_us if self.start_us is None else max(self.start_us, now_us)
        if self.duration_us is None:
            return start_us, None
        return start_us, (start_us if self.start_us is None else self.start_us) + self.duration_us

    def __str__(self) -> str:
        return self.text


# --- writing numbers back ------------------------------------------------------------------------
def number_text(value: float) -> str:
    """The shortest text that reads back as the same float, without a trailing '.0'."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def vector_text(values) -> str:
    return ",".join(number_text(v) for v in values)


def seconds_text(t_us: int) -> str:
    """Integer microseconds as seconds, exactly (30000000 -> '30', 1500 -> '0.0015')."""
    whole, frac = divmod(int(t_us), US_PER_S)
    return str(whole) if frac == 0 else f"{whole}.{frac:06d}".rstrip("0")


# --- parsing -------------------------------------------------------------------------------------
def parse_fault_spec(text: str, n_rotors: int | None = None) -> FaultSpec:
    """The FaultSpec of `text`; FaultSpecError otherwise. With n_rotors, a rotor index must be
    below it (the simulator's check); without, any index >= 0 passes (the command line's)."""
    if not isinstance(text, str):
        raise FaultSpecError(f"a fault spec is text, got {type(text).__name__}")
    spec = text.strip()
    if not spec:
        raise FaultSpecError("empty fault spec (e.g. motor:2@t=30; docs/faults.md)")
    if len(spec) > MAX_SPEC_CHARS:
        raise FaultSpecError(f"fault spec of {len(spec)} characters, at most {MAX_SPEC_CHARS}")
    if not spec.isprintable() or any(c.isspace() for c in spec):
        raise FaultSpecError(f"{spec!r}: a fault spec has no spaces or control characters")
    body, at, when = spec.partition("@")
    if at and not when:
        raise FaultSpecError(f"{spec!r}: nothing after '@' (expected t=START or t=START+DURATION)")
    kind, *fields = body.split(":")
    parser = _PARSERS.get(kind)
    if parser is None:
        raise FaultSpecError(f"{spec!r}: unknown fault {kind!r}; one of {', '.join(_PARSERS)}")
    try:
        effect = parser(fields, n_rotors)
        start_us, duration_us = _parse_when(when) if at else (None, None)
        if isinstance(effect, Gust) and duration_us is not None \
                and 2 * round(effect.rise_s * US_PER_S) > duration_us:
            raise FaultSpecError(f"rise={number_text(effect.rise_s)} s up and as long down do "
                                 f"not fit in {seconds_text(duration_us)} s")
        if isinstance(effect, Clear) and duration_us is not None:
            raise FaultSpecError("a clear has a time but no duration (clear@t=START)")
    except FaultSpecError as exc:
        raise FaultSpecError(f"{spec!r}: {exc}") from None
    return FaultSpec(effect, start_us, duration_us)


def _parse_when(when: str) -> tuple[int | None, int | None]:
    """'t=30' -> (30 s, None); 't=30+5' -> (30 s, 5 s); '+5' -> (None, 5 s), in us."""
    start_text, plus, duration_text = when.partition("+")
    if plus and not duration_text:
        raise FaultSpecError("nothing after '+' (expected a duration in seconds)")
    start_us = None
    if start_text or not plus:
        if not start_text.startswith("t="):
            raise FaultSpecError(f"expected t=START after '@', got {when!r}")
        start_us = _time_us(start_text[2:], "start", allow_zero=True)
    duration_us = _time_us(duration_text, "duration", allow_zero=False) if plus else None
    return start_us, duration_us


def _time_us(text: str, name: str, allow_zero: bool) -> int:
    seconds = _number(text, f"{name} (s)")
    if seconds < 0.0 or (seconds == 0.0 and not allow_zero):
        raise FaultSpecError(f"{name} must be {'>= 0' if allow_zero else '> 0'} s, got {text}")
    t_us = round(seconds * US_PER_S)
    if t_us == 0 and not allow_zero:
        raise FaultSpecError(f"{name} {text} s is below 1 us")
    return t_us


def _number(text: str, name: str) -> float:
    try:
        return finite_number(text)
    except ValueError as exc:
        raise FaultSpecError(f"{name}: {exc}") from None


def _vector(text: str, name: str, limit: float) -> tuple[float, float, float]:
    parts = text.split(",")
    if len(parts) != 3:
        raise FaultSpecError(f"{name}: expected N,E,D (3 numbers), got {text!r}")
    values = tuple(_number(p, name) for p in parts)
    if any(abs(v) > limit for v in values):
        raise FaultSpecError(f"{name}: each component within +-{number_text(limit)}, got {text!r}")
    return values


def _rotor(text: str, n_rotors: int | None) -> int:
    if not text.isdigit() or not text.isascii():
        raise FaultSpecError(f"rotor index: expected an integer >= 0, got {text!r}")
    index = int(text)
    if n_rotors is not None and index >= n_rotors:
        raise FaultSpecError(f"rotor {index} does not exist: this airframe has rotors "
                             f"0..{n_rotors - 1}")
    return index


def _fields(fields: list[str], count: int, allowed: tuple[str, ...],
            usage: str) -> tuple[list[str], dict[str, str]]:
    """(the first `count` fields, the name=value options after them, each one of `allowed`);
    FaultSpecError naming `usage` when the counts, the forms or the names do not match."""
    if len(fields) < count or any("=" in f for f in fields[:count]):
        raise FaultSpecError(f"expected {usage}")
    if len(fields) > count and not allowed:
        raise FaultSpecError(f"too many fields: expected {usage}")
    options: dict[str, str] = {}
    for option in fields[count:]:
        name, eq, value = option.partition("=")
        if not eq or not name or not value:
            raise FaultSpecError(f"expected name=value options after the first {count} "
                                 f"field(s) of {usage}, got {option!r}")
        if name not in allowed:
            raise FaultSpecError(f"unknown option {name!r}: expected {usage}")
        if name in options:
            raise FaultSpecError(f"option {name!r} given twice")
        options[name] = value
    return fields[:count], options


def _duration_option(options: dict[str, str], name: str) -> float:
    if name not in options:
        return 0.0
    value = _number(options[name], f"{name} (s)")
    if value < 0.0:
        raise FaultSpecError(f"{name} must be >= 0 s, got {options[name]}")
    return value


def _parse_motor(fields, n_rotors) -> MotorStop:
    (index,), _ = _fields(fields, 1, (), "motor:I")
    return MotorStop(_rotor(index, n_rotors))


def _parse_prop(fields, n_rotors) -> PropDamage:
    (index, loss), _ = _fields(fields, 2, (), "prop:I:F (F, the thrust lost, 0 < F <= 1)")
    rotor = _rotor(index, n_rotors)
    fraction = _number(loss, "thrust lost")
    if not 0.0 < fraction <= 1.0:
        raise FaultSpecError(f"thrust lost must be within 0 < F <= 1 (0.3: 30 % lost), got {loss}")
    return PropDamage(rotor, fraction)


def _parse_gps_jam(fields, _n_rotors) -> GpsJam:
    if fields:
        raise FaultSpecError("gps-jam takes no fields")
    return GpsJam()


def _parse_gps_spoof(fields, _n_rotors) -> GpsSpoof:
    usage = "gps-spoof:N,E,D[:vel=VN,VE,VD][:ramp=S]"
    (offset,), options = _fields(fields, 1, ("vel", "ramp"), usage)
    vel = _vector(options["vel"], "vel (m/s)", MAX_SPOOF_VEL_M_S) if "vel" in options else (0.0, 0.0, 0.0)
    return GpsSpoof(_vector(offset, "offset (m)", MAX_OFFSET_M), vel, _duration_option(options, "ramp"))


def _parse_gust(fields, _n_rotors) -> Gust:
    usage = "gust:N,E,D[:rise=S]"
    (wind,), options = _fields(fields, 1, ("rise",), usage)
    return Gust(_vector(wind, "gust (m/s)", MAX_WIND_M_S), _duration_option(options, "rise"))


def _parse_clear(fields, _n_rotors) -> Clear:
    if fields:
        raise FaultSpecError("clear takes no fields")
    return Clear()


_PARSERS = {
    "motor": _parse_motor,
    "prop": _parse_prop,
    "gps-jam": _parse_gps_jam,
    "gps-spoof": _parse_gps_spoof,
    "gust": _parse_gust,
    "clear": _parse_clear,
}
