"""`sitl plot --plan`: the plan's waypoints, fence and rally points on the track panel, projected
around the home the track's NED frame starts from."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from contract.map_projection import reproject
from fleet.recording.plan_overlay import plan_overlay
from gcs_scripts.plan_files import parse_qgc_plan
from sitl.geo import DEFAULT_HOME
from test_recording_plot import write_climb

HOME = DEFAULT_HOME


def ll(north_m, east_m):
    return list(reproject(HOME.lat_deg, HOME.lon_deg, north_m, east_m))


def plan_text():
    def wp(n, e):
        return {"type": "SimpleItem", "command": 16, "frame": 3, "params": [0, 0, 0, None, *ll(n, e), 10]}
    return json.dumps({
        "fileType": "Plan", "mission": {"items": [wp(10, 0), wp(10, 10)]},
        "geoFence": {"polygons": [{"inclusion": True, "polygon": [ll(-20, -20), ll(30, -20), ll(30, 30), ll(-20, 30)]}],
                     "circles": [{"inclusion": False, "circle": {"center": ll(5, 5), "radius": 2.0}}]},
        "rallyPoints": {"points": [[*ll(-5, 0), 15]]}})


def test_overlay_projects_the_plan_around_home():
    overlay = plan_overlay(parse_qgc_plan(plan_text()), HOME.lat_deg, HOME.lon_deg)
    # degE7 keeps positions to about 1 cm
    assert overlay.waypoints_ne_m == [pytest.approx((10.0, 0.0), abs=0.02), pytest.approx((10.0, 10.0), abs=0.02)]
    assert len(overlay.polygons) == 1 and overlay.polygons[0][1] is True and len(overlay.polygons[0][0]) == 4
    (centre, radius, inclusion), = overlay.circles
    assert centre == pytest.approx((5.0, 5.0), abs=0.02) and radius == 2.0 and inclusion is False
    assert overlay.rally_ne_m[0] == pytest.approx((-5.0, 0.0), abs=0.02)


def test_sitl_plot_with_a_plan_writes_the_png_and_a_bad_plan_is_one_error_line(tmp_path):
    rec = tmp_path / "rec.jsonl"
    write_climb(rec)
    plan = tmp_path / "flight.plan"
    plan.write_text(plan_text())
    out = tmp_path / "flight.png"
    done = subprocess.run([sys.executable, "-m", "fleet", "plot", str(rec), "--plan", str(plan), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert out.stat().st_size > 20_000
    plan.write_text("{broken")
    bad = subprocess.run([sys.executable, "-m", "fleet", "plot", str(rec), "--plan", str(plan), "--out", str(out)],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "--plan" in bad.stderr and "Traceback" not in bad.stderr, bad.stderr
