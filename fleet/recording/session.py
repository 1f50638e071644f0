"""A recorder's Zenoh side: subscriptions whose samples wait in Zenoh channels for the writer,
and a watch on the link to the router.

The recorder is a Zenoh *client* of the router. When the router goes away, the client keeps
retrying its endpoint and, once the router is back, re-declares its subscriptions there by
itself (zenoh does this; tests/integration/test_record_reconnect.py checks it), so samples flow
into the same channels again, within the retry period every session of the project uses
(contract/zenoh_session.py: 0.2 .. 1 s instead of zenoh's 1 .. 4 s). `RouterLink` only observes the link, from the routers the session is
connected to, so the recorder can say when the link went and came back and count reconnects.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from contract import autopilot_keys
from contract import sitl_keys

DEFAULT_KEYS = f"{sitl_keys.ROOT}/**,{autopilot_keys.ROOT}/**"   # every telemetry key of both processes


def parse_key_list(text: str) -> list[str]:
    """'a/**, b/*/c' -> ['a/**', 'b/*/c']; ValueError for an empty list."""
    keys = [part.strip() for part in text.split(",") if part.strip()]
    if not keys:
        raise ValueError(f"no key expression in {text!r}")
    return keys


def _sample_item(sample) -> tuple[str, float, bytes | None]:
    """(key, recv_wall_s, payload bytes) of a Zenoh sample; payload None when the binding cannot
    convert it (the writer counts it as unreadable)."""
    recv_wall_s = time.time()
    try:
        key = str(sample.key_expr)
    except Exception:
        key = "?"
    try:
        payload = sample.payload.to_bytes()
    except Exception:
        payload = None
    return key, recv_wall_s, payload


class SampleQueue:
    """The recorder's subscriptions, each with a FIFO channel (CHANNEL_CAPACITY samples) that
    Zenoh fills on its own threads without Python; the recorder's thread takes the samples out
    (`get`, `drain`) as (key, recv_wall_s, payload bytes), recv_wall_s stamped when taken
    (within IDLE_SLEEP_S of arrival while the recorder keeps up). No Python callback thread, no
    handover between threads per sample, and samples taken in batches: at 2000 samples/s a third
    less CPU than a callback feeding a queue (bench/fleet_load.py's load). A full
    channel holds Zenoh's receive thread back, so a slow disk delays samples rather than losing
    them, up to the router's own queue."""

    CHANNEL_CAPACITY = 1 << 16   # samples per key expression (~30 s of a 10-vehicle stack)
    IDLE_SLEEP_S = 0.02          # wall s between looks at empty channels

    def __init__(self) -> None:
        self._subscribers: list = []
        self._next = 0           # the channel looked at first, for fairness between expressions

    def subscribe(self, session, key_expressions: list[str]) -> None:
        import zenoh

        for expression in key_expressions:
            self._subscribers.append(session.declare_subscriber(
                expression, zenoh.handlers.FifoChannel(self.CHANNEL_CAPACITY)))

    def _take(self):
        """One sample from any channel, None when all are empty."""
        count = len(self._subscribers)
        for offset in range(count):
            index = (self._next + offset) % count
            try:
                sample = self._subscribers[index].try_recv()
            except Exception:   # a channel closed under us (session closing): nothing to take
                sample = None
            if sample is not None:
                self._next = index
                return _sample_item(sample)
        return None

    def get(self, timeout_s: float):
        """The next sample, or None after timeout_s."""
        deadline_s = time.monotonic() + timeout_s
        while True:
            item = self._take()
            if item is not None:
                return item
            left_s = deadline_s - time.monotonic()
            if left_s <= 0:
                return None
            time.sleep(min(self.IDLE_SLEEP_S, left_s))

    def drain(self):
        """Every sample waiting now, without waiting for more."""
        while (item := self._take()) is not None:
            yield item

    def close(self) -> None:
        for subscriber in self._subscribers:
            try:
                subscriber.undeclare()
            except Exception:  # session already closed: nothing left to release
                pass
        self._subscribers.clear()


@dataclass(frozen=True)
class LinkChange:
    """The link to the router went (`up` False) or came back (`up` True)."""
    up: bool
    router: str | None        # the Zenoh id of the router lost, or of the one joined
    reconnects: int           # reconnects so far, this one included
    down_s: float | None      # with up: monotonic seconds the link was down (None: not seen down)

    def as_payload(self) -> dict:
        """The recording's LINK_KEY line payload."""
        payload = {"state": "back" if self.up else "lost", "router": self.router,
                   "reconnects": self.reconnects}
        if self.down_s is not None:
            payload["down_s"] = round(self.down_s, 3)
        return payload


def _router_of(session) -> str | None:
    """The Zenoh id of the first router the session is connected to, None when none is."""
    try:
        routers = list(session.info.routers_zid())
    except Exception:   # a session closing under us has no router
        return None
    return str(routers[0]) if routers else None


class RouterLink:
    """Whether a client session has its router, polled: `poll()` returns a LinkChange when the
    link went or came back since the last poll. A router that restarted between two polls shows
    as another router id: counted as a reconnect too (down_s None)."""

    def __init__(self, session, clock=time.monotonic, router_of=_router_of):
        self._session = session
        self._clock = clock
        self._router_of = router_of
        self.router = router_of(session)
        self.reconnects = 0
        self._joined = self.router is not None   # the first router seen is no reconnect
        self._lost_at_s: float | None = None if self.router else clock()

    @property
    def up(self) -> bool:
        return self.router is not None

    def poll(self) -> LinkChange | None:
        current = self._router_of(self._session)
        if current == self.router:
            return None
        previous, self.router = self.router, current
        if current is None:
            self._lost_at_s = self._clock()
            return LinkChange(up=False, router=previous, reconnects=self.reconnects, down_s=None)
        if self._joined:
            self.reconnects += 1
        self._joined = True
        down_s = None if previous is not None else self._clock() - self._lost_at_s
        self._lost_at_s = None
        return LinkChange(up=True, router=current, reconnects=self.reconnects, down_s=down_s)
