"""The Zenoh truth recorders keep well-formed samples and count the rest, never raising."""
import json

import numpy as np

from fleet.truth_recorder import TruthStateRecorder
from zenoh_fakes import FakeSample as _Sample, FakeSession as _Session


GOOD = {"time_usec": 2_000_000, "pos_ned_m": [1.0, 2.0, -3.0], "vel_ned_m_s": [0.5, 0.0, 0.0],
        "q_wxyz": [1.0, 0.0, 0.0, 0.0], "omega_frd_rad_s": [0.0, 0.0, 0.1], "on_ground": False}


def test_whole_truth_rows_and_malformed_samples_counted():
    session = _Session()
    rec = TruthStateRecorder(session, 2)
    assert session.key == "sitl/2/truth" and np.all(np.isnan(rec.pos_ned_m)) and np.isnan(rec.t_s)
    bad = [b"not json", b"\xff\xfe", json.dumps({**GOOD, "q_wxyz": [1.0, 0.0]}).encode(),
           json.dumps({k: v for k, v in GOOD.items() if k != "vel_ned_m_s"}).encode(),
           json.dumps({**GOOD, "pos_ned_m": ["a", 0, 0]}).encode(), json.dumps([1, 2]).encode()]
    for data in bad:
        session.callback(_Sample(data))
    session.callback(_Sample(json.dumps(GOOD).encode()))
    session.callback(_Sample(json.dumps({**GOOD, "time_usec": 2_004_000}).encode()))
    assert rec.bad_samples == len(bad) and len(rec.rows) == 2, (rec.bad_samples, rec.rows)
    assert rec.t_s == 2.004 and np.array_equal(rec.pos_ned_m, [1.0, 2.0, -3.0])
    assert [r.t_s for r in rec.since(2.001)] == [2.004]
    assert rec.latest().omega_frd_rad_s[2] == 0.1 and rec.latest().q_wxyz.shape == (4,)
    rec.close()
