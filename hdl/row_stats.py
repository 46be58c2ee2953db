"""The figures a decision needs of a Q row, taken a clock ahead of the decision."""

from amaranth.hdl import Cat, Module, Mux, Signal, signed
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from .argmax import pairwise_ge
from .qtable import row_layout

__all__ = ["RowStats"]


class RowStats(wiring.Component):
    """A row's maximum and the masks of its maxima, with one entry replaced by a late value.

    Reference: ``row'`` is ``row`` with entry ``patch_entry`` replaced by ``patch_value``
    when ``patch``; ``row_max = max(row')``; bit ``i`` of ``max_mask`` is
    ``row'[i] == row_max``; ``m3`` is the maximum of ``row'`` over the entries other than
    ``excl`` and bit ``i`` of ``below_mask`` is ``i != excl and row'[i] == m3``
    (``tests/test_hdl_row_stats.py``).

    The comparisons among the entries as read run side by side with the late value's
    arrival; the late value then meets four comparators, a mux and an AND-OR select.

    Attributes
    ----------
    row : In(row_layout)
    patch, patch_entry, patch_value : In
        The late replacement (a TD write landing on this row).
    excl : In(2)
        The entry left out of ``m3`` and ``below_mask``.
    row_out : Out(row_layout)
        ``row'``.
    row_max, max_mask, m3, below_mask : Out
    """

    def __init__(self, params):
        w = params.q_width
        super().__init__({
            "row": In(row_layout(params)),
            "patch": In(1),
            "patch_entry": In(2),
            "patch_value": In(signed(w)),
            "excl": In(2),
            "row_out": Out(row_layout(params)),
            "row_max": Out(signed(w)),
            "max_mask": Out(4),
            "m3": Out(signed(w)),
            "below_mask": Out(4),
        })

    def elaborate(self, platform):
        m = Module()
        n = 4
        q = [self.row[i] for i in range(n)]
        v = self.patch_value
        ge = pairwise_ge(m, q, "ge")
        sel = [Signal(name=f"sel{i}") for i in range(n)]
        m.d.comb += [sel[i].eq(self.patch & (self.patch_entry == i)) for i in range(n)]
        v_ge = [Signal(name=f"v_ge{k}") for k in range(n)]
        ge_v = [Signal(name=f"ge_v{k}") for k in range(n)]
        m.d.comb += [v_ge[k].eq(v >= q[k]) for k in range(n)]
        m.d.comb += [ge_v[k].eq(q[k] >= v) for k in range(n)]

        # row'[i] >= row'[k], for i != k
        def ge_after(i, k):
            return Mux(sel[i], v_ge[k], Mux(sel[k], ge_v[i], ge[i][k]))

        excl = self.excl
        is_max = []
        below = []
        for i in range(n):
            cmp = {k: Signal(name=f"ge_after{i}{k}") for k in range(n) if k != i}
            m.d.comb += [c.eq(ge_after(i, k)) for k, c in cmp.items()]
            is_max.append(Cat(*cmp.values()).all())
            below.append((excl != i) & Cat(*(c | (excl == k) for k, c in cmp.items())).all())
        m.d.comb += [self.max_mask.eq(Cat(*is_max)), self.below_mask.eq(Cat(*below))]

        after = [Mux(sel[i], v, q[i]) for i in range(n)]
        m.d.comb += [self.row_out[i].eq(after[i]) for i in range(n)]
        # every selected entry holds the same value, so an OR of them is that value
        row_max = 0
        m3 = 0
        for i in range(n):
            row_max = row_max | Mux(self.max_mask[i], after[i].as_unsigned(), 0)
            m3 = m3 | Mux(self.below_mask[i], after[i].as_unsigned(), 0)
        m.d.comb += [self.row_max.eq(row_max), self.m3.eq(m3)]
        return m
