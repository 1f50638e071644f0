"""`sitl bridge`: a local UDP MAVLink endpoint for vehicles anywhere on the Zenoh network.

Vehicle -> ground station: every payload on `mavlink/{i}/out` (one MAVLink frame, contract/autopilot_keys.py)
is sent as one UDP datagram to the ground station's address (`--udp`, QGroundControl's
127.0.0.1:14550 by default) and to every peer that has sent the bridge a valid frame (as PX4's
UDP links do, so MAVProxy or pymavlink on any port get the traffic too). The system id in each
frame's header is learned: system id -> instance.

Ground station -> vehicle: each datagram on the bridge's own UDP port is split into frames
(pymavlink's parser); a frame addressed to a system (target_system != 0) goes to that vehicle's
`mavlink/{i}/in`; a broadcast frame (no target, or target 0: HEARTBEAT, most GCS traffic) goes
to every vehicle seen. A frame for a system not seen, garbage bytes, a frame with a bad CRC:
counted, dropped, never fatal.

Zenoh: a client of the router at `--zenoh-connect`; a client reconnects by itself when the
router goes away and comes back. Zenoh's callback thread sends UDP; the main thread receives it.
"""

from __future__ import annotations

import logging
import socket
import threading
from collections import OrderedDict
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink

from contract import autopilot_keys
from contract.mavlink_framing import SYSTEM_ID_OFFSET

log = logging.getLogger("sitl.bridge")

MAX_DATAGRAM_BYTES = 2048       # a MAVLink 2 frame is at most 280 bytes; GCSs send one a datagram
MAX_LEARNED_PEERS = 8           # ground-station addresses kept besides --udp


def frame_system_id(frame: bytes) -> int | None:
    """The sender's system id from a MAVLink 1 or 2 frame header; None if it is not a frame."""
    if len(frame) < 8:
        return None
    offset = SYSTEM_ID_OFFSET.get(frame[0])   # byte of the sender's system id, by start marker
    return None if offset is None else frame[offset]


def parse_address(text: str) -> tuple[str, int]:
    """'HOST:PORT' -> (host, port); ValueError naming the problem."""
    host, colon, port_text = str(text).rpartition(":")
    if not colon or not host:
        raise ValueError(f"{text!r} is not HOST:PORT (e.g. 127.0.0.1:14550)")
    try:
        port = int(port_text)
    except ValueError:
        raise ValueError(f"{text!r}: port {port_text!r} is not a number") from None
    if not 0 <= port <= 65535:
        raise ValueError(f"{text!r}: port {port} outside 0..65535")
    return host, port


@dataclass
class BridgeCounters:
    to_gcs_frames: int = 0
    to_vehicle_frames: int = 0
    udp_send_errors: int = 0
    bad_datagrams: int = 0          # datagrams from the ground station with no valid frame
    bad_frames: int = 0             # frames with a bad CRC or unknown id
    unknown_target: int = 0         # frames for a system no vehicle has announced
    put_errors: int = 0             # frames Zenoh refused (session closing, router gone)
    bad_vehicle_frames: int = 0     # payloads on mavlink/{i}/out that are not a MAVLink frame
    vehicles: dict[int, int] = field(default_factory=dict)   # system id -> instance

    def as_dict(self) -> dict:
        return {**{k: v for k, v in self.__dict__.items() if k != "vehicles"},
                "vehicles": {str(sysid): inst for sysid, inst in sorted(self.vehicles.items())}}


class MavlinkBridge:
    """Joins `session` (a zenoh client) and a UDP socket bound at `bind` sending to `gcs`."""

    def __init__(self, session, gcs: tuple[str, int], bind: tuple[str, int] = ("127.0.0.1", 0),
                 instances: tuple[int, ...] = ()) -> None:
        self.counters = BridgeCounters()
        self._gcs = gcs
        self._peers: OrderedDict[tuple[str, int], None] = OrderedDict()
        self._destinations: tuple[tuple[str, int], ...] = (gcs,)
        self._lock = threading.Lock()
        self._publishers: dict[int, object] = {}
        self._session = session
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._sock.bind(bind)
        except OSError as exc:
            self._sock.close()
            raise OSError(f"cannot bind udp {bind[0]}:{bind[1]}: {exc.strerror or exc}") from None
        self._sock.settimeout(0.2)
        keys = [autopilot_keys.mavlink_out_key(i) for i in instances] or [autopilot_keys.ALL_MAVLINK_OUT]
        self._subscribers = [session.declare_subscriber(k, self._on_vehicle_frame) for k in keys]

    @property
    def local_address(self) -> tuple[str, int]:
        return self._sock.getsockname()

    # ---- vehicle -> ground station (Zenoh's thread) -------------------------------------
    def _on_vehicle_frame(self, sample) -> None:
        try:
            key, frame = str(sample.key_expr), bytes(sample.payload.to_bytes())
        except Exception:  # a sample the binding cannot convert
            self.counters.bad_vehicle_frames += 1
            return
        instance = autopilot_keys.instance_of_mavlink_key(key)
        sysid = frame_system_id(frame)
        if instance is None or sysid is None:
            self.counters.bad_vehicle_frames += 1
            return
        if self.counters.vehicles.get(sysid) != instance:
            self._learn_vehicle(sysid, instance)
        for addr in self._destinations:
            try:
                self._sock.sendto(frame, addr)
            except OSError:   # nobody listening yet, buffer full: UDP drops, the bridge goes on
                self.counters.udp_send_errors += 1
        self.counters.to_gcs_frames += 1

    def _learn_vehicle(self, sysid: int, instance: int) -> None:
        with self._lock:
            self.counters.vehicles[sysid] = instance
            if instance not in self._publishers:
                self._publishers[instance] = self._session.declare_publisher(
                    autopilot_keys.mavlink_in_key(instance))
        log.info("vehicle system id %d on %s", sysid, autopilot_keys.mavlink_out_key(instance))
        print(f"sitl bridge: vehicle system id {sysid} (instance {instance}) on the network", flush=True)

    # ---- ground station -> vehicle (the caller's thread) --------------------------------
    def serve_once(self) -> None:
        """Receive at most one datagram (waits up to 0.2 s) and route its frames."""
        try:
            data, addr = self._sock.recvfrom(MAX_DATAGRAM_BYTES)
        except (socket.timeout, BlockingIOError):
            return
        except OSError:       # ECONNREFUSED from an earlier send to a closed port
            return
        frames = self._frames_of(data)
        if not frames:
            self.counters.bad_datagrams += 1
            return
        self._note_peer(addr)
        for msg in frames:
            self._route_to_vehicle(msg)

    def _frames_of(self, data: bytes) -> list:
        parser = mavlink.MAVLink(None)     # one a datagram: a partial frame never spills into the next
        parser.robust_parsing = True
        try:
            msgs = parser.parse_buffer(data) or []
        except Exception:    # pymavlink raises on some malformed input even when robust
            return []
        good = [m for m in msgs if m.get_type() != "BAD_DATA"]
        self.counters.bad_frames += len(msgs) - len(good)
        return good

    def _route_to_vehicle(self, msg) -> None:
        target = getattr(msg, "target_system", 0)
        with self._lock:
            if target:
                instance = self.counters.vehicles.get(target)
                pubs = [] if instance is None else [self._publishers[instance]]
            else:
                pubs = list(self._publishers.values())
        if not pubs:
            self.counters.unknown_target += 1
            return
        frame = bytes(msg.get_msgbuf())
        for pub in pubs:
            try:
                pub.put(frame)
            except Exception:   # zenoh raises its own errors on a closing session: count, go on
                self.counters.put_errors += 1
                continue
            self.counters.to_vehicle_frames += 1

    def _note_peer(self, addr: tuple[str, int]) -> None:
        if addr == self._gcs:
            return
        with self._lock:
            peers = self._peers
            peers[addr] = None
            peers.move_to_end(addr)
            if len(peers) > MAX_LEARNED_PEERS:
                peers.popitem(last=False)
            self._destinations = (self._gcs, *peers.keys())

    def close(self) -> None:
        for sub in self._subscribers:
            try:
                sub.undeclare()
            except Exception:  # the session may already be gone
                pass
        self._subscribers = []
        for pub in self._publishers.values():
            try:
                pub.undeclare()
            except Exception:
                pass
        self._publishers = {}
        self._sock.close()
