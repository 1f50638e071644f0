"""The manual control signal: the latest sticks a joystick sent (MANUAL_CONTROL), when they came and
from where.

PX4's MAVLink receiver turns each MANUAL_CONTROL into a manual_control_setpoint stamped with its
arrival; PX4's ManualControlSelector keeps one source and counts it lost COM_RC_LOSS_T after its
last sample (src/modules/manual_control/ManualControlSelector.cpp). ManualSticks is the setpoint
(PX4's convention: pitch, roll, yaw and throttle each in [-1, 1]); ManualControlSignal the
bookkeeping: the latest sticks, their arrival on the simulation clock and on the wall clock, and
the source that holds the signal.

Time: a joystick sends at its own wall-clock rate whatever the simulation's pace, so, like the GCS
link watch (failsafes.GcsLinkWatch), the signal counts as lost only when no sample came for the
timeout on both clocks: at --speed 0 (10-50x) a live joystick's samples are simulated seconds apart
and never read as a loss; a stream that stops is lost the timeout later in wall time faster than
real time, and after the timeout of flight slower than it; a paused simulation never loses it.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Hashable


@dataclass(frozen=True)
class ManualSticks:
    """One manual_control_setpoint (PX4 ManualControlSetpoint.msg), each axis in [-1, 1]:
    pitch + forward (nose down), roll + right, yaw + clockwise seen from above, throttle -1 bottom,
    0 centre, 1 top."""
    pitch: float = 0.0
    roll: float = 0.0
    yaw: float = 0.0
    throttle: float = 0.0
    buttons: int = 0

    def __post_init__(self) -> None:
        """ValueError naming the axis outside [-1, 1] or not finite (the MAVLink side clamps first)."""
        for name in ("pitch", "roll", "yaw", "throttle"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and -1.0 <= value <= 1.0):
                raise ValueError(f"ManualSticks.{name} must be a finite number in [-1, 1], got {value!r}")


CENTRED = ManualSticks()           # what the modes fly without a signal (PX4 Sticks: zero on timeout)


class ManualControlSignal:
    """The latest sticks, their arrival (simulation us, wall s) and the source holding the signal."""

    def __init__(self, wall_clock: Callable[[], float] = time.monotonic) -> None:
        self._wall_clock = wall_clock
        self.latest: ManualSticks | None = None
        self.received_us = -1
        self.received_wall_s = 0.0
        self.source: Hashable | None = None
        self.samples = 0

    def present(self, t_us: int, timeout_s: float) -> bool:
        """A sample came within timeout_s at t_us on the simulation clock or on the wall clock."""
        if self.received_us < 0:
            return False
        if t_us - self.received_us < timeout_s * 1e6:
            return True
        return self._wall_clock() - self.received_wall_s < timeout_s

    def note(self, sticks: ManualSticks, t_us: int, source: Hashable, timeout_s: float, keep_first: bool) -> bool:
        """Sticks from `source` arrived at t_us; keep_first: another source holding a present signal
        keeps it (PX4 COM_RC_IN_MODE 1 and 3: "we only stick to the first discovered mavlink
        channel"), so the sample is refused (False). Otherwise the sample becomes the signal (True)."""
        if not isinstance(sticks, ManualSticks):
            raise TypeError(f"expected ManualSticks, got {sticks!r}")
        if keep_first and self.source is not None and source != self.source and self.present(t_us, timeout_s):
            return False
        self.latest = sticks
        self.received_us = int(t_us)
        self.received_wall_s = self._wall_clock()
        self.source = source
        self.samples += 1
        return True

    def sticks(self, t_us: int, timeout_s: float) -> ManualSticks:
        """The latest sticks while present, else CENTRED."""
        return self.latest if self.latest is not None and self.present(t_us, timeout_s) else CENTRED
