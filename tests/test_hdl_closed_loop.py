"""The closed loop (core and hardware world) under Amaranth's simulator against the golden
model stepping the world's reference; and the synthesis harnesses and report parsers (the
synthesis itself is not run here: ``python -m flow.synth``)."""

import json
import re

import pytest
from amaranth.hdl import Const, Module, Signal
from amaranth.sim import Simulator

from flow import synth
from flow.synth_harness import DESIGNS, design_verilog, fold
from flow.synth_report import (is_clock, parse_nextpnr_log, parse_nextpnr_report, parse_yosys_stat,
                               summarize, summary_markdown)
from hdl.core.learner_core import LEARNER_CODES, step_burst_cycles
from hdl.world.closed_loop import ClosedLoop, loop_cycles
from hdl.world.reference import WorldReference, world_seed_state
from model.learner import Learner
from model.lfsr import seed_state
from model.params import Params
from model.trace import FIELD_NAMES, Event, TraceRecord
from step_reference import SMALL, SMALL_MAZES

BUSY = Params(trial_limit=30, success_run=2, rp_slots=2)


def golden(params, kind, nc, seed, steps, mazes=None):
    """The model's records of a run in :class:`WorldReference`, as :func:`model.run.run`
    makes them (the maze is the one active at the step)."""
    agent = Learner(params, kind, "fixed", seed, trace=True)
    world = WorldReference(nc, seed, params.trial_limit, mazes)
    obs = world.observe()
    active = []
    for _ in range(steps):
        active.append(world.maze)
        obs = world.step(agent.step(*obs))
    return [TraceRecord(r[0], mz, *r[2:]) for r, mz in zip(agent.records, active)], agent


def run_loop(params, kind, nc, seed, steps, mazes=None):
    """The closed loop's trace records and the clocks it took for ``steps`` steps."""
    dut = ClosedLoop(params, nc, mazes)
    out = {"records": []}

    async def bench(ctx):
        ctx.set(dut.learner, LEARNER_CODES[kind])
        ctx.set(dut.seed, seed_state(seed))
        ctx.set(dut.world_seed, world_seed_state(seed))
        clocks = 0
        while len(out["records"]) < steps:
            if ctx.get(dut.trace.valid):
                rec = ctx.get(dut.trace.payload)
                out["records"].append(TraceRecord(*(getattr(rec, f) for f in FIELD_NAMES)))
            await ctx.tick()
            clocks += 1
            assert clocks < 40 * steps + 1000, "the loop stopped"
        out["clocks"] = clocks

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    return out["records"], out["clocks"]


@pytest.mark.parametrize("kind,long_run,quick_run", [
    # (params, nc, seed, steps, mazes) of each tier. rp: every RP event happens, by step
    # 2315 of the long run and by step 76 of the quick one, in the small world; ppc: a PPC
    # and a maze switch, by step 91 of the quick run (nc 30); q: a maze switch (step 21)
    ("rp", (BUSY, 200, 8, 3000, None), (SMALL, 10, 87, 80, SMALL_MAZES)),
    ("ppc", (BUSY, 300, 3, 2000, None), (BUSY, 30, 3, 100, None)),
    ("q", (Params(), 250, 3, 2000, None), (Params(), 20, 3, 60, None)),
], ids=["rp", "ppc", "q"])
def test_closed_loop_trace_is_the_golden_run(kind, long_run, quick_run, tier):
    params, nc, seed, steps, mazes = tier.pick(quick=quick_run, long=long_run)
    got, clocks = run_loop(params, kind, nc, seed, steps, mazes)
    want, agent = golden(params, kind, nc, seed, steps, mazes)
    assert len(got) == steps
    for t, (g, w) in enumerate(zip(got, want)):
        assert g == w, (t, g, w)
    assert len({r.maze for r in want}) > 1
    if kind == "rp":
        assert all(agent.event_counts), agent.event_counts
    if kind == "ppc":
        assert agent.event_counts[Event.NAMES.index("ppc")]
    # one step per clock after the clear (the world starts meanwhile), but for the first
    # observation's read and figures, the bursts, and the trace buffer's clock
    bursts = sum(step_burst_cycles(params, r.events, lookahead=True) for r in want)
    assert clocks == params.n_states + 4 + steps + bursts
    assert clocks == loop_cycles(params, [r.events for r in want])


# -- synthesis helpers (no tools run) -------------------------------------------------------

@pytest.mark.parametrize("design", list(DESIGNS))
def test_harnesses_convert_to_verilog(design):
    text = design_verilog(design, Params(), nc=100)
    top = text[text.index("module top("):]
    top = top[:top.index("endmodule")]
    pins = 0
    for mo in re.finditer(r"^\s*(?:input|output)\s+(?:\[(\d+):0\]\s+)?\w+;", top, re.M):
        pins += int(mo.group(1)) + 1 if mo.group(1) else 1
    assert pins <= 39            # fits the UP5K's sg48 (39 user IOs), clock and reset included
    assert design_verilog(design, Params(), nc=100, harness=False).count("module ") > 3


def test_fold_keeps_every_bit():
    m = Module()
    x = Signal(11)
    y = Signal(4)
    m.d.comb += y.eq(fold(x, 4))
    sim = Simulator(m)
    seen = {}

    async def bench(ctx):
        for i in range(11):
            ctx.set(x, 1 << i)
            seen[i] = ctx.get(y)
        ctx.set(x, Const(0b111, 11))
        seen["three"] = ctx.get(y)

    sim.add_testbench(bench)
    sim.run()
    assert [seen[i] for i in range(11)] == [1 << (i % 4) for i in range(11)]
    assert seen["three"] == 0b111


NEXTPNR_REPORT = {
    "fmax": {"$glbnet$clk$TRELLIS_IO_IN": {"achieved": 17.8884, "constraint": 50}},
    "utilization": {"TRELLIS_COMB": {"used": 3034, "available": 24288},
                    "TRELLIS_FF": {"used": 543, "available": 24288},
                    "DP16KD": {"used": 0, "available": 56},
                    "MULT18X18D": {"used": 2, "available": 28}},
    "critical_paths": [
        {"from": "<async>", "to": "<async>", "path": [
            {"type": "source", "delay": 0, "from": {"cell": "a", "port": "O"},
             "to": {"cell": "a", "port": "O"}}]},
        {"from": "posedge $glbnet$clk$TRELLIS_IO_IN", "to": "posedge $glbnet$clk$TRELLIS_IO_IN",
         "path": [
             {"type": "clk-to-q", "delay": 0.5, "from": {"cell": "core.s_end_TRELLIS_FF_Q",
                                                         "port": "Q"},
              "to": {"cell": "core.s_end_TRELLIS_FF_Q", "port": "Q"}},
             {"type": "routing", "delay": 1.0, "from": {"cell": "core.s_end_TRELLIS_FF_Q",
                                                        "port": "Q"},
              "to": {"cell": "x_LUT4", "port": "A"}},
             {"type": "logic", "delay": 0.25, "from": {"cell": "x_LUT4", "port": "A"},
              "to": {"cell": "x_LUT4", "port": "Z"}},
             {"type": "setup", "delay": 0.1, "from": {"cell": "core.prev_q$x", "port": "DI"},
              "to": {"cell": "core.prev_q$x", "port": "DI"}}]},
    ],
}


def test_nextpnr_report_is_parsed():
    r = parse_nextpnr_report(json.dumps(NEXTPNR_REPORT), "ecp5")
    assert r["util"] == {"luts": (3034, 24288), "ffs": (543, 24288), "brams": (0, 56),
                         "dsps": (2, 28)}
    assert r["fmax_mhz"] == pytest.approx(17.8884) and r["constraint_mhz"] == 50
    assert r["path"]["from"] == "core.s_end" and r["path"]["to"] == "core.prev_q"
    assert r["path"]["delay_ns"] == pytest.approx(1.85) and r["path"]["levels"] == 1


def test_nextpnr_log_is_parsed():
    log = ("Info: Max frequency for clock '$PACKER_GND_NET_$glb_clk': 386.40 MHz (PASS)\n"
           "Info: Max frequency for clock    'clk$SB_IO_IN_$glb_clk': 9.61 MHz (FAIL)\n"
           "Warning: Max frequency for clock    'clk$SB_IO_IN_$glb_clk': 9.29 MHz (FAIL)\n")
    assert parse_nextpnr_log(log) == 9.29
    assert parse_nextpnr_log("nothing") is None
    assert is_clock("posedge $glbnet$clk$TRELLIS_IO_IN")
    assert not is_clock("$PACKER_GND_NET_$glb_clk")


def test_yosys_stat_and_summary():
    stat = parse_yosys_stat(json.dumps({"modules": {"\\top": {
        "num_cells": 7, "num_cells_by_type": {"SB_LUT4": 4, "SB_DFFE": 2, "SB_RAM40_4K": 1}}}}))
    assert stat == {"cells": 7, "by_type": {"SB_LUT4": 4, "SB_DFFE": 2, "SB_RAM40_4K": 1}}
    pnr = {"util": {"luts": (5, 5280)}, "fmax_mhz": 20.0, "constraint_mhz": 50,
           "path": {"from": "a", "to": "b", "delay_ns": 50.0}}
    e = summarize("closed_loop", "ice40-up5k", stat, pnr)
    assert (e["luts"], e["ffs"], e["brams"], e["dsps"], e["fmax_mhz"]) == (4, 2, 1, 0, 20.0)
    assert e["steps_per_s"] == 20_000_000
    gates = summarize("core", "gates", parse_yosys_stat(
        {"design": {"num_cells": 3, "num_cells_by_type": {"$_AND_": 2, "$_DFF_P_": 1}}}))
    assert gates["cells"] == 3 and gates["ffs"] == 1
    table = summary_markdown([e, gates])
    assert "| closed_loop | iCE40 UP5K (sg48) | 4 | 5 / 5280 | 2 | 1 | 0 | 20.0 |" in table
    assert "20.0 M steps/s" in table


def test_placement_out_of_cells_is_a_result(tmp_path):
    out = tmp_path / "pnr.out"
    out.write_text("Warning: No PCF file specified\nERROR: Unable to place cell 'x_LC', no BELs "
                   "remaining to implement cell type 'ICESTORM_LC'\n1 warning, 1 error\n")
    assert synth.does_not_fit(str(out)) == "no ICESTORM_LC left"
    out.write_text("ERROR: something else\n")
    assert synth.does_not_fit(str(out)) is None
    assert synth.does_not_fit(str(tmp_path / "missing")) is None
