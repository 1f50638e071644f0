"""Nothing is encoded or put for a high-rate Zenoh key nobody subscribes to: the autopilot's
estimate / setpoint / actuators, its Zenoh MAVLink link's streams, the simulator's truth; status
and events always go out; a publisher that cannot say counts as listened to."""
from __future__ import annotations

from autopilot.mavlink.endpoints import EndpointConfig
from autopilot.mavlink.interface import MavlinkInterface
from autopilot.mavlink.zenoh_endpoint import ZenohMavlinkEndpoint
from autopilot.telemetry import LISTENED_ONLY, PUBLISHED, AutopilotTelemetry
from contract.zenoh_session import has_subscribers
from mavlink_fake_app import DT_US, FakeApp, MavClient
from sitl.telemetry import ZenohTelemetry


class Matching:
    def __init__(self, matching: bool) -> None:
        self.matching = matching


class FakePublisher:
    """A zenoh Publisher's matching status and puts."""

    def __init__(self, matching: bool = False) -> None:
        self.status = Matching(matching)
        self.puts: list[bytes] = []

    @property
    def matching_status(self) -> Matching:
        return self.status

    def put(self, data: bytes) -> None:
        self.puts.append(bytes(data))


class UnknownStatusPublisher(FakePublisher):
    @property
    def matching_status(self):
        raise RuntimeError("session closing")


def open_autopilot_telemetry(matching: bool) -> tuple[AutopilotTelemetry, dict[str, FakePublisher]]:
    telemetry = AutopilotTelemetry(0)
    pubs = {name: FakePublisher(matching) for name in PUBLISHED}
    telemetry._pubs = pubs          # what _open() sets once the session is open
    return telemetry, pubs


def test_has_subscribers_reads_the_matching_status_and_assumes_yes_when_it_cannot():
    assert has_subscribers(FakePublisher(True)) is True
    assert has_subscribers(FakePublisher(False)) is False
    assert has_subscribers(UnknownStatusPublisher()) is True


def test_listened_only_keys_are_not_encoded_without_a_subscriber_status_and_events_are():
    telemetry, pubs = open_autopilot_telemetry(matching=False)
    encoded: list[str] = []

    def encoder(name):
        return lambda seq: encoded.append(name) or f"{name}:{seq}".encode()

    for name in PUBLISHED:
        sent = telemetry._put(name, encoder(name))
        assert sent == (name not in LISTENED_ONLY), (name, sent)
    assert sorted(encoded) == sorted(set(PUBLISHED) - LISTENED_ONLY), encoded
    assert LISTENED_ONLY == {"estimate", "setpoint", "actuators"}
    assert all(telemetry.seq[name] == 0 for name in LISTENED_ONLY), telemetry.seq
    assert pubs["status"].puts == [b"status:0"] and pubs["events"].puts == [b"events:0"]
    # a subscriber appears: the next sample goes out, numbered from where the key stood
    pubs["estimate"].status.matching = True
    assert telemetry._put("estimate", encoder("estimate"))
    assert pubs["estimate"].puts == [b"estimate:0"] and telemetry.seq["estimate"] == 1


class FakeZenohSide:
    """The part of AutopilotTelemetry the Zenoh MAVLink link uses."""

    def __init__(self, listened: bool) -> None:
        self.listened = listened
        self.frames: list[bytes] = []

    def mavlink_listened(self) -> bool:
        return self.listened

    def publish_mavlink(self, frame: bytes) -> bool:
        self.frames.append(frame)
        return True

    def take_mavlink(self):
        return None


def test_the_zenoh_mavlink_link_packs_no_streams_while_nobody_listens():
    app, gcs_client = FakeApp(None, None), MavClient()
    zenoh_side = FakeZenohSide(listened=False)
    gcs = EndpointConfig("gcs", "127.0.0.1", 0, "127.0.0.1", gcs_client.port)
    iface = MavlinkInterface(app, (gcs,), system_id=1, extra_endpoints=(ZenohMavlinkEndpoint(zenoh_side),),
                             unix_time_us=lambda: 1_700_000_000_000_000)
    try:
        zenoh_link = iface.links[-1]
        for _ in range(250):            # 1 s of polls
            app.t_us += DT_US
            iface.poll(app.t_us)
            gcs_client.drain()
        heard_by_gcs = iface.links[0].sent_messages
        assert heard_by_gcs > 20, heard_by_gcs          # the UDP link streams as PX4 does
        assert zenoh_side.frames == [] and zenoh_link.sent_messages == 0, zenoh_link.sent_messages
        zenoh_side.listened = True                       # `sitl bridge` subscribes
        for _ in range(250):
            app.t_us += DT_US
            iface.poll(app.t_us)
            gcs_client.drain()
        # the schedule moved on while unheard: one second of streams, not a backlog of two
        zenoh_sent = zenoh_link.sent_messages
        gcs_second = iface.links[0].sent_messages - heard_by_gcs
        assert 0.8 * gcs_second <= zenoh_sent <= 1.2 * gcs_second, (zenoh_sent, gcs_second)
        assert len(zenoh_side.frames) == zenoh_sent
    finally:
        iface.close()
        gcs_client.close()


def test_a_frame_for_the_zenoh_link_nobody_hears_is_counted_not_an_error():
    zenoh_side = FakeZenohSide(listened=False)
    endpoint = ZenohMavlinkEndpoint(zenoh_side)
    endpoint.send(b"\xfd\x00")
    assert (endpoint.tx_unheard, endpoint.tx_errors, endpoint.tx_datagrams, zenoh_side.frames) == (1, 0, 0, [])
    zenoh_side.listened = True
    endpoint.send(b"\xfd\x00")
    assert (endpoint.tx_unheard, endpoint.tx_datagrams, len(zenoh_side.frames)) == (1, 1, 1)


def test_the_simulator_truth_is_heard_only_with_a_subscriber():
    telemetry = ZenohTelemetry(0)
    assert not telemetry.truth_heard                 # not open yet
    pub = FakePublisher(matching=False)
    telemetry._truth_pub = pub
    assert not telemetry.truth_heard
    pub.status.matching = True
    assert telemetry.truth_heard


def test_the_loop_builds_no_truth_sample_nobody_hears():
    """sitl/lockstep.py asks truth_heard before it converts the position and encodes the sample,
    and its truth seq counts the samples put."""
    from sitl.lockstep import Simulation

    class Unheard:
        truth_heard = False
        published: list = []

        def publish_truth(self, *args):
            self.published.append(args)

        def publish_status(self, status):
            pass

    sim = Simulation.__new__(Simulation)      # only the fields _publish reads
    sim._telemetry, sim.t_us, sim._truth_seq = Unheard(), 40_000, 0
    sim._next_telemetry_us, sim._next_status_us = 0, 10**12
    sim._clock = lambda: 0.0

    class Times:
        telemetry = 0.0
    sim.times = Times()
    sim._geodetic = lambda truth: (_ for _ in ()).throw(AssertionError("geodetic built for nobody"))
    sim._publish()
    assert Unheard.published == [] and sim._truth_seq == 0
