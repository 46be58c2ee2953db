"""The two arithmetic modes behind the same learner code.

:class:`FloatArith` is plain floating point. :class:`FixedArith` is what the core computes,
bit for bit (``docs/hardware-contract.md``): signed Q values of ``q_width`` bits with
``q_frac`` fraction bits, alpha and gamma as multiples of ``2**-coef_frac``, one rounding
(half up, or floor) of the exact TD step, saturation to the word's range.
"""

from .params import ParamError

__all__ = ["FloatArith", "FixedArith", "make_arith", "MODES"]

MODES = ("float", "fixed")


class FloatArith:
    """Q values as Python floats."""

    name = "float"

    def __init__(self, params):
        self.alpha = params.alpha
        self.gamma = params.gamma
        self.zero = 0.0
        self.load = float(params.q_load)

    def update(self, q, reward, max_next, end):
        """``q + alpha * (target - q)``; the target is ``reward`` alone on a trial end."""
        target = reward if end else reward + self.gamma * max_next
        return q + self.alpha * (target - q)

    def to_float(self, q):
        return q


class FixedArith:
    """Q values as integers in units of ``2**-q_frac``."""

    name = "fixed"

    def __init__(self, params):
        params.check_fixed()
        self.q_frac = params.q_frac
        self.coef_frac = params.coef_frac
        self.a = params.fixed_coefficient("alpha")
        self.g = params.fixed_coefficient("gamma")
        self.one = 1 << params.q_frac
        self.lo = -(1 << (params.q_width - 1))
        self.hi = (1 << (params.q_width - 1)) - 1
        self.zero = 0
        self.load = params.fixed_q_load()
        self._shift = 2 * params.coef_frac
        self._half = 1 << (self._shift - 1) if params.rounding == "nearest" else 0

    def update(self, q, reward, max_next, end):
        """The TD step, exactly as the core's update datapath computes it:

        ``t = r*2**(q_frac+cf) + (0 if end else g*max_next)``,
        ``d = a*(t - q*2**cf)``, ``q' = sat(q + floor((d + h) / 2**(2cf)))`` with
        ``h = 2**(2cf-1)`` for ``rounding="nearest"`` and 0 for ``"floor"``.
        """
        q = self.unsaturated(q, reward, max_next, end)
        return self.lo if q < self.lo else self.hi if q > self.hi else q

    def unsaturated(self, q, reward, max_next, end):
        """The TD step of :meth:`update` before saturation (an integer of any size)."""
        cf = self.coef_frac
        t = (reward * self.one) << cf
        if not end:
            t += self.g * max_next
        d = self.a * (t - (q << cf))
        return q + ((d + self._half) >> self._shift)

    def to_float(self, q):
        return q / self.one


def make_arith(mode, params):
    if mode == "float":
        return FloatArith(params)
    if mode == "fixed":
        return FixedArith(params)
    raise ParamError(f"arithmetic mode {mode!r}: must be one of {', '.join(MODES)}")
