"""The TD update of :class:`hdl.core.update.UpdateDatapath` cut in two, for a pipeline:
:class:`TdConstant` takes what is known before the row is read (the previous entry's value,
the reward, the trial end), :class:`TdFinish` the row's maximum; a register between them
makes the same value, bit for bit :meth:`model.arith.FixedArith.update`.

The reordering is UpdateDatapath's: ``q + floor((d + h) / 2**(2cf))`` is
``floor((K*m + C) / 2**(2cf))`` with ``K = a*g``, ``m`` the maximum (0 on an end) and
``C = q*(2**(2cf) - a*2**cf) + a*r*2**(q_frac+cf) + h``; the constant part here also
carries the +1 of each negative digit of ``K*m`` (none on an end).
"""

from amaranth.hdl import Module, Mux, Signal, signed
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.core.update import UpdateDatapath, _range_shape, carry_save, const_mul, csd_terms

__all__ = ["TdConstant", "TdFinish", "constant_shape"]


def _plan(params):
    """The constants and bounds of UpdateDatapath for ``params``."""
    ref = UpdateDatapath(params)
    ref._MustUse__silence = True        # only its arithmetic is used
    bounds = ref._bounds()
    terms = csd_terms(ref.a * ref.g)
    negs = sum(1 for digit, _ in terms if digit < 0)
    c_lo, c_hi = bounds["const"]
    s_lo, s_hi = bounds["sum"]
    width = max(s_lo.bit_length(), s_hi.bit_length(), c_lo.bit_length(),
                c_hi.bit_length()) + 2
    return ref, bounds, terms, negs, width


def constant_shape(params):
    """The shape of :class:`TdConstant`'s ``const``."""
    _, _, _, _, width = _plan(params)
    return signed(width)


class TdConstant(wiring.Component):
    """The TD step's constant part ``C`` (with the negative digits' +1s), combinational.

    Attributes
    ----------
    q : In(signed(q_width))
        The entry's value before the update.
    reward, end : In(1)
    const : Out(constant_shape(params))
    """

    def __init__(self, params):
        self.params = params
        super().__init__({"q": In(signed(params.q_width)), "reward": In(1), "end": In(1),
                          "const": Out(constant_shape(params))})

    def elaborate(self, platform):
        m = Module()
        ref, bounds, _, negs, _ = _plan(self.params)
        a, one, cf = ref.a, 1 << ref.q_frac, ref.coef_frac
        qk = Signal(_range_shape(*bounds["q_scaled"]))
        m.d.comb += [
            qk.eq(const_mul(self.q, bounds["kq"])),
            self.const.eq(qk + Mux(self.reward, a * (one << cf) + ref.half, ref.half)
                          + Mux(self.end, 0, negs)),
        ]
        return m


class TdFinish(wiring.Component):
    """The TD step from ``C`` and the row maximum: ``K*m`` as masked shifted terms, one
    carry-save level per three operands, one adder, the shift and the clamp.

    Attributes
    ----------
    const : In(constant_shape(params))
    max_next : In(signed(q_width))
    end : In(1)
    q_new : Out(signed(q_width))
    """

    def __init__(self, params):
        self.params = params
        super().__init__({"const": In(constant_shape(params)),
                          "max_next": In(signed(params.q_width)), "end": In(1),
                          "q_new": Out(signed(params.q_width))})

    def elaborate(self, platform):
        m = Module()
        ref, bounds, terms, _, width = _plan(self.params)
        shift, w = 2 * ref.coef_frac, ref.q_width
        ops = [self.const.as_unsigned()]
        for n, (digit, i) in enumerate(terms):
            op = Signal(signed(width), name=f"term{n}")
            shifted = self.max_next << i
            m.d.comb += op.eq(Mux(self.end, 0, shifted if digit > 0 else ~shifted))
            ops.append(op.as_unsigned())
        full = Signal(width)
        m.d.comb += full.eq(sum(carry_save(m, ops, width)))
        total = Signal(_range_shape(*bounds["total"]))
        m.d.comb += total.eq(full.as_signed() >> shift)
        if len(total) <= w:
            m.d.comb += self.q_new.eq(total)
        else:
            top = total[w - 1:]
            fits = Signal()
            m.d.comb += [fits.eq(top.all() | ~top.any()),
                         self.q_new.eq(Mux(fits, total[:w], Mux(total[-1], -(1 << (w - 1)),
                                                               (1 << (w - 1)) - 1)))]
        return m
