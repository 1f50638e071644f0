"""UDP endpoints of the MAVLink interface (GCS link and API link).

Each endpoint binds a local port and sends to a configured remote; like PX4 it also learns
the address of every peer that sends it a valid MAVLink frame and sends to those too, so a
client on any port gets replies and streams. Sockets are non-blocking: recv returns at once.
"""
from __future__ import annotations

import errno
import socket
from collections import OrderedDict
from dataclasses import dataclass

from contract import ports
from contract.ports import GCS_REMOTE_PORT, LOOPBACK_HOST as LOOPBACK

MAX_LEARNED_PEERS = 8            # most recently heard peers kept per endpoint
MAX_DATAGRAM_BYTES = 2048        # a MAVLink 2 frame is at most 280 bytes


class EndpointError(OSError):
    """An endpoint could not be opened (the message names it and the address)."""


@dataclass(frozen=True)
class EndpointConfig:
    name: str                    # "gcs" or "api"
    bind_host: str
    bind_port: int
    remote_host: str
    remote_port: int
    stream_profile: str = "normal"   # default stream rates: "normal" or "onboard" (streams.STREAM_PROFILES)


def default_endpoints(
    instance: int,
    bind_host: str = LOOPBACK,
    gcs_bind_port: int | None = None,
    gcs_remote_port: int = GCS_REMOTE_PORT,
    api_bind_port: int | None = None,
    api_remote_port: int | None = None,
    remote_host: str = LOOPBACK,
    api_stream_profile: str = "normal",
) -> tuple[EndpointConfig, EndpointConfig]:
    """The GCS and API endpoints of instance i, PX4 SITL's ports unless overridden.

    api_stream_profile "onboard" gives the API link PX4 SITL's offboard-link rates."""
    if instance < 0:
        raise ValueError(f"instance must be >= 0, got {instance}")
    gcs = EndpointConfig(
        "gcs", bind_host, ports.gcs_bind_port(instance) if gcs_bind_port is None else gcs_bind_port,
        remote_host, gcs_remote_port,
    )
    api = EndpointConfig(
        "api", bind_host, ports.api_bind_port(instance) if api_bind_port is None else api_bind_port,
        remote_host, ports.api_remote_port(instance) if api_remote_port is None else api_remote_port,
        api_stream_profile,
    )
    for cfg in (gcs, api):
        for port in (cfg.bind_port, cfg.remote_port):
            if not 0 <= port <= 65535:
                raise ValueError(f"{cfg.name} endpoint: port {port} outside 0..65535")
    return gcs, api


class UdpEndpoint:
    # A UDP link always sends its streams: PX4's MAVLink instances send to their remote port
    # whether or not a ground station is there (a GCS that appears later sees them at once).
    listening = True

    def __init__(self, config: EndpointConfig) -> None:
        self.config = config
        self.name = config.name
        self._remote = (config.remote_host, config.remote_port)
        self._peers: OrderedDict[tuple[str, int], None] = OrderedDict()
        self._destinations: tuple[tuple[str, int], ...] = (self._remote,)
        self.rx_datagrams = 0
        self.tx_datagrams = 0
        self.tx_errors = 0
        self.rx_errors = 0
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.setblocking(False)
            sock.bind((config.bind_host, config.bind_port))
        except OSError as exc:
            sock.close()
            raise EndpointError(
                f"{config.name} endpoint: cannot bind udp {config.bind_host}:{config.bind_port}: {exc.strerror or exc}"
            ) from exc
        self._sock = sock
        self._recvfrom = sock.recvfrom
        self._sendto = sock.sendto

    @property
    def local_address(self) -> tuple[str, int]:
        return self._sock.getsockname()

    @property
    def destinations(self) -> tuple[tuple[str, int], ...]:
        return self._destinations

    def fileno(self) -> int:
        return self._sock.fileno()

    def recv(self) -> tuple[bytes, tuple[str, int]] | None:
        """One datagram if one is waiting, else None (never blocks)."""
        try:
            data, addr = self._recvfrom(MAX_DATAGRAM_BYTES)
        except BlockingIOError:
            return None
        except OSError as exc:  # e.g. ECONNREFUSED reported for an earlier send
            if exc.errno not in (errno.ECONNREFUSED, errno.EAGAIN, errno.EWOULDBLOCK):
                self.rx_errors += 1
            return None
        self.rx_datagrams += 1
        return data, addr

    def note_peer(self, addr: tuple[str, int]) -> None:
        """Remember a peer that sent a valid frame (most recent first; at most MAX_LEARNED_PEERS)."""
        if addr == self._remote:
            return
        peers = self._peers
        if addr in peers:
            peers.move_to_end(addr)
            return
        peers[addr] = None
        if len(peers) > MAX_LEARNED_PEERS:
            peers.popitem(last=False)
        self._destinations = (self._remote, *peers.keys())

    def send(self, data: bytes) -> None:
        """Send one frame to the configured remote and every learned peer; never blocks."""
        for addr in self._destinations:
            try:
                self._sendto(data, addr)
                self.tx_datagrams += 1
            except OSError:  # buffer full, peer gone: UDP may drop, the loop goes on
                self.tx_errors += 1

    def close(self) -> None:
        self._sock.close()
