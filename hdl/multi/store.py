"""The contexts of the multi-learner loop's learners (:mod:`hdl.multi.loop`): LUT RAM, one
word per learner, read at stage 0 (the fields stages 1 to 7 read) and again at stage 7 (all
of them, for stage 8), written at stage 8.

The words are split over a few memories, each with a write address of its own: a counter
that runs ``lag`` clocks behind the learner counter (it equals stage 8's learner index
whenever the loop runs), so that no one register drives the write address of every LUT-RAM
cell of a lane (one did, and that wire was a lane's critical path). The counters are not
copies of one register but loops of their own, so synthesis keeps them apart; the
write enable is constant (:meth:`ContextStore.write`).
"""

from amaranth.hdl import Mux, Signal
from amaranth.lib import data, memory

from .carry import context_fields

__all__ = ["ContextStore"]


class ContextStore:
    """The context memories of P learners, built into module ``m``.

    Parameters
    ----------
    m : Module
    ctx_l : StructLayout
        The context's layout (:func:`hdl.multi.context.context_layout`).
    learners : int
        P.
    lag : int
        Clocks from a round's stage 0 to its write (stage 8).
    parts : int
        Memories the second read's words are split over.
    """

    def __init__(self, m, ctx_l, learners, lag, parts=2):
        self.ctx_l = ctx_l
        early = context_fields(1)
        # the second read's fields in parts of about equal width, in layout order
        groups = [[] for _ in range(parts)]
        for name, field in ctx_l:
            groups[min(parts - 1, (field.offset + field.width // 2) * parts // ctx_l.size)
                   ].append(name)
        self._mems = []
        for k, fields in enumerate([early] + groups):
            layout = data.StructLayout({f: ctx_l.members[f] for f in fields})
            mem = memory.Memory(shape=layout, depth=learners, init=[])
            name = "context_early" if k == 0 else f"context{k}"
            m.submodules[name] = mem
            waddr = Signal(range(learners), init=-lag % learners, name=f"{name}_waddr")
            m.d.sync += waddr.eq(Mux(waddr == learners - 1, 0, waddr + 1))
            wr = mem.write_port()
            m.d.comb += wr.addr.eq(waddr)
            self._mems.append((fields, mem.read_port(domain="comb"), wr))

    def read_early(self, m, addr):
        """The fields stages 1 to 7 read of learner ``addr``'s context (the others 0),
        combinational."""
        fields, rd, _ = self._mems[0]
        out = Signal(self.ctx_l, name="ctx_rd0")
        m.d.comb += rd.addr.eq(addr)
        m.d.comb += [out[f].eq(rd.data[f]) for f in fields]
        return out

    def read_all(self, m, addr):
        """Learner ``addr``'s whole context, combinational."""
        out = Signal(self.ctx_l, name="ctx_rd7")
        for fields, rd, _ in self._mems[1:]:
            m.d.comb += rd.addr.eq(addr)
            m.d.comb += [out[f].eq(rd.data[f]) for f in fields]
        return out

    def write(self, m, ctx):
        """Write context ``ctx`` of stage 8's learner, on every clock: a round that is not
        valid (before the loop runs) writes back the word it read, or (in the clocks after
        a reset, while the counters and the stage registers disagree) a word that no round
        reads, since a learner's first round takes its context from the configuration and
        writes it before any round reads it."""
        for fields, _, wr in self._mems:
            m.d.comb += [wr.en.eq(1)] + [wr.data[f].eq(ctx[f]) for f in fields]
