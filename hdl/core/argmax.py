"""Action selection from one Q row: epsilon-greedy choice, learned policy and row maximum."""

from amaranth.hdl import Cat, Module, Mux, Signal, signed
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

__all__ = ["Argmax", "pairwise_ge", "max_select", "first_from"]

N_ACTIONS = 4


def pairwise_ge(m, q, name="ge"):
    """All pairwise comparisons of the values ``q``, side by side (one comparator per pair).

    Returns ``ge`` with ``ge[i][j]`` a signal for ``q[i] >= q[j]`` (``i != j``): the pairs
    ``i < j`` have a comparator each, the reverse ones are ``~ge[i][j] | (q[i] == q[j])``.
    """
    n = len(q)
    ge = [[None] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1, n):
            fwd = Signal(name=f"{name}{i}{j}")
            rev = Signal(name=f"{name}{j}{i}")
            m.d.comb += [fwd.eq(q[i] >= q[j]), rev.eq(~fwd | (q[i] == q[j]))]
            ge[i][j], ge[j][i] = fwd, rev
    return ge


def max_select(m, q, ge, subset, name):
    """The maximum of ``q[i]`` over ``subset`` from :func:`pairwise_ge`'s comparisons.

    Returns ``(value, winner)``: ``winner`` is one-hot over ``range(len(q))``, the first
    entry of ``subset`` holding the maximum (ties to the lowest index), and ``value`` its
    value, an AND-OR select (no compare tree).
    """
    bits = []
    for i in range(len(q)):
        if i not in subset:
            bits.append(0)
            continue
        # i wins: strictly above every lower entry, at least every higher one
        terms = [~ge[k][i] for k in subset if k < i] + [ge[i][k] for k in subset if k > i]
        w = Signal(name=f"{name}_win{i}")
        m.d.comb += w.eq(Cat(*terms).all() if terms else 1)
        bits.append(w)
    winner = Signal(len(q), name=f"{name}_winner")
    m.d.comb += winner.eq(Cat(*bits))
    value = Signal.like(q[0], name=f"{name}_max")
    acc = 0
    for i in subset:
        acc = acc | Mux(winner[i], q[i].as_unsigned(), 0)
    m.d.comb += value.eq(acc)
    return value, winner


def first_from(m, mask, offset, name):
    """The first index ``offset, offset+1, ...`` (mod 4) whose bit of ``mask`` is set (3
    past the offset if none is)."""
    rotated = Signal(N_ACTIONS, name=f"{name}_rotated")
    m.d.comb += rotated.eq(Cat(mask, mask).bit_select(offset, N_ACTIONS))
    step = Signal(2, name=f"{name}_step")
    with m.If(rotated[0]):
        m.d.comb += step.eq(0)
    with m.Elif(rotated[1]):
        m.d.comb += step.eq(1)
    with m.Elif(rotated[2]):
        m.d.comb += step.eq(2)
    with m.Else():
        m.d.comb += step.eq(3)
    index = Signal(2, name=f"{name}_index")
    m.d.comb += index.eq(offset + step)
    return index


class Argmax(wiring.Component):
    """Combinational argmax of a row of 4 signed Q values.

    Reference: :func:`model.learner.select_action` (``action``) and
    :func:`model.learner.greedy_lowest` (``greedy``).

    Parameters
    ----------
    params : model.params.Params
        Gives ``q_width``, ``random_bits`` and ``epsilon_count``.

    Attributes
    ----------
    row : In(ArrayLayout(signed(q_width), 4))
        ``Q(s, 0..3)``.
    draw : In(random_bits)
        The LFSR word of this decision: bits ``[1:0]`` random action, ``[3:2]`` tie offset
        ``o``, ``[k-1:4]`` exploration draw ``u``.
    action : Out(2)
        ``draw[1:0]`` if ``u < epsilon_count`` (exploration), otherwise the first action of
        ``o, o+1, o+2, o+3`` (mod 4) whose value equals the row's maximum.
    explore : Out(1)
        ``u < epsilon_count``.
    greedy : Out(2)
        The first action whose value equals the maximum (ties to the lowest action).
    max : Out(signed(q_width))
        The row's maximum.
    """

    def __init__(self, params):
        self.epsilon_count = params.epsilon_count
        super().__init__({
            "row": In(data.ArrayLayout(signed(params.q_width), N_ACTIONS)),
            "draw": In(params.random_bits),
            "action": Out(2),
            "explore": Out(1),
            "greedy": Out(2),
            "max": Out(signed(params.q_width)),
        })

    def elaborate(self, platform):
        m = Module()
        q = [self.row[i] for i in range(N_ACTIONS)]

        # Six comparators side by side, then a one-hot select (no compare tree).
        ge = pairwise_ge(m, q)
        row_max, winner = max_select(m, q, ge, range(N_ACTIONS), "row")
        m.d.comb += [self.max.eq(row_max),
                     self.greedy.eq(Mux(winner[0], 0, Mux(winner[1], 1,
                                                          Mux(winner[2], 2, 3))))]

        # is_max from the comparisons: action i holds the maximum iff q[i] >= every q[k].
        is_max = Signal(N_ACTIONS)
        m.d.comb += is_max.eq(Cat(*(Cat(*(ge[i][k] for k in range(N_ACTIONS) if k != i)).all()
                                    for i in range(N_ACTIONS))))
        tie_action = first_from(m, is_max, self.draw[2:4], "tie")

        m.d.comb += [
            self.explore.eq(self.draw[4:] < self.epsilon_count),
            self.action.eq(Mux(self.explore, self.draw[:2], tie_action)),
        ]
        return m
