"""The hardware maze world: its Python reference against the model's world, the component
against its reference under Amaranth's simulator."""

import copy
import random
from collections import Counter

import pytest
from amaranth.sim import Simulator

from hdl.world.maze_world import MazeWorld
from hdl.world.reference import (DRAW_BITS, LfsrMazeDraw, WorldReference, scale_draw,
                                 world_seed_state)
from model.lfsr import seed_state
from model.maze import default_mazes
from model.params import Params, ParamError
from model.world import World
from step_reference import Inputs

# each state's and action's next state in each of the six mazes (default_mazes reads and
# parses the maze file on every call)
NEXT = [m.transitions() for m in default_mazes()]


def shared_draws(seed):
    """The model world's draw sequence (``random.Random(seed).randrange(n)``) as a callable."""
    rng = random.Random(seed)
    n = len(NEXT)
    return lambda: rng.randrange(n)


@pytest.mark.parametrize("nc,limit", [(7, 12), (1, 5), (50, 100), (3, 1)])
def test_reference_with_the_model_draws_is_the_model_world(nc, limit):
    seed = 11
    model = World(nc, seed, limit)
    ref = WorldReference(nc, seed, limit, draw=shared_draws(seed))
    acts = random.Random(5)
    assert ref.observe() == model.observe()
    seen = Counter()
    for _ in range(3000):
        assert ref.maze == model.maze
        a = acts.randrange(4)
        before, maze = model.state, model.maze
        got, want = ref.step(a), model.step(a)
        assert got == want
        s, reward, end = want
        switched = model.maze != maze or model.steps % nc == 0
        seen["goal"] += reward
        seen["limit"] += end and not reward
        seen["wall bump"] += not end and not switched and s == before
        if switched and not end:
            moved = NEXT[maze][before * 4 + a]
            seen["relocated"] += s != moved
        seen["switch at trial end"] += switched and end
    assert ref.trials == model.trials
    assert ref.switches == model.switches
    assert ref.total_reward == model.total_reward
    if limit > 1 and nc > 1:
        assert all(seen[k] for k in ("goal", "limit", "wall bump", "relocated",
                                     "switch at trial end")), seen


def test_lfsr_draws_cover_the_mazes_nearly_uniformly():
    assert [scale_draw(u, 6) for u in (0, (1 << DRAW_BITS) - 1)] == [0, 5]
    counts = Counter(scale_draw(u, 6) for u in range(1 << DRAW_BITS))
    assert set(counts) == set(range(6))
    assert max(counts.values()) - min(counts.values()) <= 1
    draw = LfsrMazeDraw(world_seed_state(0), 6)
    assert set(draw() for _ in range(200)) == set(range(6))
    assert world_seed_state(3) != seed_state(3)      # not the learner's stream


def ahead_of(ref):
    """``(state, reward, end)`` for each of the four actions, from copies of ``ref``; the
    copies share its mazes and transition tables, which a step only reads, and start with
    empty histories, which a step only appends to (deep copies of those would cost more
    than the world's whole clock)."""
    return [copy.deepcopy(ref, {id(ref.mazes): ref.mazes, id(ref._next): ref._next,
                                id(ref.trials): [], id(ref.switches): []}).step(b)
            for b in range(4)]


def simulate_world(params, nc, seed, steps, mazes=None, stalls=None):
    """Drive :class:`MazeWorld` with random actions; check every observation and the maze
    against :class:`WorldReference`. ``stalls`` (a Random) makes the consumer refuse
    observations and the producer hold actions back at random."""
    dut = MazeWorld(params, nc, mazes)
    ref = WorldReference(nc, seed, params.trial_limit, mazes)
    acts = random.Random(seed + 1)
    out = {}

    def obs_tuple(ctx):
        o = ctx.get(dut.obs.payload)
        return o.state, o.reward, o.end

    async def bench(ctx):
        inputs = Inputs(ctx, ready=dut.obs.ready, valid=dut.action.valid,
                        action=dut.action.payload)
        ctx.set(dut.seed, world_seed_state(seed))
        expect = ref.observe()          # an observation is due: the first one
        waiting = True
        clocks = t = 0
        while t < steps:
            ready = not stalls or stalls.random() < 0.6
            if waiting:
                inputs.set(ready=ready, valid=bool(stalls) and stalls.random() < 0.5)
                if ctx.get(dut.obs.valid):
                    assert not ctx.get(dut.action.ready)
                    assert obs_tuple(ctx) == expect, (t, obs_tuple(ctx), expect)
                    waiting = not ready
            elif not stalls or stalls.random() < 0.7:
                inputs.set(ready=ready)
                a = acts.randrange(4)
                assert ctx.get(dut.maze) == ref.maze
                # the state each action leads to, before it is taken
                ahead = ahead_of(ref)
                assert list(ctx.get(dut.preview)) == [s for s, _, _ in ahead], (t, ahead)
                assert ctx.get(dut.preview_end) == sum(e << b for b, (_, _, e) in
                                                       enumerate(ahead)), (t, ahead)
                inputs.set(valid=1, action=a)
                assert ctx.get(dut.action.ready) and ctx.get(dut.obs.valid)
                expect = ref.step(a)
                t += 1
                assert obs_tuple(ctx) == expect, (t, obs_tuple(ctx), expect)
                waiting = not ready
            else:
                inputs.set(ready=ready, valid=0)
                assert not ctx.get(dut.obs.valid)
            await ctx.tick()
            clocks += 1
        out["clocks"] = clocks

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    return out["clocks"], ref


def test_world_matches_reference_one_step_per_clock(tier):
    p = Params(trial_limit=12)
    # random actions reach the goal seldom: seed 4 once (at step 524), seed 38 twice by 36
    seed, steps = tier.pick(quick=(38, 150), long=(4, 600))
    clocks, ref = simulate_world(p, nc=7, seed=seed, steps=steps)
    assert clocks == 3 + 1 + steps   # 3 to start, the first observation, one per step
    assert len(ref.switches) == 1 + steps // 7 and ref.total_reward > 0


def test_world_matches_reference_switching_every_step(tier):
    p = Params(trial_limit=6)
    steps = tier.pick(quick=100, long=300)
    clocks, ref = simulate_world(p, nc=1, seed=5, steps=steps)
    assert len(ref.switches) == steps + 1


def test_world_matches_reference_with_stalls(tier):
    p = Params(trial_limit=9)
    steps = tier.pick(quick=150, long=400)
    clocks, ref = simulate_world(p, nc=5, seed=9, steps=steps, stalls=random.Random(2))
    assert clocks > 1.5 * steps


def test_world_takes_other_mazes(tier):
    mazes = default_mazes()[::-1][:4]
    p = Params(trial_limit=20)
    steps = tier.pick(quick=100, long=300)
    clocks, ref = simulate_world(p, nc=3, seed=1, steps=steps, mazes=mazes)
    assert {m for _, m in ref.switches} == set(range(4))


def test_world_refuses_bad_nc():
    with pytest.raises(ParamError, match="nc=0"):
        MazeWorld(Params(), 0)
    with pytest.raises(ParamError, match="nc=0"):
        WorldReference(0)
