"""One PNG of a recorded flight of one instance (matplotlib, Agg backend).

Panels (4 rows x 2): height, horizontal track; attitude, estimate - truth position; position
setpoint vs actual, roll / pitch setpoint vs actual; motors (speeds and commands), summary.
The figure draws a FlightData (fleet/recording/flight_data.py), built from a `sitl record`
recording or from a .tlog (fleet/recording/tlog_reader.py).
"""

from __future__ import annotations

from pathlib import Path

from fleet.recording.flight_data import FlightData, PlotError, flight_from_recording
from fleet.recording.reader import Recording
from fleet.recording.setpoint_panels import (attitude_setpoint_panel, motor_panel,
                                            position_setpoint_panel)
from fleet.recording.state_panels import (attitude_panel, error_panel, height_panel,
                                         summary_panel, track_panel)

FIGURE_SIZE_IN = (13.0, 15.0)   # inches
FIGURE_DPI = 100
PANELS = ((height_panel, track_panel),
          (attitude_panel, error_panel),
          (position_setpoint_panel, attitude_setpoint_panel),
          (motor_panel, summary_panel))

__all__ = ["FIGURE_DPI", "FIGURE_SIZE_IN", "PlotError", "draw_flight", "plot_flight"]


def draw_flight(flight: FlightData, out_path) -> Path:
    """Draw `flight` into the PNG `out_path`."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(PANELS), 2, figsize=FIGURE_SIZE_IN)
    try:
        for row, panels in enumerate(PANELS):
            for column, panel in enumerate(panels):
                panel(axes[row, column], flight)
        fig.suptitle(flight.title)
        fig.tight_layout()
        out_path = Path(out_path)
        fig.savefig(out_path, dpi=FIGURE_DPI, format="png")
    finally:
        plt.close(fig)
    return out_path


def plot_flight(recording: Recording, out_path, instance: int = 0) -> Path:
    """Draw instance's flight from a `sitl record` recording into the PNG `out_path`;
    PlotError if the recording has no ground truth of that instance."""
    return draw_flight(flight_from_recording(recording, instance), out_path)
