"""The valid/ready stream rules seen from the testbench: receivers that raise ``ready`` in
the ways AXI-Stream and :mod:`amaranth.lib.stream` allow, and a monitor that fails on any
break of the rules by the sender.

Both are plain Python, clocked by the testbench (cocotb or Amaranth's simulator): once per
clock, after the sender's ``valid`` and payload have settled and before the clock edge.
"""

import random

__all__ = ["RECEIVER_MODES", "LONGEST_LOW", "Receiver", "StreamRuleError", "StreamMonitor"]

#: The longest stretch of clocks a ``stretches`` receiver holds ``ready`` low.
LONGEST_LOW = 60

#: How a receiver drives ``ready``:
#: ``ready``: always high; ``random``: high with a fixed probability on each clock;
#: ``after-valid``: high only on a clock after one on which it saw ``valid`` high and took
#: nothing (a receiver that waits for ``valid``); ``stretches``: low for long random
#: stretches (10 to :data:`LONGEST_LOW` clocks), high for short ones (1 to 8);
#: ``toggle``: high every other clock.
RECEIVER_MODES = ("ready", "random", "after-valid", "stretches", "toggle")


class Receiver:
    """One stream's receiver.

    Parameters
    ----------
    mode : str
        One of :data:`RECEIVER_MODES`.
    rng : random.Random or int
        Source (or seed) of the random modes.
    p_ready : float
        Probability of ``ready`` per clock in mode ``random``.
    """

    def __init__(self, mode="ready", rng=0, p_ready=0.7):
        if mode not in RECEIVER_MODES:
            raise ValueError(f"receiver mode {mode!r}: must be one of "
                             f"{', '.join(RECEIVER_MODES)}")
        self.mode = mode
        self.rng = rng if isinstance(rng, random.Random) else random.Random(rng)
        self.p_ready = p_ready
        self._clock = 0
        self._saw_valid = False
        self._stretch = 0
        self._high = True

    def ready(self):
        """``ready`` for this clock; it does not look at this clock's ``valid``."""
        mode = self.mode
        if mode == "ready":
            return True
        if mode == "random":
            return self.rng.random() < self.p_ready
        if mode == "after-valid":
            return self._saw_valid
        if mode == "toggle":
            return self._clock % 2 == 1
        if self._stretch == 0:          # stretches
            self._high = not self._high
            self._stretch = (self.rng.randint(1, 8) if self._high
                             else self.rng.randint(10, LONGEST_LOW))
        self._stretch -= 1
        return self._high

    def clock(self, valid, transferred):
        """What the receiver saw on the clock: the sender's ``valid``, and whether a
        transfer happened."""
        self._saw_valid = bool(valid) and not transferred
        self._clock += 1


class StreamRuleError(AssertionError):
    """The sender broke a stream rule; the message names the stream, the clock and how."""


class StreamMonitor:
    """Checks a sender: once ``valid`` is up it stays up, with the same payload, until the
    transfer.

    Parameters
    ----------
    name : str
        The stream, for messages.
    """

    def __init__(self, name):
        self.name = name
        self.clocks = 0
        self.transfers = 0
        self._pending = None            # the payload offered and not yet taken

    def clock(self, valid, ready, payload):
        """One clock of the stream, as sampled before the edge; returns whether a transfer
        happens on it."""
        pending = self._pending
        if pending is not None:
            if not valid:
                raise StreamRuleError(f"{self.name}: valid fell at clock {self.clocks} "
                                      f"without a transfer (payload {pending!r} pending)")
            if payload != pending:
                raise StreamRuleError(f"{self.name}: payload changed at clock {self.clocks} "
                                      f"while pending: {pending!r} -> {payload!r}")
        transferred = bool(valid and ready)
        self._pending = payload if valid and not transferred else None
        self.transfers += transferred
        self.clocks += 1
        return transferred

    def reset(self):
        """A reset of the sender ends what was pending (AXI-Stream allows valid to fall in
        reset)."""
        self._pending = None
