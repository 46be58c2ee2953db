"""The testbench's stream receivers and monitor (sim/streams.py)."""

import random

import pytest

from sim.streams import LONGEST_LOW, RECEIVER_MODES, Receiver, StreamMonitor, StreamRuleError


def drive(receiver, valids):
    """The readies a receiver gives a sender whose valid follows ``valids`` (a transfer
    drops valid for a clock)."""
    readies = []
    for valid in valids:
        ready = receiver.ready()
        readies.append(ready)
        receiver.clock(valid, valid and ready)
    return readies


def test_a_receiver_that_waits_for_valid_raises_ready_only_after_seeing_it():
    rx = Receiver("after-valid")
    valids = [0, 0, 1, 1, 0, 1, 1, 1, 1, 0]
    readies = drive(rx, valids)
    assert readies == [False, False, False, True, False, False, True, False, True, False]


def test_receiver_modes_hold_ready_as_they_say():
    n = 5000
    toggle = drive(Receiver("toggle"), [1] * n)
    assert toggle[:6] == [False, True, False, True, False, True]
    assert all(drive(Receiver("ready"), [1] * 100))
    share = sum(drive(Receiver("random", 3, p_ready=0.7), [1] * n)) / n
    assert 0.65 < share < 0.75
    stretches = drive(Receiver("stretches", random.Random(4)), [1] * n)
    lows, run = [], 0
    for r in stretches + [True]:
        if r:
            if run:
                lows.append(run)
            run = 0
        else:
            run += 1
    assert min(lows) >= 10 and LONGEST_LOW - 10 <= max(lows) <= LONGEST_LOW and sum(stretches) < 0.3 * n
    with pytest.raises(ValueError, match="receiver mode 'eager'"):
        Receiver("eager")
    assert set(RECEIVER_MODES) == {"ready", "random", "after-valid", "stretches", "toggle"}


def test_the_monitor_passes_a_sender_that_keeps_the_rules():
    mon = StreamMonitor("s")
    # valid held with its payload until the transfer; a new payload after it
    for valid, ready, payload in [(0, 0, 9), (1, 0, 5), (1, 0, 5), (1, 1, 5), (1, 1, 6),
                                  (0, 1, 6), (1, 0, 7), (1, 1, 7)]:
        mon.clock(valid, ready, payload)
    assert mon.transfers == 3


def test_the_monitor_fails_on_a_valid_that_falls_untaken():
    mon = StreamMonitor("action")
    mon.clock(1, 0, 2)
    with pytest.raises(StreamRuleError, match="action: valid fell at clock 1 without a "
                                              "transfer"):
        mon.clock(0, 1, 2)


def test_the_monitor_fails_on_a_payload_that_changes_while_pending():
    mon = StreamMonitor("trace")
    mon.clock(1, 0, 2)
    mon.clock(1, 0, 2)
    with pytest.raises(StreamRuleError, match="trace: payload changed at clock 2 while "
                                              "pending: 2 -> 3"):
        mon.clock(1, 1, 3)
    mon.reset()
    mon.clock(0, 0, 3)          # after a reset nothing is pending
