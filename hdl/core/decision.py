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
    """What :class:`hdl.core.step.StepDatapath` computes, from :class:`hdl.core.row_stats.RowStats`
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

    With the figures in registers, the path is the pick of the set's maximum, one TD step,
    one compare with ``m3``, and the choice among candidates made from the registers alone
    (the tie choices come from the masks and the draw). ``v_ge`` and ``ge_v`` compare
    ``q_new`` with ``target_row``, the row it is written to, for
    :class:`hdl.core.row_stats.RowStats` of the rows that read it on this clock. (A TD step and
    its compares per set, picked after, was tried: four times the adders and compares in
    the loop, and the longer wires cost more than the pick saved.)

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
        # one TD step, from the observed row's maximum (the set prev_action picks)
        m.submodules.update = upd = UpdateDatapath(p)
        m.d.comb += [upd.q.eq(self.prev_q), upd.reward.eq(self.reward),
                     upd.max_next.eq(self.bootstraps[pa]), upd.end.eq(0)]
        m.d.comb += self.q_new.eq(upd.q_new)
        raw = upd.unclamped

        # comparisons with q_new, made on the value before its clamp
        def td_ge(y):               # TD result >= y
            return (y == lo) | (raw >= y)

        def ge_td(y):               # y >= TD result
            return (y == hi) | (y >= raw)

        target = [self.target_row[k] for k in range(4)]
        m.d.comb += [
            self.v_ge.eq(Cat(*(td_ge(y) for y in target))),
            self.ge_v.eq(Cat(*(ge_td(y) for y in target))),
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
        # the TD result against m3
        above = Signal()
        equal = Signal()
        m.d.comb += [above.eq(~ge_td(m3)), equal.eq(td_ge(m3) & ge_td(m3))]
        offset = draw[2:4]
        pick_max = first_from(m, max_mask, offset, "pick_max")
        pick_below = first_from(m, below_mask, offset, "pick_below")
        pick_equal = first_from(m, below_mask | (1 << pa), offset, "pick_equal")
        explore = Signal()
        m.d.comb += explore.eq(draw[4:] < p.epsilon_count)
        rand = draw[:2]
        # The choice as the model makes it: exploring, ``rand``; else, with no TD write on
        # this row, its greedy action; else by the TD value against m3: above, the written
        # entry; equal, a tie; below, the others'. Only ``above`` and ``equal`` are late (the
        # TD value's compares), so they pick last, among candidates made from registers.
        early = Signal()            # the choice does not wait for the TD value
        early_action = Signal(2)
        m.d.comb += [early.eq(explore | ~self.hit),
                     early_action.eq(Mux(explore, rand, pick_max))]
        cands = [Signal(2, name=f"action_if_{what}") for what in ("above", "equal", "below")]
        m.d.comb += [c.eq(Mux(early, early_action, x))
                     for c, x in zip(cands, (pa, pick_equal, pick_below))]
        m.d.comb += self.action.eq(Mux(above, cands[0], Mux(equal, cands[1], cands[2])))
        # chosen_q: the TD value where the choice is the written entry, else from registers
        takes_new = Signal()
        other_q = Signal(signed(p.q_width))
        m.d.comb += [
            takes_new.eq(Mux(explore, self.hit & (rand == pa), self.hit & above)),
            other_q.eq(Mux(explore, Array(row)[rand], Mux(~self.hit, row_max, m3))),
            self.chosen_q.eq(Mux(takes_new, q_new, other_q)),
        ]
        return m
