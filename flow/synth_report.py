"""The tools' logs and reports read, and the summary of a run of :mod:`flow.synth`.

Yosys's ``stat -json`` census (:func:`parse_yosys_stat`), nextpnr's log and its ``--report``
JSON (:func:`parse_nextpnr_log`, :func:`parse_nextpnr_report`, with :func:`is_clock` and
:func:`short_cell_name` for its net and cell names), one summary entry per design and target
(:func:`summarize`) and the summary as a Markdown table (:func:`summary_markdown`). No tools
are run here.

:data:`TARGETS` is here because a summary entry takes its family and device from it; the flow
(:mod:`flow.synth`) imports it from here.
"""

import json
import re
import statistics

__all__ = ["TARGETS", "STEPS_PER_CYCLE", "parse_yosys_stat", "is_clock", "short_cell_name",
           "parse_nextpnr_log", "parse_nextpnr_report", "steps_per_clock", "summarize",
           "add_seeds", "summary_markdown"]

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
    "ecp5-85f-6": ("ecp5", "", ["--85k", "--speed", "6", "--package", "CABGA381"],
                   "ECP5-85F speed 6 (CABGA381)"),
    "gates": ("gates", "", None, "generic gates (yosys abc -g)"),
}

#: Learning steps per clock of a closed loop, bursts aside (:func:`summarize`'s default;
#: the flow gives it :func:`steps_per_clock`, bursts counted).
STEPS_PER_CYCLE = 1.0


def steps_per_clock(design, params, mazes=None, learners=1, steps=20000):
    """Learning steps per clock *per learner* over the Fig. 3 run (the RP system, Nc 1000,
    seed 0, ``steps`` steps, in the hardware world of ``mazes``), bursts and the start
    counted from the golden run's records exactly as the designs' tests hold them: the
    core's ``n_states + 1 + steps`` plus its bursts' clocks, the closed loop's
    :func:`hdl.world.closed_loop.loop_cycles`, the multi-learner loop's ``learners`` clocks a
    round for :func:`hdl.multi.loop.learner_rounds` rounds."""
    from model.learner import Learner

    from hdl.world.closed_loop import loop_cycles
    from hdl.core.interface import step_burst_cycles
    from hdl.multi.loop import learner_rounds
    from hdl.world.reference import WorldReference
    agent = Learner(params, "rp", "fixed", 0, trace=True)
    world = WorldReference(1000, 0, params.trial_limit, mazes)
    obs = world.observe()
    for _ in range(steps):
        obs = world.step(agent.step(*obs))
    events = [r[-1] for r in agent.records]
    if design == "closed_loop":
        clocks = loop_cycles(params, events)
    elif design == "multi_loop":
        clocks = learners * learner_rounds(params, events)
    else:
        clocks = params.n_states + 1 + steps + sum(step_burst_cycles(params, e)
                                                   for e in events)
    return steps / clocks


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


def summarize(design, target, stat, pnr=None, log_text="", learners=1, per_clock=None):
    """One summary entry from the yosys census and (FPGA targets) nextpnr's report:
    ``learners``, and for the loops ``steps_per_s``, Fmax x ``per_clock`` (steps per clock
    per learner; default :data:`STEPS_PER_CYCLE`) x ``learners``."""
    family, _, _, device = TARGETS[target]
    cells = stat["by_type"]
    entry = {"design": design, "target": target, "device": device, "learners": learners}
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
        per = STEPS_PER_CYCLE if per_clock is None else per_clock
        if (design != "core" or per_clock is not None) and fmax:
            entry["steps_per_clock"] = round(per, 6)
            entry["steps_per_s"] = round(fmax * 1e6 * per * learners)
    return entry


def add_seeds(entries):
    """One entry from the entries of the same design and target placed with seeds 1 to N
    (in seed order): the median seed's (the lower middle one), with ``seeds`` (N),
    ``fmax_mhz_seeds`` (None for a seed that failed), ``fmax_mhz_median`` and
    ``steps_per_s_median`` (the medians over all N seeds, a seed that failed counted as 0:
    a failure never raises a median) and, if any failed, ``seeds_failed`` (each one's seed
    and error). If the median seed failed, the entry is its error's."""
    placed = [e for e in entries if e.get("fmax_mhz")]
    if not placed:
        return entries[0]
    fmaxes = [e.get("fmax_mhz") for e in entries]
    values = [f or 0.0 for f in fmaxes]
    order = sorted(range(len(entries)), key=lambda i: values[i])
    entry = dict(entries[order[(len(entries) - 1) // 2]])
    entry.update(seeds=len(entries), fmax_mhz_seeds=fmaxes,
                 fmax_mhz_median=round(statistics.median(values), 2))
    failed = [{"seed": seed, "error": e.get("error", e.get("does_not_fit", "not placed"))}
              for seed, e in enumerate(entries, 1) if not e.get("fmax_mhz")]
    if failed:
        entry["seeds_failed"] = failed
    if "steps_per_s" in placed[0]:
        entry["steps_per_s_median"] = round(statistics.median(
            e.get("steps_per_s") or 0 for e in entries))
    return entry


def summary_markdown(entries):
    """The summary as a Markdown table."""
    lines = ["| design | device | LUT4s / gates | placed cells (of device) | FFs | BRAMs | DSPs "
             "| Fmax (MHz) | learners | steps/s | critical path: start -> end (delay) |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for e in entries:
        if "error" in e:
            lines.append(f"| {e['design']} | {e['device']} | failed: {e['error']} "
                         f"| | | | | | | | |")
            continue
        size = e.get("luts", e.get("cells"))
        placed = e.get("placed", {}).get("luts")
        placed = f"{placed[0]} / {placed[1]}" if placed else ""
        fmax = e.get("fmax_mhz_median", e.get("fmax_mhz"))
        fmax = "" if fmax is None else f"{fmax:.1f}"
        rate = e.get("steps_per_s_median", e.get("steps_per_s"))
        rate = "" if rate is None else f"{rate / 1e6:.1f} M"
        if "does_not_fit" in e:
            placed, fmax = f"does not fit ({e['does_not_fit']})", ""
        cp = e.get("critical_path")
        path = f"`{cp['from']}` -> `{cp['to']}` ({cp['delay_ns']:.1f} ns)" if cp else ""
        lines.append(f"| {e['design']} | {e['device']} | {size} | {placed} | {e['ffs']} "
                     f"| {e['brams']} | {e['dsps']} | {fmax} | {e.get('learners', 1)} "
                     f"| {rate} | {path} |")
    loops = [e for e in entries if e.get("steps_per_s")]
    if loops:
        lines += ["", "Learning steps per second, aggregate (Fmax x steps per clock per "
                  "learner x learners; with several placement seeds, the medians, and the "
                  "table's Fmax, path and cells are the median seed's):", ""]
        for e in loops:
            rate = e.get("steps_per_s_median", e["steps_per_s"])
            fmax = e.get("fmax_mhz_median", e["fmax_mhz"])
            seeds = e.get("seeds", 1)
            lines.append(f"- {e['design']}, {e['device']}: {rate / 1e6:.1f} M steps/s "
                         f"({fmax:.1f} MHz x {e.get('steps_per_clock', STEPS_PER_CYCLE):.4g} "
                         f"x {e.get('learners', 1)}; {seeds} seed{'s' if seeds > 1 else ''}"
                         + (": " + ", ".join("failed" if f is None else f"{f:.1f}"
                                             for f in e["fmax_mhz_seeds"]) + " MHz"
                            if seeds > 1 else "")
                         + (f"; nextpnr's {e['router']}" if "router" in e else "")
                         + (f", placer timing weight {e['timing_weight']}"
                            if "timing_weight" in e else "") + ")")
    return "\n".join(lines) + "\n"
