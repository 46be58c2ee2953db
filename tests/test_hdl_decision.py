"""hdl.core.decision.Decision, fed by hdl.core.row_stats.RowStats, against the model: the TD update
(FixedArith.update) and the decision (select_action) on the row as that update leaves it."""

import random

import pytest
from amaranth.hdl import Module, Mux, Signal
from amaranth.sim import Simulator

from hdl.core.decision import Decision
from hdl.core.row_stats import RowStats
from model.arith import FixedArith
from step_reference import PARAMS, Inputs, covering, step_reference

# what the random cases must reach, each more than 20 times
CORNERS = ("explore", "greedy", "hit", "miss", "hit_tie", "hit_above", "clamped",
           "trial_end")


@pytest.mark.parametrize("name", PARAMS)
def test_matches_model(name, tier):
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

    def case():
        row = [value() for _ in range(4)]
        draw = rng.randrange(1 << p.random_bits)
        hit = rng.random() < 0.5
        prev_action = rng.randrange(4)
        end = rng.random() < 0.2
        reward = int(rng.random() < 0.3)     # with or without a trial end
        prev_q = row[prev_action] if hit else value()
        q_new, back, action = step_reference(arith, p, row, draw, hit, prev_action,
                                             prev_q, reward, end)
        rows = [row if x == prev_action else [value() for _ in row] for x in range(4)]
        target = [value() for _ in range(4)]
        corners = {
            "explore": (draw >> 4) < p.epsilon_count,
            "greedy": (draw >> 4) >= p.epsilon_count,
            "hit": hit,
            "miss": not hit,
            "hit_tie": hit and back.count(max(back)) > 1,
            "hit_above": hit and q_new > max(back[i] for i in range(4) if i != prev_action),
            "clamped": q_new in (lo, hi),
            "trial_end": end}
        return (rows, target, draw, hit, prev_action, prev_q, reward, end, q_new, back,
                action, [c for c in CORNERS if corners[c]])

    # the long tier simulates 3000 random cases; the quick tier those of them that reach
    # each corner 21 times (about 120)
    cases = (case() for _ in range(3000))
    cases = list(cases) if tier.long else covering(cases, lambda c: c[-1], 21, CORNERS)

    async def bench(ctx):
        inputs = Inputs(ctx, row0=stats[0].row, row1=stats[1].row, row2=stats[2].row,
                        row3=stats[3].row, target=dec.target_row, draw=dec.draw,
                        hit=dec.hit, prev_action=dec.prev_action, prev_q=dec.prev_q,
                        reward=dec.reward, end=trial_end)
        cases_seen = dict.fromkeys(CORNERS, 0)
        for (rows, target, draw, hit, prev_action, prev_q, reward, end, q_new, back, action,
             corners) in cases:
            inputs.set(row0=rows[0], row1=rows[1], row2=rows[2], row3=rows[3], target=target,
                       draw=draw, hit=hit, prev_action=prev_action, prev_q=prev_q,
                       reward=reward, end=end)
            row = rows[prev_action]
            assert ctx.get(dec.q_new) == q_new
            assert ctx.get(dec.action) == action, (row, draw, hit, prev_action, q_new)
            assert ctx.get(dec.chosen_q) == back[action]
            assert ctx.get(dec.v_ge) == sum((q_new >= x) << k for k, x in enumerate(target))
            assert ctx.get(dec.ge_v) == sum((x >= q_new) << k for k, x in enumerate(target))
            for c in corners:
                cases_seen[c] += 1
        assert all(n > 20 for n in cases_seen.values()), sorted(cases_seen.items())

    sim = Simulator(m)
    sim.add_testbench(bench)
    sim.run()
