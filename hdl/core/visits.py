"""The PPC visit counters: visits of each state in the current trial, up to V."""

from amaranth.hdl import Module, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

__all__ = ["VisitCounters"]


class VisitCounters(wiring.Component):
    """One saturating counter per state.

    Reference: ``Learner.visits`` in :mod:`model.learner`.

    Attributes
    ----------
    inc, state : In
        Count a visit of ``state`` on this clock (up to ``visit_threshold``).
    restart : In(1)
        Clear every counter on this clock, before the visit ``inc`` counts: a new trial.
    over : Out(n_states)
        Bit ``s``: state ``s`` has been visited at least V times.
    """

    def __init__(self, params):
        self.n_states = params.n_states
        self.v = params.visit_threshold
        super().__init__({
            "inc": In(1),
            "state": In(range(self.n_states)),
            "restart": In(1),
            "over": Out(self.n_states),
        })
        # The counters (internal; named here so that a formal harness can check them).
        self.counts = [Signal(range(self.v + 1), name=f"count{s}")
                       for s in range(self.n_states)]

    def elaborate(self, platform):
        m = Module()
        for s, count in enumerate(self.counts):
            hit = self.inc & (self.state == s)
            with m.If(self.restart):
                m.d.sync += count.eq(hit)
            with m.Elif(hit & (count != self.v)):
                m.d.sync += count.eq(count + 1)
            m.d.comb += self.over[s].eq(count == self.v)
        return m
