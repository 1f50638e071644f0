"""One map projection for both processes (contract/map_projection.py): the simulator's
geodetic_to_ned and the estimator's local frame give the same metres for the same fix, and a
round trip returns the point."""
from __future__ import annotations

import numpy as np
import pytest

from autopilot.estimator.local_frame import LocalOrigin
from contract.map_projection import project, reproject
from sitl.geo import GeoPoint, geodetic_to_ned, ned_to_geodetic

RNG = np.random.default_rng(11)
HOMES = [(47.397742, 8.545594, 488.0), (-33.9, 151.2, 20.0), (78.2, 15.6, 5.0), (0.0, 179.9999, 0.0)]


@pytest.mark.parametrize("home", HOMES)
def test_simulator_and_estimator_agree_on_every_fix(home):
    geo, local = GeoPoint(*home), LocalOrigin(*home)
    for north_m, east_m, down_m in RNG.uniform(-5000.0, 5000.0, size=(50, 3)):
        lat, lon, alt = ned_to_geodetic(geo, (north_m, east_m, down_m))
        sim = geodetic_to_ned(geo, lat, lon, alt)
        est = local.to_local(lat, lon, alt)
        assert np.array_equal(sim, est), (home, sim, est)
        assert np.allclose(sim, (north_m, east_m, down_m), atol=1e-6), (home, sim, (north_m, east_m, down_m))


def test_zero_offset_is_the_origin_exactly_and_the_antipode_is_refused():
    assert reproject(47.397742, 8.545594, 0.0, 0.0) == (47.397742, 8.545594)
    assert project(47.397742, 8.545594, 47.397742, 8.545594) == (0.0, 0.0)
    with pytest.raises(ValueError, match="antipode"):
        project(47.397742, 8.545594, -47.397742, 8.545594 - 180.0)
    with pytest.raises(ValueError, match="antipode"):
        reproject(10.0, 20.0, 2.1e7, 0.0)
