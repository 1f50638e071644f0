"""A test double of the autopilot app for MAVLink interface tests, and a pymavlink client.

FakeApp exposes the contract attributes MavlinkInterface reads (core, commander, params,
events, airframe, battery, gps, plans, mission_progress, time_us) with real EventBus, ParamStore,
Battery, PlanStore, MissionProgress, VehicleStatus, Home, Check and Estimate objects; only the commander's decisions and the
estimator's numbers are scripted. MavClient is a ground station on an ephemeral loopback
port that speaks pymavlink and collects what the interface sends.
"""
from __future__ import annotations

import math
import socket
from dataclasses import dataclass, field, replace
from typing import Iterator

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from autopilot.battery import PARAMS as BATTERY_PARAMS, Battery
from autopilot.rotor_power import RotorPower
from autopilot.commander.checks import Check
from autopilot.commander.status import LANDED_STATE_ON_GROUND, Home, Result, VehicleStatus
from autopilot.estimator.estimate import Estimate, EstimatorFlags, TestRatios
from autopilot.events import EventBus, WARNING
from autopilot.faults.injection import FailureInjection
from autopilot.faults.params import PARAMS as FAULT_PARAMS
from autopilot.mavlink.endpoints import EndpointConfig
from autopilot.mavlink.interface import MavlinkInterface
from autopilot.mavlink.link_params import PARAMS as LINK_PARAMS
from autopilot.params.store import ParamStore
from autopilot.mission.plans import PlanStore
from autopilot.wiring import make_mission_progress
from autopilot.commander.px4_modes import MAIN_AUTO, MAIN_POSCTL, SUB_AUTO_LAND, SUB_AUTO_LOITER, SUB_AUTO_RTL, \
    SUB_AUTO_TAKEOFF, mode_name
from autopilot.params.definitions import ParamDef
from autopilot.setpoint import Setpoint

HOME_LAT_DEG, HOME_LON_DEG, HOME_ALT_M = 47.397742, 8.545594, 488.0   # PX4 SITL default home
DT_US = 4000   # one HIL_SENSOR period at 250 Hz

EXTRA_PARAMS = (
    ParamDef("MIS_TAKEOFF_ALT", 2.5, "m", 0.0, 80.0, "takeoff altitude above home"),
    ParamDef("NAV_DLL_ACT", 0, "enum", 0, 6, "link loss action", is_int=True),
    ParamDef("COM_DL_LOSS_T", 10, "s", 5, 300, "link loss timeout", is_int=True),
    ParamDef("NEG_INT", -1, "", -100, 100, "a negative int (bytewise NaN pattern)", is_int=True),
)


def flags(ok: bool = True) -> EstimatorFlags:
    return EstimatorFlags(*([ok] * 11))


def estimate(pos_ned_m=(0.0, 0.0, 0.0), vel_ned_m_s=(0.0, 0.0, 0.0), yaw_rad=0.0, ok: bool = True) -> Estimate:
    half = 0.5 * yaw_rad
    z3 = np.zeros(3)
    return Estimate(
        t_us=0, q_ned_frd=np.array([math.cos(half), 0.0, 0.0, math.sin(half)]), roll_rad=0.0, pitch_rad=0.0,
        yaw_rad=yaw_rad, omega_frd_rad_s=np.array([0.01, -0.02, 0.03]), pos_ned_m=np.array(pos_ned_m, float),
        vel_ned_m_s=np.array(vel_ned_m_s, float), accel_ned_m_s2=z3,
        lat_deg=HOME_LAT_DEG + pos_ned_m[0] / 111_194.9, lon_deg=HOME_LON_DEG, alt_m=HOME_ALT_M - pos_ned_m[2],
        origin=None, gyro_bias_frd_rad_s=z3, accel_bias_ned_m_s2=z3, baro_offset_m=0.0, pos_std_ned_m=z3,
        vel_std_ned_m_s=z3, tilt_std_rad=0.0, yaw_std_rad=0.0, flags=flags(ok),
        test_ratios=TestRatios(0.0, 0.0, 0.0, 0.0, 0.0),
    )


@dataclass
class FakeOutputs:
    collective_thrust: float = 0.0
    mode: str = "disarmed"
    vel_sp_ned_m_s: tuple = (0.0, 0.0, 0.0)
    accel_sp_ned_m_s2: tuple = (0.0, 0.0, 0.0)
    yaw_sp_rad: float = 0.0
    q_sp_ned_frd: tuple = (1.0, 0.0, 0.0, 0.0)
    rate_sp_frd_rad_s: tuple = (0.0, 0.0, 0.0)


@dataclass
class FakeCore:
    estimate: Estimate = field(default_factory=estimate)
    outputs: FakeOutputs = field(default_factory=FakeOutputs)

    @property
    def state(self) -> Estimate:        # the real core's live view has the same attributes
        return self.estimate

    @property
    def collective_thrust(self) -> float:
        return self.outputs.collective_thrust


@dataclass
class GpsFix:
    time_us: int
    fix_type: int
    lat_deg: float
    lon_deg: float
    alt_m: float
    vel_ned_m_s: tuple
    eph_m: float
    epv_m: float
    satellites: int


@dataclass
class FakeChannel:
    index: int
    kind: str


@dataclass
class FakeAirframe:
    mav_type: str = "QUADROTOR"
    channels: tuple = tuple(FakeChannel(i, "motor") for i in range(4))


class FakeCommander:
    """Records requests; refuses what `refuse` names (with an event, like the real one)."""

    SUPPORTED = {(MAIN_POSCTL, 0), (MAIN_AUTO, SUB_AUTO_TAKEOFF), (MAIN_AUTO, SUB_AUTO_LOITER),
                 (MAIN_AUTO, SUB_AUTO_RTL), (MAIN_AUTO, SUB_AUTO_LAND)}

    def __init__(self, events: EventBus) -> None:
        self.events = events
        self.calls: list[tuple] = []
        self.refuse: dict[str, str] = {}
        self.gcs_heartbeats: list[int] = []
        self.offboard_setpoints: list = []   # every OffboardSetpoint handed over
        self.manual_inputs: list = []        # every (ManualSticks, t_us, source) handed over
        self.manual_taken = True             # what note_manual_control answers
        self.setpoint = Setpoint.on_ground_idle()
        self.orbit_status = None         # an OrbitStatus while "orbiting" (ORBIT_EXECUTION_STATUS)
        self.status = VehicleStatus(
            time_usec=0, armed=False, main_mode=MAIN_AUTO, sub_mode=SUB_AUTO_LOITER, mode_name="AUTO.LOITER",
            landed_state=LANDED_STATE_ON_GROUND, ground_contact=True, maybe_landed=True, landed=True,
            checks=(Check("gyro", True, ""), Check("GPS fix", True, "")),
            home=Home(HOME_LAT_DEG, HOME_LON_DEG, HOME_ALT_M, (0.0, 0.0, 0.0)),
            failsafe=None, nav_phase="hold", gcs_link_lost=False)

    def _answer(self, what: str, *args) -> Result:
        self.calls.append((what, *args))
        if what in self.refuse:
            self.events.emit(WARNING, self.refuse[what], "refusal")
            return Result(False, self.refuse[what])
        return Result(True, what)

    def request_arm(self, force=False):
        r = self._answer("arm", force)
        if r.ok:
            self.status = replace(self.status, armed=True)
        return r

    def request_disarm(self, force=False):
        r = self._answer("disarm", force)
        if r.ok:
            self.status = replace(self.status, armed=False)
        return r

    def request_mode(self, main_mode, sub_mode=0):
        if (main_mode, sub_mode) not in self.SUPPORTED:
            self.calls.append(("mode", main_mode, sub_mode))
            return Result(False, f"Mode {mode_name(main_mode, sub_mode)} not supported")   # no event: tests dedupe
        r = self._answer("mode", main_mode, sub_mode)
        if r.ok:
            self.status = replace(self.status, main_mode=main_mode, sub_mode=sub_mode)
        return r

    def request_takeoff(self, alt_m=math.nan):
        return self._answer("takeoff", alt_m)

    def request_land(self):
        return self._answer("land")

    def request_rtl(self):
        return self._answer("rtl")

    def request_reposition(self, lat_deg, lon_deg, alt_m=math.nan, speed_m_s=math.nan, yaw_rad=math.nan):
        return self._answer("reposition", lat_deg, lon_deg, alt_m, speed_m_s, yaw_rad)

    def request_change_speed(self, speed_m_s):
        return self._answer("change_speed", speed_m_s)

    def request_orbit(self, radius_m, speed_m_s=math.nan, yaw_behaviour=math.nan, lat_deg=math.nan,
                      lon_deg=math.nan, alt_m=math.nan):
        return self._answer("orbit", radius_m, speed_m_s, yaw_behaviour, lat_deg, lon_deg, alt_m)

    def set_home(self, lat_deg, lon_deg, alt_m):
        r = self._answer("set_home", lat_deg, lon_deg, alt_m)
        if r.ok:
            self.status = replace(self.status, home=Home(lat_deg, lon_deg, alt_m, (0.0, 0.0, 0.0)))
        return r

    def note_gcs_heartbeat(self, t_us):
        self.gcs_heartbeats.append(t_us)

    def note_offboard_setpoint(self, setpoint, t_us):
        self.offboard_setpoints.append((setpoint, t_us))

    def note_manual_control(self, sticks, t_us, source):
        self.manual_inputs.append((sticks, t_us, source))
        return self.manual_taken


class FakeApp:
    def __init__(self, param_path=None, plan_path=None) -> None:
        self.events = EventBus()
        self.params = ParamStore(BATTERY_PARAMS + LINK_PARAMS + FAULT_PARAMS + EXTRA_PARAMS, param_path)
        self.plans = PlanStore(plan_path, self.events)
        self.mission_progress = make_mission_progress(self.plans)   # as the app wires it
        self.core = FakeCore()
        self.commander = FakeCommander(self.events)
        self.airframe = FakeAirframe()
        # four iris rotors: 7.07 N at full command, 10 in propellers, 3.76 N each in hover (quad_x.toml)
        self.battery = Battery(self.params, RotorPower.from_rotors((0, 1, 2, 3), (7.066,) * 4, (0.127,) * 4,
                                                                   (3.763,) * 4))
        self.gps: GpsFix | None = GpsFix(0, 3, HOME_LAT_DEG, HOME_LON_DEG, HOME_ALT_M, (0.0, 0.0, 0.0), 0.8, 1.2, 10)
        self.faults = FailureInjection(4)
        self.t_us = 0
        self.actuator_controls = [0.0] * 16

    def time_us(self) -> int:
        return self.t_us


class MavClient:
    """A ground station: ephemeral loopback port, MAVLink 2, system 255 component 190."""

    def __init__(self, system_id: int = 255, component_id: int = 190) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.mav = mavlink.MAVLink(self, system_id, component_id)
        self.decoder = mavlink.MAVLink(None, 0, 0)
        self.target = None
        self.received: list = []

    def write(self, buf: bytes) -> None:       # pymavlink's file interface
        self.sock.sendto(buf, self.target)

    def send_raw(self, data: bytes) -> None:
        self.sock.sendto(data, self.target)

    def drain(self) -> list:
        """Every message waiting on the socket (appended to self.received too)."""
        got = []
        while True:
            try:
                data, _ = self.sock.recvfrom(4096)
            except BlockingIOError:
                break
            got.append(self.decoder.decode(bytearray(data)))
        self.received.extend(got)
        return got

    def close(self) -> None:
        self.sock.close()


class Bench:
    """A FakeApp with a MavlinkInterface whose GCS remote is `client`; time advances per step."""

    def __init__(self, param_path=None, system_id: int = 1, plan_path=None) -> None:
        self.app = FakeApp(param_path, plan_path)
        self.client = MavClient()
        self.other = MavClient()     # a second ground station, only learned from its traffic
        gcs = EndpointConfig("gcs", "127.0.0.1", 0, "127.0.0.1", self.client.port)   # bind: any free port
        self.iface = MavlinkInterface(self.app, (gcs,), system_id=system_id,
                                      unix_time_us=lambda: 1_700_000_000_000_000)
        self.gcs_port = self.iface.links[0].endpoint.local_address[1]
        self.client.target = ("127.0.0.1", self.gcs_port)
        self.other.target = ("127.0.0.1", self.gcs_port)

    def step(self, n: int = 1) -> list:
        """n polls of one HIL period each; the client drains after every poll (no socket overflow)."""
        got = []
        for _ in range(n):
            self.app.t_us += DT_US
            self.iface.poll(self.app.t_us)
            got.extend(self.client.drain())
        return got

    def step_client(self, client=None) -> list:
        """One poll of one HIL period; what `client` (default: the GCS) received after it."""
        self.app.t_us += DT_US
        self.iface.poll(self.app.t_us)
        return (client or self.client).drain()

    def exchange(self, send, n: int = 2, client=None) -> list:
        """Send with `send(client.mav)`, poll n times, return what the client received."""
        client = client or self.client
        send(client.mav)
        got = []
        for _ in range(n):
            self.app.t_us += DT_US
            self.iface.poll(self.app.t_us)
            got.extend(client.drain())
        return got

    def close(self) -> None:
        self.iface.close()
        self.client.close()
        self.other.close()


def stepped_bench() -> Iterator[Bench]:
    """Fixture body: a Bench after one poll (the interface has sent its first HEARTBEAT), closed
    afterwards. Use as `bench = pytest.fixture(stepped_bench, name="bench")`."""
    bench = Bench()
    try:
        bench.step(1)
        yield bench
    finally:
        bench.close()


def of_type(msgs, name: str) -> list:
    return [m for m in msgs if m.get_type() == name]
