"""The port-slot pool (stack_support): disjoint ranges per xdist worker, one holder per slot."""

import pytest

from stack_support import MAX_SLOT, SlotPool, port_offset, worker_slot_range


@pytest.mark.parametrize("workers", [1, 2, 3, 4])
def test_worker_ranges_are_disjoint_and_inside_the_slots(workers):
    ranges = [worker_slot_range(f"gw{i}", workers) for i in range(workers)]
    slots = [slot for r in ranges for slot in r]
    assert len(slots) == len(set(slots)), ranges
    assert min(slots) == 0 and max(slots) <= MAX_SLOT, ranges
    assert all(len(r) == (MAX_SLOT + 1) // workers for r in ranges), ranges
    assert worker_slot_range(None, 1) == range(0, MAX_SLOT + 1)


def test_a_worker_outside_the_count_is_refused():
    with pytest.raises(ValueError, match="gw2"):
        worker_slot_range("gw2", 2)


def test_a_slot_has_one_holder_and_is_reused_last():
    pool = SlotPool(range(10, 13))
    first, second = pool.take(), pool.take()
    assert (first, second) == (10, 11)
    pool.give_back(first)
    assert pool.take() == 12, "the slot just given back is reused last"
    assert pool.take() == 10
    with pytest.raises(RuntimeError, match="in use"):
        pool.take()


def test_a_lease_gives_its_slot_back():
    pool = SlotPool(range(5, 6))
    with pool.lease() as slot:
        assert slot == 5 and port_offset(slot) == 3500
    with pool.lease() as again:
        assert again == 5


def test_the_fixtures_hand_out_different_slots(port_slot, port_slots):
    more = {port_slots(), port_slots()}
    assert len(more) == 2 and port_slot not in more, (port_slot, more)
