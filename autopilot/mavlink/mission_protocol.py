"""The MAVLink mission protocol (plans: mission, geofence, rally points), as PX4 runs it.

One transfer at a time for the whole vehicle (PX4's static _transfer_in_progress), on the link
and with the ground station (system, component) that started it. Behaviour and numbers from PX4
src/modules/mavlink/mavlink_mission.cpp / mavlink_mission.h (MavlinkMissionManager):

- Upload: MISSION_COUNT -> MISSION_REQUEST(_INT) 0 .. n-1, each answered by MISSION_ITEM(_INT)
  -> MISSION_ACK. Each item is checked on arrival (autopilot/mission/checks.py); a refusal ends
  the upload with that MISSION_ACK result. The plan is checked whole at the end and stored
  (PlanStore.replace: persisted, then swapped in); the ACK carries its opaque id. Until then
  the previous plan stays in place, whole, whatever happens. An upload of the plan already
  stored (same checksum) is acknowledged without touching it, so the mission's progress stays
  (PX4: "only need to update if the mission actually changed"). MISSION_COUNT 0 clears the plan.
- Re-requests: a missing item is requested again every RETRY_TIMEOUT_US (250 ms) until
  PROTOCOL_TIMEOUT_US (5 s) pass without a message from the ground station; then the upload is
  given up: STATUSTEXT "Operation timeout" (PX4's) and MISSION_ACK MAV_MISSION_OPERATION_CANCELLED
  (PX4 sends no ACK there; ArduPilot sends this one, and it tells a still-listening client why).
  With one poll per 4 ms that is 19 re-requests.
- An item with another sequence number than the one requested is ignored (PX4); the re-request
  asks for the right one. MISSION_ACK MAV_MISSION_OPERATION_CANCELLED from the ground station
  cancels an upload; MAV_MISSION_UNSUPPORTED switches between MISSION_REQUEST and
  MISSION_REQUEST_INT and asks again (what MAVSDK answers to a MISSION_REQUEST).
- Download: MISSION_REQUEST_LIST -> MISSION_COUNT (with the opaque id) -> MISSION_REQUEST(_INT)
  k -> MISSION_ITEM(_INT) k; the request of the item just sent is answered again, any other is
  MISSION_ACK MAV_MISSION_ERROR and ends the download; the ground station's MISSION_ACK ends it.
  A new MISSION_REQUEST_LIST for the same type restarts it (PX4).
- INT or float: PX4's _int_mode, per link, starting in float mode: a MISSION_REQUEST_INT or
  MISSION_ITEM_INT switches the link to the _INT messages, a MISSION_REQUEST or MISSION_ITEM back.
- A second transfer while one runs: MISSION_COUNT gets MISSION_ACK MAV_MISSION_ERROR and a
  STATUSTEXT ("busy"), addressed to the one who sent it (PX4 addresses its ACK to the ongoing
  transfer's partner, which would break that transfer); a MISSION_REQUEST_LIST gets PX4's "Mission
  download request ignored, already active"; an item from someone else MISSION_ACK ERROR. The
  running transfer goes on. A download whose items were all sent counts as finished for a new
  request (PX4, for a quick reconnect that never sent the final ACK).
- MISSION_CLEAR_ALL (a type or MAV_MISSION_TYPE_ALL) -> MISSION_ACK; MISSION_SET_CURRENT ->
  MissionProgress.request_current, out of range a STATUSTEXT; both refused while a transfer runs.
- pump() each poll: re-requests and timeouts, MISSION_CURRENT on every link as soon as the
  mission's progress changes, one MISSION_ITEM_REACHED per item reached.

Times are the interface's schedule clock (microseconds of simulation time that keep running
while the simulation is silent), taken from link.schedule_us in handle() and given to pump().
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

from pymavlink.dialects.v20 import common as mavlink

from autopilot.events import ERROR, INFO, WARNING
from autopilot.mavlink import mission_messages as mm
from autopilot.mission.checks import (MISSION, MISSION_TYPES, Refusal, check_count, check_item, check_legacy_frame,
                                      check_plan, type_name)
from autopilot.mission.items import MissionItem
from autopilot.mission.plans import Plan, plan_checksum

M = mavlink
HANDLED = frozenset({
    "MISSION_COUNT", "MISSION_ITEM", "MISSION_ITEM_INT", "MISSION_REQUEST", "MISSION_REQUEST_INT",
    "MISSION_REQUEST_LIST", "MISSION_ACK", "MISSION_CLEAR_ALL", "MISSION_SET_CURRENT",
    "MISSION_WRITE_PARTIAL_LIST", "MISSION_REQUEST_PARTIAL_LIST",   # not supported by PX4 either: ignored
})
RETRY_TIMEOUT_US = 250_000        # PX4 mavlink_mission.h MAVLINK_MISSION_RETRY_TIMEOUT_DEFAULT
PROTOCOL_TIMEOUT_US = 5_000_000   # PX4 mavlink_mission.h MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT
UPLOAD, DOWNLOAD = "upload", "download"

_log = logging.getLogger(__name__)


@dataclass
class Transfer:
    kind: str                      # UPLOAD (ground station -> vehicle) or DOWNLOAD
    mission_type: int
    count: int
    link: object
    partner: tuple[str, int, int]  # (link name, system, component) of the ground station
    last_recv_us: int              # schedule clock of the partner's last message
    last_sent_us: int              # schedule clock of our last request or item
    next_seq: int = 0              # upload: the item expected next; download: the item to send next
    items: list[MissionItem] = field(default_factory=list)   # upload: the items received so far
    plan: Plan | None = None       # download: the plan being sent (a snapshot)
    retries: int = 0

    def is_from(self, msg, link) -> bool:
        return self.partner == (link.name, msg.get_srcSystem(), msg.get_srcComponent())


def _partner(msg, link) -> tuple[str, int, int]:
    return link.name, msg.get_srcSystem(), msg.get_srcComponent()


class MissionProtocol:
    def __init__(self, plans, progress, events, current_message: Callable[[], object]) -> None:
        """plans: PlanStore; progress: MissionProgress; current_message(): the MISSION_CURRENT to
        send now (built where the stream builds it)."""
        self._plans = plans
        self._progress = progress
        self._events = events
        self._current_message = current_message
        self._transfer: Transfer | None = None
        self._int_mode: dict[str, bool] = {}          # link name -> PX4 _int_mode (False until INT is seen)
        self._last_upload: tuple | None = None        # (partner, type, count, opaque_id) of the last upload
        self._sent_version = progress.version
        self._sent_reached = progress.reached_count
        self.counters = {"uploads_completed": 0, "uploads_failed": 0, "uploads_cancelled": 0,
                         "downloads_completed": 0, "re_requests": 0, "timeouts": 0}
        self.ignored: dict[str, int] = {}
        self._handlers = {
            "MISSION_COUNT": self._on_count,
            "MISSION_ITEM": lambda msg, link: self._on_item(msg, link, legacy=True),
            "MISSION_ITEM_INT": lambda msg, link: self._on_item(msg, link, legacy=False),
            "MISSION_REQUEST": lambda msg, link: self._on_request(msg, link, int_mode=False),
            "MISSION_REQUEST_INT": lambda msg, link: self._on_request(msg, link, int_mode=True),
            "MISSION_REQUEST_LIST": self._on_request_list,
            "MISSION_ACK": self._on_ack,
            "MISSION_CLEAR_ALL": self._on_clear_all,
            "MISSION_SET_CURRENT": self._on_set_current,
        }

    def stats(self) -> dict[str, object]:
        return {**self.counters, "ignored": dict(self.ignored)}

    # ----- the loop ----------------------------------------------------------------------
    def handle(self, msg, link) -> None:
        """One mission message (HANDLED) from `link`."""
        handler = self._handlers.get(msg.get_type())
        if handler is None:
            self._ignore(f"unsupported:{msg.get_type()}")
        else:
            handler(msg, link)

    def pump(self, links: Sequence, schedule_us: int) -> None:
        """Each poll: re-requests and timeouts of the transfer, MISSION_CURRENT on a change of
        the mission's progress, MISSION_ITEM_REACHED for each item reached, on every link."""
        if self._transfer is not None:
            self._check_timeouts(self._transfer, schedule_us)
        progress = self._progress
        # reached items first: a ground station that sees MISSION_CURRENT say COMPLETE has
        # already heard that the last item was reached
        if progress.reached_count != self._sent_reached:
            for seq in progress.reached_since(self._sent_reached):
                for link in links:
                    link.send(mm.mission_item_reached(link.encoder, seq))
            self._sent_reached = progress.reached_count
        if progress.version != self._sent_version:
            self._sent_version = progress.version
            msg = self._current_message()
            for link in links:
                link.send(msg)

    # ----- uploads -----------------------------------------------------------------------
    def _on_count(self, msg, link) -> None:
        mission_type, count = msg.mission_type, msg.count
        self._end_finished_download()
        transfer = self._transfer
        if transfer is not None and not (transfer.kind == UPLOAD and transfer.is_from(msg, link)
                                         and transfer.next_seq == 0):   # same client again: MISSION_REQUEST 0 lost
            self._refuse(msg, link, mission_type, Refusal(M.MAV_MISSION_ERROR, f"mission upload refused: busy with "
                                                          f"a {transfer.kind} of the {type_name(transfer.mission_type)}"))
            return
        self._transfer = None
        self._last_upload = None
        refusal = check_count(mission_type, count)
        if refusal is not None:
            self._refuse(msg, link, mission_type, refusal)
        elif count == 0:
            self._store(link, (msg.get_srcSystem(), msg.get_srcComponent()), mission_type, ())
        else:
            now = link.schedule_us
            self._transfer = Transfer(UPLOAD, mission_type, count, link, _partner(msg, link), now, now)
            self._request(self._transfer, now)

    def _on_item(self, msg, link, legacy: bool) -> None:
        self._int_mode[link.name] = not legacy
        transfer = self._transfer
        if transfer is None and self._repeats_last_item(msg, link):
            self._ack(link, msg, msg.mission_type, M.MAV_MISSION_ACCEPTED, self._last_upload[3])
            return
        if transfer is None or transfer.kind != UPLOAD or not transfer.is_from(msg, link):
            why = "no upload in progress" if transfer is None else f"busy with a {transfer.kind}"
            self._refuse(msg, link, msg.mission_type, Refusal(M.MAV_MISSION_ERROR, f"mission item ignored: {why}"))
            return
        if msg.mission_type != transfer.mission_type:
            self._fail_upload(transfer, Refusal(M.MAV_MISSION_ERROR, f"mission upload: item of type "
                                                f"{msg.mission_type} in a {type_name(transfer.mission_type)} upload"))
            return
        transfer.last_recv_us = link.schedule_us
        if msg.seq != transfer.next_seq:
            self._ignore("item_out_of_sequence")     # PX4 ignores it; the re-request asks for the right one
            return
        item = MissionItem.from_mission_item(msg) if legacy else MissionItem.from_mission_item_int(msg)
        refusal = (check_legacy_frame(msg.frame) if legacy else None) or check_item(item, transfer.count)
        if refusal is not None:
            self._fail_upload(transfer, refusal)
            return
        transfer.items.append(item)
        transfer.next_seq += 1
        if transfer.next_seq < transfer.count:
            self._request(transfer, link.schedule_us)
        else:
            self._finish_upload(transfer)

    def _finish_upload(self, transfer: Transfer) -> None:
        self._transfer = None
        refusal = check_plan(transfer.mission_type, transfer.items)
        if refusal is not None:
            self._fail_upload(transfer, refusal)
            return
        self._store(transfer.link, transfer.partner[1:], transfer.mission_type, transfer.items)

    def _store(self, link, target: tuple[int, int], mission_type: int, items) -> None:
        """Make `items` the plan (unless it is the one stored) and acknowledge to `target`
        (system, component)."""
        opaque_id = plan_checksum(items)
        problem = None
        if opaque_id != self._plans.get(mission_type).opaque_id:
            problem = self._plans.replace(mission_type, items)
        if problem is not None:
            self.counters["uploads_failed"] += 1
            self._events.emit(ERROR, f"{type_name(mission_type)} upload failed: {problem}", "info")
            link.send(mm.mission_ack(link.encoder, *target, M.MAV_MISSION_ERROR, mission_type))
            return
        self.counters["uploads_completed"] += 1
        self._last_upload = ((link.name, *target), mission_type, len(items), opaque_id) if items else None
        link.send(mm.mission_ack(link.encoder, *target, M.MAV_MISSION_ACCEPTED, mission_type, opaque_id))

    def _fail_upload(self, transfer: Transfer, refusal: Refusal) -> None:
        """End the upload with the refusal's MISSION_ACK; the stored plan is untouched."""
        self._transfer = None
        self.counters["uploads_failed"] += 1
        self._events.emit(WARNING, refusal.reason, "refusal")
        link = transfer.link
        link.send(mm.mission_ack(link.encoder, *transfer.partner[1:], refusal.result, transfer.mission_type))

    def _repeats_last_item(self, msg, link) -> bool:
        """The last item of the upload just completed, sent again (its ACK was lost): PX4 ACKs it."""
        last = self._last_upload
        return (last is not None and last[0] == _partner(msg, link) and last[1] == msg.mission_type
                and msg.seq == last[2] - 1)

    def _request(self, transfer: Transfer, now_us: int) -> None:
        link = transfer.link
        link.send(mm.mission_request(link.encoder, *transfer.partner[1:], transfer.next_seq, transfer.mission_type,
                                     self._int_mode.get(link.name, False)))
        transfer.last_sent_us = now_us

    # ----- downloads ---------------------------------------------------------------------
    def _on_request_list(self, msg, link) -> None:
        mission_type = msg.mission_type
        self._end_finished_download()
        transfer = self._transfer
        if mission_type not in MISSION_TYPES:
            self._refuse(msg, link, mission_type, Refusal(M.MAV_MISSION_UNSUPPORTED,
                                                          f"mission type {mission_type} is not supported"))
            return
        if transfer is not None and not (transfer.kind == DOWNLOAD and transfer.mission_type == mission_type):
            self._ignore("download_while_busy")
            self._events.emit(INFO, "Mission download request ignored, already active", "refusal")
            return
        plan = self._plans.get(mission_type)
        link.send(mm.mission_count(link.encoder, msg.get_srcSystem(), msg.get_srcComponent(), len(plan),
                                   mission_type, plan.opaque_id))
        self._transfer = None
        if len(plan):
            now = link.schedule_us
            self._transfer = Transfer(DOWNLOAD, mission_type, len(plan), link, _partner(msg, link), now, now,
                                      plan=plan)

    def _on_request(self, msg, link, int_mode: bool) -> None:
        self._int_mode[link.name] = int_mode
        transfer = self._transfer
        if transfer is None:
            self._ignore("request_without_download")    # PX4: silently, some OSDs send these
            return
        if not transfer.is_from(msg, link) or transfer.kind != DOWNLOAD or msg.mission_type != transfer.mission_type:
            self._ignore("request_not_for_this_transfer")
            return
        transfer.last_recv_us = link.schedule_us
        seq = msg.seq
        if seq == transfer.next_seq and seq < transfer.count:
            transfer.next_seq += 1
        elif seq != transfer.next_seq - 1:          # anything but the item just sent, asked again
            self._transfer = None
            self._refuse(msg, link, transfer.mission_type, Refusal(
                M.MAV_MISSION_ERROR, f"mission download: item {seq} requested, expected {transfer.next_seq}"))
            return
        link.send(self._item_message(transfer.plan.items[seq], link, msg, int_mode))
        transfer.last_sent_us = link.schedule_us

    def _item_message(self, item: MissionItem, link, msg, int_mode: bool):
        if item.mission_type == MISSION:
            item = replace(item, current=int(item.seq == self._progress.current_seq))
        to_message = item.to_mission_item_int if int_mode else item.to_mission_item
        return to_message(link.encoder, msg.get_srcSystem(), msg.get_srcComponent())

    def _end_finished_download(self) -> None:
        """A download whose items were all sent ends with the next request even without its
        final MISSION_ACK (PX4 handle_mission_request_list, "maybe_completed")."""
        transfer = self._transfer
        if transfer is not None and transfer.kind == DOWNLOAD and transfer.next_seq >= transfer.count:
            self._transfer = None
            self.counters["downloads_completed"] += 1

    # ----- acknowledgements, clear, set current ------------------------------------------
    def _on_ack(self, msg, link) -> None:
        transfer = self._transfer
        if transfer is None or not transfer.is_from(msg, link) or msg.mission_type != transfer.mission_type:
            self._ignore("ack_not_for_this_transfer")
        elif transfer.kind == DOWNLOAD:
            self._transfer = None
            done = msg.type == M.MAV_MISSION_ACCEPTED and transfer.next_seq == transfer.count
            self.counters["downloads_completed"] += int(done)
        elif msg.type == M.MAV_MISSION_OPERATION_CANCELLED:
            self._transfer = None
            self.counters["uploads_cancelled"] += 1
        elif msg.type == M.MAV_MISSION_UNSUPPORTED:     # the client wants the other request message
            self._int_mode[link.name] = not self._int_mode.get(link.name, False)
            transfer.last_recv_us = link.schedule_us
            self._request(transfer, link.schedule_us)
        else:
            self._ignore(f"ack_{msg.type}_during_upload")   # PX4 only warns

    def _on_clear_all(self, msg, link) -> None:
        mission_type = msg.mission_type
        self._end_finished_download()
        if self._transfer is not None:
            self._refuse(msg, link, mission_type, Refusal(M.MAV_MISSION_ERROR, "mission clear refused: busy with a "
                                                          f"{self._transfer.kind}"))
            return
        types = MISSION_TYPES if mission_type == M.MAV_MISSION_TYPE_ALL else (mission_type,)
        if not set(types) <= set(MISSION_TYPES):
            self._refuse(msg, link, mission_type, Refusal(M.MAV_MISSION_UNSUPPORTED,
                                                          f"mission type {mission_type} is not supported"))
            return
        self._last_upload = None
        problems = [p for p in (self._plans.clear(t) for t in types if len(self._plans.get(t))) if p]
        if problems:
            self._events.emit(ERROR, f"mission clear failed: {'; '.join(problems)}", "info")
        self._ack(link, msg, mission_type, M.MAV_MISSION_ERROR if problems else M.MAV_MISSION_ACCEPTED)

    def _on_set_current(self, msg, link) -> None:
        if self._transfer is not None:
            self._ignore("set_current_while_busy")
            self._events.emit(WARNING, f"mission item {msg.seq} not set as current: busy with a "
                                       f"{self._transfer.kind}", "refusal")
        elif not self._progress.request_current(msg.seq):
            self._events.emit(WARNING, f"mission item {msg.seq} not set as current: the mission has "
                                       f"{self._progress.total} items", "refusal")
            link.send(self._current_message())    # MISSION_CURRENT answers every MISSION_SET_CURRENT

    # ----- timeouts ----------------------------------------------------------------------
    def _check_timeouts(self, transfer: Transfer, now_us: int) -> None:
        if now_us < transfer.last_recv_us or now_us < transfer.last_sent_us:   # the clock restarted
            transfer.last_recv_us = transfer.last_sent_us = now_us
            return
        if transfer.kind == UPLOAD and now_us - transfer.last_sent_us > RETRY_TIMEOUT_US:
            transfer.retries += 1
            self.counters["re_requests"] += 1
            self._request(transfer, now_us)
        elif now_us - transfer.last_recv_us > PROTOCOL_TIMEOUT_US:
            self._time_out(transfer)

    def _time_out(self, transfer: Transfer) -> None:
        self._transfer = None
        if transfer.kind == DOWNLOAD and transfer.next_seq >= transfer.count:
            self.counters["downloads_completed"] += 1    # all items sent; only the final ACK is missing
            return
        self.counters["timeouts"] += 1
        what = f"{type_name(transfer.mission_type)} {transfer.kind}"
        if transfer.kind == UPLOAD:
            self.counters["uploads_failed"] += 1
            link = transfer.link
            link.send(mm.mission_ack(link.encoder, *transfer.partner[1:], M.MAV_MISSION_OPERATION_CANCELLED,
                                     transfer.mission_type))
            what += f" abandoned at item {transfer.next_seq} after {transfer.retries} re-requests"
        self._events.emit(ERROR, f"Operation timeout: {what}", "info")

    # ----- helpers -----------------------------------------------------------------------
    def _ack(self, link, msg, mission_type: int, result: int, opaque_id: int = 0) -> None:
        link.send(mm.mission_ack(link.encoder, msg.get_srcSystem(), msg.get_srcComponent(), result, mission_type,
                                 opaque_id))

    def _refuse(self, msg, link, mission_type: int, refusal: Refusal) -> None:
        """MISSION_ACK with the refusal's result to the sender of msg, and a STATUSTEXT."""
        self._ignore(f"refused:{refusal.result}")
        self._events.emit(WARNING, refusal.reason, "refusal")
        self._ack(link, msg, mission_type, refusal.result)

    def _ignore(self, why: str) -> None:
        self.ignored[why] = self.ignored.get(why, 0) + 1
