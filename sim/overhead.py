"""What the cosimulation's clock costs without the model: a cocotb test that only waits for
falling edges, and one that also reads and writes what the testbench reads and writes each
clock. For ``benchmarks/cosim_speed.py``; the number of clocks comes from
``RP_OVERHEAD_CLOCKS``."""

import json
import os
import time

import cocotb
from cocotb.triggers import FallingEdge

from sim.cosim import start_core


async def _start(dut):
    await start_core(dut, "rp", 0)
    return int(os.environ["RP_OVERHEAD_CLOCKS"])


def _report(name, clocks, wall):
    path = os.path.join(os.getcwd(), f"overhead_{name}.json")
    with open(path, "w", encoding="utf-8") as f:
        json.dump({"clocks": clocks, "wall_s": wall}, f)


@cocotb.test()
async def edges_only(dut):
    """Await one falling edge per clock, nothing else."""
    clocks = await _start(dut)
    falling = FallingEdge(dut.clk)
    start = time.perf_counter()
    for _ in range(clocks):
        await falling
    _report("edges", clocks, time.perf_counter() - start)


@cocotb.test()
async def edges_and_signals(dut):
    """Also read the action, readiness and trace record and write an observation."""
    clocks = await _start(dut)
    falling = FallingEdge(dut.clk)
    obs_valid, obs_ready, obs_payload = dut.obs__valid, dut.obs__ready, dut.obs__payload
    action_valid, action_payload, trace_payload = (dut.action__valid, dut.action__payload,
                                                   dut.trace__payload)
    start = time.perf_counter()
    for i in range(clocks):
        await falling
        _ = obs_ready.value == 1
        if action_valid.value == 1:
            _ = trace_payload.value.to_unsigned()
            _ = int(action_payload.value)
        obs_payload.value = 20
        obs_valid.value = i & 1
    _report("signals", clocks, time.perf_counter() - start)
