"""The cocotb testbench: an environment (the maze world, or random observations) drives the
core's streams, the golden model runs in lockstep, and every step's trace record is checked
(see :mod:`sim.checker`).

The environment acts on the falling clock edge: it reads the action the core offers and, in
the same cycle, offers the next observation, so the core can take a step every clock. One
simulation runs one or more configurations (:class:`sim.config.CosimConfig`) one after
another, each from a reset; a configuration may also reset the core in the middle of its
run, aimed at a state of the core's controller (``resets``).
"""

import json
import os
import random
import time

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import FallingEdge, RisingEdge, Timer

from hdl.core.learner_core import LEARNER_CODES, ErrorCode
from model.learner import ObservationError
from model.lfsr import seed_state
from model.output import write_atomic
from model.trace import Event, FIELD_NAMES, write_trace
from sim.checker import Checker
from sim.codec import Codec
from sim.config import DEBUG_ENV, CosimConfig
from sim.coverage import Coverage, run_bins
from sim.streams import Receiver, StreamMonitor
from sim.waves import Window

__all__ = ["start_core", "reset_core", "six_maze_run"]

_EVENTS = FIELD_NAMES.index("events")


def _summary(cfg, records, total_reward, cycles, wall, mismatch, error):
    return {
        "simulator": os.environ.get("RP_COSIM_SIMULATOR", cocotb.SIM_NAME),
        "learner": cfg.learner, "nc": cfg.nc, "seed": cfg.seed, "steps": len(records),
        "steps_requested": cfg.steps, "stalls": cfg.stalls,
        "receivers": dict(zip(("action", "trace"), cfg.receivers())),
        "environment": "random" if cfg.random_observations is not None else "world",
        "total_reward": total_reward,
        "rps": sum(1 for r in records if r[_EVENTS] & Event.ADD),
        "cycles": cycles, "mismatches": int(mismatch is not None),
        "first_mismatch": str(mismatch).splitlines()[0] if mismatch else None,
        "error": error,
        "wall_s": round(wall, 3), "steps_per_s": round(len(records) / wall) if wall else None,
    }


async def reset_core(dut, learner, seed):
    """Hold the core in reset for three clocks, configured for ``learner`` and ``seed``."""
    dut.rst.value = 1
    dut.learner.value = LEARNER_CODES[learner]
    dut.seed.value = seed_state(seed)
    dut.obs__valid.value = 0
    dut.obs__payload.value = 0
    dut.action__ready.value = 1
    dut.trace__ready.value = 1
    dut.q_rb_addr.value = 0
    dut.rp_rb_addr.value = 0
    for _ in range(3):
        await RisingEdge(dut.clk)
    dut.rst.value = 0


async def start_core(dut, learner, seed):
    """Start the clock and reset the core, configured for ``learner`` and ``seed``."""
    Clock(dut.clk, 10, unit="ns").start()
    await reset_core(dut, learner, seed)


def _bad_state(params, seed):
    """A state the observation's field holds and the grid does not."""
    spare = (1 << params.state_bits) - params.n_states
    return params.n_states + seed % spare


def _aimed(dut, point, codes):
    """Whether the core is where the reset ``point`` aims, on this clock."""
    where = point["in"]
    if where == "ANY":
        return True
    if int(dut.fsm_state.value) != codes[where]:
        return False
    if where == "RUN":
        return dut.action__valid.value == 1
    if where == "RESUME":
        return True
    return int(dut.scan.value) == point.get("at", 2)


class _XCheck:
    """Every output of the core, checked for X and Z bits each clock, and both read-back
    words 0 one clock after an address past the grid. Drives the read-back addresses as
    ``read_back`` says (:class:`sim.config.CosimConfig`)."""

    def __init__(self, dut, params, outputs, rng, read_back="random"):
        self.dut, self.n, self.rng = dut, params.n_states, rng
        self.span = 1 << params.state_bits
        self.read_back = read_back
        self.outputs = [(name, getattr(dut, name)) for name in outputs]
        self.words = (("q_rb_data", dut.q_rb_data), ("rp_rb_data", dut.rp_rb_data))
        self.addresses = None       # the addresses driven on the last clock
        self.clocks = 0

    def clock(self, step):
        dut = self.dut
        for name, handle in self.outputs:
            value = handle.value
            if not value.is_resolvable:
                raise AssertionError(f"step {step}: output {name} is {value}")
        for (name, handle), address in zip(self.words, self.addresses or ()):
            if address >= self.n and handle.value.to_unsigned() != 0:
                raise AssertionError(f"step {step}: {name} is {handle.value} one clock "
                                     f"after address {address}, past the grid")
        if self.read_back == "random":
            q_addr, rp_addr = self.rng.randrange(self.n), self.rng.randrange(self.n)
        elif self.read_back == "sweep":
            q_addr = self.clocks % self.span
            rp_addr = (self.clocks + self.span // 2) % self.span
        else:
            q_addr = rp_addr = self.read_back
        self.clocks += 1
        # (set now, they are taken on the next rising edge: the next clock sees the words)
        dut.q_rb_addr.value, dut.rp_rb_addr.value = self.addresses = (q_addr, rp_addr)


class _Run:
    """One configuration's run, clock by clock: the environment, the receivers and the
    monitors, the golden model's checker of the run since the last reset, and what the
    testbench drives and has seen."""

    def __init__(self, dut, cfg, debug, window):
        self.dut, self.cfg, self.window = dut, cfg, window
        self.params = params = cfg.make_params()
        self.codec = Codec(params)
        self.coverage = Coverage(params)
        self.checker = self._new_checker(True)
        self.finished = []          # the checkers of the runs a reset ended
        self.rng = rng = random.Random(cfg.stall_seed)
        self.action_rx, self.trace_rx = (Receiver(mode, random.Random(rng.random()))
                                         for mode in cfg.receivers())
        self.action_mon, self.trace_mon = StreamMonitor("action"), StreamMonitor("trace")
        self.timeout = cfg.timeout_clocks(params)
        self.resets = list(cfg.resets)
        self.fired = []
        self.codes = debug["fsm"] if self.resets else None
        self.xcheck = (_XCheck(dut, params, debug["outputs"],
                               random.Random(cfg.stall_seed + 1), cfg.read_back)
                       if cfg.x_check else None)

        self.obs_valid, self.obs_ready, self.obs_payload = (dut.obs__valid, dut.obs__ready,
                                                            dut.obs__payload)
        self.action_valid, self.action_ready, self.action_payload = (
            dut.action__valid, dut.action__ready, dut.action__payload)
        self.trace_valid, self.trace_ready, self.trace_payload = (
            dut.trace__valid, dut.trace__ready, dut.trace__payload)
        self.obs = self.checker.obs
        self.shown = None           # the observation on the payload lines
        self.valid = False          # what obs.valid is driven to
        self.readies = (True, True)  # what action.ready and trace.ready are driven to
        self.pending = True         # the observation is yet to be taken by the core
        self.hold = 0               # clocks the environment still holds it back
        self.refused = None         # the cycle the bad observation was first offered
        self.in_reset = False       # rst is high for this clock
        self.done = 0               # records checked by the finished checkers
        self.cycles = 0
        self.model_s = 0.0          # time spent in the model, the world and the checker
        self.last_step_cycle = 0
        self.mismatch = self.error = self.crash = None
        self.falling = FallingEdge(dut.clk)
        self.settle = Timer(debug.get("settle_ps", 1000), unit="ps")
        self.settle_always = debug.get("settle_always", False)    # a netlist with delays

    def _new_checker(self, first):
        cfg = self.cfg
        return Checker(self.params, cfg.learner, cfg.nc, cfg.seed,
                       corrupt_step=cfg.corrupt_step if first else None,
                       world=cfg.make_environment(self.params), coverage=self.coverage)

    async def clock(self):
        """One falling edge of the clock; False once the run is over (an observation
        refused for good)."""
        self.cycles += 1
        checker = self.checker
        if self.window is not None:
            self.window.clock(self.done + checker.actions, self.done + checker.steps)
        if self.in_reset:
            self._after_reset()
        elif self.resets and checker.actions >= self.resets[0]["after"] \
                and _aimed(self.dut, self.resets[0], self.codes):
            await self._reset()
            return True
        if not self._check_progress():
            return False
        if self.xcheck is not None:
            self.xcheck.clock(self.done + self.checker.steps)
        wait = self._drive_readies()
        self._take_action()
        self._take_record()
        await self._offer_observation(wait)
        if self.hold:
            self.hold -= 1
        return True

    def _after_reset(self):
        """The reset is over: a new run from the same seeds."""
        self.dut.rst.value = 0
        self.in_reset = False
        self.finished.append(self.checker)
        self.done += self.checker.steps
        self.checker = self._new_checker(False)
        self.obs, self.shown, self.pending, self.hold, self.refused = (self.checker.obs, None,
                                                                       True, 0, None)
        self.action_mon.reset()
        self.trace_mon.reset()
        self.last_step_cycle = self.cycles

    async def _reset(self):
        """The next reset of the configuration, where it aims: no valid and no ready may be
        high while ``rst`` is."""
        self.fired.append(self.resets.pop(0)["in"])
        self.dut.rst.value = 1
        self.obs_valid.value = 0
        self.valid = False
        await self.settle
        if 1 in (self.action_valid.value, self.trace_valid.value, self.obs_ready.value):
            raise AssertionError(f"step {self.done + self.checker.steps}: a valid or ready "
                                 f"is high while rst is")
        self.in_reset = True

    def _check_progress(self):
        """A step within the timeout, ``error`` raised exactly for a refused observation;
        False once a refused observation has been refused for good."""
        dut, timeout = self.dut, self.timeout
        if self.refused is None and self.cycles - self.last_step_cycle > timeout:
            raise AssertionError(
                f"no step completed for {timeout} clocks at step {self.checker.steps} "
                f"(controller state {dut.fsm_state.value})")
        if self.refused is not None:
            if dut.error.value != 1 or dut.error_code.value != ErrorCode.STATE.value:
                raise AssertionError(f"the observation with state {self.obs[0]} was refused "
                                     f"but error is {dut.error.value}, code "
                                     f"{dut.error_code.value}")
            if self.cycles > self.refused + timeout:
                self.error = ErrorCode.STATE.name
                return False    # refused for good; no step came of it
        elif dut.error.value == 1:
            raise AssertionError(f"error rose (code {dut.error_code.value}) with no bad "
                                 f"input")
        return True

    def _drive_readies(self):
        """The receivers' readies for this clock; whether obs.ready must settle before it
        is read (it depends on action.ready)."""
        now = (self.action_rx.ready(), self.trace_rx.ready())
        # obs.ready depends on action.ready and, for a bad state, on the payload: after
        # writing either, let the core's logic settle before reading it
        wait = now[0] != self.readies[0] or self.settle_always
        if now != self.readies:
            self.action_ready.value, self.trace_ready.value = self.readies = now
        return wait

    def _take_action(self):
        """The action, if it moves on this clock: the model's world answers it."""
        cfg, checker = self.cfg, self.checker
        # `== 1`: before the first clocks after power-up some outputs are still X.
        a_valid = self.action_valid.value == 1
        a_payload = int(self.action_payload.value) if a_valid else None
        a_moved = self.action_mon.clock(a_valid, self.readies[0], a_payload)
        self.action_rx.clock(a_valid, a_moved)
        if not a_moved:
            return
        t0 = time.perf_counter()
        self.obs = checker.act(a_payload)
        self.model_s += time.perf_counter() - t0
        self.pending = self.done + checker.actions < cfg.steps or bool(self.resets)
        self.hold = self.rng.randrange(4) if cfg.stalls else 0
        if checker.actions == cfg.bad_state_at:
            self.obs = (_bad_state(self.params, cfg.seed), self.obs[1], self.obs[2])

    def _take_record(self):
        """The trace record, if it moves on this clock: checked against the model's."""
        checker = self.checker
        t_valid = self.trace_valid.value == 1
        raw = self.trace_payload.value if t_valid else None
        if t_valid and not raw.is_resolvable:
            raise AssertionError(f"step {checker.steps}: the trace record has X or Z "
                                 f"bits: {raw}")
        t_payload = raw.to_unsigned() if t_valid else None
        t_moved = self.trace_mon.clock(t_valid, self.readies[1], t_payload)
        self.trace_rx.clock(t_valid, t_moved)
        if not t_moved:
            return
        t0 = time.perf_counter()
        checker.record(self.codec.unpack_trace(t_payload))
        self.model_s += time.perf_counter() - t0
        self.last_step_cycle = self.cycles
        if (self.done + checker.steps) % 5000 == 0:
            self.dut._log.info(f"{self.done + checker.steps} of {self.cfg.steps} steps "
                               f"checked")

    async def _offer_observation(self, wait):
        """The observation offered (unless held back), and whether the core takes it; a
        state outside the grid must be refused by the core and by the model."""
        obs, n = self.obs, self.params.n_states
        offered = self.pending and self.hold == 0
        if offered and self.shown is not obs:
            wait |= obs[0] >= n
            self.obs_payload.value = self.codec.pack_obs(*obs)
            self.shown = obs
        if offered != self.valid:
            self.obs_valid.value = int(offered)
            self.valid = offered
        if not offered:
            return
        if wait:
            await self.settle
        if self.obs_ready.value == 1:
            if obs[0] >= n:
                raise AssertionError(f"the core took an observation with state "
                                     f"{obs[0]}, outside the grid")
            self.pending = False
        elif obs[0] >= n and self.refused is None:
            if self.checker.actions != self.cfg.bad_state_at:
                raise AssertionError(f"the environment gave state {obs[0]}, outside "
                                     f"the {self.params.rows}x{self.params.cols} grid")
            self.refused = self.cycles
            try:
                self.checker.model.step(*obs)
            except ObservationError:
                pass
            else:
                raise AssertionError(f"the model took the observation with state "
                                     f"{obs[0]}, outside the grid")

    def write_outputs(self, wall):
        """Both traces and ``summary.json`` in the configuration's folder."""
        cfg, finished = self.cfg, self.finished + [self.checker]
        os.makedirs(cfg.out_dir, exist_ok=True)
        hw = [r for c in finished for r in c.hw_records]
        model = [r for c in finished for r in c.model_records]
        write_trace(os.path.join(cfg.out_dir, "trace_core.tsv"), hw)
        write_trace(os.path.join(cfg.out_dir, "trace_model.tsv"), model)
        summary = _summary(cfg, hw, sum(c.world.total_reward for c in finished), self.cycles,
                           wall, self.mismatch, self.error)
        crash = self.crash
        summary["testbench_error"] = f"{type(crash).__name__}: {crash}" if crash else None
        summary["model_and_checker_s"] = round(self.model_s, 3)
        summary["resets_fired"] = self.fired
        summary["coverage"] = dict(sorted((self.coverage.counts
                                           + run_bins(cfg, self.params, self.fired)).items()))
        write_atomic(os.path.join(cfg.out_dir, "summary.json"),
                     json.dumps(summary, indent=1) + "\n")


async def run(dut, cfg, debug, window=None):
    """One configuration's run, from a reset; writes its traces and summary and returns the
    exception that ended it (a mismatch, a broken stream rule, a stopped core) or None.
    ``window`` (a :class:`sim.waves.Window`) opens and ends the waveform dump."""
    bench = _Run(dut, cfg, debug, window)
    if window is not None:
        window.clock(0, 0)      # a window from step 0 holds the reset and the clear too
    await reset_core(dut, cfg.learner, cfg.seed)
    start = time.perf_counter()
    try:
        while bench.done + bench.checker.steps < cfg.steps:
            await bench.falling
            if not await bench.clock():
                break
    except AssertionError as e:     # a mismatch, a broken stream rule, X on an output, or
        bench.mismatch = e          # the core stopped
    except Exception as e:          # the testbench or the model broke: neither the core's
        bench.crash = e             # fault nor a pass
    wall = time.perf_counter() - start
    dut.rst.value = 0
    bench.write_outputs(wall)
    return bench.mismatch or bench.crash


@cocotb.test()
async def six_maze_run(dut):
    """The core against the golden model, for each configuration given."""
    configs = CosimConfig.from_env()
    debug = json.loads(os.environ.get(DEBUG_ENV, "{}"))
    Clock(dut.clk, debug.get("clock_ps", 10_000), unit="ps").start()
    failures = []
    window = Window.from_env(dut)       # the first configuration's run, when waves are on
    for i, cfg in enumerate(configs):
        failure = await run(dut, cfg, debug, window if i == 0 else None)
        if failure is not None:
            dut._log.error(f"{cfg.out_dir}: {failure}")
            failures.append(failure)
    if failures:
        raise failures[0]
