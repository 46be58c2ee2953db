"""The fixed-point TD update datapath."""

from amaranth.hdl import Module, Mux, Signal, signed
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

__all__ = ["UpdateDatapath"]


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
    """

    def __init__(self, params):
        params.check_fixed()
        self.q_width = params.q_width
        self.q_frac = params.q_frac
        self.coef_frac = params.coef_frac
        self.a = params.fixed_coefficient("alpha")
        self.g = params.fixed_coefficient("gamma")
        self.half = 1 << (2 * params.coef_frac - 1) if params.rounding == "nearest" else 0
        super().__init__({
            "q": In(signed(params.q_width)),
            "reward": In(1),
            "max_next": In(signed(params.q_width)),
            "end": In(1),
            "q_new": Out(signed(params.q_width)),
        })

    def elaborate(self, platform):
        m = Module()
        cf, shift = self.coef_frac, 2 * self.coef_frac
        lo = -(1 << (self.q_width - 1))
        hi = (1 << (self.q_width - 1)) - 1

        def exact(name, expr, low, high):
            # A signal for every value in [low, high], the range of expr over all inputs.
            sig = Signal(range(low, high + 1), name=name)
            m.d.comb += sig.eq(expr)
            return sig

        g, a, one = self.g, self.a, 1 << self.q_frac
        bootstrap = exact("bootstrap", Mux(self.end, 0, self.max_next * g),
                          min(0, g * lo), max(0, g * hi))
        target = exact("target", (self.reward << (self.q_frac + cf)) + bootstrap,
                       min(0, g * lo), (one << cf) + max(0, g * hi))
        diff_lo = min(0, g * lo) - (hi << cf)
        diff_hi = (one << cf) + max(0, g * hi) - (lo << cf)
        delta = exact("delta", (target - (self.q << cf)) * a, a * diff_lo, a * diff_hi)
        step_lo = (a * diff_lo + self.half) >> shift
        step_hi = (a * diff_hi + self.half) >> shift
        step = exact("step", (delta + self.half) >> shift, step_lo, step_hi)
        total = exact("total", self.q + step, lo + step_lo, hi + step_hi)
        m.d.comb += self.q_new.eq(Mux(total < lo, lo, Mux(total > hi, hi, total)))
        return m
