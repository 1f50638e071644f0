"""The MAVLink interface's Zenoh link: frames out on `mavlink/{i}/out`, in from `mavlink/{i}/in`.

It behaves as a UdpEndpoint does for the interface (recv / send / note_peer / counters), so the
Zenoh link is one more Link with its own sequence numbers, stream schedule and replies: a ground
station behind `sitl bridge` sees exactly what one on the UDP GCS link sees. The frames travel
through the autopilot's Zenoh session (autopilot/telemetry.py); while it is not open, sends are
counted as not delivered and nothing arrives. While no subscriber matches `mavlink/{i}/out`
(`listening` False), the interface packs no streams for this link (nothing is packed for a link
nobody listens to); replies to what arrives on `mavlink/{i}/in` still go out.
"""
from __future__ import annotations

from dataclasses import dataclass

ZENOH_PEER = ("zenoh", 0)        # the "address" every frame from mavlink/{i}/in comes from


@dataclass(frozen=True)
class ZenohLinkConfig:
    name: str = "zenoh"
    stream_profile: str = "normal"   # streams.STREAM_PROFILES: the GCS link's rates by default


class ZenohMavlinkEndpoint:
    def __init__(self, telemetry, config: ZenohLinkConfig = ZenohLinkConfig()) -> None:
        self.config = config
        self.name = config.name
        self._telemetry = telemetry
        self.rx_datagrams = 0
        self.tx_datagrams = 0
        self.tx_errors = 0          # frames not delivered (session not open, or a failed put)
        self.tx_unheard = 0         # frames not put because nobody subscribed to mavlink/{i}/out
        self.rx_errors = 0

    def recv(self) -> tuple[bytes, tuple[str, int]] | None:
        """One payload from mavlink/{i}/in if one is waiting, else None (never blocks)."""
        data = self._telemetry.take_mavlink()
        if data is None:
            return None
        self.rx_datagrams += 1
        return data, ZENOH_PEER

    @property
    def listening(self) -> bool:
        return self._telemetry.mavlink_listened()

    def note_peer(self, addr) -> None:
        """Every Zenoh subscriber gets every frame: there are no peers to learn."""

    def send(self, data: bytes) -> None:
        if not self.listening:
            self.tx_unheard += 1
            return
        if self._telemetry.publish_mavlink(data):
            self.tx_datagrams += 1
        else:
            self.tx_errors += 1

    def close(self) -> None:
        """The session belongs to the telemetry object, which closes it."""
