"""MavlinkInterface: the autopilot as ground stations and APIs see it (PX4-compatible).

The app calls poll(t_us) once per HIL_SENSOR iteration (and on wall time while the HIL link is
silent, with a separate schedule clock: poll(t_us, schedule_us), so streams keep going while the
vehicle's time, which every message carries, stands still). A poll reads every endpoint
(non-blocking; at most MAX_DATAGRAMS_PER_POLL each), handles what arrived, sends the streams
that are due in sim time, continues any parameter list in progress, runs the mission protocol's
timers (mission_protocol.py: re-requests, MISSION_CURRENT on a change, MISSION_ITEM_REACHED),
hands offboard setpoints and MANUAL_CONTROL sticks to the commander (offboard_receiver.py,
manual_control_receiver.py), turns pending events into STATUSTEXT and saves changed parameters. With nothing to do it costs one recv per socket
and a few integer comparisons.
"""
from __future__ import annotations

import logging
from typing import Callable, Sequence

from pymavlink.dialects.v20 import common as mavlink

from autopilot.events import ERROR, INFO, Event
from autopilot.faults.injection import MAVLINK_SIGNAL, OFF
from autopilot.mavlink import messages as m
from autopilot.mavlink.commands import CommandDispatcher, CommandOutcome, CommandRequest
from autopilot.mavlink.endpoints import EndpointConfig, UdpEndpoint
from autopilot.mavlink.framing import RxCounters, decode_datagram
from autopilot.mavlink.ftp import nak_payload
from autopilot.mavlink.mission_protocol import HANDLED as MISSION_MESSAGES, MissionProtocol
from autopilot.mavlink.offboard_receiver import HANDLED as OFFBOARD_MESSAGES, OffboardReceiver
from autopilot.mavlink.manual_control_receiver import HANDLED as MANUAL_MESSAGES, ManualControlReceiver
from autopilot.mavlink.param_protocol import ParamProtocol
from autopilot.commander.px4_modes import decode_custom_mode
from autopilot.mavlink.streams import STREAM_PROFILES, StreamScheduler
from autopilot.mavlink.vehicle_messages import VehicleMessages

MAX_DATAGRAMS_PER_POLL = 64      # per endpoint: a flood cannot stall the control loop
# mission messages may also address the mission planner component (PX4 mavlink_mission.cpp
# CHECK_SYSID_COMPID_MISSION: our component, MAV_COMP_ID_MISSIONPLANNER or MAV_COMP_ID_ALL)
MISSION_PLANNER_COMPONENT = mavlink.MAV_COMP_ID_MISSIONPLANNER
SAVE_RETRY_US = 5_000_000        # sim time between attempts while the parameter file cannot be written
COMPONENT_ID = mavlink.MAV_COMP_ID_AUTOPILOT1

_log = logging.getLogger(__name__)


class Link:
    """One endpoint with its own sequence numbers, stream schedule and parameter cursor, and
    optionally a .tlog of every frame it sends and every valid frame it receives (tlog.py),
    stamped tlog_epoch_us + the schedule clock (so a tlog's time advances with the simulation)."""

    def __init__(self, endpoint: UdpEndpoint, system_id: int, component_id: int, tlog=None,
                 tlog_epoch_us: int = 0) -> None:
        self.endpoint = endpoint
        self.name = endpoint.name
        self.encoder = mavlink.MAVLink(None, system_id, component_id)
        self.scheduler = StreamScheduler(STREAM_PROFILES[endpoint.config.stream_profile])
        self.param_cursor: int | None = None
        self.sent_messages = 0
        self.schedule_us = 0      # the stream schedule's clock at the current poll
        self.tlog = tlog
        self.tlog_epoch_us = tlog_epoch_us

    def send(self, msg) -> None:
        enc = self.encoder
        buf = msg.pack(enc)
        enc.seq = (enc.seq + 1) & 0xFF
        self.endpoint.send(buf)
        self.sent_messages += 1
        if self.tlog is not None:
            self.tlog.write(self.tlog_epoch_us + self.schedule_us, buf)

    def log_received(self, msg) -> None:
        if self.tlog is not None:
            self.tlog.write(self.tlog_epoch_us + self.schedule_us, bytes(msg.get_msgbuf()))

    def close(self) -> None:
        self.endpoint.close()
        if self.tlog is not None:
            self.tlog.close()


class MavlinkInterface:
    def __init__(
        self,
        app,
        endpoints: Sequence[EndpointConfig],
        system_id: int,
        component_id: int = COMPONENT_ID,
        unix_time_us: Callable[[], int] | None = None,
        extra_endpoints: Sequence = (),
        tlogs: Callable[[str], object] | None = None,
        tlog_epoch_us: int = 0,
    ) -> None:
        """endpoints: UDP links to open; extra_endpoints: links already made that behave as a
        UdpEndpoint does (the Zenoh link, zenoh_endpoint.py), served after the UDP ones;
        tlogs(link_name): that link's tlog.TlogWriter or None (no tlog)."""
        if not 1 <= system_id <= 255:
            raise ValueError(f"MAVLink system id must be 1..255, got {system_id}")
        self._app = app
        self.system_id = system_id
        self.component_id = component_id
        for cfg in (*endpoints, *(ep.config for ep in extra_endpoints)):
            if cfg.stream_profile not in STREAM_PROFILES:
                raise ValueError(f"{cfg.name} endpoint: stream profile {cfg.stream_profile!r} is not one of "
                                 f"{sorted(STREAM_PROFILES)}")
        opened: list[UdpEndpoint] = []
        try:
            for cfg in endpoints:
                opened.append(UdpEndpoint(cfg))
        except Exception:
            for ep in opened:
                ep.close()
            raise
        self.links = tuple(Link(ep, system_id, component_id, tlogs(ep.name) if tlogs else None, tlog_epoch_us)
                           for ep in (*opened, *extra_endpoints))
        self._decoder = mavlink.MAVLink(None, 0, 0)
        self.rx = RxCounters()
        self.ignored: dict[str, int] = {}
        self.handler_errors = 0
        enc = self.links[0].encoder if self.links else mavlink.MAVLink(None, system_id, component_id)
        self._vm = VehicleMessages(app, enc, self.rx, unix_time_us)
        self._commands = CommandDispatcher(app, self._vm, enc, system_id)
        self._param_protocol = ParamProtocol(app.params, app.events)
        self._missions = MissionProtocol(app.plans, app.mission_progress, app.events,
                                         lambda: self._vm.mission_current(self._now_us))
        self._offboard = OffboardReceiver(app)
        self._manual_control = ManualControlReceiver(app, system_id)
        self._pending_events: list[Event] = []
        self._statustext_id = 0
        self._now_us = 0
        self._schedule_us = 0
        self._next_save_us = 0
        self._save_problem: str | None = None
        self._handlers = {
            "HEARTBEAT": self._on_heartbeat,
            "COMMAND_LONG": self._on_command_long,
            "COMMAND_INT": self._on_command_int,
            "SET_MODE": self._on_set_mode,
            "PARAM_REQUEST_LIST": self._on_param_request_list,
            "PARAM_REQUEST_READ": self._on_param_request_read,
            "PARAM_SET": self._on_param_set,
            "TIMESYNC": self._on_timesync,
            "FILE_TRANSFER_PROTOCOL": self._on_ftp,
        }
        for name in MISSION_MESSAGES:
            self._handlers[name] = self._on_mission
        for name in OFFBOARD_MESSAGES:
            self._handlers[name] = self._offboard.handle
        for name in MANUAL_MESSAGES:
            self._handlers[name] = self._manual_control.handle
        self._event_subscriber = self._pending_events.append
        app.events.subscribe(self._event_subscriber)

    # ----- the loop ----------------------------------------------------------------------
    def poll(self, t_us: int, schedule_us: int | None = None) -> None:
        """t_us: the vehicle's time (every message's timestamp, commands, TIMESYNC);
        schedule_us: the clock the streams and parameter saves are scheduled on (default t_us;
        the app runs it on past t_us while the simulation is silent)."""
        s_us = t_us if schedule_us is None else schedule_us
        if s_us < self._schedule_us:          # clock went backwards: restart the schedules
            for link in self.links:
                link.scheduler.restart(s_us)
            self._next_save_us = s_us
        self._now_us = t_us
        self._schedule_us = s_us
        for link in self.links:
            link.schedule_us = s_us
            self._receive(link)
        built: dict[int, object] | None = None     # a message due on several links is built once
        for link in self.links:
            sched = link.scheduler
            if s_us >= sched.next_due_us:
                due = sched.due(s_us)     # the schedule moves on whether or not the link is heard
                if link.endpoint.listening:
                    if built is None:
                        built = {}
                    self._send_streams(link, due, t_us, built)
            if link.param_cursor is not None:
                self._param_protocol.pump(link)
        self._missions.pump(self.links, s_us)
        if self._pending_events:
            self._send_statustexts()
        params = self._app.params
        if params.dirty and s_us >= self._next_save_us:
            self._save_params(params, s_us)

    def _save_params(self, params, t_us: int) -> None:
        """Save changed parameters; while that fails, retry every SAVE_RETRY_US and say so once."""
        problem = params.save_if_dirty()
        if problem is None:
            if self._save_problem is not None:
                self._app.events.emit(INFO, "parameters saved again", "info")
            self._save_problem = None
            return
        self._next_save_us = t_us + SAVE_RETRY_US
        if problem != self._save_problem:
            self._app.events.emit(ERROR, f"parameters not saved: {problem}", "info")
        self._save_problem = problem

    def close(self) -> None:
        self._app.events.unsubscribe(self._event_subscriber)
        for link in self.links:
            link.close()

    def stats(self) -> dict[str, object]:
        """Counters for logs and tests: received frames, problems, ignored traffic."""
        return {
            "rx": self.rx.as_dict(),
            "ignored": dict(self.ignored),
            "handler_errors": self.handler_errors,
            "param_sets_refused": self._param_protocol.refused_sets,
            "param_reads_unknown": self._param_protocol.unknown_requests,
            "missions": self._missions.stats(),
            "offboard": self._offboard.stats(),
            "manual_control": self._manual_control.stats(),
            "links": {l.name: {"sent": l.sent_messages, "rx_datagrams": l.endpoint.rx_datagrams,
                               "tx_errors": l.endpoint.tx_errors} for l in self.links},
        }

    # ----- receive -----------------------------------------------------------------------
    def _receive(self, link: Link) -> None:
        recv = link.endpoint.recv
        for _ in range(MAX_DATAGRAMS_PER_POLL):
            got = recv()
            if got is None:
                return
            data, addr = got
            msgs = decode_datagram(self._decoder, data, self.rx)
            if not msgs:
                continue
            link.endpoint.note_peer(addr)
            for msg in msgs:
                link.log_received(msg)
                self._dispatch(msg, link)

    def _ignore(self, why: str) -> None:
        self.ignored[why] = self.ignored.get(why, 0) + 1

    def _dispatch(self, msg, link: Link) -> None:
        if msg.get_srcSystem() == self.system_id and msg.get_srcComponent() == self.component_id:
            self._ignore("own_echo")
            return
        if self._app.faults.kind(MAVLINK_SIGNAL) == OFF and not _ends_signal_failure(msg):
            self._ignore("mavlink_signal_failure")     # injected (faults/injection.py)
            return
        handler = self._handlers.get(msg.get_type())
        if handler is None:
            self._ignore(f"unhandled:{msg.get_type()}")
            return
        if not self._addressed_to_us(msg):
            return
        try:
            handler(msg, link)
        except Exception:   # a bug reached by odd input must not stop the flight loop
            self.handler_errors += 1
            _log.exception("MAVLink %s handler failed on %s", msg.get_type(), msg)

    def _addressed_to_us(self, msg) -> bool:
        target_system = getattr(msg, "target_system", 0)
        if target_system not in (0, self.system_id):
            self._ignore("other_system")
            return False
        target_component = getattr(msg, "target_component", 0)
        if target_component in (0, self.component_id):
            return True
        if target_component == MISSION_PLANNER_COMPONENT and msg.get_type() in MISSION_MESSAGES:
            return True
        self._ignore("other_component")
        return False

    # ----- handlers ----------------------------------------------------------------------
    def _on_heartbeat(self, msg, link: Link) -> None:
        if msg.type == mavlink.MAV_TYPE_GCS:
            self._app.commander.note_gcs_heartbeat(self._now_us)

    def _on_command_long(self, msg, link: Link) -> None:
        self._run_command(CommandRequest.from_command_long(msg), link)

    def _on_command_int(self, msg, link: Link) -> None:
        self._run_command(CommandRequest.from_command_int(msg), link)

    def _run_command(self, req: CommandRequest, link: Link) -> None:
        try:
            outcome = self._commands.handle(req, link, self._now_us)
        except Exception:   # a bug behind the command: answer FAILED rather than leave the client retrying
            self.handler_errors += 1
            _log.exception("command %d failed", req.command)
            self._app.events.emit(ERROR, f"command {req.command} failed: internal error (see the autopilot log)",
                                  "refusal")
            outcome = CommandOutcome(mavlink.MAV_RESULT_FAILED)
        link.send(m.command_ack(link.encoder, req.command, outcome.result, req.source_system, req.source_component))
        for reply in outcome.replies:
            link.send(reply)

    def _on_set_mode(self, msg, link: Link) -> None:
        mode = decode_custom_mode(msg.custom_mode)
        outcome = self._commands.set_mode(msg.base_mode, mode.main_mode, mode.sub_mode)
        link.send(m.command_ack(link.encoder, mavlink.MAV_CMD_DO_SET_MODE, outcome.result,
                                msg.get_srcSystem(), msg.get_srcComponent()))

    def _on_param_request_list(self, msg, link: Link) -> None:
        self._param_protocol.start_list(link)

    def _on_param_request_read(self, msg, link: Link) -> None:
        self._param_protocol.read(msg, link)

    def _on_param_set(self, msg, link: Link) -> None:
        self._param_protocol.set(msg, self.links)

    def _on_timesync(self, msg, link: Link) -> None:
        """Answer a TIMESYNC request (tc1 == 0) with our clock, sim time in ns, as PX4 does."""
        if msg.tc1 == 0:
            link.send(link.encoder.timesync_encode(self._now_us * 1000, msg.ts1))

    def _on_ftp(self, msg, link: Link) -> None:
        """MAVLink FTP is not implemented: NAK every request at once (see ftp.py)."""
        payload = nak_payload(msg.payload)
        if payload is None:
            self._ignore("ftp_too_short")
            return
        link.send(link.encoder.file_transfer_protocol_encode(0, msg.get_srcSystem(), msg.get_srcComponent(),
                                                             payload))

    def _on_mission(self, msg, link: Link) -> None:
        self._missions.handle(msg, link)

    # ----- send --------------------------------------------------------------------------
    def _send_streams(self, link: Link, due_ids: list[int], t_us: int, built: dict) -> None:
        vm = self._vm
        for msg_id in due_ids:
            if msg_id in built:
                msg = built[msg_id]
            else:
                msg = built[msg_id] = vm.build(msg_id, t_us)
            if msg is not None:
                link.send(msg)

    def _send_statustexts(self) -> None:
        events = list(self._pending_events)
        self._pending_events.clear()      # same list object: it is the bus subscription
        for event in events:
            self._statustext_id = (self._statustext_id + 1) & 0xFFFF or 1
            for link in self.links:
                for chunk in m.statustext_chunks(link.encoder, event.severity, event.text, self._statustext_id):
                    link.send(chunk)


def _ends_signal_failure(msg) -> bool:
    """An injected MAVLink signal failure drops every message except the INJECT_FAILURE command
    that can end it (PX4 has no way back once its link is gone; a test needs one)."""
    return msg.get_type() in ("COMMAND_LONG", "COMMAND_INT") and msg.command == mavlink.MAV_CMD_INJECT_FAILURE

