"""The whole learner core under Amaranth's simulator against the golden model: every step's
trace record, the Q-table and the RP memory, for each learner.

In the quick tier the runs are shorter, each chosen to reach what its test asserts, and
those whose point is the streams, the stalls, a reset or a refusal run in a small world
(:func:`busy`); the long tier runs them at full size."""

import random

import pytest
from amaranth.back import verilog

from core_bench import cosimulate, extra_clocks, simulate, with_reset
from hdl.core.learner_core import LEARNER_CODES, ErrorCode, LearnerCore
from model.params import Params, ParamError
from model.trace import Event
from step_reference import SMALL, SMALL_MAZES

# Short trials and short success runs make every RP event happen in a short run.
BUSY = Params(trial_limit=30, success_run=2, rp_slots=2)
# A one-slot memory that every learned policy replaces, in 16-bit Q with truncation.
WRAP = Params(trial_limit=30, success_run=2, rp_slots=1, corr_threshold=1.0, q_width=16,
              q_frac=14, rounding="floor")


def busy(tier):
    """``(params, nc, seed, mazes)`` of the runs whose point is the streams, the stalls, a
    reset or a refusal with bursts of every kind about: BUSY's seed 2 in the six mazes (the
    long tier), or SMALL's seed 52 in SMALL_MAZES (the quick tier), which has had every RP
    event by step 70."""
    return tier.pick(quick=(SMALL, 8, 52, SMALL_MAZES), long=(BUSY, 200, 2, None))


def first_clocks(lookahead):
    """Clocks from the first observation's transfer to its decision (the read, and with
    look-ahead the read again and the figures), and the one in which the last record
    leaves the trace buffer after its action."""
    return (3 if lookahead else 1) + 1


@pytest.mark.parametrize("kind,lookahead", [
    ("q", False), ("ppc", False), ("rp", False), ("ppc", True),
    # the quick tier holds the look-ahead core with the q learner and the default
    # parameters to the model in tests/test_hdl_closed_loop.py (the closed loop is that
    # core in the hardware world), and the rp learner in it through every RP event there
    # and in test_core_matches_model_through_every_rp_event; in the first steps the rp
    # learner meets what the ppc learner does (a detection and its PPC burst)
    pytest.param("q", True, marks=pytest.mark.long),
    pytest.param("rp", True, marks=pytest.mark.long),
], ids=["q-plain", "ppc-plain", "rp-plain", "ppc-lookahead", "q-lookahead", "rp-lookahead"])
def test_core_matches_model_step_by_step(kind, lookahead, tier):
    # the default parameters; the first detection (ppc, rp: a PPC burst) comes at step 300
    steps = tier.pick(quick=320, long=1500)
    clocks, model = cosimulate(Params(), kind, nc=250, seed=3, steps=steps,
                               lookahead=lookahead)
    # one step per clock, but for the bursts; plus clearing the table and the first read
    p = Params()
    if kind != "q":
        assert model.event_counts[Event.NAMES.index("ppc")]
    assert clocks == (p.n_states + first_clocks(lookahead) + steps
                      + extra_clocks(p, model, lookahead))


@pytest.mark.parametrize("lookahead", [False, True], ids=["plain", "lookahead"])
def test_core_matches_model_through_every_rp_event(lookahead, tier):
    # quick: plain in the six 5x5 mazes, where BUSY's seed 17 with nc 100 has had every
    # event by step 629 (seed 2's long run: by 2433); look-ahead in the small world (by 70)
    if tier.long:
        params, nc, seed, steps, mazes = BUSY, 200, 2, 3000, None
    elif lookahead:
        params, nc, seed, mazes = busy(tier)
        steps = 75
    else:
        params, nc, seed, steps, mazes = BUSY, 100, 17, 650, None
    clocks, model = cosimulate(params, "rp", nc=nc, seed=seed, steps=steps,
                               lookahead=lookahead, mazes=mazes)
    seen = {name for name, n in zip(Event.NAMES, model.event_counts) if n}
    assert seen == set(Event.NAMES), seen
    assert clocks == (params.n_states + first_clocks(lookahead) + steps
                      + extra_clocks(params, model, lookahead))


def test_core_matches_model_when_a_full_memory_replaces_its_oldest(tier):
    # quick: WRAP in the small world, whose third policy is built at step 113
    params, nc, seed, steps, mazes = tier.pick(
        quick=(WRAP.replace(rows=3, cols=3, trial_limit=6), 20, 30, 130, SMALL_MAZES),
        long=(WRAP, 200, 0, 3000, None))
    clocks, model = cosimulate(params, "rp", nc=nc, seed=seed, steps=steps, mazes=mazes)
    assert model.rps_built >= 3 and model.n_rps == 1


@pytest.mark.parametrize("lookahead", [False, True], ids=["plain", "lookahead"])
def test_core_with_stalls_gives_the_same_records(lookahead, tier):
    params, nc, seed, mazes = busy(tier)
    steps = tier.pick(quick=75, long=1500)
    clocks, model = cosimulate(params, "rp", nc=nc, seed=seed, steps=steps,
                               stalls=random.Random(7), lookahead=lookahead, mazes=mazes)
    if not tier.long:
        assert all(model.event_counts)      # stalls around every kind of burst
    # the stalls did stall
    assert clocks > 1.5 * (steps + extra_clocks(params, model, lookahead))


@pytest.mark.parametrize("receivers", [("after-valid", "after-valid"), ("stretches", "ready"),
                                       ("ready", "stretches"), ("toggle", "toggle"),
                                       ("random", "after-valid")], ids="-".join)
def test_core_gives_the_same_records_to_any_receiver(receivers, tier):
    # the stream monitor fails on any valid that falls, or payload that changes, untaken
    params, nc, seed, mazes = busy(tier)
    steps = tier.pick(quick=75, long=1200)
    clocks, model = cosimulate(params, "rp", nc=nc, seed=seed, steps=steps,
                               receivers=receivers, stalls=random.Random(3), mazes=mazes)
    assert clocks > 1.8 * steps


def test_core_without_the_trace_stream_takes_the_same_steps(tier):
    params, nc, seed, mazes = busy(tier)
    steps = tier.pick(quick=75, long=1500)
    clocks, model = cosimulate(params, "rp", nc=nc, seed=seed, steps=steps, trace=False,
                               mazes=mazes)
    text = verilog.convert(LearnerCore(params, trace=False), name="learner_core")
    assert "trace__" not in text and "action__valid" in text
    # the last step's action is the end: no record to wait for
    assert clocks == (params.n_states + first_clocks(False) - 1 + steps
                      + extra_clocks(params, model))


@pytest.mark.parametrize("lookahead", [False, True], ids=["plain", "lookahead"])
@pytest.mark.parametrize("kind,at", [("q", 0), ("rp", 1), ("rp", "late")])
def test_core_refuses_a_state_outside_the_grid(kind, at, lookahead, tier):
    # the run stops at the bad observation: the records and the tables are the model's
    # before it, and the error stays up (cosimulate checks both). Late: step 777 of the
    # long tier's run; step 75 of the quick tier's, after every kind of event
    params, nc, seed, mazes = busy(tier)
    if at == "late":
        at = tier.pick(quick=75, long=777)
    clocks, model = cosimulate(params, kind, nc=nc, seed=seed, steps=at + 10, bad_state_at=at,
                               lookahead=lookahead, receivers=("random", "random"),
                               mazes=mazes)
    assert model.steps == at


@pytest.mark.parametrize("where", ["CLEAR", "RUN", "LOAD", "PPC", "CORRELATE", "ADD"])
def test_a_reset_anywhere_starts_a_new_run(where, tier):
    # inside the clear, with an action offered, and inside each kind of burst; the
    # records after it are a fresh run's, and the tables at the end are the model's
    # (the quick tier's run has a burst of each kind by step 35, and the new run its first
    # PPC at step 14 and its first addition at 23)
    params, nc, seed, mazes = busy(tier)
    steps = tier.pick(quick=30, long=300)
    cosimulate(params, "rp", nc=nc, seed=seed, steps=steps, reset_in=where,
               receivers=("random", "random"), mazes=mazes)


@pytest.mark.parametrize("learner,seed,code", [
    (LEARNER_CODES["rp"], 1, ErrorCode.NONE), (3, 5, ErrorCode.LEARNER),
    (LEARNER_CODES["q"], 0, ErrorCode.SEED), (3, 0, ErrorCode.LEARNER)])
def test_the_clear_after_reset_and_a_configuration_outside_the_contract(learner, seed, code):
    # obs.ready rises n_states clocks after the reset falls, unless the learner or the
    # seed sampled meanwhile is outside the contract: then error rises with its code and
    # no observation is ever taken
    p = Params(rows=3, cols=5)
    dut = LearnerCore(p)
    top, domain = with_reset(dut)

    async def bench(ctx):
        ctx.set(dut.learner, learner)
        ctx.set(dut.seed, seed)
        ctx.set(dut.obs.valid, 1)
        ctx.set(dut.obs.payload, {"state": 3, "reward": 0, "end": 0})
        ctx.set(dut.action.ready, 1)
        ctx.set(dut.trace.ready, 1)
        ctx.set(domain.rst, 1)
        for _ in range(3):
            await ctx.tick()
            assert not (ctx.get(dut.obs.ready) or ctx.get(dut.action.valid)
                        or ctx.get(dut.trace.valid))
        ctx.set(domain.rst, 0)
        ready_at = None
        for clock in range(1, 3 * p.n_states):
            await ctx.tick()
            if ctx.get(dut.obs.ready) and ready_at is None:
                ready_at = clock
            assert ctx.get(dut.error_code) == (code if clock >= p.n_states else ErrorCode.NONE)
            assert ctx.get(dut.error) == (code != ErrorCode.NONE and clock >= p.n_states)
        assert ready_at == (p.n_states if code == ErrorCode.NONE else None)

    simulate(top, bench)


def test_the_action_payload_is_zero_while_no_observation_is_held():
    # the environment offers an observation every other clock, so between steps the core
    # holds none (and offers no action: a Q-learner has no bursts, the trace is always
    # taken), where an ungated payload would show the action being picked
    p = Params(rows=3, cols=5)
    dut = LearnerCore(p)
    top, domain = with_reset(dut)
    seen = []

    async def bench(ctx):
        ctx.set(dut.learner, LEARNER_CODES["q"])
        ctx.set(dut.seed, 12345)
        ctx.set(dut.action.ready, 1)
        ctx.set(dut.trace.ready, 1)
        ctx.set(domain.rst, 1)
        await ctx.tick()
        ctx.set(domain.rst, 0)
        rng = random.Random(3)
        for clock in range(300):
            ctx.set(dut.obs.valid, clock % 2)
            ctx.set(dut.obs.payload, {"state": rng.randrange(p.n_states), "reward": 0,
                                      "end": 0})
            await ctx.tick()
            seen.append((ctx.get(dut.action.valid), ctx.get(dut.action.payload)))

    simulate(top, bench)
    assert sum(v for v, _ in seen) > 50            # steps were taken
    assert all(payload == 0 for valid, payload in seen if not valid)


def test_core_refuses_parameters_it_cannot_build():
    with pytest.raises(ParamError, match="rp_slots=0"):
        LearnerCore(Params(rp_slots=0))
    with pytest.raises(ParamError, match="alpha=0.1"):
        LearnerCore(Params(alpha=0.1))


def test_core_converts_to_verilog():
    text = verilog.convert(LearnerCore(Params()), name="learner_core")
    assert "module learner_core" in text
