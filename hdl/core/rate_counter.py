"""The rate of reach achievement R over the last K trials, in hardware."""

from amaranth.hdl import Module
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

__all__ = ["RateCounter"]


class RateCounter(wiring.Component):
    """Window of the last K trial outcomes, its fill and its success count.

    Reference: :class:`model.rate.RateCounter`. After the clock on which ``record`` or
    ``clear`` is asserted, the outputs equal the model's ``window``, ``count``, ``filled`` and
    ``below`` after the same call.

    Parameters
    ----------
    params : model.params.Params
        Gives ``K = rate_window`` and ``rate_count_threshold``.

    Attributes
    ----------
    record : In(1)
        Shift ``success`` into the window on the next clock; the fill counts up to K.
    success : In(1)
        The outcome ``record`` shifts in.
    clear : In(1)
        Empty the window and zero the fill on the next clock. It has priority over
        ``record`` (the model never does both in one step).
    window : Out(K)
        The last outcomes since the clear, the newest in bit 0.
    count : Out(range(K + 1))
        Successes in the window.
    filled : Out(range(K + 1))
        Outcomes recorded since the clear, up to K.
    below : Out(1)
        ``filled == K`` and ``count < rate_count_threshold``: R is below Rg.
    count_next, below_next : Out
        What ``count`` and ``below`` become if ``success`` is recorded on this clock
        (combinational, so a controller can act on the outcome in the same cycle).
    """

    def __init__(self, params):
        self.k = params.rate_window
        self.threshold = params.rate_count_threshold
        super().__init__({
            "record": In(1),
            "success": In(1),
            "clear": In(1),
            "window": Out(self.k),
            "count": Out(range(self.k + 1)),
            "filled": Out(range(self.k + 1)),
            "below": Out(1),
            "count_next": Out(range(self.k + 1)),
            "below_next": Out(1),
        })

    def elaborate(self, platform):
        m = Module()
        k = self.k
        with m.If(self.clear):
            m.d.sync += [self.window.eq(0), self.count.eq(0), self.filled.eq(0)]
        with m.Elif(self.record):
            # The oldest outcome, window[k-1], leaves as the new one comes in.
            m.d.sync += [
                self.window.eq((self.window << 1) | self.success),
                self.count.eq(self.count_next),
            ]
            with m.If(self.filled != k):
                m.d.sync += self.filled.eq(self.filled + 1)
        m.d.comb += self.below.eq((self.filled == k) & (self.count < self.threshold))
        fills = (self.filled == k) | (self.filled == k - 1)
        m.d.comb += [
            self.count_next.eq(self.count + self.success - self.window[k - 1]),
            self.below_next.eq(fills & (self.count_next < self.threshold)),
        ]
        return m
