"""The RP correlator: how many states each stored RP shares with the learned policy."""

from amaranth.hdl import Module, Signal, unsigned
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

__all__ = ["Correlator"]


class Correlator(wiring.Component):
    """Per-RP match counts over one pass of the states, one state per cycle.

    Reference: :func:`model.learner.correlation_matches` (``counts[i]``) and the addition test
    of the contract's *add or eliminate* (``all_below``).

    Parameters
    ----------
    params : model.params.Params
        Gives ``n_states``, ``rp_slots`` and ``corr_match_threshold``.

    Attributes
    ----------
    start : In(1)
        Begin a pass: the counts and the state count restart. A state presented with
        ``valid`` in the same cycle is the pass's first.
    valid : In(1)
        ``pi`` and ``rps`` hold the next state's actions. Ignored once ``done``.
    pi : In(2)
        The learned policy's action in this state.
    rps : In(ArrayLayout(unsigned(2), rp_slots))
        Every RP slot's action in this state.
    n_rps : In(rp_count_bits)
        RPs stored; slots from ``n_rps`` on do not count for ``all_below``. Read
        combinationally: hold it while ``all_below`` is used.
    counts : Out(ArrayLayout(range(n_states + 1), rp_slots))
        States so far of this pass on which slot ``i`` equals ``pi``.
    done : Out(1)
        ``n_states`` states have been seen since ``start``.
    all_below : Out(1)
        Every stored RP's count is below ``corr_match_threshold`` (true when none is
        stored). Final once ``done``.
    """

    def __init__(self, params):
        self.n_states = params.n_states
        self.slots = params.rp_slots
        self.threshold = params.corr_match_threshold
        super().__init__({
            "start": In(1),
            "valid": In(1),
            "pi": In(2),
            "rps": In(data.ArrayLayout(unsigned(2), self.slots)),
            "n_rps": In(params.rp_count_bits),
            "counts": Out(data.ArrayLayout(range(self.n_states + 1), self.slots)),
            "done": Out(1),
            "all_below": Out(1),
        })

    def elaborate(self, platform):
        m = Module()
        seen = Signal(range(self.n_states + 1))
        m.d.comb += self.done.eq(seen == self.n_states)
        match = [Signal(name=f"match{i}") for i in range(self.slots)]
        m.d.comb += [match[i].eq(self.rps[i] == self.pi) for i in range(self.slots)]

        with m.If(self.start):
            m.d.sync += seen.eq(self.valid)
            m.d.sync += [self.counts[i].eq(self.valid & match[i]) for i in range(self.slots)]
        with m.Elif(self.valid & ~self.done):
            m.d.sync += seen.eq(seen + 1)
            m.d.sync += [self.counts[i].eq(self.counts[i] + match[i])
                         for i in range(self.slots)]

        below = Signal(self.slots)
        m.d.comb += [below[i].eq((i >= self.n_rps) | (self.counts[i] < self.threshold))
                     for i in range(self.slots)]
        m.d.comb += self.all_below.eq(below.all())
        return m
