"""A Zenoh session and samples as the recorders see them, for unit tests of subscribers: the
session hands the test the subscriber's callback; samples carry a payload with to_bytes()."""
from __future__ import annotations


class FakePayload:
    def __init__(self, data: bytes) -> None:
        self._data = data

    def to_bytes(self) -> bytes:
        return self._data


class FakeSample:
    def __init__(self, data: bytes) -> None:
        self.payload = FakePayload(data)


class FakeSession:
    """declare_subscriber keeps the key and the callback and returns itself as the subscriber."""

    def declare_subscriber(self, key, callback):
        self.key, self.callback = key, callback
        return self

    def undeclare(self) -> None:
        raise RuntimeError("session closed")          # a recorder's close() must swallow it
