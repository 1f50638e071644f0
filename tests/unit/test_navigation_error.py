"""Navigation error truth - estimate from geodetic samples (fleet/navigation_error.py): known
offsets come back in metres, the window and the truth's time span bound what is counted, bad
samples are counted and never kept."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from contract.map_projection import reproject
from fleet.navigation_error import GeodeticRecorder, navigation_error
from zenoh_fakes import FakeSample, FakeSession

HOME = (47.397742, 8.545594, 488.0)


def rows_at(t_s, north_m, east_m, up_m) -> np.ndarray:
    """(N, 4) rows: t, lat, lon, alt of points north / east / up of HOME."""
    out = []
    for t, n, e, u in zip(t_s, north_m, east_m, up_m):
        lat, lon = reproject(HOME[0], HOME[1], n, e)
        out.append((t, lat, lon, HOME[2] + u))
    return np.array(out)


def test_a_known_offset_comes_back_in_metres():
    t = np.arange(0.0, 20.0, 0.02)
    truth = rows_at(t, 3.0 + 0.1 * t, np.full_like(t, -2.0), np.full_like(t, 10.0))
    t_est = t[5::3] + 0.007                                           # between truth samples
    est = rows_at(t_est, 3.0 + 0.1 * t_est - 0.6, np.full_like(t_est, -2.0 + 0.8), np.full_like(t_est, 10.25))
    err = navigation_error(truth, est, 5.0, 15.0)
    assert err is not None
    assert err.rms_horizontal_m == pytest.approx(1.0, abs=1e-6), err       # hypot(0.6, 0.8)
    assert err.max_horizontal_m == pytest.approx(1.0, abs=1e-6), err
    assert err.rms_vertical_m == pytest.approx(0.25, abs=1e-9), err
    in_window = int(np.sum((t_est >= 5.0) & (t_est <= 15.0)))
    assert err.samples == in_window, (err.samples, in_window)
    assert "RMS horizontal 1.000 m" in err.line("hover")


def test_rms_weighs_each_sample():
    t = np.arange(0.0, 10.0, 0.02)
    truth = rows_at(t, np.zeros_like(t), np.zeros_like(t), np.zeros_like(t))
    t_est = np.array([1.0, 2.0, 3.0, 4.0])
    est = rows_at(t_est, [0.0, 0.0, 0.0, 2.0], [0.0] * 4, [0.0] * 4)
    err = navigation_error(truth, est, 0.0, 10.0)
    assert err.rms_horizontal_m == pytest.approx(1.0, abs=1e-6), err       # sqrt(4 / 4)
    assert err.max_horizontal_m == pytest.approx(2.0, abs=1e-6), err


def test_no_overlap_gives_none():
    t = np.arange(0.0, 5.0, 0.02)
    truth = rows_at(t, np.zeros_like(t), np.zeros_like(t), np.zeros_like(t))
    est = rows_at(np.array([6.0, 7.0]), [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    assert navigation_error(truth, est, 0.0, 10.0) is None            # after the truth's last sample
    assert navigation_error(truth, est[:0], 0.0, 10.0) is None
    assert navigation_error(truth[:1], est, 0.0, 10.0) is None


def test_the_recorder_keeps_good_samples_and_counts_bad_ones():
    session = FakeSession()
    rec = GeodeticRecorder(session, "sitl/0/truth")
    good = {"time_usec": 2_000_000, "lat_deg": HOME[0], "lon_deg": HOME[1], "alt_m": HOME[2], "extra": 1}
    session.callback(FakeSample(json.dumps(good).encode()))
    for bad in (b"not json", b"\xff\xfe", json.dumps({"time_usec": 1}).encode(),
                json.dumps({**good, "lat_deg": "north"}).encode(), json.dumps({**good, "alt_m": math.nan}).encode(),
                json.dumps([1, 2]).encode()):
        session.callback(FakeSample(bad))
    rows = rec.rows()
    assert rows.shape == (1, 4) and rows[0, 0] == 2.0, rows
    assert rec.bad_samples == 6, rec.bad_samples
    rec.close()                                     # the closed session's error swallowed
