"""hdl.step.StepDatapath against the model: the TD update (FixedArith.update) and the
decision (select_action) on the row as that update leaves it."""

import random

import pytest
from amaranth.sim import Simulator

from hdl.step import StepDatapath
from model.arith import FixedArith
from step_reference import PARAMS, step_reference


@pytest.mark.parametrize("name", PARAMS)
def test_matches_model(name):
    p = PARAMS[name]
    arith = FixedArith(p)
    dut = StepDatapath(p)
    rng = random.Random(name)
    one = arith.one

    def value():
        # few distinct values, so that ties and q_new landing on a tie are common
        return rng.choice((0, 0, one // 8, one // 4, one // 2, one, -1, rng.randrange(one)))

    async def bench(ctx):
        cases = {"explore": 0, "hit": 0, "hit_tie": 0}
        for _ in range(3000):
            row = [value() for _ in range(4)]
            draw = rng.randrange(1 << p.random_bits)
            hit = rng.random() < 0.5
            prev_action = rng.randrange(4)
            end = rng.random() < 0.2
            reward = int(end and rng.random() < 0.5)
            # prev_q: the entry's value before the write (the row's entry when hit)
            prev_q = row[prev_action] if hit else value()
            q_new, back, action = step_reference(arith, p, row, draw, hit, prev_action,
                                                 prev_q, reward, end)
            for sig, v in ((dut.row, row), (dut.draw, draw), (dut.hit, hit),
                           (dut.prev_action, prev_action), (dut.prev_q, prev_q),
                           (dut.reward, reward), (dut.end, end)):
                ctx.set(sig, v)
            assert ctx.get(dut.q_new) == q_new
            assert ctx.get(dut.action) == action, (row, draw, hit, prev_action, q_new)
            assert ctx.get(dut.chosen_q) == back[action]
            cases["explore"] += (draw >> 4) < p.epsilon_count
            cases["hit"] += hit
            cases["hit_tie"] += hit and back.count(max(back)) > 1
        assert all(n > 50 for n in cases.values()), cases

    sim = Simulator(dut)
    sim.add_testbench(bench)
    sim.run()
