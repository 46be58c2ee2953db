"""The hardware maze world: its Python reference against the model's world, the component
against its reference under Amaranth's simulator."""

import copy
import random
from collections import Counter

import pytest
from amaranth.sim import Simulator

from hdl.world import (DRAW_BITS, LfsrMazeDraw, MazeWorld, WorldReference, scale_draw,
                       world_seed_state)
from model.lfsr import seed_state
from model.maze import default_mazes
from model.params import Params, ParamError
from model.world import World


def shared_draws(seed):
    """The model world's draw sequence (``random.Random(seed).randrange(n)``) as a callable."""
    rng = random.Random(seed)
    return lambda: rng.randrange(len(default_mazes()))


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
            moved = default_mazes()[maze].transitions()[before * 4 + a]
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
        ctx.set(dut.seed, world_seed_state(seed))
        expect = ref.observe()          # an observation is due: the first one
        waiting = True
        clocks = t = 0
        while t < steps:
            ready = not stalls or stalls.random() < 0.6
            ctx.set(dut.obs.ready, ready)
            if waiting:
                ctx.set(dut.action.valid, bool(stalls) and stalls.random() < 0.5)
                if ctx.get(dut.obs.valid):
                    assert not ctx.get(dut.action.ready)
                    assert obs_tuple(ctx) == expect, (t, obs_tuple(ctx), expect)
                    waiting = not ready
            elif not stalls or stalls.random() < 0.7:
                a = acts.randrange(4)
                assert ctx.get(dut.maze) == ref.maze
                # the state each action leads to, before it is taken
                ahead = [copy.deepcopy(ref).step(b) for b in range(4)]
                assert list(ctx.get(dut.preview)) == [s for s, _, _ in ahead], (t, ahead)
                assert ctx.get(dut.preview_end) == sum(e << b for b, (_, _, e) in
                                                       enumerate(ahead)), (t, ahead)
                ctx.set(dut.action.valid, 1)
                ctx.set(dut.action.payload, a)
                assert ctx.get(dut.action.ready) and ctx.get(dut.obs.valid)
                expect = ref.step(a)
                t += 1
                assert obs_tuple(ctx) == expect, (t, obs_tuple(ctx), expect)
                waiting = not ready
            else:
                ctx.set(dut.action.valid, 0)
                assert not ctx.get(dut.obs.valid)
            await ctx.tick()
            clocks += 1
        out["clocks"] = clocks

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    return out["clocks"], ref


def test_world_matches_reference_one_step_per_clock():
    p = Params(trial_limit=12)
    clocks, ref = simulate_world(p, nc=7, seed=4, steps=600)
    assert clocks == 3 + 1 + 600     # 3 to start, the first observation, one per step
    assert len(ref.switches) > 50 and ref.total_reward > 0


def test_world_matches_reference_switching_every_step():
    p = Params(trial_limit=6)
    clocks, ref = simulate_world(p, nc=1, seed=5, steps=300)
    assert len(ref.switches) == 301


def test_world_matches_reference_with_stalls():
    p = Params(trial_limit=9)
    clocks, ref = simulate_world(p, nc=5, seed=9, steps=400, stalls=random.Random(2))
    assert clocks > 600


def test_world_takes_other_mazes():
    mazes = default_mazes()[::-1][:4]
    p = Params(trial_limit=20)
    clocks, ref = simulate_world(p, nc=3, seed=1, steps=300, mazes=mazes)
    assert {m for _, m in ref.switches} == set(range(4))


def test_world_refuses_bad_nc():
    with pytest.raises(ParamError, match="nc=0"):
        MazeWorld(Params(), 0)
    with pytest.raises(ParamError, match="nc=0"):
        WorldReference(0)
