"""A plan drawn over the horizontal track: mission waypoints and the geofence, in the NED frame
of the track (north, east in m from a home: the simulator's home for a recording's ground truth,
about the autopilot's local origin for a .tlog's estimate), projected as PX4 does
(contract/map_projection.py)."""
from __future__ import annotations

from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink

from autopilot.navigator.mission_targets import POSITION_COMMANDS
from contract.map_projection import project

M = mavlink
POLYGON_COMMANDS = {M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION: True, M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION: False}
CIRCLE_COMMANDS = {M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION: True, M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION: False}
@dataclass
class PlanOverlay:
    waypoints_ne_m: list[tuple[float, float]] = field(default_factory=list)
    polygons: list[tuple[list[tuple[float, float]], bool]] = field(default_factory=list)   # (vertices, inclusion)
    circles: list[tuple[tuple[float, float], float, bool]] = field(default_factory=list)   # (centre, radius m, inclusion)
    rally_ne_m: list[tuple[float, float]] = field(default_factory=list)


def plan_overlay(plan, home_lat_deg: float, home_lon_deg: float) -> PlanOverlay:
    """plan: gcs_scripts.plan_files.Plan. Takeoff / land items at 0, 0 ("here") are not drawn."""
    def ne(item) -> tuple[float, float]:
        return project(home_lat_deg, home_lon_deg, item.x * 1e-7, item.y * 1e-7)

    overlay = PlanOverlay()
    overlay.waypoints_ne_m = [ne(i) for i in plan.mission if i.command in POSITION_COMMANDS and (i.x, i.y) != (0, 0)]
    overlay.rally_ne_m = [ne(i) for i in plan.rally]
    vertices: list[tuple[float, float]] = []
    for item in plan.fence:
        if item.command in POLYGON_COMMANDS:
            vertices.append(ne(item))
            if len(vertices) >= int(item.param1):
                overlay.polygons.append((vertices, POLYGON_COMMANDS[item.command]))
                vertices = []
        elif item.command in CIRCLE_COMMANDS:
            overlay.circles.append((ne(item), float(item.param1), CIRCLE_COMMANDS[item.command]))
    return overlay


def draw_overlay(ax, overlay: PlanOverlay) -> None:
    """Waypoints numbered on a dashed line, fences green (inclusion) or red (exclusion)."""
    import matplotlib.patches as patches

    if overlay.waypoints_ne_m:
        north = [p[0] for p in overlay.waypoints_ne_m]
        east = [p[1] for p in overlay.waypoints_ne_m]
        ax.plot(east, north, "s--", color="tab:purple", markersize=5, linewidth=0.8, label="planned waypoints")
        for k, (n, e) in enumerate(overlay.waypoints_ne_m):
            ax.annotate(str(k + 1), (e, n), textcoords="offset points", xytext=(4, 4), fontsize="x-small")
    for vertices, inclusion in overlay.polygons:
        xy = [(e, n) for n, e in vertices]
        ax.add_patch(patches.Polygon(xy, closed=True, fill=False, color="tab:green" if inclusion else "tab:red",
                                     linewidth=1.2, label="fence (inclusion)" if inclusion else "fence (exclusion)"))
    for (n, e), radius, inclusion in overlay.circles:
        ax.add_patch(patches.Circle((e, n), radius, fill=False, color="tab:green" if inclusion else "tab:red",
                                    linewidth=1.2))
    if overlay.rally_ne_m:
        ax.plot([p[1] for p in overlay.rally_ne_m], [p[0] for p in overlay.rally_ne_m], "^", color="tab:orange",
                label="rally points")
