"""Building the autopilot's components from its AppConfig: the parameter table (airframe
defaults, the per-instance file), the plans and the mission's progress, the battery, the Zenoh telemetry and its MAVLink link, the
.tlog opener, the HIL packer, and the routing of parameter changes and events. The app
(app.py) calls these in order; each returns what it built."""
from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from pymavlink.dialects.v20 import common as mavlink

from autopilot.battery import Battery
from autopilot.events import EventBus
from autopilot.faults.injection import BATTERY, OFF, FailureInjection
from autopilot.flight_core import FLIGHT_CORE_PARAMS
from autopilot.hil.link import HilAddress
from autopilot.hil.messages import HilPacker
from autopilot.mavlink.endpoints import EndpointConfig
from autopilot.mavlink.messages import MAV_TYPES
from autopilot.mavlink.tlog import TlogWriter, tlog_path
from autopilot.mavlink.zenoh_endpoint import ZenohMavlinkEndpoint
from autopilot.mission.plans import PlanStore
from autopilot.mission.progress import MissionProgress
from autopilot.params.definitions import all_param_defs
from autopilot.params.store import ParamStore
from autopilot.rotor_power import RotorPower
from autopilot.telemetry import AutopilotTelemetry
from contract.busy_poll import AUTOPILOT_DEFAULT_US

log = logging.getLogger("autopilot")   # the app's logger: these lines have always carried its name

# SYS_AUTOSTART reported per frame type (PX4 airframe numbers: 4001 generic quadcopter,
# 6001 generic hexarotor x)
SYS_AUTOSTART_BY_TYPE = {"QUADROTOR": 4001, "HEXAROTOR": 6001}


@dataclass(frozen=True)
class AppConfig:
    airframe: str
    instance: int
    hil: HilAddress
    endpoints: tuple[EndpointConfig, ...]
    state_dir: Path | None = None
    use_ground_truth: bool = False
    zenoh: bool = True
    zenoh_connect: str | None = None
    zenoh_mavlink: bool = True        # with zenoh: a MAVLink link on mavlink/{i}/out and /in
    tlog_dir: Path | None = None      # a .tlog per MAVLink link per run in this directory (None: none)
    hil_timeout_s: float = 1.0
    hil_busy_poll_s: float = AUTOPILOT_DEFAULT_US * 1e-6   # contract/busy_poll.py
    stats_period_s: float = 0.0       # > 0: log loop statistics this often (wall)


def open_params(config: AppConfig, airframe) -> ParamStore:
    """Every parameter (autopilot/params/definitions.py), the airframe's defaults and
    SYS_AUTOSTART applied, the instance's stored values loaded from config.state_dir."""
    defs = all_param_defs()
    names = {d.name for d in defs}
    overrides = {}
    for name, value in airframe.param_overrides.items():
        if name in names:
            overrides[name] = value
        else:
            log.warning("airframe %s: parameter %s is not in the table; ignored", airframe.name, name)
    autostart = SYS_AUTOSTART_BY_TYPE.get(airframe.mav_type)
    if autostart is not None and "SYS_AUTOSTART" in names:
        overrides.setdefault("SYS_AUTOSTART", autostart)
    path = None
    if config.state_dir is not None:
        path = Path(config.state_dir) / f"params_instance{config.instance}.json"
    store = ParamStore(defs, path, overrides)
    for problem in store.load_problems:
        log.warning("%s", problem)
    return store


def open_plans(config: AppConfig, events: EventBus) -> PlanStore:
    """The mission, geofence and rally plans, kept in missions_instance<i>.json in
    config.state_dir (in memory only without one); a file that cannot be read is an ERROR event."""
    path = None
    if config.state_dir is not None:
        path = Path(config.state_dir) / f"missions_instance{config.instance}.json"
    return PlanStore(path, events)


def make_mission_progress(plans: PlanStore) -> MissionProgress:
    """The mission's progress, reset by every new mission plan."""
    progress = MissionProgress()
    progress.follow(plans)
    return progress


def motor_channels(airframe) -> tuple[int, ...]:
    """The index in controls[16] of each motor, in motor order (motor 1 first), as PX4 numbers
    motors for MAV_CMD_INJECT_FAILURE and the ESC reports."""
    return tuple(ch.index for ch in airframe.channels if ch.kind == "motor")


def make_battery(airframe, params: ParamStore) -> Battery:
    """The battery model, drawn by the airframe's rotors (momentum-theory power, rotor_power.py)."""
    return Battery(params, RotorPower.from_airframe(airframe))


def route_param_changes(params: ParamStore, core, battery: Battery) -> None:
    """Apply each parameter change to the flight core (its parameters) and the battery (BAT*)."""
    core_param_names = frozenset(d.name for d in FLIGHT_CORE_PARAMS)

    def on_param_change(name: str, value: float) -> None:
        if name in core_param_names:
            try:
                core.apply_params({name: value})
            except ValueError as exc:
                log.error("parameter %s=%s not applied to the flight core: %s", name, value, exc)
        if name.startswith(("BAT", "SIM_BAT")):
            battery.apply_params(params)
    params.subscribe(on_param_change)


def route_fault_changes(faults: FailureInjection, battery: Battery, commander=None) -> None:
    """An injected battery failure makes the pack read empty until it is cleared; an injected motor
    failure reaches the commander as the ESC report of a stopped motor (PX4 FailureDetector)."""
    faults.subscribe(lambda: setattr(battery, "forced_empty", faults.kind(BATTERY) == OFF))
    if commander is not None:
        faults.subscribe(lambda: commander.note_motor_failures(stopped_motor_mask(faults)))


def stopped_motor_mask(faults: FailureInjection) -> int:
    """Bit i set for each motor i (0-based) an injected failure stopped."""
    return sum(1 << i for i in faults.stopped_motors())


def make_telemetry(config: AppConfig) -> AutopilotTelemetry | None:
    """The Zenoh session (None with zenoh off)."""
    return AutopilotTelemetry(config.instance, config.zenoh_connect) if config.zenoh else None


def publish_events(events: EventBus, telemetry: AutopilotTelemetry, time_us: Callable[[], int]) -> None:
    """Every event also goes to Zenoh, stamped with the vehicle's time."""
    events.subscribe(lambda event: telemetry.publish_event(time_us(), event))


def zenoh_mavlink_links(config: AppConfig, telemetry: AutopilotTelemetry | None) -> tuple:
    """The MAVLink link on mavlink/{i}/out|in, when Zenoh and zenoh_mavlink are on."""
    if telemetry is not None and config.zenoh_mavlink:
        return (ZenohMavlinkEndpoint(telemetry),)
    return ()


def tlog_opener(config: AppConfig, start_unix_s: float):
    """link name -> a new TlogWriter in config.tlog_dir (tlog.py names it); None without a dir."""
    directory = config.tlog_dir
    if directory is None:
        return None

    def open_tlog(link_name: str) -> TlogWriter:
        writer = TlogWriter.open(tlog_path(directory, config.instance, link_name, start_unix_s))
        log.info("MAVLink %s link logged to %s", link_name, writer.path)
        return writer
    return open_tlog


def make_packer(system_id: int, airframe) -> HilPacker:
    """The HIL message packer, speaking as the autopilot component of this vehicle type."""
    return HilPacker(system_id, mavlink.MAV_COMP_ID_AUTOPILOT1,
                     MAV_TYPES.get(airframe.mav_type, mavlink.MAV_TYPE_GENERIC))
