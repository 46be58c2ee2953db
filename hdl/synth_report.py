"""The tools' logs and reports read, and the summary of a run of :mod:`hdl.synth`.

Yosys's ``stat -json`` census (:func:`parse_yosys_stat`), nextpnr's log and its ``--report``
JSON (:func:`parse_nextpnr_log`, :func:`parse_nextpnr_report`, with :func:`is_clock` and
:func:`short_cell_name` for its net and cell names), one summary entry per design and target
(:func:`summarize`) and the summary as a Markdown table (:func:`summary_markdown`). No tools
are run here.

:data:`TARGETS` is here because a summary entry takes its family and device from it; the flow
(:mod:`hdl.synth`) imports it from here.
"""

import json
import re

__all__ = ["TARGETS", "STEPS_PER_CYCLE", "parse_yosys_stat", "is_clock", "short_cell_name",
           "parse_nextpnr_log", "parse_nextpnr_report", "summarize", "summary_markdown"]

#: name: (family, synthesis options, nextpnr options, device). One synthesis per family
#: serves its targets. The UP5K's DSPs are not used: ``synth_ice40 -dsp`` puts the TD step's
#: constant multiplication into combinational SB_MAC16s, which nextpnr times as registers
#: clocked by a net of their own (tied low), cutting the paths through them, so its Fmax
#: would not be the design's. ECP5 keeps ``synth_ecp5``'s default (MULT18X18D, timed
#: combinationally).
TARGETS = {
    "ice40-up5k": ("ice40", "", ["--up5k", "--package", "sg48"], "iCE40 UP5K (sg48)"),
    "ice40-hx8k": ("ice40", "", ["--hx8k", "--package", "ct256"], "iCE40 HX8K (ct256)"),
    "ecp5-25f-6": ("ecp5", "", ["--25k", "--speed", "6", "--package", "CABGA256"],
                   "ECP5-25F speed 6 (CABGA256)"),
    "ecp5-25f-8": ("ecp5", "", ["--25k", "--speed", "8", "--package", "CABGA256"],
                   "ECP5-25F speed 8 (CABGA256)"),
    "gates": ("gates", "", None, "generic gates (yosys abc -g)"),
}

#: Learning steps per clock of the closed loop (one step per clock but for the bursts).
STEPS_PER_CYCLE = 1.0


def parse_yosys_stat(stat):
    """Cell counts from ``stat -json`` (the text or the parsed object): the top module's
    ``num_cells_by_type`` (after flattening, the whole design)."""
    if isinstance(stat, str):
        stat = json.loads(stat)
    if "design" in stat:
        cells = stat["design"].get("num_cells_by_type", {})
        total = stat["design"].get("num_cells", sum(cells.values()))
    else:
        mod = next(iter(stat["modules"].values()))
        cells = mod.get("num_cells_by_type", {})
        total = mod.get("num_cells", sum(cells.values()))
    return {"cells": int(total), "by_type": {k: int(v) for k, v in cells.items()}}


def _edge(name):
    """A report's clock edge name without ``posedge``/``negedge``."""
    return re.sub(r"^(posedge|negedge)\s+", "", name)


_FMAX = re.compile(r"Max frequency for clock\s+'([^']+)':\s*([\d.]+)\s*MHz")


def is_clock(name, clock="clk"):
    """Whether nextpnr's clock net ``name`` is the design's ``clock``: the nets are named
    like ``clk$SB_IO_IN_$glb_clk`` (iCE40) or ``$glbnet$clk$TRELLIS_IO_IN`` (ECP5), the
    signal being one of the ``$``-separated parts."""
    return clock in _edge(name).split("$")


def parse_nextpnr_log(text, clock="clk"):
    """The last "Max frequency for clock" of ``clock`` in a nextpnr log (the post-route
    figure), MHz, or ``None``."""
    found = None
    for name, mhz in _FMAX.findall(text):
        if is_clock(name, clock):
            found = float(mhz)
    return found


# Utilisation entries of nextpnr's report, per family: our name -> bel type(s).
_UTIL = {
    "ice40": {"luts": ("ICESTORM_LC",), "brams": ("ICESTORM_RAM",), "dsps": ("ICESTORM_DSP",),
              "ios": ("SB_IO",)},
    "ecp5": {"luts": ("TRELLIS_COMB",), "ffs": ("TRELLIS_FF",), "brams": ("DP16KD",),
             "dsps": ("MULT18X18D",), "ios": ("TRELLIS_IO",)},
}


def short_cell_name(cell):
    """The design's signal in a cell name that synthesis has decorated
    (``core.s_end_SB_DFFESR_Q_DFFLC`` is ``core.s_end``)."""
    return re.split(r"_(?:SB_|TRELLIS_|LUT4|DFF|CCU2C|DP16KD|MULT18)|\$", cell, maxsplit=1)[0]


def parse_nextpnr_report(report, family):
    """Utilisation, Fmax and the critical path from nextpnr's ``--report`` JSON.

    Returns ``{"util": {name: (used, available)}, "fmax_mhz", "constraint_mhz",
    "path": {"from", "to", "from_cell", "to_cell", "delay_ns", "logic_ns", "levels"}}``;
    the path is the ``clk`` to ``clk`` one (register to register), its ends given as the
    design's signal names (:func:`short_cell_name`) and as nextpnr's ``cell.port``.
    """
    if isinstance(report, str):
        report = json.loads(report)
    util = {}
    raw = report.get("utilization", {})
    for name, bels in _UTIL[family].items():
        used = sum(raw[b]["used"] for b in bels if b in raw)
        avail = sum(raw[b]["available"] for b in bels if b in raw)
        if any(b in raw for b in bels):
            util[name] = (used, avail)
    fmax = constraint = None
    for clk, f in report.get("fmax", {}).items():
        if is_clock(clk):
            fmax, constraint = f.get("achieved"), f.get("constraint")
    path = None
    for cp in report.get("critical_paths", []):
        ends = [_edge(cp.get(k, "")) for k in ("from", "to")]
        steps = cp.get("path", [])
        if not (steps and all(is_clock(e) for e in ends)):
            continue
        first, last = steps[0], steps[-1]
        path = {"from": short_cell_name(first["from"]["cell"]),
                "to": short_cell_name(last["to"]["cell"]),
                "from_cell": f"{first['from']['cell']}.{first['from']['port']}",
                "to_cell": f"{last['to']['cell']}.{last['to']['port']}",
                "delay_ns": round(sum(st.get("delay", 0.0) for st in steps), 3),
                "logic_ns": round(sum(st.get("delay", 0.0) for st in steps
                                      if st.get("type") == "logic"), 3),
                "levels": sum(1 for st in steps if st.get("type") == "logic")}
    return {"util": util, "fmax_mhz": fmax, "constraint_mhz": constraint, "path": path}


def _ffs_from_cells(by_type, family):
    """Flip-flops in a yosys cell census."""
    if family == "ice40":
        return sum(v for k, v in by_type.items() if k.startswith("SB_DFF"))
    if family == "ecp5":
        return sum(v for k, v in by_type.items() if k == "TRELLIS_FF")
    return sum(v for k, v in by_type.items()
               if re.match(r"^\$_(S?DFF|DFFE|SDFFE|SDFFCE|ALDFF|DFFSR|DFFSRE|DLATCH)", k))


def summarize(design, target, stat, pnr=None, log_text=""):
    """One summary entry from the yosys census and (FPGA targets) nextpnr's report."""
    family, _, _, device = TARGETS[target]
    cells = stat["by_type"]
    entry = {"design": design, "target": target, "device": device}
    if family == "gates":
        entry.update(cells=stat["cells"], ffs=_ffs_from_cells(cells, family), brams=0, dsps=0,
                     fmax_mhz=None, by_type=dict(sorted(cells.items())))
        return entry
    lut = "SB_LUT4" if family == "ice40" else "LUT4"
    bram = "SB_RAM40_4K" if family == "ice40" else "DP16KD"
    dsp = "SB_MAC16" if family == "ice40" else "MULT18X18D"
    entry.update(luts=cells.get(lut, 0), ffs=_ffs_from_cells(cells, family),
                 brams=cells.get(bram, 0), dsps=cells.get(dsp, 0))
    if family == "ice40":
        entry["carries"] = cells.get("SB_CARRY", 0)
    else:
        entry["carries"] = cells.get("CCU2C", 0)
        entry["lutram"] = cells.get("TRELLIS_DPR16X4", 0)
    if pnr is not None:
        entry["placed"] = {k: list(v) for k, v in pnr["util"].items()}
        fmax = pnr["fmax_mhz"]
        if fmax is None:
            fmax = parse_nextpnr_log(log_text)
        entry["fmax_mhz"] = None if fmax is None else round(fmax, 2)
        entry["critical_path"] = pnr["path"]
        if design == "closed_loop" and fmax:
            entry["steps_per_s"] = round(fmax * 1e6 * STEPS_PER_CYCLE)
    return entry


def summary_markdown(entries):
    """The summary as a Markdown table."""
    lines = ["| design | device | LUT4s / gates | placed cells (of device) | FFs | BRAMs | DSPs "
             "| Fmax (MHz) | critical path: start -> end (delay) |",
             "|---|---|---:|---:|---:|---:|---:|---:|---|"]
    for e in entries:
        if "error" in e:
            lines.append(f"| {e['design']} | {e['device']} | failed: {e['error']} "
                         f"| | | | | | |")
            continue
        size = e.get("luts", e.get("cells"))
        placed = e.get("placed", {}).get("luts")
        placed = f"{placed[0]} / {placed[1]}" if placed else ""
        fmax = "" if e.get("fmax_mhz") is None else f"{e['fmax_mhz']:.1f}"
        if "does_not_fit" in e:
            placed, fmax = f"does not fit ({e['does_not_fit']})", ""
        cp = e.get("critical_path")
        path = f"`{cp['from']}` -> `{cp['to']}` ({cp['delay_ns']:.1f} ns)" if cp else ""
        lines.append(f"| {e['design']} | {e['device']} | {size} | {placed} | {e['ffs']} "
                     f"| {e['brams']} | {e['dsps']} | {fmax} | {path} |")
    loops = [e for e in entries if e.get("steps_per_s")]
    if loops:
        lines += ["", "Closed loop, learning steps per second (Fmax x "
                  f"{STEPS_PER_CYCLE:g} step per clock, bursts aside):", ""]
        lines += [f"- {e['device']}: {e['steps_per_s'] / 1e6:.1f} M steps/s" for e in loops]
    return "\n".join(lines) + "\n"
