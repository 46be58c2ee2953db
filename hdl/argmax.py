"""Action selection from one Q row: epsilon-greedy choice, learned policy and row maximum."""

from amaranth.hdl import Cat, Module, Mux, Signal, signed
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

__all__ = ["Argmax"]

N_ACTIONS = 4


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

        # Compare tree; ">=" keeps the lower action on a tie.
        def pick(name, value_a, index_a, value_b, index_b):
            b_wins = Signal(name=f"{name}_b_wins")
            value = Signal.like(self.max, name=f"{name}_max")
            index = Signal(2, name=f"{name}_index")
            m.d.comb += [
                b_wins.eq(value_b > value_a),
                value.eq(Mux(b_wins, value_b, value_a)),
                index.eq(Mux(b_wins, index_b, index_a)),
            ]
            return value, index

        max01, index01 = pick("pair01", q[0], 0, q[1], 1)
        max23, index23 = pick("pair23", q[2], 2, q[3], 3)
        row_max, greedy = pick("row", max01, index01, max23, index23)
        m.d.comb += [self.max.eq(row_max), self.greedy.eq(greedy)]

        # is_max rotated right by the offset: bit j says whether action o+j holds the maximum.
        is_max = Signal(N_ACTIONS)
        m.d.comb += is_max.eq(Cat(q[i] == row_max for i in range(N_ACTIONS)))
        offset = self.draw[2:4]
        rotated = Signal(N_ACTIONS)
        m.d.comb += rotated.eq(Cat(is_max, is_max).bit_select(offset, N_ACTIONS))
        step = Signal(2)
        with m.If(rotated[0]):
            m.d.comb += step.eq(0)
        with m.Elif(rotated[1]):
            m.d.comb += step.eq(1)
        with m.Elif(rotated[2]):
            m.d.comb += step.eq(2)
        with m.Else():
            m.d.comb += step.eq(3)
        tie_action = Signal(2)
        m.d.comb += tie_action.eq(offset + step)

        m.d.comb += [
            self.explore.eq(self.draw[4:] < self.epsilon_count),
            self.action.eq(Mux(self.explore, self.draw[:2], tie_action)),
        ]
        return m
