"""A whole stack: a Zenoh router (or a client of one) and N simulator/autopilot pairs.

Instance i: `sitl run --instance i` serving HIL on port hil_base+i, `autopilot run --instance i`
(MAVLink system id 1+i) talking to it, sending GCS traffic to the GCS port and API traffic to
api_base+i, both joined to the same Zenoh router. `Stack.start()` returns once every autopilot
reports ready, or raises StackError (a child died, or the bounded wait ran out) after stopping
everything. Used by `sitl up`, `sitl demo`, the integration tests and the benchmarks.
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from contract import ports
from contract.busy_poll import MAX_US as MAX_BUSY_POLL_US, stack_children_busy_poll_us
from fleet.kernel_progress import compile_note
from fleet.launcher import Child, Supervisor
from fleet.readiness import ReadinessMonitor
from fleet.zenoh_router import DEFAULT_LISTEN, open_client_retrying, open_router

MAX_VEHICLES = 10  # ports are base+i: API 14540+i must stay below the GCS port 14550
READY_TIMEOUT_S = 120.0  # wall seconds for every autopilot to report ready (numba compiles first)
PROGRESS_PERIOD_S = 5.0  # wall seconds between two progress lines while waiting
POLL_S = 0.2  # wall seconds between two checks of the children


class StackError(Exception):
    """The stack could not start or lost a process; the message says which and why."""


@dataclass(frozen=True)
class StackPorts:
    """UDP ports of one stack (docs/architecture.md, processes and ports)."""

    hil_base: int = ports.HIL_PORT_BASE  # sitl i serves HIL on hil_base+i (PX4 simulator port)
    gcs: int = ports.GCS_REMOTE_PORT  # every autopilot sends GCS traffic here (QGroundControl's port)
    api_base: int = ports.API_REMOTE_PORT_BASE  # autopilot i sends API traffic to api_base+i (MAVSDK's port)
    gcs_bind_base: int = ports.GCS_BIND_PORT_BASE  # autopilot i's local GCS-link port (PX4 SITL: 18570+i)
    api_bind_base: int = ports.API_BIND_PORT_BASE  # autopilot i's local API-link port (PX4 SITL: 14580+i)

    def for_instance(self, i: int) -> dict[str, int]:
        return {
            "hil": self.hil_base + i,
            "gcs": self.gcs,
            "api": self.api_base + i,
            "gcs_bind": self.gcs_bind_base + i,
            "api_bind": self.api_bind_base + i,
        }

    @classmethod
    def offset(cls, delta: int) -> StackPorts:
        """Every port shifted by delta (tests give each stack its own range)."""
        base = cls()
        return cls(base.hil_base + delta, base.gcs + delta, base.api_base + delta,
                   base.gcs_bind_base + delta, base.api_bind_base + delta)


@dataclass(frozen=True)
class StackConfig:
    airframe: str = "quad_x"
    vehicles: int = 1
    speed: float = 1.0  # simulation speed: 1 real time, k times real time, 0 as fast as possible
    seed: int = 0
    zenoh_connect: str | None = None  # alone: join this router as a client instead of embedding one
    zenoh_listen: str | None = None  # where the embedded router listens (DEFAULT_LISTEN); with
    #                                  zenoh_connect too: the embedded router links to that one
    first_instance: int = 0  # instances first_instance .. first_instance+vehicles-1
    ports: StackPorts = field(default_factory=StackPorts)
    sim_args: tuple[str, ...] = ()  # extra `sitl run` arguments, e.g. ("--wind", "5")
    autopilot_args: tuple[str, ...] = ()  # extra `autopilot run` arguments
    state_dir: Path | None = None  # autopilot parameter storage (params_instance<i>.json in it)
    log_dir: Path | None = None  # where children's logs go (a fresh temp dir when None)
    ready_timeout_s: float = READY_TIMEOUT_S
    busy_poll_us: float | None = None  # the children's --busy-poll-us; None: contract/busy_poll.py decides

    def validate(self) -> None:
        if not 1 <= self.vehicles <= MAX_VEHICLES:
            raise StackError(f"--vehicles {self.vehicles} is outside 1..{MAX_VEHICLES}")
        if self.first_instance < 0 or self.first_instance + self.vehicles > MAX_VEHICLES:
            raise StackError(f"--first-instance {self.first_instance} with --vehicles {self.vehicles}: instances "
                             f"must stay within 0..{MAX_VEHICLES - 1} (API port 14540+i below the GCS port 14550)")
        if not (self.speed == 0 or 0.01 <= self.speed <= 1000):
            raise StackError(f"--speed {self.speed} must be 0 (as fast as possible) or within 0.01..1000")
        if self.seed < 0:
            raise StackError(f"--seed {self.seed} must be >= 0")
        if self.busy_poll_us is not None and not 0.0 <= self.busy_poll_us <= MAX_BUSY_POLL_US:
            raise StackError(f"--busy-poll-us {self.busy_poll_us} must be within 0..{MAX_BUSY_POLL_US:g}")
        top = max(self.ports.hil_base, self.ports.api_base, self.ports.gcs_bind_base, self.ports.api_bind_base)
        if min(self.ports.hil_base, self.ports.gcs, self.ports.api_base) < 1024 or top + self.first_instance + self.vehicles > 65535:
            raise StackError(f"ports {self.ports} do not fit 1024..65535 for {self.vehicles} vehicles")

    @property
    def instances(self) -> range:
        return range(self.first_instance, self.first_instance + self.vehicles)

    @property
    def embeds_router(self) -> bool:
        """False only when joining another router as a client (zenoh_connect without zenoh_listen)."""
        return not (self.zenoh_connect and not self.zenoh_listen)

    @property
    def zenoh_endpoint(self) -> str:
        """The router every child connects to."""
        if not self.embeds_router:
            return self.zenoh_connect
        return self.zenoh_listen or DEFAULT_LISTEN


def busy_poll_argv(config: StackConfig) -> list[str]:
    """--busy-poll-us for both children of every pair: as configured, or 0 when the pairs need
    more cores than this machine allows (contract/busy_poll.py); nothing: their own default."""
    us = stack_children_busy_poll_us(config.busy_poll_us, config.vehicles)
    return [] if us is None else ["--busy-poll-us", f"{us:g}"]


def sim_argv(config: StackConfig, i: int) -> list[str]:
    ports = config.ports.for_instance(i)
    return [
        sys.executable, "-m", "sitl", "run",
        "--instance", str(i),
        "--airframe", config.airframe,
        "--speed", f"{config.speed:g}",
        "--seed", str(config.seed + i),
        "--hil-port", str(ports["hil"]),
        "--zenoh-connect", config.zenoh_endpoint,
        *busy_poll_argv(config),
        *config.sim_args,
    ]


def autopilot_argv(config: StackConfig, i: int, state_root: Path, tlog_root: Path) -> list[str]:
    ports = config.ports.for_instance(i)
    return [
        sys.executable, "-m", "autopilot", "run",
        "--instance", str(i),
        "--airframe", config.airframe,
        "--hil", f"udp:127.0.0.1:{ports['hil']}",
        "--gcs-remote-port", str(ports["gcs"]),
        "--gcs-bind-port", str(ports["gcs_bind"]),
        "--api-remote-port", str(ports["api"]),
        "--api-bind-port", str(ports["api_bind"]),
        "--zenoh-connect", config.zenoh_endpoint,
        "--state-dir", str(state_root),  # the autopilot keeps params_instance<i>.json there
        "--tlog-dir", str(tlog_root),  # one .tlog per MAVLink link per run
        *busy_poll_argv(config),
        *config.autopilot_args,
    ]


class Stack:
    """Context manager: `with Stack(config) as stack:` starts and waits ready; exit stops it all."""

    def __init__(self, config: StackConfig, progress: Callable[[str], None] = print):
        config.validate()
        self.config = config
        self.progress = progress
        self.log_dir = config.log_dir or Path(tempfile.mkdtemp(prefix="sitl-stack-"))
        self.state_root = config.state_dir or self.log_dir / "state"
        self.tlog_dir = self.log_dir / "tlog"     # the autopilots' .tlog files
        self.supervisor = Supervisor(self.log_dir)
        self.session = None
        self.readiness: ReadinessMonitor | None = None

    def __enter__(self) -> Stack:
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.stop()

    # ---- start ------------------------------------------------------------------------
    def start(self) -> None:
        cfg = self.config
        if cfg.embeds_router:
            self.session = open_router(cfg.zenoh_endpoint, connect=cfg.zenoh_connect)
        else:   # the router may be starting too (docker compose): wait for it, saying so
            self.session = open_client_retrying(
                cfg.zenoh_connect, time.monotonic() + cfg.ready_timeout_s,
                progress=lambda waited_s: self.progress(f"waiting for the Zenoh router at {cfg.zenoh_connect} "
                                                        f"({waited_s:.0f} s; is zenohd or the other stack up?)"),
                first_progress_s=0.0)
        self.readiness = ReadinessMonitor(self.session, cfg.instances)
        self.tlog_dir.mkdir(parents=True, exist_ok=True)
        self.progress(f"logs in {self.log_dir}, MAVLink .tlog files in {self.tlog_dir}")
        for i in cfg.instances:
            self.supervisor.start(f"sitl{i}", sim_argv(cfg, i))
        for i in cfg.instances:
            self.supervisor.start(f"autopilot{i}", autopilot_argv(cfg, i, self.state_root, self.tlog_dir))
        self.wait_ready()

    def wait_ready(self) -> None:
        """Poll until every autopilot is ready; StackError on a dead child or on timeout."""
        start_s = time.monotonic()
        next_progress_s = start_s + PROGRESS_PERIOD_S
        while not self.readiness.all_ready():
            self.raise_if_child_died()
            now_s = time.monotonic()
            if now_s - start_s > self.config.ready_timeout_s:
                raise StackError(
                    f"not ready after {self.config.ready_timeout_s:g} s: {self.readiness.describe()}\n"
                    + self.tails(self.supervisor.children)
                )
            if now_s >= next_progress_s:
                compiling = compile_note()
                self.progress(f"waiting ({now_s - start_s:.0f} s): {compiling or self.readiness.describe()}")
                next_progress_s = now_s + PROGRESS_PERIOD_S
            time.sleep(POLL_S)

    def raise_if_child_died(self) -> None:
        dead = self.supervisor.dead_children()
        if dead:
            names = ", ".join(f"{c.name} (exit code {c.exit_code()})" for c in dead)
            raise StackError(f"{names} stopped unexpectedly\n" + self.tails(dead))

    @staticmethod
    def tails(children: list[Child]) -> str:
        parts = []
        for child in children:
            lines = child.log_tail()
            body = "\n".join(f"    {line}" for line in lines) if lines else "    (no output)"
            parts.append(f"  last lines of {child.log_path}:\n{body}")
        return "\n".join(parts)

    # ---- report and stop --------------------------------------------------------------
    def ready_line(self) -> str:
        cfg, n = self.config, self.config.vehicles
        sysids = ", ".join(str(ports.system_id(i)) for i in cfg.instances)
        api = ", ".join(str(cfg.ports.api_base + i) for i in cfg.instances)
        plural = "vehicle" if n == 1 else "vehicles"
        return (f"ready: {n} {plural}; GCS udp 127.0.0.1:{cfg.ports.gcs} (sysid {sysids}); "
                f"API udp 127.0.0.1:{api}; zenoh {cfg.zenoh_endpoint}"
                + (f" linked to {cfg.zenoh_connect}" if cfg.embeds_router and cfg.zenoh_connect else ""))

    def stop(self) -> None:
        """Stop every child (SIGTERM, then SIGKILL), then close the Zenoh session. Idempotent."""
        for note in self.supervisor.stop_all():
            self.progress(note)
        if self.readiness is not None:
            self.readiness.close()
            self.readiness = None
        if self.session is not None:
            try:
                self.session.close()
            finally:
                self.session = None
