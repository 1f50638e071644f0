"""A refusal's reason reaches the script even when its STATUSTEXT comes after the COMMAND_ACK.

The vehicle (PX4 too) sends acks at once and queues text, so the two arrive in either order; the
scripts must show the vehicle's reason in both.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from gcs_scripts.common import MAV, REASON_WAIT_VEHICLE_S, Vehicle

SYSID = 1
COMMAND = MAV.MAV_CMD_INJECT_FAILURE


class ScriptedLink:
    """A pymavlink-like connection that answers each COMMAND_LONG with a scripted message train."""

    def __init__(self, train: list[mavlink.MAVLink_message]):
        self._encoder = mavlink.MAVLink(None, srcSystem=SYSID, srcComponent=1)
        self._decoder = mavlink.MAVLink(None)
        self._train = train          # what the vehicle sends after the command, in order
        self._queue: list = []
        self.mav = self
        self.target_system = self.target_component = 0

    def _wire(self, msg: mavlink.MAVLink_message):
        return self._decoder.parse_char(msg.pack(self._encoder))

    def command_long_send(self, *args) -> None:
        self._queue = [self._wire(m) for m in self._train]

    def heartbeat_send(self, *args) -> None:
        pass

    def recv_match(self, blocking: bool = False, timeout: float | None = None):
        """One message per blocking read, so each pump sees the train one message further."""
        return self._queue.pop(0) if blocking and self._queue else None


def system_time(ms: int) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_system_time_message(0, ms)


def ack(result: int) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_command_ack_message(COMMAND, result, 0, 0, 255, 190)


def text(words: str) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_statustext_message(MAV.MAV_SEVERITY_WARNING, words.encode(), 0, 0)


def refused_with(train) -> str:
    vehicle = Vehicle(ScriptedLink(train), SYSID, echo_statustext=False)
    vehicle.time_boot_ms = 1000
    result = vehicle.command_long(COMMAND, (0.0,) * 7, "a failure")
    assert result == MAV.MAV_RESULT_DENIED, result
    return vehicle.refusal_reason()


def test_text_after_the_ack_is_waited_for_and_shown():
    later_ms = 1000 + int(REASON_WAIT_VEHICLE_S * 1000 / 2)
    reason = refused_with([system_time(1000), ack(MAV.MAV_RESULT_DENIED),
                           system_time(later_ms), text("injection disabled")])
    assert reason == " (vehicle says: 'injection disabled')", reason


def test_text_before_the_ack_is_shown():
    reason = refused_with([text("injection disabled"), ack(MAV.MAV_RESULT_DENIED)])
    assert reason == " (vehicle says: 'injection disabled')", reason


def test_no_text_within_the_wait_gives_no_reason_and_no_stale_one():
    late_ms = 1000 + int(REASON_WAIT_VEHICLE_S * 1000) + 100
    vehicle = Vehicle(ScriptedLink([ack(MAV.MAV_RESULT_DENIED), system_time(late_ms)]), SYSID,
                      echo_statustext=False)
    vehicle.time_boot_ms = 1000
    vehicle.statustexts.append("an old message")     # from before the request: never the reason
    vehicle.statustext_count = 1
    assert vehicle.command_long(COMMAND, (0.0,) * 7, "a failure") == MAV.MAV_RESULT_DENIED
    reason = vehicle.refusal_reason()
    assert reason == "", reason
