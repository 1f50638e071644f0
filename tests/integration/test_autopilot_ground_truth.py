"""`autopilot run --use-ground-truth` flies on the simulator's HIL_STATE_QUATERNION instead of its
estimator: a whole --speed 0 stack (sitl + autopilot + Zenoh router) flies arm -> take off to
5 m -> hover 3 s -> land through the GCS port, and the autopilot's published estimate
(`autopilot/0/estimate`) follows the simulator's truth (`sitl/0/truth`) to within the
HIL_STATE_QUATERNION quantisation and one sensor step, far tighter than any estimator."""
from __future__ import annotations

import numpy as np

from fleet.demo_flight import fly_measured
from fleet.stack import Stack
from contract import autopilot_keys
from fleet.truth_recorder import PositionRecorder, TruthRecorder
from stack_support import fast_stack_config

ALT_M = 5.0
HOVER_S = 3.0
# HIL_STATE_QUATERNION carries lat/lon in 1e-7 deg (1.1 cm) and alt in mm, and the autopilot flies
# the truth of the previous step (4 ms: 6 mm at the 1.5 m/s climb); an estimator's error wanders by
# tenths of a metre over a flight (GPS and baro drift).
TRUTH_TRACKING_M = 0.03


def test_flight_on_ground_truth_follows_the_truth(tmp_path, port_slot):
    config = fast_stack_config(port_slot, tmp_path, autopilot_args=("--use-ground-truth",))
    with Stack(config, progress=print) as stack:
        truth = TruthRecorder(stack.session, 0)
        estimate = PositionRecorder(stack.session, autopilot_keys.estimate_key(0))
        try:
            result = fly_measured(stack, ALT_M, HOVER_S)
        finally:
            truth.close()
            estimate.close()
        ap_log = (config.log_dir / "autopilot0.log").read_text()
    figures = "; ".join(result.summary_lines())
    print(figures)
    assert result.disarmed, f"not disarmed after landing: {figures}"

    t_truth, p_truth, _ = truth.arrays()
    t_est, p_est, _ = estimate.arrays()
    airborne = -p_truth[:, 2] > 0.5
    assert airborne.sum() > 100, f"only {airborne.sum()} truth samples above 0.5 m"
    start, end = t_truth[airborne][0], t_truth[airborne][-1]
    window = (t_est >= start) & (t_est <= end)
    assert window.sum() > 100, f"{window.sum()} estimates in the flight window"
    truth_at = np.column_stack([np.interp(t_est[window], t_truth, p_truth[:, k]) for k in range(3)])
    diff = p_est[window] - truth_at
    offset = np.median(diff, axis=0)      # the estimate's origin is the truth position at start
    spread = np.max(np.linalg.norm(diff - offset, axis=1))
    climb = float(-p_truth[:, 2].min())
    assert abs(climb - ALT_M) < 0.5, f"climbed to {climb:.2f} m, want {ALT_M} m: {figures}"
    assert spread <= TRUTH_TRACKING_M, (f"estimate vs truth: worst {spread * 100:.1f} cm beyond the constant "
                                        f"origin offset {offset.round(3)} over {window.sum()} samples")
    assert "flying on ground truth: first HIL_STATE_QUATERNION" in ap_log, ap_log[-2000:]
    print(f"ground truth flight: estimate within {spread * 100:.2f} cm of the truth over {window.sum()} samples, "
          f"climb {climb:.2f} m")
