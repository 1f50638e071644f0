"""Per-vehicle state folded from Zenoh samples: pure, no I/O, times passed in by the caller.

A sample is (key, payload bytes, arrival time in seconds of a monotonic clock). Keys are
`{root}/{instance}/{leaf}` with root `sitl` or `autopilot` (contract/sitl_keys.py, contract/autopilot_keys.py);
a source is `{root}/{leaf}`, e.g. `sitl/truth`. Payloads are JSON objects (docs/telemetry.md).
A payload that is not a JSON object, or whose known fields have the wrong type, is counted as bad for its source and otherwise ignored (it does not refresh the age or the
rate); a key not of that form is counted in `Fleet.unparsed_keys`; command keys
(`sitl/{i}/reset`) are skipped.
"""

from __future__ import annotations

import json
import math
from collections import deque
from dataclasses import dataclass, field

from contract import autopilot_keys
from contract import sitl_keys

RATE_WINDOW_S = 3.0      # wall s over which message rates are measured (3 periods of 1 Hz status)
STALE_AFTER_S = 2.5      # wall s without a good sample after which a source's link is stale
MAX_WINDOW_SAMPLES = 4096  # bound on arrivals kept per source (50 Hz x speed 20 over 3 s fits)
ROOTS = ("sitl", "autopilot")
TRUTH_SOURCE = f"{sitl_keys.ROOT}/{sitl_keys.TRUTH}"
ESTIMATE_SOURCE = f"{autopilot_keys.ROOT}/{autopilot_keys.ESTIMATE}"
STATUS_SOURCE = f"{autopilot_keys.ROOT}/{autopilot_keys.STATUS}"
EVENTS_SOURCE = f"{autopilot_keys.ROOT}/{autopilot_keys.EVENTS}"
BATTERY_SOURCE = f"{autopilot_keys.ROOT}/battery"   # a battery key of another publisher (this one puts it in status)
COMMAND_SOURCES = frozenset({f"{sitl_keys.ROOT}/{sitl_keys.RESET}"})  # keys others put commands on: skipped


class BadPayload(ValueError):
    """A payload that is not a JSON object of the documented field types."""


def parse_key(key: str) -> tuple[str, int] | None:
    """`sitl/3/truth` -> ('sitl/truth', 3); None for any other shape."""
    parts = key.split("/")
    if len(parts) != 3 or parts[0] not in ROOTS or not parts[1].isdigit() or not parts[2]:
        return None
    return f"{parts[0]}/{parts[2]}", int(parts[1])


def decode_object(payload: bytes) -> dict:
    """The JSON object in payload; BadPayload for anything else."""
    try:
        value = json.loads(payload)
    except (UnicodeDecodeError, ValueError) as exc:
        raise BadPayload(f"not JSON: {exc}") from None
    if not isinstance(value, dict):
        raise BadPayload(f"a JSON {type(value).__name__}, not an object")
    return value


def _number(obj: dict, name: str) -> float | None:
    value = obj.get(name)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise BadPayload(f"{name} is {value!r}, not a number")
    return float(value)


def _vector(obj: dict, name: str, length: int) -> list[float] | None:
    value = obj.get(name)
    if value is None:
        return None
    if (not isinstance(value, list) or len(value) != length
            or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
        raise BadPayload(f"{name} is {value!r}, not {length} numbers")
    return [float(v) for v in value]


def _typed(obj: dict, name: str, kind: type) -> object | None:
    value = obj.get(name)
    if value is not None and not isinstance(value, kind):
        raise BadPayload(f"{name} is {value!r}, not a {kind.__name__}")
    return value


def _finite_or_none(value: float | None) -> float | None:
    return value if value is not None and math.isfinite(value) else None


@dataclass
class Kinematics:
    """Where a vehicle is, from truth or estimate: NED m from home, WGS84 deg, AMSL m, NED m/s."""
    pos_ned_m: list[float] | None = None
    vel_ned_m_s: list[float] | None = None
    lat_deg: float | None = None
    lon_deg: float | None = None
    alt_m: float | None = None

    @classmethod
    def from_payload(cls, obj: dict) -> Kinematics:
        return cls(pos_ned_m=_vector(obj, "pos_ned_m", 3), vel_ned_m_s=_vector(obj, "vel_ned_m_s", 3),
                   lat_deg=_finite_or_none(_number(obj, "lat_deg")),
                   lon_deg=_finite_or_none(_number(obj, "lon_deg")),
                   alt_m=_finite_or_none(_number(obj, "alt_m")))

    def ground_speed_m_s(self) -> float | None:
        if self.vel_ned_m_s is None:
            return None
        return math.hypot(self.vel_ned_m_s[0], self.vel_ned_m_s[1])


@dataclass
class Commander:
    """The autopilot's `autopilot/{i}/status` fields the monitor shows."""
    armed: bool | None = None
    mode: str | None = None
    landed_state_name: str | None = None
    failsafe: str | None = None
    checks_ok: bool | None = None

    @classmethod
    def from_payload(cls, obj: dict) -> Commander:
        return cls(armed=_typed(obj, "armed", bool), mode=_typed(obj, "mode", str),
                   landed_state_name=_typed(obj, "landed_state_name", str),
                   failsafe=_typed(obj, "failsafe", str), checks_ok=_typed(obj, "checks_ok", bool))


@dataclass
class Battery:
    """A `battery` object in any payload, or an `autopilot/{i}/battery` sample."""
    voltage_v: float | None = None
    remaining: float | None = None  # fraction 0..1

    @classmethod
    def from_payload(cls, obj: dict) -> Battery | None:
        body = obj.get("battery", obj)
        if not isinstance(body, dict):
            raise BadPayload(f"battery is {body!r}, not an object")
        battery = cls(voltage_v=_number(body, "voltage_v"), remaining=_number(body, "remaining"))
        return battery if battery.voltage_v is not None or battery.remaining is not None else None


@dataclass
class SourceLink:
    """Arrivals of good samples of one source of one vehicle, and its bad-payload count."""
    arrivals_s: deque = field(default_factory=lambda: deque(maxlen=MAX_WINDOW_SAMPLES))
    last_s: float | None = None
    good: int = 0
    bad: int = 0
    last_error: str | None = None

    def note_good(self, now_s: float) -> None:
        self.arrivals_s.append(now_s)
        self.last_s = now_s
        self.good += 1

    def note_bad(self, error: str) -> None:
        self.bad += 1
        self.last_error = error

    def rate_hz(self, now_s: float, window_s: float = RATE_WINDOW_S) -> float:
        """Good samples per wall second over the last window_s: the n - 1 intervals between the
        n samples in the window over their span; once the source falls silent for longer than a
        mean interval the span reaches to now minus one interval, so the rate decays towards 0
        instead of freezing. 0 with fewer than 2 samples in the window."""
        arrivals = self.arrivals_s
        while arrivals and arrivals[0] < now_s - window_s:
            arrivals.popleft()
        intervals = len(arrivals) - 1
        if intervals < 1:
            return 0.0
        span_s = arrivals[-1] - arrivals[0]
        span_s = max(span_s, now_s - arrivals[0] - span_s / intervals)
        return intervals / span_s if span_s > 0 else 0.0

    def age_s(self, now_s: float) -> float | None:
        return None if self.last_s is None else max(0.0, now_s - self.last_s)


@dataclass
class Vehicle:
    """Everything known about one instance."""
    instance: int
    links: dict[str, SourceLink] = field(default_factory=dict)
    truth: Kinematics | None = None
    truth_armed: bool | None = None
    estimate: Kinematics | None = None
    commander: Commander | None = None
    battery: Battery | None = None
    last_event: dict | None = None     # the latest autopilot/{i}/events payload: text, kind, severity_name

    def link(self, source: str) -> SourceLink:
        if source not in self.links:
            self.links[source] = SourceLink()
        return self.links[source]

    def apply(self, source: str, obj: dict) -> None:
        """Fold one decoded payload in; BadPayload (nothing changed) if a field has the wrong type."""
        battery = Battery.from_payload(obj) if source == BATTERY_SOURCE or "battery" in obj else None
        if source == TRUTH_SOURCE:
            truth = Kinematics.from_payload(obj)
            self.truth_armed = _typed(obj, "armed", bool)
            self.truth = truth
        elif source == ESTIMATE_SOURCE:
            self.estimate = Kinematics.from_payload(obj)
        elif source == STATUS_SOURCE:
            self.commander = Commander.from_payload(obj)
        elif source == EVENTS_SOURCE:
            self.last_event = {"text": _typed(obj, "text", str), "kind": _typed(obj, "kind", str),
                               "severity_name": _typed(obj, "severity_name", str)}
        if battery is not None:
            self.battery = battery

    def kinematics(self) -> Kinematics | None:
        """Truth when the simulator publishes it, else the autopilot's estimate."""
        return self.truth if self.truth is not None else self.estimate

    def snapshot(self, now_s: float, stale_after_s: float = STALE_AFTER_S) -> dict:
        kin = self.kinematics()
        cmd = self.commander or Commander()
        ages = {name: link.age_s(now_s) for name, link in sorted(self.links.items())}
        return {
            "instance": self.instance,
            "armed": cmd.armed if cmd.armed is not None else self.truth_armed,
            "mode": cmd.mode,
            "landed": cmd.landed_state_name,
            "failsafe": cmd.failsafe,
            "position_source": None if kin is None else ("truth" if kin is self.truth else "estimate"),
            "pos_ned_m": None if kin is None else kin.pos_ned_m,
            "lat_deg": None if kin is None else kin.lat_deg,
            "lon_deg": None if kin is None else kin.lon_deg,
            "alt_m": None if kin is None else kin.alt_m,
            "speed_m_s": None if kin is None else kin.ground_speed_m_s(),
            "battery": None if self.battery is None else {"voltage_v": self.battery.voltage_v,
                                                          "remaining": self.battery.remaining},
            "last_event": self.last_event,
            "rates_hz": {name: link.rate_hz(now_s) for name, link in sorted(self.links.items())},
            "age_s": ages,
            "stale": sorted(name for name, age in ages.items() if age is None or age > stale_after_s),
            "bad": {name: link.bad for name, link in sorted(self.links.items()) if link.bad},
            "last_error": {name: link.last_error for name, link in sorted(self.links.items())
                           if link.last_error},
        }


@dataclass
class Fleet:
    """Every vehicle seen, by instance; feed it with ingest(), read it with snapshot()."""
    vehicles: dict[int, Vehicle] = field(default_factory=dict)
    unparsed_keys: int = 0
    samples: int = 0

    def ingest(self, key: str, payload: bytes, now_s: float) -> bool:
        """Fold one sample in; False when it was counted as bad (or its key not understood)."""
        self.samples += 1
        parsed = parse_key(key)
        if parsed is None:
            self.unparsed_keys += 1
            return False
        source, instance = parsed
        if source in COMMAND_SOURCES:
            return False
        vehicle = self.vehicles.get(instance)
        if vehicle is None:
            vehicle = self.vehicles[instance] = Vehicle(instance)
        link = vehicle.link(source)
        try:
            vehicle.apply(source, decode_object(payload))
        except BadPayload as exc:
            link.note_bad(str(exc))
            return False
        link.note_good(now_s)
        return True

    def snapshot(self, now_s: float, stale_after_s: float = STALE_AFTER_S) -> dict:
        return {"vehicles": [self.vehicles[i].snapshot(now_s, stale_after_s) for i in sorted(self.vehicles)],
                "samples": self.samples, "unparsed_keys": self.unparsed_keys}
