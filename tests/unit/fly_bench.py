"""A MAVLink test bench whose commander is the real one: the interface (mavlink_fake_app.Bench) in
front of commander_fakes.Rig, sharing its EventBus, so every commander event becomes a STATUSTEXT;
`texts` joins the STATUSTEXT chunks a client received."""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from commander_fakes import Rig
from mavlink_fake_app import Bench, of_type

M = mavlink
NAN = math.nan
STEPS_PER_S = 250


class FlyBench:
    """A MAVLink test bench whose commander is the real one (commander_fakes.Rig), sharing its
    EventBus, so every event becomes a STATUSTEXT."""

    def __init__(self, overrides=None) -> None:
        self.bench = Bench()
        self.rig = Rig(overrides, events=self.bench.app.events)
        self.bench.app.commander = self.rig.cmd
        self.rig.ready()
        self.bench.step(1)
        self.bench.client.drain()

    @property
    def cmd(self):
        return self.rig.cmd

    def run_s(self, seconds: float) -> list:
        """Fly and poll the interface together; what the client received."""
        got = []
        for _ in range(int(round(seconds * STEPS_PER_S))):
            self.rig.step()
            got.extend(self.bench.step())
        return got

    def command(self, cmd, *params, as_int=False, frame=M.MAV_FRAME_GLOBAL_INT, x=0, y=0):
        p = [float(v) for v in params] + [NAN] * (7 - len(params))
        if as_int:
            send = lambda mav: mav.command_int_send(1, 1, frame, cmd, 0, 0, p[0], p[1], p[2], p[3], x, y, p[6])
        else:
            send = lambda mav: mav.command_long_send(1, 1, cmd, 0, *p)
        msgs = self.bench.exchange(send)
        acks = [a for a in of_type(msgs, "COMMAND_ACK") if a.command == cmd]
        assert len(acks) == 1, msgs
        return acks[0].result, of_type(msgs, "STATUSTEXT")

    def take_off(self, alt_m: float = 5.0) -> None:
        assert self.cmd.request_arm().ok and self.cmd.request_takeoff_above_home(alt_m).ok
        self.run_s(0.1)
        self.rig.run_until(lambda: self.cmd.mode_name == "AUTO.LOITER", 20.0)
        self.run_s(1.0)

    def close(self) -> None:
        self.bench.close()


def texts(statustexts, severity=None) -> list[str]:
    """The STATUSTEXT lines, chunks of one id joined (MAVLink 2 splits at 50 characters)."""
    lines: dict[object, list] = {}
    for n, t in enumerate(statustexts):
        if severity is None or t.severity == severity:
            lines.setdefault(t.id or f"single {n}", []).append(t)    # id 0: a text in one message
    return ["".join(c.text for c in sorted(chunks, key=lambda c: c.chunk_seq)) for chunks in lines.values()]
