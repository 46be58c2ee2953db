"""The contexts of the multi-learner loop's learners (:mod:`hdl.multi.loop`), one word per
learner, in LUT RAM: read at stage 0 (the fields stages 1 to 7 read) and again at stage 7
(all of them, for stage 8), written a clock after stage 8 (from the register stage 8's
context ends at).

An ECP5 LUT-RAM cell has one read address besides its write address, so the two reads at
two addresses take two copies of the word: the first copy holds only the fields stages 1
to 7 read. The copies are split over a few memories, each with a write address of its own:
a counter that runs ``lag`` clocks behind the learner counter (it equals the learner index
of the round being written whenever the loop runs), so that no one register drives the
write address of every LUT-RAM cell of a lane (one did, and that wire was a lane's critical
path). The counters are not copies of one register but loops of their own, so synthesis
keeps them apart; the write enable is constant (:meth:`ContextStore.write`).

The second copy was once mostly in block RAM (seven ECP5 block RAMs a lane, 16 words of
36 bits each): a block RAM's output comes late in the clock and its few sites pull a lane's
logic towards them. In LUT RAM (ECP5-25F, four lanes of 16, placement seed 1): 103.2 MHz,
where the block-RAM version's seed 1 gave 79.4, and 6 block RAMs a lane against 13, for
63 more LUT-RAM cells a lane (175: 2,450 of the 85F's 10,455 on fourteen lanes).
"""

from amaranth.hdl import Mux, Signal
from amaranth.lib import data, memory

from .carry import context_fields

__all__ = ["ContextStore", "CHUNK_BITS"]

#: At most this many bits in one memory of the second copy (each with its own
#: write-address counter: 24 LUT-RAM cells a counter).
CHUNK_BITS = 96


def _chunks(ctx_l, limit):
    """The fields of layout ``ctx_l`` in layout order, in runs of at most ``limit`` bits
    together (a wider field alone)."""
    runs, run, used = [], [], 0
    for name, field in ctx_l:
        if run and used + field.width > limit:
            runs.append(run)
            run, used = [], 0
        run.append(name)
        used += field.width
    return runs + ([run] if run else [])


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
        Clocks from a round's stage 0 to its write.
    """

    def __init__(self, m, ctx_l, learners, lag):
        self.ctx_l = ctx_l
        self._early = self._memory(m, "context_early", context_fields(1), learners, lag)
        self._whole = [self._memory(m, f"context{i}", chunk, learners, lag)
                       for i, chunk in enumerate(_chunks(ctx_l, CHUNK_BITS))]

    def _memory(self, m, name, fields, learners, lag):
        """A LUT-RAM memory of ``fields`` with its own write-address counter:
        ``(fields, read port, write port)``."""
        layout = data.StructLayout({f: self.ctx_l.members[f] for f in fields})
        mem = memory.Memory(shape=layout, depth=learners, init=[],
                            attrs={"ram_style": "distributed"})
        m.submodules[name] = mem
        waddr = Signal(range(learners), init=-lag % learners, name=f"{name}_waddr")
        m.d.sync += waddr.eq(Mux(waddr == learners - 1, 0, waddr + 1))
        wr = mem.write_port()
        m.d.comb += wr.addr.eq(waddr)
        return fields, mem.read_port(domain="comb"), wr

    def read_early(self, m, addr, written=None):
        """The fields stages 1 to 7 read of learner ``addr``'s context (the others 0),
        combinational; with ``written``, taken from that context instead (the word being
        written on this clock: a lane of :data:`~hdl.multi.loop.DEPTH` learners reads a
        learner's context on the clock its last round writes it)."""
        fields, rd, _ = self._early
        out = Signal(self.ctx_l, name="ctx_rd0")
        m.d.comb += rd.addr.eq(addr)
        source = rd.data if written is None else written
        m.d.comb += [out[f].eq(source[f]) for f in fields]
        return out

    def read_all(self, m, addr):
        """Learner ``addr``'s whole context, combinational."""
        out = Signal(self.ctx_l, name="ctx_rd7")
        for fields, rd, _ in self._whole:
            m.d.comb += [rd.addr.eq(addr)] + [out[f].eq(rd.data[f]) for f in fields]
        return out

    def write(self, m, ctx):
        """Write context ``ctx`` of the learner ``lag`` clocks after stage 0, on every clock:
        a round that is not valid (before the loop runs) writes back the word it read, or
        (in the clocks after a reset, while the counters and the stage registers disagree) a
        word that no round reads, since a learner's first round takes its context from the
        configuration and writes it before any round reads it."""
        for fields, _, wr in [self._early] + self._whole:
            m.d.comb += [wr.en.eq(1)] + [wr.data[f].eq(ctx[f]) for f in fields]
