"""The whole learner core under Amaranth's simulator against the golden model: every step's
trace record, the Q-table and the RP memory, for each learner."""

import copy
import random

import pytest
from amaranth.back import verilog
from amaranth.sim import Simulator

from hdl.core import LEARNER_CODES, LearnerCore, step_burst_cycles
from model.learner import Learner
from model.lfsr import seed_state
from model.params import Params, ParamError
from model.trace import CORE_FIELDS, FIELD_NAMES, Event
from model.world import World

# Short trials and short success runs make every RP event happen in a short run.
BUSY = Params(trial_limit=30, success_run=2, rp_slots=2)
# A one-slot memory that every learned policy replaces, in 16-bit Q with truncation.
WRAP = Params(trial_limit=30, success_run=2, rp_slots=1, corr_threshold=1.0, q_width=16,
              q_frac=14, rounding="floor")


def cosimulate(params, kind, nc, seed, steps, stalls=None, lookahead=False):
    """Run the core and the model side by side in the model's world; check every step's
    record, then the Q-table and the RP memory. Return the clocks taken and the model.

    With ``stalls`` (a :class:`random.Random`), the environment holds each observation back
    for 0 to 3 clocks and refuses the action and the trace record at random. With
    ``lookahead``, the core is built so and is given the state each action leads to."""
    dut = LearnerCore(params, lookahead=lookahead)
    model = Learner(params, kind, "fixed", seed, trace=True)
    world = World(nc, seed, params.trial_limit)
    out = {}

    def preview(ctx):
        # the state each action leads to, from copies of the world
        if lookahead:
            outcomes = [copy.deepcopy(world).step(b) for b in range(4)]
            ctx.set(dut.preview, [s for s, _, _ in outcomes])
            ctx.set(dut.preview_end, sum(end << b for b, (_, _, end) in enumerate(outcomes)))

    def offer(ctx, obs, on):
        ctx.set(dut.obs.valid, on)
        if on:
            ctx.set(dut.obs.payload, {"state": obs[0], "reward": obs[1], "end": obs[2]})

    async def bench(ctx):
        ctx.set(dut.learner, LEARNER_CODES[kind])
        ctx.set(dut.seed, seed_state(seed))
        clocks = t = hold = 0
        obs = world.observe()
        expect = model.step(*obs)
        moved = True
        pending = True                   # an observation waits to be taken
        while t < steps:
            if moved:   # the preview of the step after a transfer, from the next clock on
                preview(ctx)
                moved = False
            ctx.set(dut.action.ready, not stalls or stalls.random() < 0.7)
            ctx.set(dut.trace.ready, not stalls or stalls.random() < 0.8)
            offer(ctx, obs, pending and hold == 0)
            if pending and hold == 0 and ctx.get(dut.obs.ready):
                pending = False
            if ctx.get(dut.action.valid) and ctx.get(dut.action.ready):
                assert ctx.get(dut.trace.valid) and ctx.get(dut.trace.ready)
                rec = ctx.get(dut.trace.payload)
                want = dict(zip(FIELD_NAMES, model.records[t]))
                for f in CORE_FIELDS:
                    assert getattr(rec, f) == want[f], (t, f, getattr(rec, f), want[f])
                assert ctx.get(dut.action.payload) == expect
                obs = world.step(expect)
                moved = True
                t += 1
                pending = t < steps
                if pending:
                    expect = model.step(*obs)
                    hold = stalls.randrange(4) if stalls else 0
                    # the environment answers in the same cycle
                    offer(ctx, obs, hold == 0)
                    if hold == 0 and ctx.get(dut.obs.ready):
                        pending = False
                else:
                    offer(ctx, obs, False)
            elif stalls:
                assert not (ctx.get(dut.trace.valid) and ctx.get(dut.trace.ready))
            await ctx.tick()
            clocks += 1
            hold = max(0, hold - 1)
            if clocks > 40 * steps + 1000:
                raise AssertionError(f"the core stopped answering at step {t}")
        offer(ctx, obs, False)
        for s in range(params.n_states):
            ctx.set(dut.q_rb_addr, s)
            ctx.set(dut.rp_rb_addr, s)
            await ctx.tick()
            assert list(ctx.get(dut.q_rb_data)) == model.q[4 * s:4 * s + 4], s
            rp_word = list(ctx.get(dut.rp_rb_data))
            for i in range(model.n_rps):
                assert rp_word[i] == model.rp[i][s], (s, i)
        assert ctx.get(dut.n_rps) == model.n_rps
        assert ctx.get(dut.cursor) == model.cursor
        assert ctx.get(dut.mode) == model.mode
        out["clocks"] = clocks

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    return out["clocks"], model


def extra_clocks(params, model, lookahead=False):
    """Clocks the bursts of a run add, from the events the model recorded."""
    events = FIELD_NAMES.index("events")
    return sum(step_burst_cycles(params, rec[events], lookahead) for rec in model.records)


def first_clocks(lookahead):
    """Clocks from the first observation's transfer to its decision: the read, and with
    look-ahead the read again and the figures."""
    return 3 if lookahead else 1


@pytest.mark.parametrize("lookahead", [False, True], ids=["plain", "lookahead"])
@pytest.mark.parametrize("kind", ["q", "ppc", "rp"])
def test_core_matches_model_step_by_step(kind, lookahead):
    steps = 1500
    clocks, model = cosimulate(Params(), kind, nc=250, seed=3, steps=steps,
                               lookahead=lookahead)
    # one step per clock, but for the bursts; plus clearing the table and the first read
    p = Params()
    assert clocks == (p.n_states + first_clocks(lookahead) + steps
                      + extra_clocks(p, model, lookahead))


@pytest.mark.parametrize("lookahead", [False, True], ids=["plain", "lookahead"])
def test_core_matches_model_through_every_rp_event(lookahead):
    steps = 3000
    clocks, model = cosimulate(BUSY, "rp", nc=200, seed=2, steps=steps, lookahead=lookahead)
    seen = {name for name, n in zip(Event.NAMES, model.event_counts) if n}
    assert seen == set(Event.NAMES), seen
    assert clocks == (BUSY.n_states + first_clocks(lookahead) + steps
                      + extra_clocks(BUSY, model, lookahead))


def test_core_matches_model_when_a_full_memory_replaces_its_oldest():
    clocks, model = cosimulate(WRAP, "rp", nc=200, seed=0, steps=3000)
    assert model.rps_built >= 3 and model.n_rps == 1


@pytest.mark.parametrize("lookahead", [False, True], ids=["plain", "lookahead"])
def test_core_with_stalls_gives_the_same_records(lookahead):
    clocks, model = cosimulate(BUSY, "rp", nc=200, seed=2, steps=1500,
                               stalls=random.Random(7), lookahead=lookahead)
    # the stalls did stall
    assert clocks > 1.5 * (1500 + extra_clocks(BUSY, model, lookahead))


def test_core_refuses_parameters_it_cannot_build():
    with pytest.raises(ParamError, match="rp_slots=0"):
        LearnerCore(Params(rp_slots=0))
    with pytest.raises(ParamError, match="alpha=0.1"):
        LearnerCore(Params(alpha=0.1))


def test_core_converts_to_verilog():
    text = verilog.convert(LearnerCore(Params()), name="learner_core")
    assert "module learner_core" in text
