"""The contexts of the multi-learner loop's learners (:mod:`hdl.multi.loop`), one word per
learner: read at stage 0 (the fields stages 1 to 7 read, LUT RAM) and again for stage 8
(all of them: a part in LUT RAM read at stage 7, the rest in block RAM, its read addressed
at stage 6 and registered), written a clock after stage 8 (from the register stage 8's
context ends at).

The words are split over a few memories, each with a write address of its own: a counter
that runs ``lag`` clocks behind the learner counter (it equals the learner index of the
round being written whenever the loop runs), so that no one register drives the write
address of every LUT-RAM cell of a lane (one did, and that wire was a lane's critical
path). The counters are not copies of one register but loops of their own, so synthesis
keeps them apart; the write enable is constant (:meth:`ContextStore.write`).

Only an eighth of an ECP5's LUTs can be LUT RAM, and the two reads of a word at two
addresses take two copies of it there: the block-RAM part moves most of the second copy
where the chip has memory to spare (a block RAM is 36 bits wide at these 16 words). What
stage 7 reads itself (its decode of stage 8's cases) stays in LUT RAM: a block RAM's
output comes late in the clock (its path to stage 8's decode bounded the one-lane loop at
94.6 MHz; 106.5 with it in LUT RAM and the write-back registered, ECP5-25F, one seed).
"""

from amaranth.hdl import Mux, Signal
from amaranth.lib import data, memory

from .carry import context_fields

__all__ = ["ContextStore", "BLOCK_BITS"]

#: Bits of the second read's word in block RAM: seven ECP5 block RAMs, 36 bits each.
BLOCK_BITS = 7 * 36

#: At most this many bits in one LUT-RAM memory of the second read (each has a
#: write-address counter of its own).
LUT_CHUNK_BITS = 96


def _chunks(ctx_l, names, limit):
    """``names`` in runs of fields of at most ``limit`` bits together (a wider field alone)."""
    runs, run, used = [], [], 0
    for name in names:
        width = ctx_l[name].width
        if run and used + width > limit:
            runs.append(run)
            run, used = [], 0
        run.append(name)
        used += width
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
    block_bits : int
        At most this many bits of the word in the block-RAM memory (the fields in layout
        order while they fit, but for ``lut_only``); the others in LUT RAM.
    lut_only : sequence of str
        Fields kept out of the block-RAM part (those read at stage 7 itself).
    """

    def __init__(self, m, ctx_l, learners, lag, block_bits=BLOCK_BITS, lut_only=()):
        self.ctx_l = ctx_l
        block, lut, used, full = [], [], 0, False
        for name, field in ctx_l:
            full = full or (name not in lut_only and used + field.width > block_bits)
            if name in lut_only or full:
                lut.append(name)
            else:
                block.append(name)
                used += field.width
        self._early = self._memory(m, "context_early", context_fields(1), learners, lag)
        self._lut = [self._memory(m, f"context_lut{i}", chunk, learners, lag)
                     for i, chunk in enumerate(_chunks(ctx_l, lut, LUT_CHUNK_BITS))]
        self._block = self._memory(m, "context_block", block, learners, lag, block=True) \
            if block else None
        self._second = self._lut + ([self._block] if block else [])   # the second read's

    def _memory(self, m, name, fields, learners, lag, block=False):
        """A memory of ``fields`` with its own write-address counter: (fields, read, write)."""
        style = "block" if block else "distributed"
        layout = data.StructLayout({f: self.ctx_l.members[f] for f in fields})
        mem = memory.Memory(shape=layout, depth=learners, init=[], attrs={"ram_style": style})
        m.submodules[name] = mem
        waddr = Signal(range(learners), init=-lag % learners, name=f"{name}_waddr")
        m.d.sync += waddr.eq(Mux(waddr == learners - 1, 0, waddr + 1))
        wr = mem.write_port()
        m.d.comb += wr.addr.eq(waddr)
        rd = mem.read_port(domain="sync" if block else "comb")
        return fields, rd, wr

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

    def address_block(self, m, addr):
        """Address the block-RAM part's read with learner ``addr`` (a clock before
        :meth:`read_all`)."""
        if self._block is not None:
            m.d.comb += self._block[1].addr.eq(addr)

    def read_all(self, m, addr):
        """Learner ``addr``'s whole context: the LUT-RAM part combinational, the block-RAM
        part as addressed on the clock before."""
        out = Signal(self.ctx_l, name="ctx_rd7")
        for _, rd, _ in self._lut:
            m.d.comb += rd.addr.eq(addr)
        for fields, rd, _ in self._second:
            m.d.comb += [out[f].eq(rd.data[f]) for f in fields]
        return out

    def write(self, m, ctx):
        """Write context ``ctx`` of the learner ``lag`` clocks after stage 0, on every clock: a round that is not
        valid (before the loop runs) writes back the word it read, or (in the clocks after
        a reset, while the counters and the stage registers disagree) a word that no round
        reads, since a learner's first round takes its context from the configuration and
        writes it before any round reads it."""
        for fields, _, wr in [self._early] + self._second:
            m.d.comb += [wr.en.eq(1)] + [wr.data[f].eq(ctx[f]) for f in fields]
