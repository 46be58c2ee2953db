"""The read-back ports of the learner core: the Q-table's and the RP memory's read-back
words as an integrator sees them, defined on every clock for every address the ports carry.
"""

from amaranth.hdl import Module, Mux, Signal, unsigned
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from .interface import outside_grid
from .qtable import row_layout

__all__ = ["ReadBack"]


class ReadBack(wiring.Component):
    """The read-back words, masked where the memories hold nothing defined.

    The memories' read-back ports are synchronous and read before a write on the same edge:
    the word out after edge E is the word as it was just before E. The masks are taken on
    the same edge, so they agree with the word:

    - an address past the grid (``n_states`` to ``2^state_bits - 1``; the memories have
      ``n_states`` words) reads 0 on both ports;
    - a Q row read on the reset's edge or in the clear before the clear has written it
      reads 0 (the row's power-up contents are undefined; the old run's are of no use);
    - a lane of the RP word reads 0 unless its slot held an RP before edge E (``n_rps``
      before E above the slot), so the last write of an RP add, which lands on the edge
      that raises ``n_rps``, shows on the next clock, not as the word before it.

    Attributes
    ----------
    q_addr, rp_addr : In(unsigned(state_bits))
        The addresses as the core's ports carry them (the memories get them too).
    q_word, rp_word : In
        The memories' read-back words (one clock after the address).
    n_rps : In(range(rp_slots + 1))
        RPs stored, on this clock.
    clearing, scan : In(1), In(range(n_states + 2))
        The core is clearing the Q-table, and the row it clears on this clock (the rows
        below it are cleared).
    q_data, rp_data : Out
        The core's ``q_rb_data`` and ``rp_rb_data``.
    """

    def __init__(self, params):
        self.n_states = params.n_states
        self.slots = params.rp_slots
        rp_word = data.ArrayLayout(unsigned(2), params.rp_slots)
        super().__init__({
            "q_addr": In(params.state_bits),
            "rp_addr": In(params.state_bits),
            "q_word": In(row_layout(params)),
            "rp_word": In(rp_word),
            "n_rps": In(range(params.rp_slots + 1)),
            "clearing": In(1),
            "scan": In(range(params.n_states + 2)),
            "q_data": Out(row_layout(params)),
            "rp_data": Out(rp_word),
        })

    def elaborate(self, platform):
        m = Module()
        # The address flags follow the addresses through a reset (reset-less); the row
        # not cleared yet is so from the reset on, and the lanes 0, as n_rps is.
        q_outside = Signal(reset_less=True)
        rp_outside = Signal(reset_less=True)
        q_uncleared = Signal(init=1)
        lanes = Signal(range(self.slots + 1))
        m.d.sync += [q_outside.eq(outside_grid(self.q_addr, self.n_states)),
                     rp_outside.eq(outside_grid(self.rp_addr, self.n_states)),
                     q_uncleared.eq(self.clearing & (self.q_addr >= self.scan)),
                     lanes.eq(self.n_rps)]
        m.d.comb += self.q_data.eq(Mux(q_outside | q_uncleared, 0, self.q_word))
        m.d.comb += [self.rp_data[i].eq(Mux(~rp_outside & (lanes > i), self.rp_word[i], 0))
                     for i in range(self.slots)]
        return m
