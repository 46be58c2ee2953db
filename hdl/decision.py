"""The step from a row's figures taken a clock ahead: the TD update of the previous
decision's entry and the epsilon-greedy decision on the row as that update leaves it."""

from amaranth.hdl import Module, Mux, Signal, signed
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from .argmax import first_from
from .qtable import row_layout
from .update import UpdateDatapath

__all__ = ["Decision"]


class Decision(wiring.Component):
    """What :class:`hdl.step.StepDatapath` computes, from :class:`hdl.row_stats.RowStats`
    of the observed row (taken with ``excl = prev_action``) instead of the row alone.

    Reference: ``q_new`` is ``FixedArith.update(prev_q, reward, row_max, end)``; the
    written-back row is ``row`` with entry ``prev_action`` replaced by ``q_new`` when
    ``hit``; ``action`` is ``select_action`` on it and ``chosen_q`` its entry of the action
    (``tests/test_hdl_decision.py``).

    With the figures in registers, the path is the TD step, one compare of ``q_new`` with
    ``m3`` and a mux; the tie choices come from the masks and the draw alone.

    Attributes
    ----------
    row, row_max, max_mask, m3, below_mask : In
        :class:`hdl.row_stats.RowStats`'s outputs for the observed row.
    draw : In(random_bits)
    hit : In(1)
        The TD write goes to this row.
    prev_action, prev_q, reward, end : In
    q_new, action, chosen_q : Out
    """

    def __init__(self, params):
        self.params = params
        w = params.q_width
        super().__init__({
            "row": In(row_layout(params)),
            "row_max": In(signed(w)),
            "max_mask": In(4),
            "m3": In(signed(w)),
            "below_mask": In(4),
            "draw": In(params.random_bits),
            "hit": In(1),
            "prev_action": In(2),
            "prev_q": In(signed(w)),
            "reward": In(1),
            "end": In(1),
            "q_new": Out(signed(w)),
            "action": Out(2),
            "chosen_q": Out(signed(w)),
        })

    def elaborate(self, platform):
        p = self.params
        m = Module()
        m.submodules.update = upd = UpdateDatapath(p)
        m.d.comb += [upd.q.eq(self.prev_q), upd.reward.eq(self.reward),
                     upd.max_next.eq(self.row_max), upd.end.eq(self.end),
                     self.q_new.eq(upd.q_new)]
        q_new, m3, pa, draw = upd.q_new, self.m3, self.prev_action, self.draw
        offset = draw[2:4]
        pick_max = first_from(m, self.max_mask, offset, "pick_max")
        pick_below = first_from(m, self.below_mask, offset, "pick_below")
        pick_equal = first_from(m, self.below_mask | (1 << pa), offset, "pick_equal")
        explore = Signal()
        m.d.comb += explore.eq(draw[4:] < p.epsilon_count)
        rand = draw[:2]
        with m.If(explore):
            m.d.comb += [self.action.eq(rand),
                         self.chosen_q.eq(Mux(self.hit & (rand == pa), q_new,
                                              self.row[rand]))]
        with m.Elif(~self.hit):
            m.d.comb += [self.action.eq(pick_max), self.chosen_q.eq(self.row_max)]
        with m.Elif(q_new > m3):
            m.d.comb += [self.action.eq(pa), self.chosen_q.eq(q_new)]
        with m.Elif(q_new == m3):
            m.d.comb += [self.action.eq(pick_equal), self.chosen_q.eq(m3)]
        with m.Else():
            m.d.comb += [self.action.eq(pick_below), self.chosen_q.eq(m3)]
        return m
