"""hdl.core.step.StepDatapath against the model: the TD update (FixedArith.update) and the
decision (select_action) on the row as that update leaves it."""

import random

import pytest
from amaranth.sim import Simulator

from hdl.core.step import StepDatapath
from model.arith import FixedArith
from step_reference import PARAMS, Inputs, covering, step_reference

# what the random cases must reach, each more than 50 times
CORNERS = ("explore", "greedy", "hit", "miss", "hit_tie", "trial_end", "reward")


@pytest.mark.parametrize("name", PARAMS)
def test_matches_model(name, tier):
    p = PARAMS[name]
    arith = FixedArith(p)
    dut = StepDatapath(p)
    rng = random.Random(name)
    one = arith.one

    def value():
        # few distinct values, so that ties and q_new landing on a tie are common
        return rng.choice((0, 0, one // 8, one // 4, one // 2, one, -1, rng.randrange(one)))

    def case():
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
        corners = {"explore": (draw >> 4) < p.epsilon_count,
                   "greedy": (draw >> 4) >= p.epsilon_count,
                   "hit": hit, "miss": not hit,
                   "hit_tie": hit and back.count(max(back)) > 1,
                   "trial_end": end, "reward": reward}
        return (row, draw, hit, prev_action, prev_q, reward, end, q_new, back, action,
                [c for c in CORNERS if corners[c]])

    # the long tier simulates 3000 random cases; the quick tier those of them that reach
    # each corner 51 times (about 230)
    cases = (case() for _ in range(3000))
    cases = list(cases) if tier.long else covering(cases, lambda c: c[-1], 51, CORNERS)

    async def bench(ctx):
        inputs = Inputs(ctx, row=dut.row, draw=dut.draw, hit=dut.hit,
                        prev_action=dut.prev_action, prev_q=dut.prev_q, reward=dut.reward,
                        end=dut.end)
        seen = dict.fromkeys(CORNERS, 0)
        for (row, draw, hit, prev_action, prev_q, reward, end, q_new, back, action,
             corners) in cases:
            inputs.set(row=row, draw=draw, hit=hit, prev_action=prev_action, prev_q=prev_q,
                       reward=reward, end=end)
            assert ctx.get(dut.q_new) == q_new
            assert ctx.get(dut.action) == action, (row, draw, hit, prev_action, q_new)
            assert ctx.get(dut.chosen_q) == back[action]
            for c in corners:
                seen[c] += 1
        assert all(n > 50 for n in seen.values()), seen

    sim = Simulator(dut)
    sim.add_testbench(bench)
    sim.run()
