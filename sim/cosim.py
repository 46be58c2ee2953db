"""The cocotb testbench: the six-maze world drives the core's streams, the golden model runs
in lockstep, and every step's trace record is checked (see :mod:`sim.checker`).

The environment acts on the falling clock edge: it reads the action the core offers and, in
the same cycle, offers the next observation, so the core can take a step every clock.
"""

import json
import os
import random
import time

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import FallingEdge, RisingEdge, Timer

from hdl.core import LEARNER_CODES
from model.lfsr import seed_state
from model.trace import Event, FIELD_NAMES
from sim.checker import Checker
from sim.codec import Codec
from sim.config import CosimConfig

_EVENTS = FIELD_NAMES.index("events")


def _summary(cfg, checker, cycles, wall, mismatch):
    hw = checker.hw_records
    return {
        "simulator": os.environ.get("RP_COSIM_SIMULATOR", cocotb.SIM_NAME),
        "learner": cfg.learner, "nc": cfg.nc, "seed": cfg.seed, "steps": len(hw),
        "steps_requested": cfg.steps, "stalls": cfg.stalls,
        "total_reward": checker.world.total_reward,
        "rps": sum(1 for r in hw if r[_EVENTS] & Event.ADD),
        "cycles": cycles, "mismatches": int(mismatch is not None),
        "first_mismatch": str(mismatch).splitlines()[0] if mismatch else None,
        "wall_s": round(wall, 3), "steps_per_s": round(len(hw) / wall) if wall else None,
    }


async def start_core(dut, learner, seed):
    """Start the clock and reset the core, configured for ``learner`` and ``seed``."""
    dut.rst.value = 1
    dut.learner.value = LEARNER_CODES[learner]
    dut.seed.value = seed_state(seed)
    dut.obs__valid.value = 0
    dut.obs__payload.value = 0
    dut.action__ready.value = 1
    dut.trace__ready.value = 1
    Clock(dut.clk, 10, unit="ns").start()
    for _ in range(3):
        await RisingEdge(dut.clk)
    dut.rst.value = 0


@cocotb.test()
async def six_maze_run(dut):
    """The core against the golden model over a whole run."""
    cfg = CosimConfig.from_env()
    params = cfg.make_params()
    codec = Codec(params)
    checker = Checker(params, cfg.learner, cfg.nc, cfg.seed, corrupt_step=cfg.corrupt_step)
    rng = random.Random(cfg.stall_seed)

    await start_core(dut, cfg.learner, cfg.seed)

    obs_valid, obs_ready, obs_payload = dut.obs__valid, dut.obs__ready, dut.obs__payload
    action_valid, action_payload, trace_payload = (dut.action__valid, dut.action__payload,
                                                   dut.trace__payload)
    obs = checker.obs
    shown = None                # the observation on the payload lines
    valid = False               # what obs.valid is driven to
    pending = True              # the observation is yet to be taken by the core
    hold = 0                    # clocks the environment still holds it back
    cycles = 0
    model_s = 0.0               # time spent in the model, the world and the checker
    last_step_cycle = 0
    mismatch = None
    falling = FallingEdge(dut.clk)
    start = time.perf_counter()
    try:
        while checker.steps < cfg.steps:
            await falling
            cycles += 1
            if cycles - last_step_cycle > cfg.timeout_clocks_per_step:
                raise AssertionError(
                    f"the core gave no action for {cfg.timeout_clocks_per_step} clocks at "
                    f"step {checker.steps} (controller state {dut.fsm_state.value})")
            if cfg.stalls:
                ready = rng.random() < 0.7
                dut.action__ready.value = ready
                dut.trace__ready.value = rng.random() < 0.8
                await Timer(1, unit="ns")
            else:
                ready = True
            offered = pending and hold == 0
            # `== 1`: before the first clocks after power-up some outputs are still X.
            taken = offered and obs_ready.value == 1
            if action_valid.value == 1 and ready:
                raw = trace_payload.value
                if not raw.is_resolvable:
                    raise AssertionError(f"step {checker.steps}: the trace record has X or Z "
                                         f"bits: {raw}")
                action = int(action_payload.value)
                t0 = time.perf_counter()
                obs = checker.check(codec.unpack_trace(raw.to_unsigned()), action)
                model_s += time.perf_counter() - t0
                last_step_cycle = cycles
                if checker.steps % 5000 == 0:
                    dut._log.info(f"{checker.steps} of {cfg.steps} steps checked")
                assert not taken, "an observation was taken while the step was in flight"
                pending = checker.steps < cfg.steps
                hold = rng.randrange(4) if cfg.stalls else 0
                offered = pending and hold == 0
                taken = offered and obs_ready.value == 1
            if offered and shown is not obs:
                obs_payload.value = codec.pack_obs(*obs)
                shown = obs
            if taken:
                pending = False
            if offered != valid:
                obs_valid.value = int(offered)
                valid = offered
            if hold:
                hold -= 1
    except Exception as e:      # a mismatch, or the core stopped: report, then fail
        mismatch = e
    wall = time.perf_counter() - start
    os.makedirs(cfg.out_dir, exist_ok=True)
    checker.write_traces(os.path.join(cfg.out_dir, "trace_core.tsv"),
                         os.path.join(cfg.out_dir, "trace_model.tsv"))
    summary = _summary(cfg, checker, cycles, wall, mismatch)
    summary["model_and_checker_s"] = round(model_s, 3)
    with open(os.path.join(cfg.out_dir, "summary.json"), "w", encoding="utf-8") as f:
        json.dump(summary, f, indent=1)
        f.write("\n")
    if mismatch is not None:
        raise mismatch
