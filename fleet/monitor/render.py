"""The monitor's text screen, from a Fleet snapshot (model.Fleet.snapshot): pure, 80 columns.

Per vehicle: its state (mode, armed, NED position, altitude, ground speed, battery), then its
links (rate in Hz of every source, `!` after a stale one, bad-payload counts), wrapped over as
many lines as they need, then its latest event (`autopilot/{i}/events`) when there was one.
"""

from __future__ import annotations

WIDTH = 80  # terminal columns every line fits in
CLEAR_HOME = "\x1b[H\x1b[2J"  # ANSI: cursor home, clear screen

SHORT_NAMES = {"sitl/truth": "truth", "sitl/status": "sim", "autopilot/status": "ap",
               "autopilot/estimate": "est", "autopilot/setpoint": "sp", "autopilot/actuators": "act",
               "autopilot/events": "ev"}
LINK_INDENT = "     "
HEADER = (" id mode         arm  north_m  east_m  down_m   alt_m  gs_m_s  bat")


def _num(value: float | None, width: int, decimals: int) -> str:
    if value is None:
        return f"{'-':>{width}}"
    return f"{round(value, decimals) + 0.0:>{width}.{decimals}f}"  # + 0.0: no "-0.0" for -1e-17


def _armed(value: bool | None) -> str:
    return {True: "ARM", False: "dis", None: "-"}[value]


def _battery(battery: dict | None) -> str:
    if not battery:
        return "-"
    if battery.get("remaining") is not None:
        return f"{battery['remaining'] * 100:.0f}%"
    return f"{battery['voltage_v']:.1f}V"


def state_line(vehicle: dict) -> str:
    pos = vehicle["pos_ned_m"] or [None, None, None]
    mode = (vehicle["mode"] or "-")[:12]
    return (f"{vehicle['instance']:>3} {mode:<12} {_armed(vehicle['armed']):<3} "
            f"{_num(pos[0], 8, 1)}{_num(pos[1], 8, 1)}{_num(pos[2], 8, 1)}"
            f"{_num(vehicle['alt_m'], 8, 1)}{_num(vehicle['speed_m_s'], 8, 1)}  "
            f"{_battery(vehicle['battery'])}")[:WIDTH]


def _source_order(source: str) -> tuple[int, str]:
    """The four documented sources first, in SHORT_NAMES order, then the others by name."""
    names = list(SHORT_NAMES)
    return (names.index(source), "") if source in SHORT_NAMES else (len(names), source)


def link_lines(vehicle: dict) -> list[str]:
    """One entry per source (`truth 50.0Hz`, `!` when stale, `bad N`), wrapped at WIDTH."""
    stale = set(vehicle["stale"])
    lines, line = [], LINK_INDENT
    for source in sorted(vehicle["rates_hz"], key=_source_order):
        name = SHORT_NAMES.get(source, source)
        flag = "!" if source in stale else ""
        bad = vehicle["bad"].get(source)
        part = f"{name} {vehicle['rates_hz'][source]:.1f}Hz{flag}" + (f" bad {bad}" if bad else "")
        if line != LINK_INDENT and len(line) + 2 + len(part) > WIDTH:
            lines.append(line)
            line = LINK_INDENT
        line += ("" if line == LINK_INDENT else "  ") + part
    lines.append(line)
    return [text[:WIDTH] for text in lines]


def event_line(vehicle: dict) -> str | None:
    """`     last event (kind, severity): text`, or None before the first event."""
    event = vehicle.get("last_event")
    if not event or not event.get("text"):
        return None
    return f"{LINK_INDENT}{event.get('kind') or '?'}/{event.get('severity_name') or '?'}: {event['text']}"[:WIDTH]


def render(snapshot: dict, title: str) -> str:
    """The whole screen as text (no ANSI codes): title, header, two lines per vehicle."""
    lines = [title[:WIDTH], HEADER]
    for vehicle in snapshot["vehicles"]:
        lines.append(state_line(vehicle))
        lines.extend(link_lines(vehicle))
        event = event_line(vehicle)
        if event is not None:
            lines.append(event)
    if not snapshot["vehicles"]:
        lines.append("  (no vehicle seen yet)")
    footer = f"samples {snapshot['samples']}"
    if snapshot["unparsed_keys"]:
        footer += f", unparsed keys {snapshot['unparsed_keys']}"
    lines.append(f"{footer}; '!' = no sample for over the stale limit; Ctrl-C quits"[:WIDTH])
    return "\n".join(lines)
