"""The whole learner core under Amaranth's simulator against the golden model: every step's
trace record, the Q-table and the RP memory, for each learner."""

import copy
import random

import pytest
from amaranth.back import verilog
from amaranth.hdl import ClockDomain, Module
from amaranth.sim import Simulator

from hdl.core import LEARNER_CODES, ErrorCode, LearnerCore, step_burst_cycles
from model.learner import ObservationError
from model.lfsr import seed_state
from model.params import Params, ParamError
from model.trace import CORE_FIELDS, FIELD_NAMES, Event
from sim.checker import Checker
from sim.streams import Receiver, StreamMonitor

# Short trials and short success runs make every RP event happen in a short run.
BUSY = Params(trial_limit=30, success_run=2, rp_slots=2)
# A one-slot memory that every learned policy replaces, in 16-bit Q with truncation.
WRAP = Params(trial_limit=30, success_run=2, rp_slots=1, corr_threshold=1.0, q_width=16,
              q_frac=14, rounding="floor")


def with_reset(dut):
    """``dut`` in a module whose sync domain's reset a testbench can drive."""
    top = Module()
    top.domains.sync = domain = ClockDomain("sync")
    top.submodules.dut = dut
    return top, domain


def simulate(top, bench):
    sim = Simulator(top)
    sim.add_clock(1e-8, domain="sync")
    sim.add_testbench(bench)
    sim.run()


def cosimulate(params, kind, nc, seed, steps, stalls=None, lookahead=False,
               receivers=("ready", "ready"), trace=True, bad_state_at=None, reset_in=None):
    """Run the core and the model side by side in the model's world; check every step's
    action and record (:class:`sim.checker.Checker`) and the stream rules
    (:class:`sim.streams.StreamMonitor`), then the Q-table and the RP memory. Return the
    clocks taken (to the last record) and the model.

    With ``stalls`` (a :class:`random.Random`), the environment holds each observation back
    for 0 to 3 clocks. ``receivers`` are the modes (:data:`sim.streams.RECEIVER_MODES`) of
    the action's and the trace's receivers. With ``lookahead``, the core is built so and is
    given the state each action leads to. With ``bad_state_at``, that step's observation
    names a state outside the grid: the core must refuse it and raise ``error``. With
    ``reset_in`` (a state of the core's controller), the reset is raised for one clock the
    first time the controller is two clocks into that state (``RUN``: with an action
    offered), and a new run starts: ``steps`` records from then on must be its own."""
    dut = LearnerCore(params, lookahead=lookahead, trace=trace)
    checker = Checker(params, kind, nc, seed)
    action_rx = Receiver(receivers[0], random.Random(seed * 2 + 1))
    trace_rx = Receiver(receivers[1], random.Random(seed * 2 + 2))
    action_mon, trace_mon = StreamMonitor("action"), StreamMonitor("trace")
    out = {}
    top, domain = with_reset(dut)

    def preview(ctx):
        # the state each action leads to, from copies of the world
        if lookahead:
            outcomes = [copy.deepcopy(checker.world).step(b) for b in range(4)]
            ctx.set(dut.preview, [s for s, _, _ in outcomes])
            ctx.set(dut.preview_end, sum(end << b for b, (_, _, end) in enumerate(outcomes)))

    def offer(ctx, obs, on):
        ctx.set(dut.obs.valid, on)
        if on:
            ctx.set(dut.obs.payload, {"state": obs[0], "reward": obs[1], "end": obs[2]})

    def done():
        return checker.steps if trace else checker.actions

    bad_state = params.n_states + seed % ((1 << params.state_bits) - params.n_states or 1)

    def reset_now(ctx, clocks):
        internals = dut.internals
        if ctx.get(internals.fsm_state) != internals.fsm_encoding[reset_in]:
            return False
        if reset_in == "RUN":
            return clocks > 100 and ctx.get(dut.action.valid)
        return ctx.get(internals.scan) == 2

    async def bench(ctx):
        nonlocal checker
        ctx.set(dut.learner, LEARNER_CODES[kind])
        ctx.set(dut.seed, seed_state(seed))
        clocks = hold = progress = 0
        obs = checker.obs
        moved = True
        pending = True                   # an observation waits to be taken
        refused = None                   # the clock the bad observation was first offered
        reset_done = reset_in is None
        while done() < steps or not reset_done:
            if not reset_done and reset_now(ctx, clocks):
                ctx.set(domain.rst, 1)
                # in reset, no valid and no ready: nothing is transferred
                assert not (ctx.get(dut.action.valid) or ctx.get(dut.obs.ready)
                            or trace and ctx.get(dut.trace.valid))
                await ctx.tick()
                clocks += 1
                ctx.set(domain.rst, 0)
                checker = Checker(params, kind, nc, seed)
                action_mon.reset()
                trace_mon.reset()
                obs, moved, pending, hold, reset_done = checker.obs, True, True, 0, True
                continue
            if moved:   # the preview of the step after a transfer, from the next clock on
                preview(ctx)
                moved = False
            if checker.actions == bad_state_at and pending:
                obs = (bad_state, obs[1], obs[2])
            a_ready, t_ready = action_rx.ready(), trace_rx.ready()
            ctx.set(dut.action.ready, a_ready)
            if trace:
                ctx.set(dut.trace.ready, t_ready)
            offer(ctx, obs, pending and hold == 0)
            a_valid = ctx.get(dut.action.valid)
            a_moved = action_mon.clock(a_valid, a_ready, ctx.get(dut.action.payload))
            action_rx.clock(a_valid, a_moved)
            if a_moved:         # the step commits; the environment answers in the same cycle
                obs = checker.act(ctx.get(dut.action.payload))
                if checker.actions == bad_state_at:
                    obs = (bad_state, obs[1], obs[2])
                moved = True
                pending = checker.actions < steps or not reset_done
                hold = stalls.randrange(4) if stalls else 0
                offer(ctx, obs, pending and hold == 0)
            if pending and hold == 0:
                if ctx.get(dut.obs.ready):
                    assert refused is None, "the core took an observation outside the grid"
                    pending = False
                elif refused is None and obs[0] >= params.n_states:
                    refused = clocks
                    with pytest.raises(ObservationError, match="outside the grid"):
                        checker.model.step(*obs)
            if trace:
                t_valid = ctx.get(dut.trace.valid)
                rec = ctx.get(dut.trace.payload)
                rec = tuple(getattr(rec, f) for f in CORE_FIELDS) if t_valid else None
                t_moved = trace_mon.clock(t_valid, t_ready, rec)
                trace_rx.clock(t_valid, t_moved)
                if t_moved:
                    checker.record(rec)
            await ctx.tick()
            clocks += 1
            hold = max(0, hold - 1)
            if refused is not None:
                assert ctx.get(dut.error) and ctx.get(dut.error_code) == ErrorCode.STATE
                if clocks > refused + 2 * params.n_states + 100:
                    break       # no step came of it
            else:
                assert not ctx.get(dut.error)
            if a_moved:
                progress = clocks
            elif clocks - progress > 1000:
                raise AssertionError(f"the core stopped answering at step {checker.steps}")
        out["clocks"] = clocks
        assert reset_done
        offer(ctx, obs, False)
        model = checker.model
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

    simulate(top, bench)
    return out["clocks"], checker.model


def extra_clocks(params, model, lookahead=False):
    """Clocks the bursts of a run add, from the events the model recorded."""
    events = FIELD_NAMES.index("events")
    return sum(step_burst_cycles(params, rec[events], lookahead) for rec in model.records)


def first_clocks(lookahead):
    """Clocks from the first observation's transfer to its decision (the read, and with
    look-ahead the read again and the figures), and the one in which the last record
    leaves the trace buffer after its action."""
    return (3 if lookahead else 1) + 1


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


@pytest.mark.parametrize("receivers", [("after-valid", "after-valid"), ("stretches", "ready"),
                                       ("ready", "stretches"), ("toggle", "toggle"),
                                       ("random", "after-valid")], ids="-".join)
def test_core_gives_the_same_records_to_any_receiver(receivers):
    # the stream monitor fails on any valid that falls, or payload that changes, untaken
    clocks, model = cosimulate(BUSY, "rp", nc=200, seed=2, steps=1200, receivers=receivers,
                               stalls=random.Random(3))
    assert clocks > 1.8 * 1200


def test_core_without_the_trace_stream_takes_the_same_steps():
    clocks, model = cosimulate(BUSY, "rp", nc=200, seed=2, steps=1500, trace=False)
    text = verilog.convert(LearnerCore(BUSY, trace=False), name="learner_core")
    assert "trace__" not in text and "action__valid" in text
    # the last step's action is the end: no record to wait for
    assert clocks == (BUSY.n_states + first_clocks(False) - 1 + 1500
                      + extra_clocks(BUSY, model))


@pytest.mark.parametrize("lookahead", [False, True], ids=["plain", "lookahead"])
@pytest.mark.parametrize("kind,at", [("q", 0), ("rp", 1), ("rp", 777)])
def test_core_refuses_a_state_outside_the_grid(kind, at, lookahead):
    # the run stops at the bad observation: the records and the tables are the model's
    # before it, and the error stays up (cosimulate checks both)
    clocks, model = cosimulate(BUSY, kind, nc=200, seed=2, steps=at + 10, bad_state_at=at,
                               lookahead=lookahead, receivers=("random", "random"))
    assert model.steps == at


@pytest.mark.parametrize("where", ["CLEAR", "RUN", "LOAD", "PPC", "CORRELATE", "ADD"])
def test_a_reset_anywhere_starts_a_new_run(where):
    # inside the clear, with an action offered, and inside each kind of burst; the
    # records after it are a fresh run's, and the tables at the end are the model's
    cosimulate(BUSY, "rp", nc=200, seed=2, steps=300, reset_in=where,
               receivers=("random", "random"))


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


def test_core_refuses_parameters_it_cannot_build():
    with pytest.raises(ParamError, match="rp_slots=0"):
        LearnerCore(Params(rp_slots=0))
    with pytest.raises(ParamError, match="alpha=0.1"):
        LearnerCore(Params(alpha=0.1))


def test_core_converts_to_verilog():
    text = verilog.convert(LearnerCore(Params()), name="learner_core")
    assert "module learner_core" in text
