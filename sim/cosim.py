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
    """Every output of the core, checked for X and Z bits each clock; the Q-table's
    read-back from the end of the first clear on (before it, rows not yet cleared are
    undefined). Drives the read-back addresses at random."""

    def __init__(self, dut, params, outputs, rng):
        self.dut, self.n, self.rng = dut, params.n_states, rng
        self.outputs = [(name, getattr(dut, name)) for name in outputs if name != "q_rb_data"]
        self.q_rb = dut.q_rb_data
        self.cleared = False

    def clock(self, step):
        dut = self.dut
        if not self.cleared and dut.obs__ready.value == 1:
            self.cleared = True
            self.outputs.append(("q_rb_data", self.q_rb))
        for name, handle in self.outputs:
            value = handle.value
            if not value.is_resolvable:
                raise AssertionError(f"step {step}: output {name} is {value}")
        dut.q_rb_addr.value = self.rng.randrange(self.n)
        dut.rp_rb_addr.value = self.rng.randrange(self.n)


async def run(dut, cfg, debug, window=None):
    """One configuration's run, from a reset; writes its traces and summary and returns the
    exception that ended it (a mismatch, a broken stream rule, a stopped core) or None.
    ``window`` (a :class:`sim.waves.Window`) opens and ends the waveform dump."""
    params = cfg.make_params()
    codec = Codec(params)
    coverage = Coverage(params)

    def new_checker(first):
        return Checker(params, cfg.learner, cfg.nc, cfg.seed,
                       corrupt_step=cfg.corrupt_step if first else None,
                       world=cfg.make_environment(params), coverage=coverage)

    checker = new_checker(True)
    finished = []               # the checkers of the runs a reset ended
    rng = random.Random(cfg.stall_seed)
    action_rx, trace_rx = (Receiver(mode, random.Random(rng.random()))
                           for mode in cfg.receivers())
    action_mon, trace_mon = StreamMonitor("action"), StreamMonitor("trace")
    timeout = cfg.timeout_clocks(params)
    resets = list(cfg.resets)
    fired = []
    codes = debug["fsm"] if resets else None
    xcheck = (_XCheck(dut, params, debug["outputs"], random.Random(cfg.stall_seed + 1))
              if cfg.x_check else None)

    if window is not None:
        window.clock(0, 0)      # a window from step 0 holds the reset and the clear too
    await reset_core(dut, cfg.learner, cfg.seed)

    obs_valid, obs_ready, obs_payload = dut.obs__valid, dut.obs__ready, dut.obs__payload
    action_valid, action_ready, action_payload = (dut.action__valid, dut.action__ready,
                                                  dut.action__payload)
    trace_valid, trace_ready, trace_payload = (dut.trace__valid, dut.trace__ready,
                                               dut.trace__payload)
    obs = checker.obs
    shown = None                # the observation on the payload lines
    valid = False               # what obs.valid is driven to
    readies = (True, True)      # what action.ready and trace.ready are driven to
    pending = True              # the observation is yet to be taken by the core
    hold = 0                    # clocks the environment still holds it back
    refused = None              # the cycle the bad observation was first offered
    in_reset = False            # rst is high for this clock
    done = 0                    # records checked by the finished checkers
    cycles = 0
    model_s = 0.0               # time spent in the model, the world and the checker
    last_step_cycle = 0
    mismatch = error = crash = None
    falling = FallingEdge(dut.clk)
    settle = Timer(1, unit="ns")
    start = time.perf_counter()
    try:
        while done + checker.steps < cfg.steps:
            await falling
            cycles += 1
            if window is not None:
                window.clock(done + checker.actions, done + checker.steps)
            if in_reset:        # the reset is over: a new run from the same seeds
                dut.rst.value = 0
                in_reset = False
                finished.append(checker)
                done += checker.steps
                checker = new_checker(False)
                obs, shown, pending, hold, refused = checker.obs, None, True, 0, None
                action_mon.reset()
                trace_mon.reset()
                last_step_cycle = cycles
            elif resets and checker.actions >= resets[0]["after"] \
                    and _aimed(dut, resets[0], codes):
                fired.append(resets.pop(0)["in"])
                dut.rst.value = 1
                obs_valid.value = 0
                valid = False
                await settle
                if 1 in (action_valid.value, trace_valid.value, obs_ready.value):
                    raise AssertionError(f"step {done + checker.steps}: a valid or ready is "
                                         f"high while rst is")
                in_reset = True
                continue
            if refused is None and cycles - last_step_cycle > timeout:
                raise AssertionError(
                    f"no step completed for {timeout} clocks at step {checker.steps} "
                    f"(controller state {dut.fsm_state.value})")
            if refused is not None:
                if dut.error.value != 1 or dut.error_code.value != ErrorCode.STATE.value:
                    raise AssertionError(f"the observation with state {obs[0]} was refused "
                                         f"but error is {dut.error.value}, code "
                                         f"{dut.error_code.value}")
                if cycles > refused + timeout:
                    error = ErrorCode.STATE.name
                    break       # refused for good; no step came of it
            elif dut.error.value == 1:
                raise AssertionError(f"error rose (code {dut.error_code.value}) with no bad "
                                     f"input")
            if xcheck is not None:
                xcheck.clock(done + checker.steps)
            now = (action_rx.ready(), trace_rx.ready())
            # obs.ready depends on action.ready and, for a bad state, on the payload: after
            # writing either, let the core's logic settle before reading it
            wait = now[0] != readies[0]
            if now != readies:
                action_ready.value, trace_ready.value = readies = now
            # `== 1`: before the first clocks after power-up some outputs are still X.
            a_valid = action_valid.value == 1
            a_payload = int(action_payload.value) if a_valid else None
            a_moved = action_mon.clock(a_valid, readies[0], a_payload)
            action_rx.clock(a_valid, a_moved)
            if a_moved:
                t0 = time.perf_counter()
                obs = checker.act(a_payload)
                model_s += time.perf_counter() - t0
                pending = done + checker.actions < cfg.steps or bool(resets)
                hold = rng.randrange(4) if cfg.stalls else 0
                if checker.actions == cfg.bad_state_at:
                    obs = (_bad_state(params, cfg.seed), obs[1], obs[2])
            t_valid = trace_valid.value == 1
            raw = trace_payload.value if t_valid else None
            if t_valid and not raw.is_resolvable:
                raise AssertionError(f"step {checker.steps}: the trace record has X or Z "
                                     f"bits: {raw}")
            t_payload = raw.to_unsigned() if t_valid else None
            t_moved = trace_mon.clock(t_valid, readies[1], t_payload)
            trace_rx.clock(t_valid, t_moved)
            if t_moved:
                t0 = time.perf_counter()
                checker.record(codec.unpack_trace(t_payload))
                model_s += time.perf_counter() - t0
                last_step_cycle = cycles
                if (done + checker.steps) % 5000 == 0:
                    dut._log.info(f"{done + checker.steps} of {cfg.steps} steps checked")
            offered = pending and hold == 0
            if offered and shown is not obs:
                wait |= obs[0] >= params.n_states
                obs_payload.value = codec.pack_obs(*obs)
                shown = obs
            if offered != valid:
                obs_valid.value = int(offered)
                valid = offered
            if offered:
                if wait:
                    await settle
                if obs_ready.value == 1:
                    if obs[0] >= params.n_states:
                        raise AssertionError(f"the core took an observation with state "
                                             f"{obs[0]}, outside the grid")
                    pending = False
                elif obs[0] >= params.n_states and refused is None:
                    if checker.actions != cfg.bad_state_at:
                        raise AssertionError(f"the environment gave state {obs[0]}, outside "
                                             f"the {params.rows}x{params.cols} grid")
                    refused = cycles
                    try:
                        checker.model.step(*obs)
                    except ObservationError:
                        pass
                    else:
                        raise AssertionError(f"the model took the observation with state "
                                             f"{obs[0]}, outside the grid")
            if hold:
                hold -= 1
    except AssertionError as e:     # a mismatch, a broken stream rule, X on an output, or
        mismatch = e                # the core stopped
    except Exception as e:          # the testbench or the model broke: neither the core's
        crash = e                   # fault nor a pass
    wall = time.perf_counter() - start
    dut.rst.value = 0
    finished.append(checker)
    os.makedirs(cfg.out_dir, exist_ok=True)
    hw = [r for c in finished for r in c.hw_records]
    model = [r for c in finished for r in c.model_records]
    write_trace(os.path.join(cfg.out_dir, "trace_core.tsv"), hw)
    write_trace(os.path.join(cfg.out_dir, "trace_model.tsv"), model)
    summary = _summary(cfg, hw, sum(c.world.total_reward for c in finished), cycles, wall,
                       mismatch, error)
    summary["testbench_error"] = f"{type(crash).__name__}: {crash}" if crash else None
    summary["model_and_checker_s"] = round(model_s, 3)
    summary["resets_fired"] = fired
    summary["coverage"] = dict(sorted((coverage.counts + run_bins(cfg, params, fired))
                                      .items()))
    write_atomic(os.path.join(cfg.out_dir, "summary.json"),
                 json.dumps(summary, indent=1) + "\n")
    return mismatch or crash


@cocotb.test()
async def six_maze_run(dut):
    """The core against the golden model, for each configuration given."""
    configs = CosimConfig.from_env()
    debug = json.loads(os.environ.get(DEBUG_ENV, "{}"))
    Clock(dut.clk, 10, unit="ns").start()
    failures = []
    window = Window.from_env(dut)       # the first configuration's run, when waves are on
    for i, cfg in enumerate(configs):
        failure = await run(dut, cfg, debug, window if i == 0 else None)
        if failure is not None:
            dut._log.error(f"{cfg.out_dir}: {failure}")
            failures.append(failure)
    if failures:
        raise failures[0]
