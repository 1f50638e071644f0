"""Commander status and the estimate over Zenoh, without ever blocking or crashing the loop.

Session: a Zenoh *peer* with multicast scouting off, listening on loopback only
(tcp/127.0.0.1, port chosen by the OS); with `--zenoh-connect ENDPOINT` it also connects to that
endpoint (normally the router `sitl up` runs). A peer keeps retrying the connection in the
background, so the autopilot runs whether or not the router is up yet (as sitl/telemetry.py).

The session opens on a background thread; until it is open, and after any failure (logged
once, then telemetry is off for the rest of the run), publishing is a no-op. Puts use Zenoh's
DROP congestion control, so a slow subscriber never stalls the loop. Rates are simulation time:
status every STATUS_INTERVAL_US, estimate every ESTIMATE_INTERVAL_US.

Payloads are JSON objects (UTF-8, SI units, frames in the names); docs/commander.md lists the fields.
"""
from __future__ import annotations

import json
import math
import logging
import threading
from dataclasses import fields

from autopilot import keys
from autopilot.estimator.estimate import EstimatorFlags
from mavsitl_common.zenoh_session import LOOPBACK_ANY_PORT, close_session, session_config

log = logging.getLogger("autopilot.telemetry")

STATUS_INTERVAL_US = 100_000          # 10 Hz of sim time
ESTIMATE_INTERVAL_US = 20_000         # 50 Hz of sim time
CLOSE_JOIN_TIMEOUT_S = 5.0            # wall: longest wait for a session still opening at close


def zenoh_config(connect_endpoint: str | None):
    """The zenoh.Config of the autopilot's session (see the module docstring)."""
    return session_config("peer", listen=[LOOPBACK_ANY_PORT],
                          connect=[connect_endpoint] if connect_endpoint else [])


def encode_status(seq: int, status) -> bytes:
    """The `autopilot/{i}/status` payload from a commander VehicleStatus."""
    home = status.home
    payload = {
        "seq": seq,
        "time_usec": status.time_usec,
        "armed": status.armed,
        "mode": status.mode_name,
        "main_mode": status.main_mode,
        "sub_mode": status.sub_mode,
        "landed_state": status.landed_state,
        "landed_state_name": status.landed_state_name,
        "nav_phase": status.nav_phase,
        "checks": [{"name": c.name, "ok": c.ok, "message": c.message} for c in status.checks],
        "checks_ok": status.checks_ok,
        "failsafe": status.failsafe,
        "gcs_link_lost": status.gcs_link_lost,
        "home": None if home is None else {
            "lat_deg": home.lat_deg, "lon_deg": home.lon_deg, "alt_m": home.alt_m,
            "pos_ned_m": list(home.pos_ned_m)},
    }
    return json.dumps(payload, separators=(",", ":"), allow_nan=True).encode()


_FLAG_NAMES = tuple(f.name for f in fields(EstimatorFlags))
# The estimate payload at 50 Hz is formatted directly (json.dumps of the dict costs ~25 us a call
# in the loop): the same JSON json.dumps writes for these types; a value that is not finite (NaN
# lat/lon before the origin is set) takes the json.dumps path, which writes NaN / Infinity.
_ESTIMATE_FORMAT = (
    '{"seq":%d,"time_usec":%d,"pos_ned_m":[%r,%r,%r],"vel_ned_m_s":[%r,%r,%r],"q_wxyz":[%r,%r,%r,%r],'
    '"omega_frd_rad_s":[%r,%r,%r],"yaw_rad":%r,"lat_deg":%r,"lon_deg":%r,"alt_m":%r,"flags":{'
    + ",".join(f'"{name}":%s' for name in _FLAG_NAMES) + "}}")


def encode_estimate(seq: int, est) -> bytes:
    """The `autopilot/{i}/estimate` payload from a FlightCore Estimate or its live view (core.state)."""
    flags = est.flags
    floats = (*est.pos_ned_m.tolist(), *est.vel_ned_m_s.tolist(), *est.q_ned_frd.tolist(),
              *est.omega_frd_rad_s.tolist(), float(est.yaw_rad), float(est.lat_deg), float(est.lon_deg),
              float(est.alt_m))
    if math.isfinite(math.fsum(floats)):
        return (_ESTIMATE_FORMAT % ((int(seq), int(est.t_us)) + floats + tuple(
            "true" if getattr(flags, name) else "false" for name in _FLAG_NAMES))).encode()
    payload = {"seq": int(seq), "time_usec": int(est.t_us), "pos_ned_m": list(floats[0:3]),
               "vel_ned_m_s": list(floats[3:6]), "q_wxyz": list(floats[6:10]), "omega_frd_rad_s": list(floats[10:13]),
               "yaw_rad": floats[13], "lat_deg": floats[14], "lon_deg": floats[15], "alt_m": floats[16],
               "flags": {name: bool(getattr(flags, name)) for name in _FLAG_NAMES}}
    return json.dumps(payload, separators=(",", ":"), allow_nan=True).encode()


class AutopilotTelemetry:
    """Publishes `autopilot/{i}/status` and `autopilot/{i}/estimate` at sim-time rates."""

    def __init__(self, instance: int, connect_endpoint: str | None = None) -> None:
        self.instance = instance
        self.connect_endpoint = connect_endpoint
        self._session = None
        self._status_pub = None
        self._estimate_pub = None
        self._disabled = False
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._open, name="zenoh-open", daemon=True)
        self._next_status_us = 0
        self._next_estimate_us = 0
        self.status_seq = 0
        self.estimate_seq = 0

    def start(self) -> None:
        self._thread.start()

    def wait_open(self, timeout_s: float) -> bool:
        self._thread.join(timeout_s)
        return self._status_pub is not None

    def maybe_publish(self, t_us: int, commander, core) -> None:
        """Publish whatever is due at simulation time t_us (cheap when nothing is)."""
        if t_us < self._next_status_us and t_us < self._next_estimate_us:
            return
        if self._status_pub is None:
            return
        if t_us >= self._next_estimate_us:
            self._next_estimate_us = _next_due(self._next_estimate_us, t_us, ESTIMATE_INTERVAL_US)
            self._put(self._estimate_pub, lambda: encode_estimate(self.estimate_seq, core.state), "estimate")
            self.estimate_seq += 1
        if t_us >= self._next_status_us:
            self._next_status_us = _next_due(self._next_status_us, t_us, STATUS_INTERVAL_US)
            self._put(self._status_pub, lambda: encode_status(self.status_seq, commander.status), "status")
            self.status_seq += 1

    def close(self) -> None:
        with self._lock:
            self._disabled = True
            self._status_pub = self._estimate_pub = None
        # A daemon thread still inside zenoh.open when the interpreter exits aborts the process
        # (forced unwinding through native frames): let it finish; it closes what it opened.
        if self._thread.is_alive():
            self._thread.join(CLOSE_JOIN_TIMEOUT_S)
        with self._lock:
            session, self._session = self._session, None
        close_session(session)   # closing at exit must not raise; an error there changes nothing

    def _put(self, pub, encode, what: str) -> None:
        if pub is None:
            return
        try:
            pub.put(encode())
        except Exception as exc:
            self._disable(f"put on {what} failed: {exc}")

    def _open(self) -> None:
        try:
            import zenoh

            session = zenoh.open(zenoh_config(self.connect_endpoint))
            drop = zenoh.CongestionControl.DROP
            status_pub = session.declare_publisher(keys.status_key(self.instance), congestion_control=drop)
            estimate_pub = session.declare_publisher(keys.estimate_key(self.instance), congestion_control=drop)
        except Exception as exc:  # zenoh raises its own error types; any failure disables
            self._disable(f"cannot open the Zenoh session: {exc}")
            return
        with self._lock:
            if self._disabled:
                session.close()
                return
            self._session = session
            self._estimate_pub = estimate_pub
            self._status_pub = status_pub
        where = f"connecting to {self.connect_endpoint}" if self.connect_endpoint else "peer, loopback only"
        log.info("zenoh telemetry on %s/* (%s)", keys.instance_prefix(self.instance), where)

    def _disable(self, reason: str) -> None:
        with self._lock:
            if self._disabled:
                return
            self._disabled = True
            self._status_pub = self._estimate_pub = None
        log.error("zenoh telemetry disabled: %s", reason)


def _next_due(due_us: int, t_us: int, interval_us: int) -> int:
    """The next time on the grid due_us + k * interval_us strictly after t_us."""
    if due_us <= 0:
        return t_us + interval_us
    k = (t_us - due_us) // interval_us + 1
    return due_us + k * interval_us

