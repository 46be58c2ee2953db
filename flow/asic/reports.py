"""Reading what the LSI flow's tools wrote: the netlist's cells and area, Yosys's own count,
the die, the router's failures, magic's DRC count and netgen's LVS verdict."""

import re
from collections import Counter

from .netlist import instances
from .tools import FlowError

__all__ = ["liberty_cells", "liberty_areas", "netlist_census", "yosys_cells", "blif_gates",
           "die_area_um2",
           "wire_length_um", "route_failures", "drc_errors", "lvs_match", "check_netlist"]


def liberty_cells(liberty_text):
    """``(name, body)`` of each cell of a liberty file, its body the text up to the next
    cell."""
    cells = list(re.finditer(r"\bcell\s*\(\s*\"?(\w+)\"?\s*\)\s*\{", liberty_text))
    for m, nxt in zip(cells, cells[1:] + [None]):
        yield m.group(1), liberty_text[m.end():nxt.start() if nxt else len(liberty_text)]


def liberty_areas(liberty_text):
    """``{cell: area in um^2}`` of a liberty file."""
    areas = {}
    for name, body in liberty_cells(liberty_text):
        area = re.search(r"^\s*area\s*:\s*([\d.]+)", body, re.MULTILINE)
        if area:
            areas[name] = float(area.group(1))
    return areas


def netlist_census(netlist_text, areas):
    """The cells of a gate-level netlist: ``cells`` (their number), ``by_kind``
    (``{cell: count}``), ``flip_flops``, ``area_um2`` (the cells' area from the liberty;
    fill cells, which a netlist of this flow does not hold, would count 0)."""
    kinds = Counter(cell for cell, _, _ in instances(netlist_text) if cell in areas)
    return {"cells": sum(kinds.values()), "by_kind": dict(sorted(kinds.items())),
            "flip_flops": sum(n for k, n in kinds.items() if k.startswith("DFF")),
            "area_um2": round(sum(areas[k] * n for k, n in kinds.items()), 1)}


def yosys_cells(synth_log):
    """The number of cells Yosys reports last in qflow's synthesis log (its ``stat`` after
    the mapping, before qflow's fanout buffers)."""
    found = re.findall(r"Number of cells:\s+(\d+)", synth_log)
    if not found:
        raise FlowError("the synthesis log holds no cell count from Yosys")
    return int(found[-1])


def blif_gates(blif_text):
    """The gates of a BLIF netlist, and whether it ends where its text ends (a net name
    that qflow's tools read as ``.end`` ends it early)."""
    gates = len(re.findall(r"^\.gate\s", blif_text, re.MULTILINE))
    ends = [m.start() for m in re.finditer(r"^\.end\s*$", blif_text, re.MULTILINE)]
    whole = len(ends) == 1 and not blif_text[ends[0]:].strip().replace(".end", "")
    return gates, whole


def die_area_um2(def_text):
    """The die's width, height and area in um (a DEF's ``DIEAREA`` over its units)."""
    units = re.search(r"UNITS DISTANCE MICRONS (\d+)", def_text)
    die = re.search(r"DIEAREA\s*\(\s*(-?\d+)\s+(-?\d+)\s*\)\s*\(\s*(-?\d+)\s+(-?\d+)\s*\)",
                    def_text)
    if units is None or die is None:
        raise FlowError("the DEF holds no DIEAREA")
    scale = int(units.group(1))
    x0, y0, x1, y1 = (int(v) / scale for v in die.groups())
    return round(x1 - x0, 2), round(y1 - y0, 2), round((x1 - x0) * (y1 - y0), 1)


_POINT = re.compile(r"\(\s*(-?\d+|\*)\s+(-?\d+|\*)\s*(?:-?\d+\s*)?\)")


def wire_length_um(def_text):
    """The routed wires' total length in um: the segments of every ``ROUTED``/``NEW``
    statement of a DEF's ``NETS`` (``*`` repeats the previous point's coordinate)."""
    units = re.search(r"UNITS DISTANCE MICRONS (\d+)", def_text)
    start, end = def_text.find("\nNETS "), def_text.find("\nEND NETS")
    if units is None or start < 0 or end < 0:
        raise FlowError("the DEF holds no routed NETS")
    total = 0
    for m in re.finditer(r"(?:ROUTED|NEW)\s+\w+(.*)", def_text[start:end]):
        points = _POINT.findall(m.group(1))
        x = y = None
        for px, py in points:
            nx = x if px == "*" else int(px)
            ny = y if py == "*" else int(py)
            if x is not None:
                total += abs(nx - x) + abs(ny - y)
            x, y = nx, ny
    return round(total / int(units.group(1)), 1)


def route_failures(route_log):
    """How many nets qrouter left unrouted at its end (0 for a complete route)."""
    found = re.findall(r"Failed net routes:\s+(\d+)", route_log)
    final = re.search(r"Final:\s+No failed routes", route_log)
    if final:
        return 0
    if not found:
        raise FlowError("the router's log says nothing of failed routes")
    return int(found[-1])


def sdf_unread(sta_out, sdf_name):
    """OpenSTA's complaints about the lines of SDF file ``sdf_name`` it could not apply
    (``Error: NAME, line N ...``), each as ``line N: ...``."""
    pattern = rf"^Error: {re.escape(sdf_name)}, (line \d+) (.*?)\.?$"
    return [f"{m.group(1)}: {m.group(2)}" for m in re.finditer(pattern, sta_out, re.MULTILINE)]


def sdf_interconnects(sdf_text):
    """How many wire delays (``INTERCONNECT`` entries) an SDF file holds."""
    return len(re.findall(r"\(INTERCONNECT\s", sdf_text))


def drc_errors(drc_log):
    """magic's DRC error count from qflow's DRC log (its script prints ``drc = N``, magic's
    ``drc list count total``)."""
    found = re.findall(r"^drc = (\d+)\s*$", drc_log, re.MULTILINE)
    if not found:
        raise FlowError("the DRC log holds no error count")
    return int(found[-1])


#: qflow's LVS stage's line when netgen found the netlists different.
LVS_FAILURE = r"Design fails LVS with (\d+) errors?\."


def lvs_errors(lvs_out):
    """The errors qflow's LVS stage counted (``Design fails LVS with N errors.``; 0 when it
    says none)."""
    m = re.search(LVS_FAILURE, lvs_out)
    return int(m.group(1)) if m else 0


def lvs_match(comp_out):
    """Whether netgen found the layout's netlist and the synthesized one equal."""
    if "Netlists do not match" in comp_out or "Netlists match with" in comp_out \
            and "errors" in comp_out.split("Netlists match with")[1][:40]:
        return False
    return bool(re.search(r"Circuits match uniquely|Netlists match uniquely", comp_out))


def check_netlist(blif_text, netlist_text, synth_log, areas):
    """The synthesized netlist checked whole: the BLIF ends at its end, its gates are
    Yosys's cells and qflow's fanout buffers, and the Verilog netlist holds every gate of
    the BLIF. Returns the netlist's census; a netlist cut short raises
    :class:`FlowError`."""
    gates, whole = blif_gates(blif_text)
    census = netlist_census(netlist_text, areas)
    yosys = yosys_cells(synth_log)
    if not whole:
        raise FlowError("the synthesized BLIF ends early (a net named like BLIF's .end?)")
    if census["cells"] != gates:
        raise FlowError(f"the gate-level Verilog holds {census['cells']} cells where the "
                        f"BLIF holds {gates}: a tool stopped reading it early")
    if gates < yosys:
        raise FlowError(f"the BLIF holds {gates} gates, fewer than Yosys's {yosys} cells")
    census["yosys_cells"] = yosys
    census["fanout_buffers"] = gates - yosys
    return census
