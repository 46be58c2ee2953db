"""The step datapath: the TD update of the previous decision's entry and the epsilon-greedy
decision on the observed row as that update leaves it, side by side in one clock."""

from amaranth.hdl import Array, Cat, Module, Mux, Signal, signed
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from .argmax import first_from, max_select, pairwise_ge
from .qtable import row_layout
from .update import UpdateDatapath

__all__ = ["StepDatapath"]


class StepDatapath(wiring.Component):
    """One learning step's arithmetic, combinational.

    Reference: in :meth:`model.learner.Learner.step`, ``q_new`` is
    ``FixedArith.update(prev_q, reward, max(row), end)``; the *written-back row* is ``row``
    with entry ``prev_action`` replaced by ``q_new`` when ``hit`` (the previous state is the
    observed one); ``action`` is ``select_action`` on the written-back row and ``chosen_q``
    that row's entry of the action.

    The decision does not wait for ``q_new``: for every ``prev_action`` the maximum of the
    other three entries (m3) and the tie choices for ``q_new`` below or equal to m3 come
    from the row as read, and the TD step runs once per entry as the row maximum (its
    maximum enters last), so ``q_new`` only drives a compare with m3 and a few muxes.

    Attributes
    ----------
    row : In(row_layout)
        The observed state's row as read.
    draw : In(random_bits)
        The decision's random draw.
    hit : In(1)
        The TD write goes to this row.
    prev_action : In(2)
        The entry it goes to, when ``hit``.
    prev_q, reward, end : In
        The previous entry's value, and the observation's reward and trial end.
    q_new : Out(signed(q_width))
        The TD update of the previous entry.
    action : Out(2)
    chosen_q : Out(signed(q_width))
    """

    def __init__(self, params):
        self.params = params
        w = params.q_width
        super().__init__({
            "row": In(row_layout(params)),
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
        entries = range(p.n_actions)
        q = [self.row[i] for i in entries]
        hit, prev_action, draw = self.hit, self.prev_action, self.draw
        offset = draw[2:4]

        # The TD step once per entry as the row maximum; the one-hot winner selects.
        upds = []
        for i in entries:
            m.submodules[f"update{i}"] = u = UpdateDatapath(p)
            m.d.comb += [u.q.eq(self.prev_q), u.reward.eq(self.reward), u.max_next.eq(q[i]),
                         u.end.eq(self.end)]
            upds.append(u)
        ge = pairwise_ge(m, q, "dge")
        row_max, winner = max_select(m, q, ge, entries, "drow")
        select = 0
        for i in entries:
            select = select | Mux(winner[i], upds[i].q_new.as_unsigned(), 0)
        m.d.comb += self.q_new.eq(select)

        # The choices, from the row as read.
        is_max = Cat(*(Cat(*(ge[i][k] for k in entries if k != i)).all() for i in entries))
        pick_row = first_from(m, is_max, offset, "pick_row")
        m3s, picks_below, picks_equal = [], [], []
        for x in entries:
            others = [i for i in entries if i != x]
            m3_x, _ = max_select(m, q, ge, others, f"excl{x}")
            below = Cat(*((0 if i == x else
                           Cat(*(ge[i][k] for k in others if k != i)).all()) for i in entries))
            m3s.append(m3_x)
            picks_below.append(first_from(m, below, offset, f"pick_below{x}"))
            picks_equal.append(first_from(m, below | (1 << x), offset, f"pick_equal{x}"))
        m3 = Signal(signed(p.q_width))
        pick_below = Signal(2)
        pick_equal = Signal(2)
        m.d.comb += [m3.eq(Array(m3s)[prev_action]),
                     pick_below.eq(Array(picks_below)[prev_action]),
                     pick_equal.eq(Array(picks_equal)[prev_action])]
        # each TD candidate compared with m3, then selected like q_new
        above = Signal()
        equal = Signal()
        above_any = equal_any = 0
        for i in entries:
            above_any = above_any | (winner[i] & (upds[i].q_new > m3))
            equal_any = equal_any | (winner[i] & (upds[i].q_new == m3))
        m.d.comb += [above.eq(above_any), equal.eq(equal_any)]

        explore = Signal()
        m.d.comb += explore.eq(draw[4:] < p.epsilon_count)
        with m.If(explore):
            m.d.comb += [self.action.eq(draw[:2]),
                         self.chosen_q.eq(Mux(hit & (draw[:2] == prev_action), self.q_new,
                                              Array(q)[draw[:2]]))]
        with m.Elif(~hit):
            m.d.comb += [self.action.eq(pick_row), self.chosen_q.eq(row_max)]
        with m.Elif(above):
            m.d.comb += [self.action.eq(prev_action), self.chosen_q.eq(self.q_new)]
        with m.Elif(equal):
            m.d.comb += [self.action.eq(pick_equal), self.chosen_q.eq(m3)]
        with m.Else():
            m.d.comb += [self.action.eq(pick_below), self.chosen_q.eq(m3)]
        return m
