"""The fixed-point TD update datapath."""

from amaranth.hdl import Module, Mux, Signal, signed, unsigned
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out
from amaranth.utils import bits_for

__all__ = ["UpdateDatapath", "const_mul", "csd_terms", "carry_save"]


def _range_shape(low, high):
    """The shape of ``range(low, high + 1)`` (as :meth:`Shape.cast` gives it), without the
    range: a span of 2**63 values or more is too long for one."""
    is_signed = low < 0 or high < 0
    width = max(bits_for(low, is_signed), bits_for(high, is_signed))
    return signed(width) if is_signed else unsigned(width)


class UpdateDatapath(wiring.Component):
    """Combinational TD step of one Q entry, bit for bit :meth:`model.arith.FixedArith.update`.

    ``t = r * 2**(q_frac+cf) + (0 if end else g * max_next)``,
    ``d = a * (t - q * 2**cf)``,
    ``q_new = sat(q + floor((d + h) / 2**(2*cf)))``, with ``cf = coef_frac``,
    ``a``, ``g`` from :meth:`model.params.Params.fixed_coefficient`, ``h = 2**(2*cf-1)`` for
    ``rounding="nearest"`` and 0 for ``"floor"``, and ``sat`` clamping to the ``q_width``-bit
    signed range. Each intermediate signal is sized from the range of its value over all
    inputs, so it holds every value exactly; only the final clamp loses information.

    Parameters
    ----------
    params : model.params.Params
        Gives ``q_width``, ``q_frac``, ``coef_frac``, ``rounding``, alpha and gamma.

    Attributes
    ----------
    q : In(signed(q_width))
        The entry's current value.
    reward : In(1)
        The reward, 0 or 1.
    max_next : In(signed(q_width))
        Maximum of the next state's row; unused when ``end``.
    end : In(1)
        Trial end: the target is the reward alone.
    q_new : Out(signed(q_width))
        The updated value.
    unclamped : Out(signed)
        The value before the clamp (``q_new`` is it clamped to the ``q_width``-bit range),
        for comparisons that need not wait for the clamp: against an in-range ``x``,
        ``q_new >= x`` is ``x == min or unclamped >= x``, and ``x >= q_new`` is
        ``x == max or x >= unclamped``.
    """

    def __init__(self, params):
        params.check_fixed()
        self.q_width = params.q_width
        self.q_frac = params.q_frac
        self.coef_frac = params.coef_frac
        self.a = params.fixed_coefficient("alpha")
        self.g = params.fixed_coefficient("gamma")
        self.half = 1 << (2 * params.coef_frac - 1) if params.rounding == "nearest" else 0
        t_lo, t_hi = self._bounds()["total"]
        super().__init__({
            "unclamped": Out(range(t_lo, t_hi + 1)),
            "q": In(signed(params.q_width)),
            "reward": In(1),
            "max_next": In(signed(params.q_width)),
            "end": In(1),
            "q_new": Out(signed(params.q_width)),
        })

    def _bounds(self):
        """``kq`` (the previous value's coefficient, see :meth:`elaborate`) and the ranges
        of the intermediate values over all inputs."""
        cf, shift = self.coef_frac, 2 * self.coef_frac
        w = self.q_width
        a, g, one = self.a, self.g, 1 << self.q_frac
        kq = (1 << shift) - (a << cf)
        c_lo, c_hi = _span(kq, w)
        c_hi += a * (one << cf) + self.half
        c_lo += self.half
        k_lo, k_hi = _span(a * g, w)
        s_lo, s_hi = min(0, k_lo) + c_lo, max(0, k_hi) + c_hi
        return {"kq": kq, "q_scaled": _span(kq, w), "const": (c_lo, c_hi),
                "sum": (s_lo, s_hi), "total": (s_lo >> shift, s_hi >> shift)}

    def elaborate(self, platform):
        m = Module()
        cf, shift = self.coef_frac, 2 * self.coef_frac
        w = self.q_width
        lo = -(1 << (w - 1))
        hi = (1 << (w - 1)) - 1

        def exact(name, expr, low, high):
            # A signal for every value in [low, high], the range of expr over all inputs.
            sig = Signal(_range_shape(low, high), name=name)
            m.d.comb += sig.eq(expr)
            return sig

        g, a, one = self.g, self.a, 1 << self.q_frac
        # The same value reordered (exact in integers): q + floor((d + h) / 2**(2cf)) is
        # floor((K*m + C) / 2**(2cf)) with K = a*g, m = max_next (0 on an end) and
        # C = q*(2**(2cf) - a*2**cf) + a*r*2**(q_frac+cf) + h, which needs only q and r,
        # registers, so it is ready while the row is read; the row maximum enters last.
        k = a * g
        bounds = self._bounds()
        kq = bounds["kq"]
        c_lo, c_hi = bounds["const"]
        s_lo, s_hi = bounds["sum"]
        # K*m + C as a carry-save sum: the terms of K*m (canonical signed digits; a
        # negative term -x as ~x, its +1 folded into C), each masked by the trial end, and
        # C, reduced three to two with one level of logic, then one carry-propagate adder.
        width = max(s_lo.bit_length(), s_hi.bit_length(), c_lo.bit_length(),
                    c_hi.bit_length()) + 2
        terms = csd_terms(k)
        negs = sum(1 for digit, _ in terms if digit < 0)
        qk = exact("q_scaled", const_mul(self.q, kq), *bounds["q_scaled"])
        const = exact("const", qk + Mux(self.reward, a * (one << cf) + self.half, self.half)
                      + Mux(self.end, 0, negs), c_lo, c_hi + negs)
        const_w = Signal(signed(width), name="const_w")
        m.d.comb += const_w.eq(const)
        ops = [const_w]
        for n, (digit, i) in enumerate(terms):
            op = Signal(signed(width), name=f"term{n}")
            shifted = self.max_next << i
            m.d.comb += op.eq(Mux(self.end, 0, shifted if digit > 0 else ~shifted))
            ops.append(op)
        ops = [op.as_unsigned() for op in ops]
        full = Signal(width)
        m.d.comb += full.eq(sum(carry_save(m, ops, width)))
        total = exact("total", full.as_signed() >> shift, *bounds["total"])
        m.d.comb += self.unclamped.eq(total)
        # Saturation: the bits from the sign bit up agree unless the value is out of range.
        if len(total) <= w:
            m.d.comb += self.q_new.eq(total)
        else:
            top = total[w - 1:]
            fits = Signal()
            m.d.comb += [fits.eq(top.all() | ~top.any()),
                         self.q_new.eq(Mux(fits, total[:w], Mux(total[-1], lo, hi)))]
        return m


def carry_save(m, ops, width):
    """Reduce ``ops`` (unsigned, ``width`` bits, the sum taken mod ``2**width``) to two
    operands of the same sum with 3:2 carry-save adders (signals ``csa<n>_sum`` and
    ``csa<n>_carry``), added to ``m``'s combinational domain; returns the two."""
    n = 0
    while len(ops) > 2:
        x, y, z = ops[:3]
        s_n = Signal(width, name=f"csa{n}_sum")
        c_n = Signal(width, name=f"csa{n}_carry")
        m.d.comb += [s_n.eq(x ^ y ^ z), c_n.eq(((x & y) | (x & z) | (y & z)) << 1)]
        ops = ops[3:] + [s_n, c_n]
        n += 1
    return ops


def _span(k, width):
    """The range of ``k * x`` over the ``width``-bit signed ``x``."""
    lo, hi = -(1 << (width - 1)), (1 << (width - 1)) - 1
    return min(k * lo, k * hi), max(k * lo, k * hi)


def csd_terms(k):
    """The canonical signed digits of ``k >= 0``: ``(digit, shift)`` pairs, digit +1 or -1,
    with ``k == sum(digit << shift)``."""
    terms = []
    i = 0
    while k:
        if k & 1:
            digit = 2 - (k & 3)        # +1 or -1, so that the next bit is 0
            terms.append((digit, i))
            k -= digit
        k >>= 1
        i += 1
    return terms


def const_mul(x, k):
    """``x * k`` for a constant ``k`` as shifts and adds of ``x`` (canonical signed digits),
    so that synthesis builds adders rather than a multiplier block."""
    if k == 0:
        return 0
    if k < 0:
        return -const_mul(x, -k)
    acc = 0
    for digit, i in csd_terms(k):
        acc = acc + (x << i) if digit > 0 else acc - (x << i)
    return acc
