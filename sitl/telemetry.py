"""Ground truth and link status over Zenoh, without ever blocking or crashing the loop.

Session: a Zenoh *peer* with multicast scouting off.
- Standalone (no `--zenoh-connect`): it listens on `tcp/127.0.0.1:{7450 + instance}`
  (`standalone_listen_endpoint`), where any subscriber connects, e.g. a Zenoh client with
  `connect/endpoints = ["tcp/127.0.0.1:7450"]` subscribing to `sitl/0/truth` (docs/hil.md).
- Joining a router (`--zenoh-connect ENDPOINT`, normally the one `sitl up` runs on
  tcp/127.0.0.1:7447): it listens on an OS-chosen loopback port; subscribers go through the
  router. A peer rather than a client because a peer keeps retrying the connection in the
  background, so the simulator starts and runs whether or not the router is up yet.
`--zenoh-listen ENDPOINT` replaces the listen endpoint in both cases.

The session opens synchronously in `start()`: with zenoh's peer-discovery wait (scouting/delay,
500 ms by default) set to 0 it takes a few milliseconds, even towards a router that is not up
(zenoh retries that connection on its own threads), and never more than
OPEN_CONNECT_TIMEOUT_MS. No Python thread is ever left inside
`zenoh.open` when the process exits (which aborts it: "FATAL: exception not rethrown"). A session
that fails to open, or a failed put, is logged once and turns telemetry off for the rest of the
run; the simulation runs on. The publishers use congestion control DROP, so a slow subscriber can
never stall the loop. The truth (50 Hz) is encoded and put only while a subscriber matches its key
(contract.zenoh_session.has_subscribers): nothing is packed for a key nobody listens to.

Payloads are JSON objects (UTF-8); the fields are documented in docs/telemetry.md. The session also
subscribes to `sitl/{i}/reset`: a put there raises a flag the loop reads between steps; and, given
a fault inbox (sitl/faults/inbox.py), serves the queryable `sitl/{i}/fault`: a get with one fault
spec as its payload is checked and queued for the next step, and answered at once with the JSON
acknowledgement or the error (docs/faults.md).
"""

from __future__ import annotations

import json
import logging
import math
import threading
import time

from contract.zenoh_session import LOOPBACK_ANY_PORT, close_session, has_subscribers, session_config
from contract import sitl_keys as keys
from contract.ports import standalone_zenoh_endpoint
from contract.rate_limited_log import RateLimitedLog

log = logging.getLogger("sitl.telemetry")

ROUTED_LISTEN = LOOPBACK_ANY_PORT    # with a router to meet at: loopback only, any free port
OPEN_CONNECT_TIMEOUT_MS = 1000       # bound on zenoh.open's wait for --zenoh-connect's endpoint


def standalone_listen_endpoint(instance: int) -> str:
    """Where a simulator without --zenoh-connect listens: tcp/127.0.0.1:7450+instance."""
    return standalone_zenoh_endpoint(instance)


def default_listen_endpoint(instance: int, connect_endpoint: str | None) -> str:
    """The listen endpoint without --zenoh-listen (see the module docstring)."""
    return ROUTED_LISTEN if connect_endpoint else standalone_listen_endpoint(instance)


def zenoh_config(listen_endpoint: str, connect_endpoint: str | None):
    """The zenoh.Config of the simulator's session (see the module docstring): scouting/delay 0
    opens at once, connecting in the background; open waits at most OPEN_CONNECT_TIMEOUT_MS for
    the connect endpoint, after which zenoh keeps retrying alone."""
    return session_config("peer", listen=[listen_endpoint],
                          connect=[connect_endpoint] if connect_endpoint else [],
                          scouting_delay_ms=0, connect_timeout_ms=OPEN_CONNECT_TIMEOUT_MS)


def _floats(values) -> list[float]:
    """values (a numpy array or a sequence) as a list of Python floats."""
    try:
        return values.tolist()
    except AttributeError:
        return [float(v) for v in values]


def _json_list(values: list[float]) -> str:
    return "[" + ",".join(map(repr, values)) + "]"


# The payload with every number finite, written directly: the same text as json.dumps of the
# dict below with separators (",", ":") (json writes a float as repr(float)), 4x faster.
_TRUTH_FORMAT = ('{"seq":%d,"time_usec":%d,"pos_ned_m":%s,"vel_ned_m_s":%s,"q_wxyz":%s,'
                 '"omega_frd_rad_s":%s,"specific_force_frd_m_s2":%s,"lat_deg":%r,"lon_deg":%r,'
                 '"alt_m":%r,"rotor_rad_s":%s,"servo_rad":%s,"wind_ned_m_s":%s,'
                 '"on_ground":%s,"armed":%s}')


def encode_truth(seq: int, t_us: int, truth, geodetic: tuple[float, float, float], armed: bool,
                 wind_ned_m_s) -> bytes:
    """The `sitl/{i}/truth` payload: JSON, SI units, frames in the names (docs/telemetry.md)."""
    lat_deg, lon_deg, alt_m = float(geodetic[0]), float(geodetic[1]), float(geodetic[2])
    pos = _floats(truth.pos_ned_m)
    vel = _floats(truth.vel_ned_m_s)
    q = _floats(truth.q_ned_frd)
    omega = _floats(truth.omega_frd_rad_s)
    force = _floats(truth.specific_force_frd_m_s2)
    rotors = _floats(truth.rotor_w_rad_s)
    servos = _floats(truth.servo_angle_rad)
    wind = _floats(wind_ned_m_s)
    on_ground = bool(truth.on_ground)
    armed = bool(armed)
    seq, t_us = int(seq), int(t_us)
    if math.isfinite(lat_deg + lon_deg + alt_m + sum(pos) + sum(vel) + sum(q) + sum(omega)
                     + sum(force) + sum(rotors) + sum(servos) + sum(wind)):
        return (_TRUTH_FORMAT % (
            seq, t_us, _json_list(pos), _json_list(vel), _json_list(q), _json_list(omega),
            _json_list(force), lat_deg, lon_deg, alt_m, _json_list(rotors), _json_list(servos),
            _json_list(wind), "true" if on_ground else "false",
            "true" if armed else "false")).encode()
    payload = {
        "seq": seq,
        "time_usec": t_us,
        "pos_ned_m": pos,
        "vel_ned_m_s": vel,
        "q_wxyz": q,
        "omega_frd_rad_s": omega,
        "specific_force_frd_m_s2": force,
        "lat_deg": lat_deg,
        "lon_deg": lon_deg,
        "alt_m": alt_m,
        "rotor_rad_s": rotors,
        "servo_rad": servos,
        "wind_ned_m_s": wind,
        "on_ground": on_ground,
        "armed": armed,
    }
    # allow_nan: a corrupted state is shown as it is (NaN) rather than raising in the loop
    return json.dumps(payload, separators=(",", ":"), allow_nan=True).encode()


class ZenohTelemetry:
    """Publishes `sitl/{instance}/truth` and `sitl/{instance}/status` for one simulator."""

    def __init__(self, instance: int, connect_endpoint: str | None = None,
                 listen_endpoint: str | None = None, fault_inbox=None):
        self.instance = instance
        self._fault_inbox = fault_inbox   # sitl.faults.inbox.FaultInbox: serve sitl/{i}/fault
        self.connect_endpoint = connect_endpoint
        self.listen_endpoint = listen_endpoint or default_listen_endpoint(instance, connect_endpoint)
        self._session = None
        self._truth_pub = None
        self._status_pub = None
        self._disabled = False
        self._lock = threading.Lock()
        self._reset_subscriber = None
        self._fault_queryable = None
        self._reset_requested = threading.Event()
        self._limited = RateLimitedLog(log)   # failed fault replies: one line per interval
        self.published = 0

    @property
    def is_open(self) -> bool:
        return self._truth_pub is not None

    def start(self) -> bool:
        """Open the session now (a few ms; see the module docstring); False if it failed, which
        is logged once and leaves telemetry off."""
        started_s = time.monotonic()
        try:
            import zenoh

            session = zenoh.open(zenoh_config(self.listen_endpoint, self.connect_endpoint))
        except Exception as exc:  # zenoh raises its own error types; any failure disables
            hint = ("; another simulator of this --instance? choose another --instance, "
                    "--zenoh-listen ENDPOINT or --no-zenoh") if "in use" in str(exc) else ""
            self._disable(f"cannot open the Zenoh session (listen {self.listen_endpoint}, connect "
                          f"{self.connect_endpoint or 'none'}): {exc}{hint}")
            return False
        try:
            drop = zenoh.CongestionControl.DROP    # never block the loop on a slow subscriber
            truth_pub = session.declare_publisher(keys.truth_key(self.instance),
                                                  congestion_control=drop)
            status_pub = session.declare_publisher(keys.status_key(self.instance),
                                                   congestion_control=drop)
            reset_subscriber = session.declare_subscriber(keys.reset_key(self.instance),
                                                          self._on_reset)
            fault_queryable = None
            if self._fault_inbox is not None:
                fault_queryable = session.declare_queryable(keys.fault_key(self.instance),
                                                            self._on_fault_query)
        except Exception as exc:
            session.close()
            self._disable(f"cannot declare the Zenoh publishers: {exc}")
            return False
        with self._lock:
            self._session = session
            self._reset_subscriber = reset_subscriber
            self._fault_queryable = fault_queryable
            self._status_pub = status_pub
            self._truth_pub = truth_pub
        where = (f"connecting to {self.connect_endpoint}" if self.connect_endpoint
                 else "standalone peer")
        log.info("zenoh telemetry on %s: listening on %s (%s), opened in %.0f ms",
                 keys.truth_key(self.instance), self.listen_endpoint, where,
                 (time.monotonic() - started_s) * 1e3)
        return True

    def _on_reset(self, _sample) -> None:     # on a Zenoh thread: only raise the flag
        self._reset_requested.set()

    def _on_fault_query(self, query) -> None:     # on a Zenoh thread: parse, queue, answer
        try:
            payload = query.payload
            reply = self._fault_inbox.submit(None if payload is None else payload.to_bytes())
            query.reply(query.key_expr, json.dumps(reply, separators=(",", ":")).encode())
        except Exception as exc:  # zenoh raises its own error types; never into zenoh's thread
            self._limited.warning("fault_reply_failed", "could not answer a query on %s (the "
                                  "spec may still be queued): %s", keys.fault_key(self.instance), exc)

    def take_reset_request(self) -> bool:
        """True once per reset put received since the last call."""
        if not self._reset_requested.is_set():
            return False
        self._reset_requested.clear()
        return True

    def _disable(self, reason: str) -> None:
        with self._lock:
            if self._disabled:
                return
            self._disabled = True
            self._truth_pub = None
            self._status_pub = None
        log.error("zenoh telemetry disabled: %s", reason)

    @property
    def truth_heard(self) -> bool:
        """True while the session is open and a subscriber matches `sitl/{i}/truth`: the loop
        builds (geodetic position) and encodes a truth sample only then."""
        pub = self._truth_pub
        return pub is not None and has_subscribers(pub)

    def publish_truth(self, seq: int, t_us: int, truth, geodetic, armed: bool, wind_ned_m_s) -> None:
        """Encode and put now: truth may be the loop's views (Vehicle.truth_view), which the
        next step overwrites, so nothing of it is kept."""
        pub = self._truth_pub
        if pub is None:
            return
        try:
            pub.put(encode_truth(seq, t_us, truth, geodetic, armed, wind_ned_m_s))
            self.published += 1
        except Exception as exc:
            self._disable(f"put on {keys.truth_key(self.instance)} failed: {exc}")

    def publish_status(self, status: dict) -> None:
        pub = self._status_pub
        if pub is None:
            return
        try:
            pub.put(json.dumps(status, separators=(",", ":")).encode())
        except Exception as exc:
            self._disable(f"put on {keys.status_key(self.instance)} failed: {exc}")

    def close(self) -> None:
        with self._lock:
            session = self._session
            self._session = None
            self._truth_pub = None
            self._status_pub = None
            self._disabled = True
        error = close_session(session)
        if error is not None:
            log.debug("closing the Zenoh session: %s", error)
