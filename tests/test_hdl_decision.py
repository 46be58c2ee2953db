"""hdl.decision.Decision, fed by hdl.row_stats.RowStats, against the model: the TD update
(FixedArith.update) and the decision (select_action) on the row as that update leaves it."""

import random

import pytest
from amaranth.hdl import Module, Mux, Signal
from amaranth.sim import Simulator

from hdl.decision import Decision
from hdl.row_stats import RowStats
from model.arith import FixedArith
from step_reference import PARAMS, step_reference


@pytest.mark.parametrize("name", PARAMS)
def test_matches_model(name):
    p = PARAMS[name]
    arith = FixedArith(p)
    m = Module()
    m.submodules.decision = dec = Decision(p)
    # one RowStats per set: the observed row's figures in set prev_action, another row's
    # in the others
    # and each set's TD maximum, 0 on a trial end
    stats = []
    trial_end = Signal()
    for x in range(4):
        m.submodules[f"stats{x}"] = st = RowStats(p)
        m.d.comb += [dec.sets[x].eq(st.figures), st.excl.eq(x), st.patch.eq(0),
                     dec.bootstraps[x].eq(Mux(trial_end, 0, st.figures.row_max))]
        stats.append(st)
    rng = random.Random(name)
    one = arith.one

    lo, hi = -(1 << (p.q_width - 1)), (1 << (p.q_width - 1)) - 1

    def value():
        # few distinct values, so that ties are common; the range's ends, so that the TD
        # step clamps and its comparisons meet the ends
        return rng.choice((0, 0, one // 8, one // 4, one // 2, one, -1, rng.randrange(one),
                           lo, hi))

    async def bench(ctx):
        cases = {"explore": 0, "hit": 0, "hit_tie": 0, "hit_above": 0, "clamped": 0}
        for _ in range(3000):
            row = [value() for _ in range(4)]
            draw = rng.randrange(1 << p.random_bits)
            hit = rng.random() < 0.5
            prev_action = rng.randrange(4)
            end = rng.random() < 0.2
            reward = int(rng.random() < 0.3)     # with or without a trial end
            prev_q = row[prev_action] if hit else value()
            q_new, back, action = step_reference(arith, p, row, draw, hit, prev_action,
                                                 prev_q, reward, end)
            for x in range(4):
                ctx.set(stats[x].row, row if x == prev_action else [value() for _ in row])
            target = [value() for _ in range(4)]
            for sig, v in ((dec.target_row, target), (dec.draw, draw), (dec.hit, hit),
                           (dec.prev_action, prev_action), (dec.prev_q, prev_q),
                           (dec.reward, reward), (trial_end, end)):
                ctx.set(sig, v)
            assert ctx.get(dec.q_new) == q_new
            assert ctx.get(dec.action) == action, (row, draw, hit, prev_action, q_new)
            assert ctx.get(dec.chosen_q) == back[action]
            assert ctx.get(dec.v_ge) == sum((q_new >= x) << k for k, x in enumerate(target))
            assert ctx.get(dec.ge_v) == sum((x >= q_new) << k for k, x in enumerate(target))
            cases["explore"] += (draw >> 4) < p.epsilon_count
            cases["hit"] += hit
            cases["hit_tie"] += hit and back.count(max(back)) > 1
            cases["hit_above"] += hit and q_new > max(back[i] for i in range(4)
                                                      if i != prev_action)
            cases["clamped"] += q_new in (lo, hi)
        assert all(n > 20 for n in cases.values()), sorted(cases.items())

    sim = Simulator(m)
    sim.add_testbench(bench)
    sim.run()
