"""The figures a decision needs of a Q row, taken a clock ahead of the decision."""

from amaranth.hdl import Array, Cat, Module, Mux, Signal, signed
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from .argmax import pairwise_ge
from .qtable import row_layout

__all__ = ["RowStats", "figures_layout"]


def figures_layout(params):
    """A row's figures: the row, its maximum, the mask of its maxima, and the maximum and
    the mask of the maxima over the entries but one."""
    w = params.q_width
    return data.StructLayout({"row": row_layout(params), "row_max": signed(w), "max_mask": 4,
                              "m3": signed(w), "below_mask": 4})


class RowStats(wiring.Component):
    """A row's maximum and the masks of its maxima, with one entry replaced by a late value.

    Reference: ``row'`` is ``row`` with entry ``patch_entry`` replaced by ``patch_value``
    when ``patch``; ``row_max = max(row')``; bit ``i`` of ``max_mask`` is
    ``row'[i] == row_max``; ``m3`` is the maximum of ``row'`` over the entries other than
    ``excl`` and bit ``i`` of ``below_mask`` is ``i != excl and row'[i] == m3``
    (``tests/test_hdl_row_stats.py``).

    Everything but the late value's part comes from the row as read: its pairwise
    comparisons, and for every entry left out (and every pair) the maximum of the rest and
    the mask of its maxima. The late value comes with its comparisons against the row's
    entries, made elsewhere (:class:`hdl.core.decision.Decision`, once for every row it lands
    in), and meets one level of logic: the new maximum is the value or the maximum of the
    others, whichever the comparisons say.

    Attributes
    ----------
    row : In(row_layout)
    patch, patch_entry, patch_value : In
        The late replacement (a TD write landing on this row).
    v_ge, ge_v : In(4)
        Bit ``k``: ``patch_value >= row[k]``, ``row[k] >= patch_value`` (used when
        ``patch``).
    excl : In(2)
        The entry left out of ``m3`` and ``below_mask``.
    figures : Out(figures_layout)
        ``row'`` (as ``row``), ``row_max``, ``max_mask``, ``m3`` and ``below_mask``.
    """

    def __init__(self, params):
        super().__init__({
            "row": In(row_layout(params)),
            "patch": In(1),
            "patch_entry": In(2),
            "patch_value": In(signed(params.q_width)),
            "v_ge": In(4),
            "ge_v": In(4),
            "excl": In(2),
            "figures": Out(figures_layout(params)),
        })

    def elaborate(self, platform):
        m = Module()
        n = 4
        q = [self.row[i] for i in range(n)]
        v, j, b, patch = self.patch_value, self.patch_entry, self.excl, self.patch
        out = self.figures
        ge = pairwise_ge(m, q, "ge")

        def top_mask(skip, name):
            """Bit i: q[i] is the maximum of the entries outside ``skip`` (i outside too)."""
            bits = []
            for i in range(n):
                if i in skip:
                    bits.append(0)
                    continue
                terms = [ge[i][k] for k in range(n) if k != i and k not in skip]
                bits.append(Cat(*terms).all() if terms else 1)
            mask = Signal(n, name=name)
            m.d.comb += mask.eq(Cat(*bits))
            return mask

        def value_of(mask, name):
            # every selected entry holds the same value, so an OR of them is that value
            sig = Signal(signed(len(q[0])), name=name)
            acc = 0
            for i in range(n):
                acc = acc | Mux(mask[i], q[i].as_unsigned(), 0)
            m.d.comb += sig.eq(acc)
            return sig

        # From the row as read.
        max0 = top_mask((), "max0")
        without = [top_mask((x,), f"without{x}") for x in range(n)]
        without2 = [[top_mask((x, y), f"without{x}{y}") for y in range(n)] for x in range(n)]
        m3_of = [value_of(without[x], f"m3_without{x}") for x in range(n)]
        m2_of = [[value_of(without2[x][y], f"m2_without{x}{y}") for y in range(n)]
                 for x in range(n)]
        without_j = Array(without)[j]
        without_bj = Array(Array(row) for row in without2)[b][j]
        m3_j = Signal.like(m3_of[0], name="m3_j")
        m3_b = Signal.like(m3_of[0], name="m3_b")
        m2_bj = Signal.like(m3_of[0], name="m2_bj")
        m.d.comb += [m3_j.eq(Array(m3_of)[j]), m3_b.eq(Array(m3_of)[b]),
                     m2_bj.eq(Array(Array(row) for row in m2_of)[b][j])]
        row_max0 = value_of(max0, "row_max0")
        other = Signal()            # the patch lands on an entry that m3 counts
        m.d.comb += other.eq(patch & (j != b))

        v_ge, ge_v = self.v_ge, self.ge_v
        # v at least every entry outside j (outside j and b)
        v_top = Signal()
        v_top2 = Signal()
        m.d.comb += [
            v_top.eq(Array(Cat(*(v_ge[k] for k in range(n) if k != x)).all()
                           for x in range(n))[j]),
            v_top2.eq(Array(Array(Cat(*(v_ge[k] for k in range(n) if k not in (x, y))).all()
                                  for y in range(n)) for x in range(n))[b][j]),
        ]

        for i in range(n):
            m.d.comb += [
                out.row[i].eq(Mux(patch & (j == i), v, q[i])),
                out.max_mask[i].eq(Mux(patch, Mux(j == i, v_top, without_j[i] & ge_v[i]),
                                       max0[i])),
                out.below_mask[i].eq((b != i) & Mux(other,
                                                    Mux(j == i, v_top2,
                                                        without_bj[i] & ge_v[i]),
                                                    Array(without)[b][i])),
            ]
        m.d.comb += [
            out.row_max.eq(Mux(patch, Mux(v_top, v, m3_j), row_max0)),
            out.m3.eq(Mux(other, Mux(v_top2, v, m2_bj), m3_b)),
        ]
        return m
