"""The Q-table's register model for the formal harnesses: :class:`RegisterQTable` (the
storage as registers, so that a harness can state an invariant over every Q value) and
:class:`QTableModelHarness`, the bounded check that the model answers as the memory does.
"""

from amaranth.asserts import AnySeq, Initial
from amaranth.hdl import (Array, Assert, Assume, Elaboratable, Module, Mux, ResetSignal,
                          Signal, Value, signed)
from amaranth.lib.wiring import In

from hdl.core.qtable import QTable

__all__ = ["RegisterQTable", "QTableModelHarness"]


class RegisterQTable(QTable):
    """A model of :class:`hdl.core.qtable.QTable` with its storage as registers (``cells[s][a]``),
    so that a harness can state an invariant over every Q value.

    It behaves as ``QTable`` documents: the row read (``rd_en``) is synchronous and
    transparent for the write of the same clock (per entry), the read-back is synchronous
    and not transparent, the look-ahead reads are combinational. With ``arbitrary_init``
    the contents and the read data are free after the first clock, where the real memory
    starts from zeros and its read data from an undefined value, and a row past the last
    state reads as anything: the model's behaviours include the memory's.
    """

    arbitrary_init = True

    @classmethod
    def adopt(cls, qtable):
        """Turn a :class:`QTable` not yet elaborated into this model (its ports stay)."""
        qtable.__class__ = cls
        n, width, actions = qtable.n_states, qtable.q_width, len(qtable.wr_en)
        qtable.cells = [[Signal(signed(width), name=f"q{s}_{a}", reset_less=True)
                         for a in range(actions)] for s in range(n)]
        qtable.read_data = [Signal(signed(width), name=f"rd{a}", reset_less=True)
                            for a in range(actions)]
        return qtable

    def elaborate(self, platform):
        m = Module()
        n, width, actions = self.n_states, self.q_width, len(self.wr_en)
        rd = self.read_data
        rb = [Signal(signed(width), name=f"rb{a}", reset_less=True) for a in range(actions)]
        abits = len(self.rd_addr)
        for a in range(actions):
            # rows past the last state (an address the memory does not hold) read as anything
            col = Array([self.cells[s][a] for s in range(n)] +
                        [AnySeq(width) for _ in range(n, 1 << abits)])
            written = self.wr_en[a] & (self.wr_addr == self.rd_addr)
            if self.arbitrary_init:
                with m.If(Initial()):
                    m.d.sync += [rd[a].eq(AnySeq(width))]
                    m.d.sync += [self.cells[s][a].eq(AnySeq(width)) for s in range(n)]
            with m.If(self.rd_en):
                m.d.sync += rd[a].eq(Mux(written, self.wr_data[a], col[self.rd_addr]))
            m.d.sync += rb[a].eq(col[self.rb_addr])
            for s in range(n):
                with m.If(self.wr_en[a] & (self.wr_addr == s)):
                    m.d.sync += self.cells[s][a].eq(self.wr_data[a])
            m.d.comb += [self.rd_data[a].eq(rd[a]), self.rb_data[a].eq(rb[a])]
            for i in range(self.ahead):
                m.d.comb += self.ahead_data[i][a].eq(col[self.ahead_addr[i]])
        return m


class QTableModelHarness(Elaboratable):
    """The register model (:class:`RegisterQTable`, here from zeros like the memory)
    beside the real :class:`hdl.core.qtable.QTable`, on the same free inputs: every output
    equal on every clock, where the memory defines it (the row read once one has happened,
    since its read data starts undefined; rows in the grid, since a row past the last state
    reads as anything in both). A bounded check that the model is the memory."""

    def __init__(self, params, ahead=0):
        self.params = params
        self.ahead = ahead

    def elaborate(self, platform):
        m = Module()
        n = self.params.n_states
        real = QTable(self.params, ahead=self.ahead)
        model = ZeroRegisterQTable.adopt(QTable(self.params, ahead=self.ahead))
        m.submodules.real = real
        m.submodules.model = model
        m.d.comb += Assume(ResetSignal() == Initial())
        theirs = {path: value for path, _, value in model.signature.flatten(model)}
        for path, member, value in real.signature.flatten(real):
            if member.flow == In:
                value = Value.cast(value)
                m.d.comb += [value.eq(AnySeq(len(value))), Value.cast(theirs[path]).eq(value)]
        read_ok = Signal(reset_less=True)         # the last row read is one of the grid
        with m.If(real.rd_en):
            m.d.sync += read_ok.eq(real.rd_addr < n)
        rb_ok = Signal(reset_less=True)           # last clock's read-back was in the grid
        m.d.sync += rb_ok.eq(real.rb_addr < n)
        m.d.comb += [
            Assert(~read_ok | (Value.cast(model.rd_data) == Value.cast(real.rd_data)),
                   "row read differs"),
            Assert(~rb_ok | (Value.cast(model.rb_data) == Value.cast(real.rb_data)),
                   "read-back differs"),
        ]
        for i in range(self.ahead):
            with m.If(real.ahead_addr[i] < n):
                m.d.comb += Assert(Value.cast(model.ahead_data[i]) ==
                                   Value.cast(real.ahead_data[i]), f"ahead read {i} differs")
        return m


class ZeroRegisterQTable(RegisterQTable):
    arbitrary_init = False
