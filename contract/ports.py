"""Ports and MAVLink identities of instance i (0, 1, 2 ...): the numbers every process and tool
agrees on, as PX4 SITL numbers them (docs/architecture.md, "Processes, ports and identities").

| link | address | who |
|---|---|---|
| HIL (UDP or TCP) | 127.0.0.1:4560+i | the simulator binds / listens, the autopilot speaks first |
| GCS link | autopilot sends to 14550, binds 18570+i | QGroundControl, MAVProxy |
| API link | autopilot sends to 14540+i, binds 14580+i | MAVSDK, offboard scripts |
| Zenoh router | tcp/127.0.0.1:7447 | `sitl up`'s embedded router (zenoh's default port) |
| standalone simulator | tcp/127.0.0.1:7450+i | a simulator without a router listens here |
"""

LOOPBACK_HOST = "127.0.0.1"       # every server binds here unless a flag opens other addresses

HIL_PORT_BASE = 4560              # PX4 simulator port of instance 0 (PX4 SimulatorMavlink)
GCS_REMOTE_PORT = 14550           # QGroundControl / MAVProxy listen here (PX4 SITL)
GCS_BIND_PORT_BASE = 18570        # PX4 SITL: udp_gcs_port_local = 18570 + instance
API_REMOTE_PORT_BASE = 14540      # MAVSDK / offboard: 14540 + instance (PX4 SITL)
API_BIND_PORT_BASE = 14580        # PX4 SITL: udp_offboard_port_local = 14580 + instance
ROUTER_PORT = 7447                # zenoh's default router port
STANDALONE_ZENOH_PORT_BASE = 7450  # a simulator without --zenoh-connect listens on 7450 + instance

SYSTEM_ID_BASE = 1                # MAVLink system id of instance i is 1 + i (PX4 SITL: MAV_SYS_ID)

ROUTER_ENDPOINT = f"tcp/{LOOPBACK_HOST}:{ROUTER_PORT}"   # `sitl up`'s router, loopback only


def hil_port(instance: int) -> int:
    """UDP/TCP port of instance `instance`'s HIL link: 4560 + instance."""
    return HIL_PORT_BASE + int(instance)


def gcs_bind_port(instance: int) -> int:
    """Local port of instance `instance`'s GCS link: 18570 + instance."""
    return GCS_BIND_PORT_BASE + int(instance)


def api_remote_port(instance: int) -> int:
    """Where instance `instance` sends its API link: 14540 + instance."""
    return API_REMOTE_PORT_BASE + int(instance)


def api_bind_port(instance: int) -> int:
    """Local port of instance `instance`'s API link: 14580 + instance."""
    return API_BIND_PORT_BASE + int(instance)


def standalone_zenoh_endpoint(instance: int) -> str:
    """Where a simulator without a router listens: tcp/127.0.0.1:7450 + instance."""
    return f"tcp/{LOOPBACK_HOST}:{STANDALONE_ZENOH_PORT_BASE + int(instance)}"


def system_id(instance: int) -> int:
    """MAVLink system id of instance `instance`: 1 + instance."""
    return SYSTEM_ID_BASE + int(instance)
