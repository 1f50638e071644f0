"""MissionProgress: what the executor moves and the MAVLink side reports."""
import pytest

from autopilot.events import EventBus
from autopilot.mission.plans import PlanStore
from autopilot.mission.progress import (MISSION_STATE_ACTIVE, MISSION_STATE_COMPLETE, MISSION_STATE_NO_MISSION,
                                        MISSION_STATE_NOT_STARTED, REACHED_HISTORY, MissionProgress)
from mission_client import FENCE, MISSION, kept_items


@pytest.fixture
def followed():
    plans = PlanStore(None, EventBus())
    progress = MissionProgress()
    progress.follow(plans)
    assert plans.replace(MISSION, kept_items(MISSION)) is None
    return plans, progress


def test_a_new_mission_starts_at_item_zero_not_started(followed):
    plans, progress = followed
    assert (progress.current_seq, progress.total, progress.state) == (0, 10, MISSION_STATE_NOT_STARTED)
    progress.advance_to(5)
    progress.set_state(MISSION_STATE_ACTIVE)
    version = progress.version
    assert plans.replace(FENCE, kept_items(FENCE)) is None          # a fence does not touch the mission
    assert (progress.current_seq, progress.state, progress.version) == (5, MISSION_STATE_ACTIVE, version)
    assert plans.clear(MISSION) is None
    assert (progress.current_seq, progress.total, progress.state) == (0, 0, MISSION_STATE_NO_MISSION)


def test_request_current_moves_within_the_mission_and_tells_the_executor(followed):
    _, progress = followed
    heard = []
    progress.subscribe_jumps(heard.append)
    v0 = progress.version
    assert progress.request_current(7) and progress.current_seq == 7 and heard == [7] and progress.version == v0 + 1
    assert progress.request_current(7) and progress.version == v0 + 2, "a repeated request is answered too"
    for bad in (10, -1, 65535):
        assert not progress.request_current(bad), bad
    assert progress.current_seq == 7 and heard == [7, 7]


def test_a_failing_jump_listener_does_not_stop_the_request(followed):
    _, progress = followed
    progress.subscribe_jumps(lambda seq: 1 / 0)
    assert progress.request_current(2) and progress.current_seq == 2


@pytest.mark.parametrize("call, arg", [("advance_to", 10), ("advance_to", -1), ("note_reached", 10),
                                       ("set_state", 6), ("set_state", -1)])
def test_the_executor_gets_a_clear_error_for_impossible_values(followed, call, arg):
    _, progress = followed
    before = (progress.current_seq, progress.state, progress.reached_count, progress.version)
    with pytest.raises(ValueError, match="mission"):
        getattr(progress, call)(arg)
    assert (progress.current_seq, progress.state, progress.reached_count, progress.version) == before


def test_every_change_bumps_the_version_and_reached_items_are_listed_once(followed):
    _, progress = followed
    v = progress.version
    progress.advance_to(1)
    progress.note_reached(1)
    progress.set_state(MISSION_STATE_COMPLETE)
    progress.set_state(MISSION_STATE_COMPLETE)         # no change, no bump
    assert progress.version == v + 3 and (progress.reached_count, progress.last_reached_seq) == (1, 1)
    seen = progress.reached_count
    for seq in (2, 3, 4):
        progress.note_reached(seq)
    assert progress.reached_since(seen) == (2, 3, 4) and progress.reached_since(progress.reached_count) == ()
    for k in range(REACHED_HISTORY + 5):
        progress.note_reached(k % 10)
    assert len(progress.reached_since(0)) == REACHED_HISTORY, "older ones are not kept"
