"""The step from a row's figures taken a clock ahead: the TD update of the previous
decision's entry and the epsilon-greedy decision on the row as that update leaves it."""

from amaranth.hdl import Array, Cat, Module, Mux, Signal, signed
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from .argmax import first_from
from .qtable import row_layout
from .row_stats import figures_layout
from .update import UpdateDatapath

__all__ = ["Decision"]


class Decision(wiring.Component):
    """What :class:`hdl.step.StepDatapath` computes, from :class:`hdl.row_stats.RowStats`
    figures of the observed row instead of the row alone.

    The figures come in four sets, one per action the previous decision might have taken;
    ``prev_action`` picks the observed row's (its ``m3`` and ``below_mask`` leave out
    entry ``prev_action``), and ``bootstraps`` the TD step's maximum for each: the row's
    maximum, or 0 where the observation ends a trial (so the step needs no trial-end input).
    Reference, with ``f = sets[prev_action]``: ``q_new`` is
    ``FixedArith.update(prev_q, reward, f.row_max, end)``; the written-back row is ``f.row``
    with entry ``prev_action`` replaced by ``q_new`` when ``hit``; ``action`` is
    ``select_action`` on it and ``chosen_q`` its entry of the action
    (``tests/test_hdl_decision.py``).

    With the figures in registers, the path is the TD step (one per set, from the
    registers), one compare with ``m3`` per set and the pick; the tie choices come from the
    masks and the draw alone. ``v_ge`` and ``ge_v`` compare ``q_new`` with ``target_row``,
    the row it is written to, for :class:`hdl.row_stats.RowStats` of the rows that read it
    on this clock; they too are made per set and picked.

    Attributes
    ----------
    sets : In(ArrayLayout(figures_layout, 4))
    bootstraps : In(ArrayLayout(signed(q_width), 4))
        ``0 if end else sets[x].row_max``, for each set ``x``.
    target_row : In(row_layout)
        The row ``q_new`` is written to, as read on this clock.
    draw : In(random_bits)
    hit : In(1)
        The TD write goes to this row.
    prev_action, prev_q, reward : In
    q_new, action, chosen_q : Out
    v_ge, ge_v : Out(4)
        Bit ``k``: ``q_new >= target_row[k]``, ``target_row[k] >= q_new``.
    """

    def __init__(self, params):
        self.params = params
        w = params.q_width
        super().__init__({
            "sets": In(data.ArrayLayout(figures_layout(params), 4)),
            "bootstraps": In(data.ArrayLayout(signed(w), 4)),
            "target_row": In(row_layout(params)),
            "draw": In(params.random_bits),
            "hit": In(1),
            "prev_action": In(2),
            "prev_q": In(signed(w)),
            "reward": In(1),
            "q_new": Out(signed(w)),
            "action": Out(2),
            "chosen_q": Out(signed(w)),
            "v_ge": Out(4),
            "ge_v": Out(4),
        })

    def elaborate(self, platform):
        p = self.params
        m = Module()
        pa, draw = self.prev_action, self.draw
        lo, hi = -(1 << (p.q_width - 1)), (1 << (p.q_width - 1)) - 1
        tds = []
        raw = []
        for x in range(4):
            m.submodules[f"update{x}"] = upd = UpdateDatapath(p)
            m.d.comb += [upd.q.eq(self.prev_q), upd.reward.eq(self.reward),
                         upd.max_next.eq(self.bootstraps[x]), upd.end.eq(0)]
            tds.append(upd.q_new)
            raw.append(upd.unclamped)
        m.d.comb += self.q_new.eq(Array(tds)[pa])

        # comparisons with q_new, made on the value before its clamp
        def td_ge(x, y):            # TD result x >= y
            return (y == lo) | (raw[x] >= y)

        def ge_td(y, x):            # y >= TD result x
            return (y == hi) | (y >= raw[x])

        target = [self.target_row[k] for k in range(4)]
        m.d.comb += [
            self.v_ge.eq(Array(Cat(*(td_ge(x, y) for y in target)) for x in range(4))[pa]),
            self.ge_v.eq(Array(Cat(*(ge_td(y, x) for y in target)) for x in range(4))[pa]),
        ]
        f = self.sets[pa]
        row = [Signal(signed(p.q_width), name=f"row{i}") for i in range(4)]
        row_max = Signal(signed(p.q_width))
        m3 = Signal(signed(p.q_width))
        max_mask = Signal(4)
        below_mask = Signal(4)
        m.d.comb += [row[i].eq(f.row[i]) for i in range(4)]
        m.d.comb += [row_max.eq(f.row_max), m3.eq(f.m3), max_mask.eq(f.max_mask),
                     below_mask.eq(f.below_mask)]
        q_new = self.q_new
        # each set's TD result against its m3, then the pick
        above = Signal()
        equal = Signal()
        m3s = [self.sets[x].m3 for x in range(4)]
        m.d.comb += [
            above.eq(Array(~ge_td(m3s[x], x) for x in range(4))[pa]),
            equal.eq(Array(td_ge(x, m3s[x]) & ge_td(m3s[x], x) for x in range(4))[pa]),
        ]
        offset = draw[2:4]
        pick_max = first_from(m, max_mask, offset, "pick_max")
        pick_below = first_from(m, below_mask, offset, "pick_below")
        pick_equal = first_from(m, below_mask | (1 << pa), offset, "pick_equal")
        explore = Signal()
        m.d.comb += explore.eq(draw[4:] < p.epsilon_count)
        rand = draw[:2]
        with m.If(explore):
            m.d.comb += [self.action.eq(rand),
                         self.chosen_q.eq(Mux(self.hit & (rand == pa), q_new,
                                              Array(row)[rand]))]
        with m.Elif(~self.hit):
            m.d.comb += [self.action.eq(pick_max), self.chosen_q.eq(row_max)]
        with m.Elif(above):
            m.d.comb += [self.action.eq(pa), self.chosen_q.eq(q_new)]
        with m.Elif(equal):
            m.d.comb += [self.action.eq(pick_equal), self.chosen_q.eq(m3)]
        with m.Else():
            m.d.comb += [self.action.eq(pick_below), self.chosen_q.eq(m3)]
        return m
