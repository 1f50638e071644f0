"""The autopilot's Zenoh session: telemetry out, MAVLink frames both ways, never blocking the loop.

Session: a Zenoh *peer* with multicast scouting off, listening on loopback only
(tcp/127.0.0.1, port chosen by the OS); with `--zenoh-connect ENDPOINT` it also connects to that
endpoint (normally the router `sitl up` runs). A peer keeps retrying the connection in the
background, so the autopilot runs whether or not the router is up yet (as sitl/telemetry.py).

The session opens on a background thread; until it is open, and after any failure (logged
once, then telemetry is off for the rest of the run), publishing is a no-op, except that events
wait in a bounded queue (EVENT_BACKLOG) and go out once it opens, so the first arming of a run
is never lost to a slow start. Puts use Zenoh's DROP congestion control, so a slow subscriber
never stalls the loop. Rates are simulation time: status every STATUS_INTERVAL_US; estimate,
setpoint and actuators every STATE_INTERVAL_US; events as they happen. The high-rate keys
(LISTENED_ONLY: estimate, setpoint, actuators) are encoded and put only while a subscriber
matches them (contract.zenoh_session.has_subscribers), and the MAVLink interface packs nothing
for `mavlink/{i}/out` while nobody subscribes to it (mavlink_listened); status and events always
go out.

MAVLink over Zenoh: `publish_mavlink(frame)` puts one frame on `mavlink/{i}/out`; frames put on
`mavlink/{i}/in` arrive on Zenoh's thread and wait in a bounded queue (MAVLINK_IN_BACKLOG
payloads; the oldest are dropped and counted beyond it) for the loop's `take_mavlink()`.

Payloads: autopilot/telemetry_payloads.py; docs/telemetry.md lists every field.
"""
from __future__ import annotations

import logging
import threading
from collections import deque

from contract import autopilot_keys as keys
from autopilot.telemetry_payloads import (
    encode_actuators, encode_estimate, encode_event, encode_setpoint, encode_status,
)
from contract.zenoh_session import LOOPBACK_ANY_PORT, close_session, has_subscribers, session_config

log = logging.getLogger("autopilot.telemetry")

STATUS_INTERVAL_US = 100_000          # 10 Hz of sim time
STATE_INTERVAL_US = 20_000            # 50 Hz of sim time: estimate, setpoint, actuators
CLOSE_JOIN_TIMEOUT_S = 5.0            # wall: longest wait for a session still opening at close
EVENT_BACKLOG = 1000                  # events kept while the session is not open yet
MAVLINK_IN_BACKLOG = 512              # payloads from mavlink/{i}/in waiting for the loop
MAX_MAVLINK_IN_BYTES = 4096           # a larger put on mavlink/{i}/in is dropped (a frame is <= 280 bytes)

PUBLISHED = ("status", "estimate", "setpoint", "actuators", "events", "mavlink_out")
LISTENED_ONLY = frozenset({"estimate", "setpoint", "actuators"})   # mavlink_out: the Zenoh link asks


def zenoh_config(connect_endpoint: str | None):
    """The zenoh.Config of the autopilot's session (see the module docstring)."""
    return session_config("peer", listen=[LOOPBACK_ANY_PORT],
                          connect=[connect_endpoint] if connect_endpoint else [])


def _key_of(instance: int, name: str) -> str:
    return {"status": keys.status_key, "estimate": keys.estimate_key, "setpoint": keys.setpoint_key,
            "actuators": keys.actuators_key, "events": keys.events_key,
            "mavlink_out": keys.mavlink_out_key}[name](instance)


class AutopilotTelemetry:
    """Publishes the autopilot's keys at sim-time rates and carries MAVLink over Zenoh."""

    def __init__(self, instance: int, connect_endpoint: str | None = None) -> None:
        self.instance = instance
        self.connect_endpoint = connect_endpoint
        self._session = None
        self._pubs: dict[str, object] | None = None
        self._subscriber = None
        self._disabled = False
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._open, name="zenoh-open", daemon=True)
        self._next_status_us = 0
        self._next_state_us = 0
        self.seq = dict.fromkeys(PUBLISHED, 0)
        self._event_backlog: deque = deque(maxlen=EVENT_BACKLOG)
        self._mavlink_in: deque[bytes] = deque(maxlen=MAVLINK_IN_BACKLOG)
        self.mavlink_in_received = 0
        self.mavlink_in_dropped = 0       # oversized puts and puts pushed out of a full backlog

    def start(self) -> None:
        self._thread.start()

    def wait_open(self, timeout_s: float) -> bool:
        self._thread.join(timeout_s)
        return self._pubs is not None

    # ------------------------------------------------------------------ telemetry
    def maybe_publish(self, t_us: int, commander, core, controls=None, battery=None) -> None:
        """Publish whatever is due at simulation time t_us (cheap when nothing is). controls:
        the 16 HIL_ACTUATOR_CONTROLS values just sent (None: no actuators payload); battery:
        the Battery model (its state goes into the status)."""
        if t_us < self._next_status_us and t_us < self._next_state_us:
            return
        pubs = self._pubs
        if pubs is None:
            return
        if t_us >= self._next_state_us:
            self._next_state_us = _next_due(self._next_state_us, t_us, STATE_INTERVAL_US)
            self._put("estimate", lambda seq: encode_estimate(seq, core.state))
            if self._heard("setpoint") or (controls is not None and self._heard("actuators")):
                outputs = core.outputs      # a snapshot (copies): taken only for someone
                self._put("setpoint", lambda seq: encode_setpoint(seq, t_us, commander.setpoint, outputs))
                if controls is not None:
                    self._put("actuators", lambda seq: encode_actuators(seq, t_us, commander.armed, controls, outputs))
        if t_us >= self._next_status_us:
            self._next_status_us = _next_due(self._next_status_us, t_us, STATUS_INTERVAL_US)
            self._put("status", lambda seq: encode_status(seq, commander.status, battery))

    def publish_event(self, t_us: int, event) -> None:
        """Put one events.Event on `autopilot/{i}/events` now, or once the session opens."""
        if self._disabled:
            return
        if self._pubs is None:
            self._event_backlog.append((t_us, event))
            return
        self._flush_event_backlog()
        self._put("events", lambda seq: encode_event(seq, t_us, event))

    def _flush_event_backlog(self) -> None:
        while self._event_backlog:
            t_us, event = self._event_backlog.popleft()
            self._put("events", lambda seq, t_us=t_us, event=event: encode_event(seq, t_us, event))

    # ------------------------------------------------------------------ MAVLink over Zenoh
    def publish_mavlink(self, frame: bytes) -> bool:
        """Put one outgoing MAVLink frame on `mavlink/{i}/out`; False when not sent."""
        if self._pubs is None:
            return False
        return self._put("mavlink_out", lambda seq: frame)

    def mavlink_listened(self) -> bool:
        """True while the session is open and a subscriber matches `mavlink/{i}/out`."""
        return self._heard("mavlink_out")

    def _heard(self, name: str) -> bool:
        """True while the session is open and a subscriber matches the key `name`."""
        pubs = self._pubs
        return pubs is not None and has_subscribers(pubs[name])

    def take_mavlink(self) -> bytes | None:
        """The oldest payload from `mavlink/{i}/in`, or None."""
        try:
            return self._mavlink_in.popleft()
        except IndexError:
            return None

    def _on_mavlink_in(self, sample) -> None:   # Zenoh's thread
        try:
            data = bytes(sample.payload.to_bytes())
        except Exception:   # a payload zenoh cannot hand over counts as dropped
            self.mavlink_in_dropped += 1
            return
        if not data or len(data) > MAX_MAVLINK_IN_BYTES:
            self.mavlink_in_dropped += 1
            return
        if len(self._mavlink_in) == MAVLINK_IN_BACKLOG:
            self.mavlink_in_dropped += 1
        self._mavlink_in.append(data)
        self.mavlink_in_received += 1

    # ------------------------------------------------------------------ session
    def close(self) -> None:
        with self._lock:
            self._disabled = True
            self._pubs = None
            subscriber, self._subscriber = self._subscriber, None
        # A daemon thread still inside zenoh.open when the interpreter exits aborts the process
        # (forced unwinding through native frames): let it finish; it closes what it opened.
        if self._thread.is_alive():
            self._thread.join(CLOSE_JOIN_TIMEOUT_S)
        if subscriber is not None:
            try:
                subscriber.undeclare()
            except Exception:   # the session may already be gone; closing it below is what matters
                pass
        with self._lock:
            session, self._session = self._session, None
        close_session(session)   # closing at exit must not raise; an error there changes nothing

    def _put(self, name: str, encode) -> bool:
        """Encode and put one sample; False when not sent (session not open, nobody subscribed
        to a LISTENED_ONLY key, or a failed put, which disables telemetry)."""
        pubs = self._pubs
        if pubs is None:
            return False
        if name in LISTENED_ONLY and not self._heard(name):
            return False
        seq = self.seq[name]
        try:
            pubs[name].put(encode(seq))
        except Exception as exc:
            self._disable(f"put on {name} failed: {exc}")
            return False
        self.seq[name] = seq + 1
        return True

    def _open(self) -> None:
        try:
            import zenoh

            session = zenoh.open(zenoh_config(self.connect_endpoint))
            drop = zenoh.CongestionControl.DROP
            pubs = {name: session.declare_publisher(_key_of(self.instance, name), congestion_control=drop)
                    for name in PUBLISHED}
            subscriber = session.declare_subscriber(keys.mavlink_in_key(self.instance), self._on_mavlink_in)
        except Exception as exc:  # zenoh raises its own error types; any failure disables
            self._disable(f"cannot open the Zenoh session: {exc}")
            return
        with self._lock:
            if self._disabled:
                session.close()
                return
            self._session = session
            self._subscriber = subscriber
            self._pubs = pubs
        where = f"connecting to {self.connect_endpoint}" if self.connect_endpoint else "peer, loopback only"
        log.info("zenoh telemetry on %s/* and MAVLink on %s|%s (%s)", keys.instance_prefix(self.instance),
                 keys.mavlink_out_key(self.instance), keys.MAVLINK_IN, where)

    def _disable(self, reason: str) -> None:
        with self._lock:
            if self._disabled:
                return
            self._disabled = True
            self._pubs = None
        log.error("zenoh telemetry disabled: %s", reason)


def _next_due(due_us: int, t_us: int, interval_us: int) -> int:
    """The next time on the grid due_us + k * interval_us strictly after t_us."""
    if due_us <= 0:
        return t_us + interval_us
    k = (t_us - due_us) // interval_us + 1
    return due_us + k * interval_us
