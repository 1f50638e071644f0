"""EventBus: ordered fan-out, checked arguments, faulty subscribers contained."""
import pytest

from autopilot.events import CRITICAL, INFO, EventBus


def test_events_reach_every_subscriber_in_order_with_sequence_numbers():
    bus = EventBus()
    a, b = [], []
    bus.subscribe(a.append)
    bus.subscribe(b.append)
    bus.emit(INFO, "Armed", "arming")
    bus.emit(CRITICAL, "Failsafe: GCS link lost, returning", "failsafe")
    assert [(e.seq, e.severity, e.text, e.kind) for e in a] == [
        (0, INFO, "Armed", "arming"), (1, CRITICAL, "Failsafe: GCS link lost, returning", "failsafe")]
    assert a == b and bus.emitted_count == 2


@pytest.mark.parametrize("severity, text, kind", [(8, "x", "info"), (-1, "x", "info"), (True, "x", "info"),
                                                  (INFO, "", "info"), (INFO, "x", "gossip"), (2.0, "x", "info")])
def test_bad_events_are_refused_clearly(severity, text, kind):
    with pytest.raises(ValueError):
        EventBus().emit(severity, text, kind)


def test_a_failing_subscriber_is_counted_and_the_others_still_get_the_event():
    bus = EventBus()
    got = []
    bus.subscribe(lambda e: 1 / 0)
    bus.subscribe(got.append)
    bus.emit(INFO, "Mode AUTO.LOITER", "mode")
    assert len(got) == 1 and bus.subscriber_errors == 1


def test_unsubscribe_a_bound_method():
    bus = EventBus()
    got = []
    bus.subscribe(got.append)
    bus.unsubscribe(got.append)          # a new bound-method object, equal to the first
    bus.emit(INFO, "x", "info")
    assert got == []
    with pytest.raises(TypeError):
        bus.subscribe("not callable")
