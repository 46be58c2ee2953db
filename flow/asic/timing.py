"""Static timing and power with OpenSTA: the constraint set, the search for the shortest
clock period that meets it, the critical path in the design's own names, the SDF for the
gate-level simulation and ``report_power`` with the simulation's switching activity.

The constraints (:class:`Constraints`) are those of the cosimulation's testbench, so that a
netlist that meets them at a period also runs the testbench at that period: the testbench
changes the inputs at the falling edge of the clock and samples the outputs there, so every
input arrives half a period after the rising edge and every output is required half a
period before it. A path from an input straight to an output through logic (``obs__ready``
follows ``action__ready`` and the observation; the valids and readies fall with ``rst``)
has a quarter period: the testbench reads such an output that long after it changed the
input (OpenSTA's ``set_max_delay`` counts the input's and the output's external delays in,
so it is set to 0.5 + 0.5 + 0.25 periods). The read-back ports (``q_rb_addr`` to
``q_rb_data``, ``rp_rb_addr`` to ``rp_rb_data``), a debug port read a whole period after
its address is set, have a whole period (a multicycle path of 2); the configuration
(``learner``, ``seed``, held from the reset to the end of the clear) is not timed. One
corner: the OSU cells' typical (1.8 V, 25 C), the only one their liberty holds; outputs
drive 10 fF, inputs change in 0.1 ns.
"""

import re
import subprocess
from dataclasses import dataclass, asdict
from pathlib import Path

from .tools import LIBERTY, FlowError

__all__ = ["Constraints", "sta_script", "run_sta", "parse_path",
           "parse_power", "parse_results"]

#: Ports the clock does not time (debug read-back, configuration held through the clear).
UNTIMED_INPUTS = ("q_rb_addr", "rp_rb_addr", "learner", "seed")
UNTIMED_OUTPUTS = ("q_rb_data", "rp_rb_data")


@dataclass(frozen=True)
class Constraints:
    """The constraint set, as fractions of the clock period.

    Parameters
    ----------
    input_delay : float
        When the inputs change after the rising edge.
    output_delay : float
        How long before the next rising edge the outputs are read.
    through_delay : float
        The time a path from an input straight to an output has (the testbench reads
        ``obs__ready`` and, after a reset, the valids this long after it changed their
        inputs).
    output_load_pf, input_transition_ns : float
        The load on each output and the inputs' transition time.
    corner : str
        The liberty's operating conditions.
    """
    input_delay: float = 0.5
    output_delay: float = 0.5
    through_delay: float = 0.25
    output_load_pf: float = 0.01
    input_transition_ns: float = 0.1
    corner: str = "typical (1.8 V, 25 C; the OSU liberty's only corner)"

    def as_dict(self):
        return asdict(self)


def _ports(ports, direction, untimed):
    """Tcl's list of the timed ports in ``direction`` (a bus as ``name[*]``)."""
    names = []
    for name, (d, width, _signed) in sorted(ports.items()):
        if d != direction or name in ("clk",) or name in untimed:
            continue
        names.append(f"{name}[*]" if width > 1 else name)
    return " ".join(names)


def sta_script(netlist, top, ports, constraints, *, sdf_in=None, search=(1.0, 200.0),
               sdf_out=None, activity=None, reports="sta"):
    """OpenSTA's script: read the cells and the netlist (and the routed delays,
    ``sdf_in``), search the shortest period at which every timed path meets the
    constraints (bisection to 1 ps between ``search``), then at that period report the
    worst setup path, the worst hold slack, the worst path from a flip-flop to a flip-flop
    (``REPORTS_internal.txt``), and with ``activity`` (a Tcl file of ``set_power_activity``
    lines) the power, in all and of every cell; write ``sdf_out`` at that period. Reports
    go to ``REPORTS_*.txt`` beside the netlist."""
    c = constraints
    inputs = _ports(ports, "input", UNTIMED_INPUTS)
    outputs = _ports(ports, "output", UNTIMED_OUTPUTS)
    readback = [(f"{a}[*]", f"{d}[*]") for a, d in (("q_rb_addr", "q_rb_data"),
                                                       ("rp_rb_addr", "rp_rb_data"))
                if a in ports and d in ports]
    config = " ".join(f"{n}[*]" if ports[n][1] > 1 else n for n in ("learner", "seed")
                      if n in ports)
    through = c.input_delay + c.output_delay + c.through_delay
    lines = [f"read_liberty {LIBERTY}", f"read_verilog {netlist}", f"link_design {top}"]
    if sdf_in:
        lines.append(f"read_sdf {sdf_in}")
    lines += [
        "proc constrain {period} {",
        "  create_clock -name clk -period $period [get_ports clk]",
        *(["  set_propagated_clock [all_clocks]"] if sdf_in else []),
        *([f"  set_input_delay [expr {{$period * {c.input_delay}}}] -clock clk "
           f"[get_ports {{{inputs} {' '.join(a for a, _ in readback)}}}]",
           f"  set_output_delay [expr {{$period * {c.output_delay}}}] -clock clk "
           f"[get_ports {{{outputs} {' '.join(d for _, d in readback)}}}]",
           # an input's change read at an output after through_delay of the period
           f"  set_max_delay [expr {{$period * {through}}}] -from [get_ports {{{inputs}}}] "
           f"-to [get_ports {{{outputs}}}]"] if inputs and outputs else []),
        *(f"  set_multicycle_path 2 -setup -from [get_ports {{{a}}}] -to [get_ports {{{d}}}]"
          for a, d in readback),
        "}",
        *([f"set_false_path -from [get_ports {{{config}}}]"] if config else []),
        f"set_load {c.output_load_pf} [all_outputs]",
        f"set_input_transition {c.input_transition_ns} [all_inputs]",
        f"set lo {search[0]}",
        f"set hi {search[1]}",
        "constrain $hi",
        "if {[sta::worst_slack -max] < 0} { puts \"period_not_met $hi\" }",
        "while {$hi - $lo > 0.001} {",
        "  set mid [expr {($lo + $hi) / 2.0}]",
        "  constrain $mid",
        "  if {[sta::worst_slack -max] >= 0} { set hi $mid } else { set lo $mid }",
        "}",
        "set period [expr {ceil($hi * 1000.0) / 1000.0}]",
        "constrain $period",
        'puts "period_ns $period"',
        'puts "setup_slack_ns [sta::worst_slack -max]"',
        'puts "hold_slack_ns [sta::worst_slack -min]"',
        f"report_checks -path_delay max -format full -fields {{net}} -digits 3 "
        f"> {reports}_path.txt",
        f"report_checks -path_delay min -format full -fields {{net}} -digits 3 "
        f"> {reports}_hold.txt",
        # the core's own logic: the worst path from a flip-flop to a flip-flop
        f"report_checks -path_delay max -from [all_registers -clock_pins] "
        f"-to [all_registers -data_pins] -format full -fields {{net}} -digits 3 "
        f"> {reports}_internal.txt",
    ]
    if activity:
        lines += [f"source {activity}", f"report_power -digits 6 > {reports}_power.txt",
                  f"report_power -instances [get_cells *] -digits 6 > {reports}_instances.txt"]
    if sdf_out:
        lines.append(f"write_sdf -divider . -digits 4 -no_timestamp {sdf_out}")
    lines.append("exit")
    return "\n".join(lines) + "\n"


def run_sta(folder, script, name):
    """Run OpenSTA on ``script`` (written to ``folder/NAME.tcl``) in ``folder``; returns
    its output. A script that fails raises :class:`FlowError`."""
    path = Path(folder, f"{name}.tcl")
    path.write_text(script)
    run = subprocess.run(["sta", "-no_init", "-no_splash", "-exit", path.name], cwd=folder,
                         capture_output=True, text=True)
    out = run.stdout + run.stderr
    Path(folder, "log", f"{name}.out").write_text(out)
    if run.returncode != 0 or "period_ns" not in out:
        tail = "\n".join(out.strip().splitlines()[-6:])
        raise FlowError(f"OpenSTA ({name}) failed (exit {run.returncode}):\n{tail}")
    return out


def parse_results(out):
    """The figures the script prints: ``period_ns``, ``setup_slack_ns``,
    ``hold_slack_ns``."""
    found = {}
    for key in ("period_ns", "setup_slack_ns", "hold_slack_ns"):
        m = re.search(rf"^{key} (\S+)$", out, re.MULTILINE)
        if m is None:
            raise FlowError(f"OpenSTA printed no {key}")
        found[key] = float(m.group(1))
    return found


_CELL_ROW = re.compile(r"^\s+(-?[\d.]+)\s+(-?[\d.]+)\s+[v^]\s+(\S+)/(\w+)\s+\((\w+)\)\s*$")


def parse_path(text, registers=None):
    """The path with the least slack in a ``report_checks -format full -fields {net}``
    report (one path a path group): see :func:`_parse_one`."""
    paths = [_parse_one("Startpoint:" + part, registers)
             for part in text.split("Startpoint:")[1:]]
    if not paths:
        raise FlowError("the timing report holds no path")
    return min(paths, key=lambda p: p["slack_ns"] if p["slack_ns"] is not None else 0.0)


def _parse_one(text, registers=None):
    """One path of a ``report_checks -format full -fields {net}`` report: ``start`` and
    ``end`` in the design's names (a port, or the net a flip-flop drives, from
    ``registers``: :func:`flow.asic.netlist.register_outputs`), the ``startpoint`` and
    ``endpoint`` as OpenSTA names them, ``arrival_ns``, ``slack_ns``, ``levels`` (the cells
    between the two, buffers included) and the cells' kinds along it."""
    registers = registers or {}

    def grab(pattern):
        m = re.search(pattern, text, re.MULTILINE)
        return m.group(1).strip() if m else None
    startpoint = grab(r"^Startpoint: (.*)$")
    endpoint = grab(r"^Endpoint: (.*)$")
    if startpoint is None or endpoint is None:
        raise FlowError("the timing report holds no path")
    cells = [m.group(5) for m in map(_CELL_ROW.match, text.splitlines()) if m]
    arrival = grab(r"^\s+(-?[\d.]+)\s+data arrival time")
    slack = grab(r"^\s+(-?[\d.]+)\s+slack \(")

    def name(point):
        word = point.split()[0]
        return registers.get(word, word)
    return {"start": name(startpoint), "end": name(endpoint), "startpoint": startpoint,
            "endpoint": endpoint, "arrival_ns": float(arrival) if arrival else None,
            "slack_ns": float(slack) if slack else None,
            "levels": sum(1 for c in cells if not c.startswith(("DFF", "LATCH"))),
            "cells": cells}


_POWER_ROW = re.compile(r"^(Sequential|Combinational|Macro|Pad|Total)\s+(\S+)\s+(\S+)\s+(\S+)"
                        r"\s+(\S+)")


def parse_power(text):
    """``report_power``'s table: ``{group: {internal, switching, leakage, total}}`` in mW."""
    groups = {}
    for line in text.splitlines():
        m = _POWER_ROW.match(line)
        if m and m.group(2) != "Power":
            values = [float(v) * 1e3 for v in m.groups()[1:]]
            groups[m.group(1).lower()] = dict(zip(("internal", "switching", "leakage",
                                                   "total"), values))
    if "total" not in groups:
        raise FlowError("the power report holds no total")
    return groups
