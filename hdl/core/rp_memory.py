"""The RP memory: the actions of every stored representation policy, one word per state."""

from amaranth.hdl import Cat, Module, unsigned
from amaranth.lib import data, memory, wiring
from amaranth.lib.wiring import In, Out

__all__ = ["RpMemory"]


class RpMemory(wiring.Component):
    """``n_states`` words of ``rp_slots`` 2-bit actions: word ``s`` holds ``RP_i(s)`` for every
    slot ``i``, so the correlator compares all stored RPs in one read.

    Writes are per slot (granularity 2). The read is synchronous and transparent to the
    write port. Slots that hold no RP are never read by the core, so the contents after
    power-up do not matter.

    Attributes
    ----------
    rd_addr, rd_en : In
        State to read; ``rd_data`` holds the word until the next enabled read.
    rd_data : Out(ArrayLayout(unsigned(2), rp_slots))
    wr_addr, wr_slot, wr_action, wr_en : In
        Write ``wr_action`` as the action of slot ``wr_slot`` in state ``wr_addr``.
    rb_addr, rb_data : In, Out
        Read-back port for inspection (synchronous, always enabled).
    """

    def __init__(self, params):
        self.n_states = params.n_states
        self.slots = params.rp_slots
        word = data.ArrayLayout(unsigned(2), self.slots)
        super().__init__({
            "rd_addr": In(range(self.n_states)),
            "rd_en": In(1),
            "rd_data": Out(word),
            "wr_addr": In(range(self.n_states)),
            "wr_slot": In(params.rp_index_bits),   # one bit at least
            "wr_action": In(2),
            "wr_en": In(1),
            "rb_addr": In(range(self.n_states)),
            "rb_data": Out(word),
        })

    def elaborate(self, platform):
        m = Module()
        m.submodules.mem = mem = memory.Memory(shape=unsigned(2 * self.slots),
                                               depth=self.n_states, init=[])
        wp = mem.write_port(granularity=2)
        rp = mem.read_port(transparent_for=(wp,))
        rb = mem.read_port()
        m.d.comb += [
            wp.addr.eq(self.wr_addr),
            wp.en.eq(Cat(self.wr_en & (self.wr_slot == i) for i in range(self.slots))),
            wp.data.eq(Cat(self.wr_action for _ in range(self.slots))),
            rp.addr.eq(self.rd_addr), rp.en.eq(self.rd_en), self.rd_data.eq(rp.data),
            rb.addr.eq(self.rb_addr), self.rb_data.eq(rb.data),
        ]
        return m
