"""The LSI flow (flow.asic): reading the tools' outputs, stored from a run of the small
design (tests/data/asic: qflow, OpenSTA, magic and netgen on the LFSR alone), the flow's own
pieces, and, where Debian's qflow, OSU cells and OpenSTA are installed, the small design
through the whole flow and a short gate-level run of the core against the golden model."""

import json
import re
import shutil
import subprocess
from collections import Counter
from pathlib import Path

import pytest

from flow.asic import activity, reports, timing, tools
from flow.asic import netlist as gates
from flow.asic import power_parts, summary
from flow.asic.designs import DESIGNS, design_params, design_verilog, plain_names
from flow.asic.run import internal_timing
from model.params import ParamError
from sim import gate_level

DATA = Path(__file__).parent / "data" / "asic"
HAVE_TOOLS = tools.tools_present()
needs_tools = pytest.mark.skipif(not HAVE_TOOLS, reason="Debian's qflow, qflow-tech-osu018 "
                                 "and opensta are not installed (make asic installs them)")


# -- names ---------------------------------------------------------------------------------

def test_plain_names_renames_every_escaped_identifier():
    text = ("module m(a);\n  wire \\trace__payload.end ;\n  wire \\end ;\n  wire \\q$12 ;\n"
            "  wire q_12;\n  assign \\trace__payload.end  = \\end ;\n"
            "  assign \\q$12  = a;\nendmodule\n")
    out = plain_names(text)
    assert "\\" not in out
    assert "wire trace__payload_end ;" in out
    assert "wire n_end ;" in out                       # a keyword gets n_ before it
    assert "wire q_12_1 ;" in out and "wire q_12;" in out   # a taken name gets a number
    assert "assign trace__payload_end  = n_end ;" in out    # the same name each time


@pytest.mark.skipif(shutil.which("iverilog") is None, reason="no Icarus Verilog")
def test_core_with_plain_names_compiles_with_its_ports(tmp_path):
    params = design_params("core-small")
    text, ports = design_verilog("core-small", params)
    assert "\\" not in text
    assert ports["trace__payload"][0] == "output" and ports["obs__payload"][0] == "input"
    (tmp_path / "core.v").write_text(text)
    run = subprocess.run(["iverilog", "-o", str(tmp_path / "a"), str(tmp_path / "core.v")],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


def test_design_params_refuses_bad_input():
    assert design_params("core-small").q_width == 16
    assert design_params("core").q_width == 24
    with pytest.raises(ParamError, match="design 'chip'"):
        design_params("chip")
    with pytest.raises(ParamError, match="q_width"):
        design_params("core", ["q_width=1"])


# -- the tools' outputs ----------------------------------------------------------------------

def _netlist():
    return (DATA / "gates_synthesized.v").read_text()


def test_netlist_census_agrees_with_the_blif():
    blif = (DATA / "lfsr.blif").read_text()
    kinds = Counter(re.findall(r"^\.gate\s+(\w+)", blif, re.MULTILINE))
    areas = {k: 2.0 for k in kinds}
    census = reports.check_netlist(blif, _netlist(), (DATA / "synth.log").read_text(), areas)
    assert census["by_kind"] == dict(sorted(kinds.items()))
    assert census["cells"] == sum(kinds.values()) == 216
    assert census["flip_flops"] == kinds["DFFPOSX1"] == 31      # the LFSR's 31 bits
    assert census["area_um2"] == 2.0 * 216
    assert census["yosys_cells"] + census["fanout_buffers"] == census["cells"]
    assert census["yosys_cells"] == int(re.findall(r"Number of cells:\s+(\d+)",
                                                   (DATA / "synth.log").read_text())[-1])


def test_a_netlist_cut_short_is_refused():
    blif = (DATA / "lfsr.blif").read_text()
    areas = {k: 1.0 for k in re.findall(r"^\.gate\s+(\w+)", blif, re.MULTILINE)}
    log = (DATA / "synth.log").read_text()
    netlist = _netlist()
    cut = netlist[:len(netlist) // 2] + "\nendmodule\n"
    with pytest.raises(tools.FlowError, match="stopped reading it early"):
        reports.check_netlist(blif, cut, log, areas)
    # a net that a reader takes for .end: the BLIF's text goes on after it
    lines = blif.splitlines()
    early = "\n".join(lines[:20] + [".end"] + lines[20:]) + "\n"
    with pytest.raises(tools.FlowError, match="ends early"):
        reports.check_netlist(early, netlist, log, areas)


def test_liberty_areas_and_outputs():
    lib = ("library(x) {\n cell (INVX1) {\n  cell_footprint : inv;\narea : 16;\n"
           "  pin(A) { direction : input; capacitance : 0.01; }\n"
           "  pin(Y) { direction : output; function : \"!A\"; timing() { } }\n }\n"
           " cell (FAX1) {\n area : 80;\n  pin(A) { direction : input; }\n"
           "  pin(YC) { direction : output; }\n  pin(YS) { direction : output; }\n }\n}\n")
    assert reports.liberty_areas(lib) == {"INVX1": 16.0, "FAX1": 80.0}
    assert activity.liberty_outputs(lib) == {"INVX1": {"Y"}, "FAX1": {"YC", "YS"}}


def test_die_drc_lvs_route():
    assert reports.die_area_um2((DATA / "def_head.def").read_text())[2] > 0
    w, h, area = reports.die_area_um2("UNITS DISTANCE MICRONS 100 ;\n"
                                      "DIEAREA ( -320 -300 ) ( 56000 40300 ) ;\n")
    assert (w, h, area) == (563.2, 406.0, round(563.2 * 406.0, 1))
    assert reports.drc_errors((DATA / "drc.log").read_text()) == 0
    assert reports.drc_errors("...\ndrc = 17\nDRC checking script ended\n") == 17
    with pytest.raises(tools.FlowError):
        reports.drc_errors("magic crashed\n")
    assert reports.lvs_match((DATA / "comp.out").read_text())
    assert not reports.lvs_match("Netlists do not match.\n")
    assert reports.route_failures((DATA / "route_tail.log").read_text()) == 0
    assert reports.route_failures("Failed net routes: 40\nFailed net routes: 12\n") == 12


def test_timing_reports():
    regs = gates.register_outputs(gates.instances(_netlist()))
    assert len(regs) == 31 and all(inst.startswith("DFFPOSX1_") for inst in regs)
    placed = timing.parse_path((DATA / "sta_placed_path.txt").read_text(), regs)
    text = (DATA / "sta_placed_path.txt").read_text()
    rows = re.findall(r"^\s+-?[\d.]+\s+-?[\d.]+\s+[v^]\s+\S+/\w+\s+\((\w+)\)", text, re.M)
    assert placed["levels"] == sum(1 for r in rows if not r.startswith("DFF"))
    assert placed["start"] == re.search(r"Startpoint: (\S+)", text).group(1)
    end_inst = re.search(r"Endpoint: (\S+)", text).group(1)
    assert placed["end"] == regs.get(end_inst, end_inst)
    assert placed["slack_ns"] == float(re.search(r"(-?[\d.]+)\s+slack", text).group(1))
    # of two paths, the one with less slack
    worse = re.sub(r"-?[\d.]+(\s+slack)", r"-1.000\1", text)
    assert timing.parse_path(text + "\n" + worse, regs)["slack_ns"] == -1.0


def test_registers_only_timing():
    """The flip-flop-to-flip-flop clock: the path's arrival and the capturing flip-flop's
    setup time, as the report (made at 1.65 ns) lists them."""
    text = (DATA / "sta_synthesized_internal.txt").read_text()
    regs = gates.register_outputs(gates.instances(_netlist()))
    internal = internal_timing(text, 1.65, regs)
    arrival = float(re.search(r"(-?[\d.]+)\s+data arrival time", text).group(1))
    setup = -float(re.search(r"(-?[\d.]+)\s+[\d.]+\s+library setup time", text).group(1))
    assert internal["period_ns"] == pytest.approx(arrival + setup, abs=0.002)
    assert internal["fmax_mhz"] == pytest.approx(1000 / internal["period_ns"], abs=0.01)
    start = re.search(r"Startpoint: (\S+)", text).group(1)
    assert internal["path"]["start"] == regs[start] and internal["path"]["levels"] == 3
    assert internal_timing("No paths found.\n", 1.65, regs) is None


def test_power_report():
    groups = timing.parse_power((DATA / "power.txt").read_text())
    total = groups["total"]
    assert total["total"] == pytest.approx(total["internal"] + total["switching"]
                                           + total["leakage"], rel=1e-4)
    assert total["total"] == pytest.approx(groups["sequential"]["total"]
                                           + groups["combinational"]["total"], rel=1e-4)
    assert 0.1 < total["total"] < 100          # mW, for 216 cells at 100 MHz
    with pytest.raises(tools.FlowError):
        timing.parse_power("no table\n")


def test_power_by_part_adds_up_to_the_total():
    """Every cell's power, summed by part, is OpenSTA's total of the same run; the lfsr's
    clock buffers are the clock tree and its 31 flip-flops the other flip-flops."""
    total = timing.parse_power((DATA / "power_default_activity.txt").read_text())["total"]
    each = power_parts.parse_instance_power(
        (DATA / "power_default_activity_instances.txt").read_text())
    cells = gates.instances(_netlist())
    assert set(each) == {name for _, name, _ in cells}
    outputs = {"CLKBUF1": {"Y"}, **{c: {"Y"} for c, _, _ in cells if not c.startswith("DFF")},
               "DFFPOSX1": {"Q"}}
    parts = power_parts.power_by_part(each, cells, outputs)
    assert sum(p["total"] for p in parts.values()) == pytest.approx(total["total"], rel=1e-4)
    assert sum(p["internal"] for p in parts.values()) == pytest.approx(total["internal"],
                                                                         rel=1e-4)
    assert parts["other_flip_flops"]["cells"] == 31 and parts["q_table_flip_flops"]["cells"] == 0
    buffers = {n for c, n, _ in cells if c == "CLKBUF1"}
    assert parts["clock_tree"]["cells"] == len(buffers) > 0
    assert sum(p["cells"] for p in parts.values()) == len(cells)


def test_sta_script_constrains_the_testbench_timing():
    ports = {"clk": ("input", 1, False), "rst": ("input", 1, False),
             "obs__payload": ("input", 7, False), "seed": ("input", 31, False),
             "q_rb_addr": ("input", 5, False), "q_rb_data": ("output", 64, False),
             "obs__ready": ("output", 1, False)}
    script = timing.sta_script("n.v", "learner_core", ports, timing.Constraints())
    assert "set_input_delay [expr {$period * 0.5}] -clock clk [get_ports {obs__payload[*] rst " \
           "q_rb_addr[*]}]" in script
    assert "set_max_delay [expr {$period * 1.25}] -from [get_ports {obs__payload[*] rst}] " \
           "-to [get_ports {obs__ready}]" in script
    assert "set_multicycle_path 2 -setup -from [get_ports {q_rb_addr[*]}] -to " \
           "[get_ports {q_rb_data[*]}]" in script
    assert "set_false_path -from [get_ports {seed[*]}]" in script
    assert "create_clock -name clk -period $period [get_ports clk]" in script
    assert "-from [all_registers -clock_pins] -to [all_registers -data_pins]" in script
    powered = timing.sta_script("n.v", "learner_core", ports, timing.Constraints(),
                                activity="a.tcl", reports="p")
    assert "report_power -instances [get_cells *] -digits 6 > p_instances.txt" in powered


# -- activity ---------------------------------------------------------------------------------

VCD = """$timescale 1ps $end
$scope module gates $end
$var wire 1 ! a $end
$var wire 2 " bus [1:0] $end
$var wire 1 b! c $end
$upscope $end
$enddefinitions $end
#0
$dumpvars
0!
b01 "
xb!
$end
#100
1!
b10 "
0b!
#300
0!
1b!
#400
b11 "
"""


def test_toggle_counts(tmp_path):
    path = tmp_path / "d.vcd"
    path.write_text(VCD)
    bits, span = activity.toggle_counts(path)
    assert span == 400
    assert bits["a"] == (2, 0.5)                 # up at 100, down at 300
    assert bits["bus[1]"] == (1, 0.75)           # 0 -> 1 at 100
    assert bits["bus[0]"] == (2, 0.25)           # 1 until 100, 0 until 400, then 1
    assert bits["c"] == (1, 0.25)                # x -> 0 is no toggle; 0 -> 1 at 300


def test_activity_tcl_gives_each_net_to_its_driver():
    text = ("INVX1 INVX1_1 ( .A(a), .Y(n1) );\nDFFPOSX1 DFFPOSX1_1 ( .CLK(clk), .D(n1), "
            ".Q(q) );\n")
    drivers = gates.net_drivers(gates.instances(text), {"INVX1": {"Y"}, "DFFPOSX1": {"Q"}})
    assert drivers == {"n1": "INVX1_1/Y", "q": "DFFPOSX1_1/Q"}
    text, counts = activity.activity_tcl({"n1": (10, 0.5), "a": (5, 0.25)}, 20, drivers,
                                         ["a", "clk"])
    assert "set_power_activity -pins [get_pins {INVX1_1/Y}] -activity 0.5 -duty 0.5" in text
    assert "set_power_activity -input_ports [get_ports {a}] -activity 0.25 -duty 0.25" in text
    assert counts == {"nets_from_simulation": 1, "nets_defaulted": 1}


def test_wire_loads_sum_each_tree():
    rc = "n1 1 INVX1_1/Y 2 ( 1.5 0.001 ( 2.0 0.002 A/B ) , ( 3.0 0.0005 C/D ) )\n"
    assert activity.wire_loads(rc) == {"INVX1_1/Y": pytest.approx(0.0035)}
    loads = activity.wire_loads((DATA / "lfsr.rc").read_text())
    assert len(loads) > 100 and all(c > 0 for c in loads.values())


# -- the gate-level wrapper -------------------------------------------------------------------

def test_netlist_ports_and_wrapper():
    ports = gate_level.netlist_ports(_netlist(), "lfsr")
    assert ("input", "seed", 30, 0) in ports and ("output", "value", 7, 0) in ports
    top = gate_level.wrapper_verilog(ports, sdf="x.sdf", dump=True)
    assert f"{gate_level.GATES_MODULE} gates(" in top and '$sdf_annotate("x.sdf", gates)' in top
    assert "input [30:0] seed;" in top and "reg waves_on" in top
    with pytest.raises(ParamError, match="no module learner_core"):
        gate_level.netlist_ports(_netlist())


# -- the command line -------------------------------------------------------------------------

def test_the_routed_delays_opensta_could_not_apply_are_counted():
    # as OpenSTA 2.0.17 printed them for the paper-sized core's rc2dly SDF (11 of 50,373)
    out = ("Warning: learner_core.rtlnopwr.v line 9, module FILL not found.\n"
           "Error: learner_core_routed.sdf, line 2829 pin ERROR not found.\n"
           "Error: other.sdf, line 7 pin ERROR not found.\n"
           "Error: learner_core_routed.sdf, line 25808 INTERCONNECT from DFFPOSX1_636/Q to "
           "DFFPOSX1_636/Q not found.\nperiod_ns 11.706\n")
    assert reports.sdf_unread(out, "learner_core_routed.sdf") == [
        "line 2829: pin ERROR not found",
        "line 25808: INTERCONNECT from DFFPOSX1_636/Q to DFFPOSX1_636/Q not found"]
    assert reports.sdf_unread("period_ns 10\n", "learner_core_routed.sdf") == []
    sdf = ("(CELL (CELLTYPE \"learner_core\") (INSTANCE) (DELAY (ABSOLUTE\n"
           "  (INTERCONNECT BUFX4_1104/Y NOR2X1_432/A (23.0205))\n"
           "  (INTERCONNECT BUFX4_1104/Y ERROR (32.3256))\n)))\n")
    assert reports.sdf_interconnects(sdf) == 2


def test_every_design_is_described():
    for name, spec in DESIGNS.items():
        assert spec.about and spec.top
        assert spec.gate_level == (spec.top == "learner_core")


# -- with the tools ---------------------------------------------------------------------------

@needs_tools
def test_small_design_through_the_whole_flow(tmp_path):
    pytest.importorskip("klayout", reason="KLayout draws the layout (make asic installs it)")
    from flow.asic.run import run
    said = []
    entry = run("lfsr", tmp_path, progress=said.append)
    assert entry["drc_errors"] == 0 and entry["lvs_match"] is True
    assert entry["cells"] == entry["yosys_cells"] + entry["fanout_buffers"]
    assert entry["fmax_mhz"]["routed"] > 50 and entry["critical_path"]["routed"]["levels"] >= 1
    assert Path(entry["gds"]).stat().st_size > 0 and Path(entry["layout_png"]).exists()
    assert entry["area_um2"]["die"] > entry["area_um2"]["cells"] > 0
    # the paths between flip-flops are among those the period met
    assert entry["registers_only"]["routed"]["fmax_mhz"] >= entry["fmax_mhz"]["routed"]
    again = run("lfsr", tmp_path, progress=said.append)
    assert set(again["reused"]) == {"synthesize", "place", "route", "migrate", "drc_repair",
                                    "drc", "lvs", "gdsii"}


@needs_tools
def test_core_gate_level_run_matches_the_model(tmp_path, tier):
    """The paper-sized core synthesized by qflow, run without delays for a few hundred steps
    of the Fig. 3 run: every record equal to the golden model's, no X after the reset; the
    same netlist with one gate's output moved to another net must not pass."""
    from flow.asic.gate_level_runs import gate_level_run
    from flow.asic.project import PlaceOptions
    from flow.asic.run import synthesize
    params = design_params("core-small")
    seconds = {}
    _, census, netlist, _ = synthesize(tmp_path, "core-small", params, PlaceOptions(),
                                       tools.tool_versions(), seconds, progress=lambda t: None)
    steps = tier.pick(quick=300, long=2000)
    summary = gate_level_run(tmp_path, "synthesized", params, netlist, steps,
                             progress=lambda t: None)
    assert summary["steps"] == steps and summary["mismatches"] == 0, summary
    assert summary["testbench_error"] is None
    # a fault: the action's low bit inverted after its gate
    text = netlist.read_text()
    broken = tmp_path / "broken.v"
    faulty = text.replace(".Y(action__payload[0])", ".Y(fault_net)", 1)
    assert faulty != text
    end = faulty.rindex("endmodule")
    broken.write_text(faulty[:end] + "wire fault_net;\nassign action__payload[0] = ~fault_net;\n"
                      + faulty[end:])
    bad = gate_level_run(tmp_path, "broken", params, broken, steps, progress=lambda t: None)
    assert bad["mismatches"] == 1


# -- the summary the docs quote ---------------------------------------------------------------

def _entry(design, complete=True):
    return {"design": design, "build": design, "complete": complete, "cells": 1234,
            "flip_flops": 56, "area_um2": {"cells": 1000.0, "die": 2000.0, "utilisation": 0.5},
            "fmax_mhz": {"routed": 90.0, "placed": 100.0},
            "registers_only": {"routed": {"fmax_mhz": 150.0}}, "steps_per_s": 87_000_000,
            "power_mw": {"total": 12.345}, "nj_per_step": 0.1234, "drc_errors": 0,
            "lvs_match": True, "gls": {"synthesized": {"steps": 20000, "mismatches": 0},
                                       "routed": {"steps": 4000, "mismatches": 0}}}


def test_publish_writes_the_readme_table_from_the_summary(tmp_path):
    out = tmp_path / "build"
    for name in ("core-small", "core"):
        (out / name).mkdir(parents=True)
        (out / name / "summary.json").write_text(json.dumps(_entry(name)))
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n\n{summary.TABLE_MARKERS[0]}\nold\n{summary.TABLE_MARKERS[1]}\n"
                      "after\n")
    published = summary.publish(out, root=tmp_path)
    text = readme.read_text()
    assert text.startswith("# x\n\n") and text.endswith(f"{summary.TABLE_MARKERS[1]}\nafter\n")
    table = summary.readme_table(text)
    assert table == summary.summary_markdown(published) and "old" not in text
    row = table.splitlines()[2]
    assert row.startswith("| core-small | 1,234 (56) | 1,000 / 2,000 (50%) | 90.0 routed "
                          "(100.0 placed; registers only 150.0) | 87.0 M | 12.3 | 0.123 | 0 | "
                          "match | 20,000 steps, 0 mismatches | 4,000 steps, 0 mismatches |")
    assert json.loads((tmp_path / summary.PUBLISHED["summary"]).read_text()) == published
    (out / "core" / "summary.json").write_text(json.dumps(_entry("core", complete=False)))
    with pytest.raises(ValueError, match="core/summary.json: missing or unfinished"):
        summary.publish(out, root=tmp_path)


def test_the_readme_table_is_the_published_summary():
    """The README's LSI figures are the published summary's (python -m flow.asic.summary)."""
    root = Path(__file__).parent.parent
    published = json.loads((root / summary.PUBLISHED["summary"]).read_text())
    assert published["designs"], "the published summary holds no design"
    for entry in published["designs"].values():
        assert entry["complete"] and entry["manifest"]["commit"]
    table = summary.readme_table((root / "README.md").read_text())
    assert table == summary.summary_markdown(published)
