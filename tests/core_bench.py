"""The learner core under Amaranth's simulator in the model's world, checked step by step
against the golden model (:func:`cosimulate`), for ``tests/test_hdl_core.py``."""

import copy
import random

import pytest
from amaranth.hdl import ClockDomain, Module, Value
from amaranth.sim import Simulator

from hdl.core.learner_core import LEARNER_CODES, ErrorCode, LearnerCore, step_burst_cycles
from model.learner import ObservationError
from model.lfsr import seed_state
from model.trace import CORE_FIELDS, FIELD_NAMES
from model.world import World
from sim.checker import Checker
from sim.streams import Receiver, StreamMonitor
from step_reference import Inputs

__all__ = ["with_reset", "simulate", "outcomes", "cosimulate", "extra_clocks"]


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


def outcomes(world):
    """``(state, reward, end)`` for each of the four actions, from copies of ``world``. The
    copies share its mazes and transition tables, which a step only reads, start with
    empty trial and switch logs (a step only appends to them) and take their share of the
    maze draws' state through ``getstate``: deep copies of those would cost more than the
    core's whole step."""
    state = world.rng.getstate()
    copies = []
    for b in range(4):
        rng = random.Random()
        rng.setstate(state)
        copies.append(copy.deepcopy(world, {id(world.mazes): world.mazes,
                                            id(world._next): world._next,
                                            id(world.trials): [], id(world.switches): [],
                                            id(world.rng): rng}))
    return [w.step(b) for b, w in enumerate(copies)]


def extra_clocks(params, model, lookahead=False):
    """Clocks the bursts of a run add, from the events the model recorded."""
    events = FIELD_NAMES.index("events")
    return sum(step_burst_cycles(params, rec[events], lookahead) for rec in model.records)


class _CoreRun:
    """A run of :func:`cosimulate`: the core, the model's checker, the receivers and the
    monitors, and what the environment has offered."""

    def __init__(self, params, kind, nc, seed, steps, stalls, lookahead, receivers, trace,
                 bad_state_at, reset_in, mazes):
        self.params, self.kind, self.nc, self.seed, self.steps = params, kind, nc, seed, steps
        self.stalls, self.lookahead, self.trace = stalls, lookahead, trace
        self.bad_state_at, self.reset_in, self.mazes = bad_state_at, reset_in, mazes
        self.dut = dut = LearnerCore(params, lookahead=lookahead, trace=trace)
        self.checker = self._new_checker()
        self.action_rx = Receiver(receivers[0], random.Random(seed * 2 + 1))
        self.trace_rx = Receiver(receivers[1], random.Random(seed * 2 + 2))
        self.action_mon, self.trace_mon = StreamMonitor("action"), StreamMonitor("trace")
        self.top, self.domain = with_reset(dut)
        if trace:
            # the record's raw bits are what the monitor compares; decoded when transferred
            self.record_layout = dut.trace.payload.shape()
            self.record_bits = Value.cast(dut.trace.payload)
        self.bad_state = params.n_states + seed % ((1 << params.state_bits) - params.n_states
                                                   or 1)
        self.clocks = self.hold = self.progress = 0
        self.obs = self.checker.obs
        self.moved = True
        self.pending = True             # an observation waits to be taken
        self.refused = None             # the clock the bad observation was first offered
        self.reset_done = reset_in is None

    def _new_checker(self):
        return Checker(self.params, self.kind, self.nc, self.seed,
                       world=World(self.nc, self.seed, self.params.trial_limit, self.mazes))

    def done(self):
        return self.checker.steps if self.trace else self.checker.actions

    def _reset_now(self, ctx):
        internals = self.dut.internals
        if ctx.get(internals.fsm_state) != internals.fsm_encoding[self.reset_in]:
            return False
        if self.reset_in == "RUN":
            return self.clocks > 100 and ctx.get(self.dut.action.valid)
        return ctx.get(internals.scan) == 2

    def _inputs(self, ctx):
        """What the environment drives on a clock, set in one go."""
        dut = self.dut
        obs_fields = dut.obs.payload
        drive = {"valid": dut.obs.valid, "state": obs_fields.state,
                 "reward": obs_fields.reward, "end": obs_fields.end,
                 "action_ready": dut.action.ready}
        if self.trace:
            drive["trace_ready"] = dut.trace.ready
        if self.lookahead:
            drive.update({f"preview{b}": dut.preview[b] for b in range(4)},
                         preview_end=dut.preview_end)
        return Inputs(ctx, **drive)

    def _offer(self, obs, on, **more):
        if on:
            more.update(state=obs[0], reward=obs[1], end=obs[2])
        self.inputs.set(valid=on, **more)

    async def bench(self, ctx):
        ctx.set(self.dut.learner, LEARNER_CODES[self.kind])
        ctx.set(self.dut.seed, seed_state(self.seed))
        self.inputs = self._inputs(ctx)
        while self.done() < self.steps or not self.reset_done:
            if not self.reset_done and self._reset_now(ctx):
                await self._reset(ctx)
            elif not await self._clock(ctx):
                break
        assert self.reset_done
        self._offer(self.obs, False)
        await self._check_memories(ctx)

    async def _reset(self, ctx):
        """The reset for one clock, and a new run."""
        dut = self.dut
        ctx.set(self.domain.rst, 1)
        # in reset, no valid and no ready: nothing is transferred
        assert not (ctx.get(dut.action.valid) or ctx.get(dut.obs.ready)
                    or self.trace and ctx.get(dut.trace.valid))
        await ctx.tick()
        self.clocks += 1
        ctx.set(self.domain.rst, 0)
        self.checker = self._new_checker()
        self.action_mon.reset()
        self.trace_mon.reset()
        self.obs, self.moved, self.pending, self.hold, self.reset_done = (
            self.checker.obs, True, True, 0, True)

    def _previews(self):
        """With look-ahead, after a transfer: the state each action leads to, for the step
        after it, from the next clock on."""
        if not (self.moved and self.lookahead):
            return {}
        ahead = outcomes(self.checker.world)
        more = {f"preview{b}": s for b, (s, _, _) in enumerate(ahead)}
        more["preview_end"] = sum(end << b for b, (_, _, end) in enumerate(ahead))
        return more

    async def _clock(self, ctx):
        """One clock: the observation offered, the action and the record taken; False once
        a refused observation has been refused long enough."""
        dut, checker, params = self.dut, self.checker, self.params
        more = self._previews()
        self.moved = False
        if checker.actions == self.bad_state_at and self.pending:
            self.obs = (self.bad_state, self.obs[1], self.obs[2])
        a_ready, t_ready = self.action_rx.ready(), self.trace_rx.ready()
        more["action_ready"] = a_ready
        if self.trace:
            more["trace_ready"] = t_ready
        self._offer(self.obs, self.pending and self.hold == 0, **more)
        a_valid = ctx.get(dut.action.valid)
        a_payload = ctx.get(dut.action.payload) if a_valid else None
        a_moved = self.action_mon.clock(a_valid, a_ready, a_payload)
        self.action_rx.clock(a_valid, a_moved)
        if a_moved:         # the step commits; the environment answers in the same cycle
            self.obs = checker.act(a_payload)
            if checker.actions == self.bad_state_at:
                self.obs = (self.bad_state, self.obs[1], self.obs[2])
            self.moved = True
            self.pending = checker.actions < self.steps or not self.reset_done
            self.hold = self.stalls.randrange(4) if self.stalls else 0
            self._offer(self.obs, self.pending and self.hold == 0)
        if self.pending and self.hold == 0:
            if ctx.get(dut.obs.ready):
                assert self.refused is None, "the core took an observation outside the grid"
                self.pending = False
            elif self.refused is None and self.obs[0] >= params.n_states:
                self.refused = self.clocks
                with pytest.raises(ObservationError, match="outside the grid"):
                    checker.model.step(*self.obs)
        if self.trace:
            self._take_record(ctx, t_ready)
        await ctx.tick()
        self.clocks += 1
        self.hold = max(0, self.hold - 1)
        if self.refused is not None:
            assert ctx.get(dut.error) and ctx.get(dut.error_code) == ErrorCode.STATE
            if self.clocks > self.refused + 2 * params.n_states + 100:
                return False        # no step came of it
        else:
            assert not ctx.get(dut.error)
        if a_moved:
            self.progress = self.clocks
        elif self.clocks - self.progress > 1000:
            raise AssertionError(f"the core stopped answering at step {checker.steps}")
        return True

    def _take_record(self, ctx, t_ready):
        t_valid = ctx.get(self.dut.trace.valid)
        bits = ctx.get(self.record_bits) if t_valid else None
        t_moved = self.trace_mon.clock(t_valid, t_ready, bits)
        self.trace_rx.clock(t_valid, t_moved)
        if t_moved:
            rec = self.record_layout.from_bits(bits)
            self.checker.record(tuple(getattr(rec, f) for f in CORE_FIELDS))

    async def _check_memories(self, ctx):
        """The Q-table, the RP memory and the controller's outputs, against the model's."""
        dut, model = self.dut, self.checker.model
        for s in range(self.params.n_states):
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


def cosimulate(params, kind, nc, seed, steps, stalls=None, lookahead=False,
               receivers=("ready", "ready"), trace=True, bad_state_at=None, reset_in=None,
               mazes=None):
    """Run the core and the model side by side in the model's world (of ``mazes``, by
    default the six); check every step's action and record
    (:class:`sim.checker.Checker`) and the stream rules (:class:`sim.streams.StreamMonitor`),
    then the Q-table and the RP memory. Return the clocks taken (to the last record) and
    the model.

    With ``stalls`` (a :class:`random.Random`), the environment holds each observation back
    for 0 to 3 clocks. ``receivers`` are the modes (:data:`sim.streams.RECEIVER_MODES`) of
    the action's and the trace's receivers. With ``lookahead``, the core is built so and is
    given the state each action leads to. With ``bad_state_at``, that step's observation
    names a state outside the grid: the core must refuse it and raise ``error``. With
    ``reset_in`` (a state of the core's controller), the reset is raised for one clock the
    first time the controller is two clocks into that state (``RUN``: with an action
    offered), and a new run starts: ``steps`` records from then on must be its own."""
    run = _CoreRun(params, kind, nc, seed, steps, stalls, lookahead, receivers, trace,
                   bad_state_at, reset_in, mazes)
    simulate(run.top, run.bench)
    return run.clocks, run.checker.model
