"""The autopilot's MAVLink side: what ground stations and APIs see (PX4-compatible)."""
