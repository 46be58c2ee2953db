"""The learner's random source: the 31-bit Fibonacci LFSR of :mod:`model.lfsr` in hardware."""

from amaranth.hdl import Cat, Module
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from model import lfsr as ref

__all__ = ["Lfsr"]


class Lfsr(wiring.Component):
    """31-bit LFSR that draws ``params.random_bits`` bits per clock.

    The register holds the last 31 bits of the stream ``s[n] = s[n-31] XOR s[n-28]``, the
    newest in bit 0, exactly as :class:`model.lfsr.Lfsr`. A draw is XOR wiring only.

    Parameters
    ----------
    params : model.params.Params
        Gives the draw width ``k = params.random_bits``.

    Attributes
    ----------
    load : In(1)
        Load ``seed`` into the register on the next clock. Has priority over ``draw``.
    seed : In(31)
        The seed; it must be nonzero (a zero register stays zero).
    draw : In(1)
        Advance the register by ``k`` bits on the next clock.
    value : Out(k)
        The word a draw in this cycle returns, combinational from the register:
        ``((x >> (31-k)) ^ (x >> (28-k))) & (2**k - 1)``, the oldest bit the most
        significant. It equals what :meth:`model.lfsr.Lfsr.draw` returns from ``state``.
    state : Out(31)
        The register. Its reset value is 1; a run loads its seed explicitly with ``load``.
    """

    def __init__(self, params):
        k = params.random_bits
        if not 1 <= k <= ref.MAX_DRAW:
            raise ValueError(f"an LFSR draw takes 1 to {ref.MAX_DRAW} bits, not {k}")
        self.k = k
        super().__init__({
            "load": In(1),
            "seed": In(ref.WIDTH),
            "draw": In(1),
            "value": Out(k),
            "state": Out(ref.WIDTH, init=1),
        })

    def elaborate(self, platform):
        m = Module()
        k, x = self.k, self.state
        # The k new stream bits, each the XOR of the bits 31 and 28 places older.
        m.d.comb += self.value.eq(x[ref.WIDTH - k:] ^ x[ref.TAP - k:ref.TAP])
        with m.If(self.load):
            m.d.sync += x.eq(self.seed)
        with m.Elif(self.draw):
            m.d.sync += x.eq(Cat(self.value, x[:ref.WIDTH - k]))
        return m
