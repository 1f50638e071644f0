"""MAVSDK (the native core's Python package) connected to one autopilot's API link, for the client
tests: `with mavsdk_system(api_port) as system:` discovers the autopilot (bounded) and destroys the
MAVSDK instance afterwards, whatever happens in the block."""
from __future__ import annotations

import contextlib

DISCOVERY_WALL_S = 30.0


@contextlib.contextmanager
def mavsdk_system(api_port: int, discovery_wall_s: float = DISCOVERY_WALL_S):
    import mavsdk

    sdk = mavsdk.Mavsdk(mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.GROUND_STATION))
    try:
        assert sdk.add_any_connection(f"udpin://127.0.0.1:{api_port}") == mavsdk.ConnectionResult.SUCCESS
        system = sdk.first_autopilot(discovery_wall_s)
        assert system is not None, f"MAVSDK discovered no autopilot on the API port within {discovery_wall_s:g} s"
        yield system
    finally:
        sdk.destroy()
