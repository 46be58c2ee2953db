"""The whole LSI flow of one design, stage by stage, into ``OUT/DESIGN/`` and
``OUT/summary.json``.

Stages: the Verilog (plain names), qflow's synthesis (checked whole against Yosys's
count), placement, static timing before routing, routing, the DRC repair (qrouter again on
the nets at magic's errors, :mod:`.drc_repair`), the routed delays (qflow's ``rc2dly`` from
qrouter's RC) and static timing after it (the SDF for the gate-level run at the reported
period), magic's DRC, netgen's LVS, the GDS, the gate-level simulations
against the golden model (the synthesized netlist without delays, the routed one with the
SDF), power from the routed run's switching activity, and the picture of the layout. Every
tool stage is skipped when its inputs have not changed (:mod:`.project`), and so is a
gate-level run; OpenSTA, a minute at most, runs each time.
"""

import hashlib
import json
import math
import shutil
import subprocess
import time
from pathlib import Path

from model.output import manifest, write_atomic

from . import drc_repair, gate_level_runs, reports
from .designs import DESIGNS, design_params, design_verilog
from .project import (PlaceOptions, go_on_after_drc_errors, read_done, run_stage,
                      set_router_script, stage_key, write_project)
from .netlist import instances, register_outputs
from .timing import Constraints, parse_path, parse_results, run_sta, sta_script
from .layout_png import render
from .tools import LIBERTY, FlowError, ensure_packages, tool_versions

__all__ = ["run", "synthesize", "memory_estimate", "FIG3_STEPS"]

#: The gate-level runs' length: the Fig. 3 run's (the RP system, Nc = 1000, seed 0:
#: :data:`flow.asic.gate_level_runs.FIG3`).
FIG3_STEPS = 20_000


def power_window(steps, routed_steps=None):
    """The steps whose switching activity gives the power: from a tenth of the run on, a
    tenth of it (steps 2,000 to 3,999 of the 20,000); when the routed run (the first
    ``routed_steps``) ends before that, the same share of the routed run."""
    first, last = steps // 10, steps // 10 + max(1, steps // 10) - 1
    if routed_steps is not None and last >= routed_steps:
        return power_window(routed_steps)
    return first, last


def _sha(text):
    return hashlib.sha256(text.encode()).hexdigest()


def _timing(folder, top, netlist, ports, constraints, name, sdf_in=None, sdf_out=None,
            activity=None):
    """OpenSTA on ``netlist``: the period found, the slacks, the critical path, and the
    flip-flop-to-flip-flop paths' own clock (:func:`internal_timing`)."""
    script = sta_script(netlist, top, ports, constraints, sdf_in=sdf_in, sdf_out=sdf_out,
                        activity=activity, reports=name)
    out = run_sta(folder, script, name)
    if "period_not_met" in out:
        raise FlowError(f"{name}: no clock period up to 200 ns meets the constraints")
    found = parse_results(out)
    registers = register_outputs(instances(Path(folder, netlist).read_text()))
    path = parse_path(Path(folder, f"{name}_path.txt").read_text(), registers)
    found["fmax_mhz"] = round(1000.0 / found["period_ns"], 2)
    found["critical_path"] = {k: path[k] for k in ("start", "end", "arrival_ns", "levels")}
    found["internal"] = internal_timing(Path(folder, f"{name}_internal.txt").read_text(),
                                        found["period_ns"], registers)
    return found


def internal_timing(report, period_ns, registers):
    """The clock the design's flip-flop-to-flip-flop paths alone would allow (no port's
    budget): the period the report was made at less the worst such path's slack, and that
    path; None for a design with no such path."""
    if "Startpoint:" not in report:
        return None
    path = parse_path(report, registers)
    period = round(period_ns - path["slack_ns"], 3)
    return {"period_ns": period, "fmax_mhz": round(1000.0 / period, 2),
            "path": {k: path[k] for k in ("start", "end", "arrival_ns", "levels")}}


def _routed_sdf(folder, top):
    """qflow's delays of the routed wires and cells (``rc2dly`` on qrouter's RC, as its
    ``backanno`` stage does), with the bus brackets SDF wants."""
    rc = Path(folder, f"{top}.rc")
    if not rc.exists():
        raise FlowError(f"the router wrote no {rc}")
    out = Path(folder, f"{top}_routed.sdf")
    run = subprocess.run(["/usr/lib/qflow/bin/rc2dly", "-r", rc.name, "-l", str(LIBERTY),
                          "-d", out.name], cwd=folder, capture_output=True, text=True)
    if run.returncode != 0 or not out.exists():
        raise FlowError(f"rc2dly failed: {(run.stdout + run.stderr).strip()[-300:]}")
    out.write_text(out.read_text().replace("<", "[").replace(">", "]"))
    return out.name


#: The SRAM density the memories are compared at: a 6T bit cell of a 0.18 um foundry
#: process, about 4.4 um^2 (TSMC's 0.18 um 6T cell is 4.4 to 4.7 um^2), at an array
#: efficiency of 50% (decoders, sense amplifiers, I/O), so 8.8 um^2 a bit. An estimate,
#: not a macro of this flow.
SRAM_UM2_PER_BIT = 8.8


def memory_estimate(design, params, census):
    """The memories as flip-flops here against the same bits at :data:`SRAM_UM2_PER_BIT`
    (the Q-table and the RP memory; their read multiplexers not counted on either side)."""
    if DESIGNS[design].top not in ("learner_core", "closed_loop"):
        return None
    dff_um2 = reports.liberty_areas(LIBERTY.read_text())["DFFPOSX1"]
    bits = {"q_table": params.n_states * 4 * params.q_width,
            "rp_memory": params.rp_slots * params.n_states * 2}
    ff_area = dff_um2 * sum(bits.values())
    return {"bits": bits, "as_flip_flops_um2": round(ff_area),
            "as_sram_um2": round(SRAM_UM2_PER_BIT * sum(bits.values())),
            "sram_density": f"{SRAM_UM2_PER_BIT} um^2 a bit (a 0.18 um 6T cell of about "
                            f"4.4 um^2 at 50% array efficiency): an estimate for comparison",
            "share_of_cell_area_as_flip_flops": round(ff_area / census["area_um2"], 3)}


def synthesize(folder, design, params, place, versions, seconds, progress=print,
               abc_delay_ps=None):
    """The design's Verilog into ``folder`` and qflow's synthesis of it (with
    ``abc_delay_ps``, ABC's area mapping under a delay target and sizing:
    :func:`.project.abc_script`),
    checked whole (:func:`flow.asic.reports.check_netlist`). Returns the stage's key, the
    netlist's census, the synthesized netlist (``gates_synthesized.v``, kept apart: the
    placement writes its own beside it) and whether the stage was read back."""
    top = DESIGNS[design].top
    verilog, ports = design_verilog(design, params)
    write_project(folder, top, verilog, place, abc_delay_ps=abc_delay_ps)
    Path(folder, "ports.json").write_text(json.dumps(ports) + "\n")
    key = stage_key(_sha(verilog), "synthesize",
                    {} if abc_delay_ps is None else {"abc_delay_ps": abc_delay_ps}, versions)
    seconds["synthesize"], was = run_stage(folder, top, "synthesize", key, progress)
    netlist = Path(folder, "gates_synthesized.v")
    if not was or not netlist.exists():
        shutil.copy(Path(folder, f"{top}.rtlnopwr.v"), netlist)
    census = reports.check_netlist(
        Path(folder, f"{top}.blif").read_text(), netlist.read_text(),
        Path(folder, "log", "synth.log").read_text(), reports.liberty_areas(LIBERTY.read_text()))
    return key, census, netlist, was


def ports_of(folder, top):
    """The design's ports as the synthesis stage wrote them (``ports.json``)."""
    return {k: tuple(v) for k, v in json.loads(Path(folder, "ports.json").read_text()).items()}


def _drc_repair(folder, top, key, versions, seconds, reused, progress, routed_now):
    """The DRC repair's rounds (:func:`.drc_repair.repair`) on the router's layout, kept as
    ``TOP_routed.def`` and ``.rc`` when the router has just written it, then qflow's
    migrate stage on the layout it left; skipped when its record holds the key and the DEF
    it left. Returns the key after it (of the layout it left) and its record. ``seconds``
    gets ``drc_repair`` and ``migrate``."""
    folder = Path(folder)
    pristine = {s: folder / f"{top}_routed.{s}" for s in ("def", "rc")}
    fresh = routed_now or not all(p.exists() for p in pristine.values())
    if fresh:
        for suffix, path in pristine.items():
            shutil.copyfile(folder / f"{top}.{suffix}", path)
    key = stage_key(key, "drc_repair", {"rounds": drc_repair.ROUNDS,
                                        "halo_um": drc_repair.HALO_UM,
                                        "small_pads_obstructed": True}, versions)
    done = read_done(folder, "drc_repair")
    if (done is not None and done.get("key") == key
            and done.get("def_sha256") == _sha((folder / f"{top}.def").read_text())):
        seconds.update(done["seconds"])
        reused += ["migrate", "drc_repair"]
        return stage_key(key, "layout", {"def": done["def_sha256"]}, versions), done["record"]
    (folder / "drc_repair.done").unlink(missing_ok=True)
    t = time.perf_counter()
    if not fresh:       # a repair changed the layout before: the router's again
        for suffix, path in pristine.items():
            shutil.copyfile(path, folder / f"{top}.{suffix}")

    record = drc_repair.repair(folder, top, progress)
    spent = {"drc_repair": time.perf_counter() - t}
    layout = _sha((folder / f"{top}.def").read_text())
    spent["migrate"] = run_stage(folder, top, "migrate",
                                 stage_key(key, "migrate", {"def": layout}, versions),
                                 progress)[0]
    spent = {k: round(v, 1) for k, v in spent.items()}
    seconds.update(spent)
    write_atomic(str(folder / "drc_repair.done"), json.dumps(
        {"key": key, "seconds": spent, "record": record, "def_sha256": layout}) + "\n")
    return stage_key(key, "layout", {"def": layout}, versions), record


def _layout(folder, top, key, place, versions, constraints, seconds, reused, progress):
    """Placement, timing before and after routing, routing, DRC, LVS, the GDS and its
    picture. Returns the summary's entries of the layout and the routed timing."""
    for stage in ("place", "route"):
        if stage == "route":
            set_router_script(folder, top, place)
        options = place.as_dict() if stage == "place" else place.route_dict()
        key = stage_key(key, stage, options, versions)
        seconds[stage], was = run_stage(folder, top, stage, key, progress)
        if was:
            reused.append(stage)
        if stage == "place":
            t = time.perf_counter()
            pre = _timing(folder, top, f"{top}.rtlnopwr.v", ports_of(folder, top),
                          constraints, "sta_placed")
            seconds["sta_placed"] = time.perf_counter() - t
    failures = reports.route_failures(Path(folder, "log", "route.log").read_text())
    if failures:
        raise FlowError(f"qrouter left {failures} nets unrouted (see {folder}/log/route.log)")
    key, repaired = _drc_repair(folder, top, key, versions, seconds, reused, progress,
                                routed_now="route" not in reused)
    t = time.perf_counter()
    sdf_in = _routed_sdf(folder, top)
    post = _timing(folder, top, f"{top}.rtlnopwr.v", ports_of(folder, top), constraints,
                   "sta_routed", sdf_in=sdf_in, sdf_out="gates_routed.sdf")
    seconds["sta_routed"] = time.perf_counter() - t
    unread = reports.sdf_unread(Path(folder, "log", "sta_routed.out").read_text(),
                                sdf_in)
    delays = {"source": f"qflow's rc2dly on qrouter's RC ({sdf_in})",
              "interconnects": reports.sdf_interconnects(Path(folder, sdf_in).read_text()),
              "unread": len(unread), "unread_lines": unread[:20]}
    if unread:
        progress(f"  the routed delays: OpenSTA could not apply {len(unread)} of "
                 f"{sdf_in}'s lines (the summary's routed_delays)")
    for stage in ("drc", "lvs", "gdsii"):
        if stage == "gdsii":
            go_on_after_drc_errors(folder)
        key = stage_key(key, stage, {}, versions)
        seconds[stage], was = run_stage(folder, top, stage, key, progress)
        if was:
            reused.append(stage)
    comp = Path(folder, "comp.out")
    routed_def = Path(folder, f"{top}.def").read_text()
    width, height, die = reports.die_area_um2(routed_def)
    t = time.perf_counter()
    picture = render(Path(folder, f"{top}.gds"), Path(folder, "layout.png"))
    seconds["picture"] = time.perf_counter() - t
    entries = {
        "drc_errors": reports.drc_errors(Path(folder, "log", "drc.log").read_text()),
        "lvs_match": reports.lvs_match(comp.read_text() if comp.exists() else ""),
        "lvs_errors": reports.lvs_errors(Path(folder, "log", "lvs.out").read_text()),
        "die": (width, height, die), "wire_length_um": reports.wire_length_um(routed_def),
        "gds": str(Path(folder, f"{top}.gds")),
        "gds_cells": "abstract", "layout_png": picture, "sdf_in": sdf_in,
        "routed_delays": delays, "drc_repair": repaired,
    }
    return entries, pre, post


def run(design, out="build/asic", clock_ns=None, assignments=(), place=None,
        steps=FIG3_STEPS, layout=True, abc_delay_ps=None, progress=print,
        routed_steps=None):
    """Run the flow for ``design`` (:data:`flow.asic.designs.DESIGNS`) and return its
    summary entry (also written to ``OUT/DESIGN/summary.json``, or with ``abc_delay_ps``
    ``OUT/DESIGN-abcPS/``). ``clock_ns`` runs the
    routed gate-level simulation and the power at that period instead of the one the
    timing found; ``steps`` is the length of the synthesized gate-level run and
    ``routed_steps`` (at most ``steps``; None: all of them) of the routed one; the
    synthesized run goes on beside the layout's stages. Without ``layout`` the flow
    stops after the synthesis: timing of the
    synthesized netlist, its gate-level run and the power from it. ``abc_delay_ps``
    synthesizes with ABC's area mapping under that delay target, and sizing."""
    params = design_params(design, assignments)
    spec = DESIGNS[design]
    place = place or PlaceOptions(density=spec.density, seed=spec.seed)
    made_by = manifest(params, design=design)
    ensure_packages(progress)
    versions = tool_versions()
    made_by["tools"] = {**made_by.get("tools", {}), **versions}
    # a variant of the synthesis builds in a folder of its own
    build = design if abc_delay_ps is None else f"{design}-abc{abc_delay_ps}"
    folder = Path(out, build).resolve()
    folder.mkdir(parents=True, exist_ok=True)
    top = spec.top
    constraints = Constraints()
    seconds, reused = {}, []
    t0 = time.perf_counter()

    progress(f"{design}: {spec.about}")
    key, census, synth_netlist, was = synthesize(folder, design, params, place, versions,
                                                 seconds, progress, abc_delay_ps)
    if was:
        reused.append("synthesize")
    ports = ports_of(folder, top)
    summary = {
        "design": design, "build": build, "about": spec.about, "top": top, "layout": layout,
        "cells": census["cells"], "cells_by_kind": census["by_kind"],
        "flip_flops": census["flip_flops"], "yosys_cells": census["yosys_cells"],
        "fanout_buffers": census["fanout_buffers"],
        "memory_estimate": memory_estimate(design, params, census),
        "constraints": constraints.as_dict(),
        "synthesis": {"abc": "qflow's script (map: for delay, no target)" if abc_delay_ps is None
                      else f"&nf under a {abc_delay_ps} ps target, then sizing"},
    }
    beside = None
    if layout and spec.gate_level:
        beside = gate_level_runs.SynthesizedRunBeside(folder, params, synth_netlist, steps)
    if layout:
        try:
            entries, pre, post = _layout(folder, top, key, place, versions, constraints,
                                         seconds, reused, progress)
        except BaseException:
            if beside is not None:
                beside.stop()
            raise
        width, height, die = entries.pop("die")
        sdf_in = entries.pop("sdf_in")
        summary.update({
            "area_um2": {"cells": census["area_um2"], "die": die, "die_wh_um": [width, height],
                         "utilisation": round(census["area_um2"] / die, 3)},
            "fmax_mhz": {"routed": post["fmax_mhz"], "placed": pre["fmax_mhz"]},
            "period_ns": {"routed": post["period_ns"], "placed": pre["period_ns"]},
            "hold_slack_ns": post["hold_slack_ns"],
            "critical_path": {"routed": post["critical_path"],
                              "placed": pre["critical_path"]},
            "registers_only": {"routed": post["internal"], "placed": pre["internal"]},
            "place": place.route_dict(), **entries})
        timed = post
    else:
        sdf_in = None
        t = time.perf_counter()
        timed = _timing(folder, top, synth_netlist.name, ports, constraints,
                        "sta_synthesized")
        seconds["sta_synthesized"] = time.perf_counter() - t
        summary.update({
            "area_um2": {"cells": census["area_um2"]},
            "fmax_mhz": {"synthesized": timed["fmax_mhz"]},
            "period_ns": {"synthesized": timed["period_ns"]},
            "hold_slack_ns": timed["hold_slack_ns"],
            "critical_path": {"synthesized": timed["critical_path"]},
            "registers_only": {"synthesized": timed["internal"]}})
    period_ns = clock_ns or timed["period_ns"]
    clock_ps = int(math.ceil(period_ns * 100 - 1e-9)) * 10    # the cells' step is 10 ps
    summary["period_ns"]["simulated"] = clock_ps / 1000
    # what is known before the gate-level runs, which take the longest
    _write(folder, summary, seconds, reused, made_by, t0, complete=False)
    routed = Path(folder, f"{top}.rtlnopwr.v") if layout else None
    wires = {"sdf_in": sdf_in,
             "rc": Path(folder, f"{top}.rc") if layout else None}
    routed_steps = min(routed_steps or steps, steps) if layout else None
    window = power_window(steps, routed_steps)
    if not spec.gate_level and top == "closed_loop":
        from flow.synth_report import steps_per_clock
        summary.update(gate_level_runs.power(
            folder, top, ports, constraints, routed or synth_netlist, None, clock_ps,
            window, steps_per_clock("closed_loop", params), seconds, **wires))
    if spec.gate_level:
        gls, runs = gate_level_runs.simulate(
            folder, params, synth_netlist, routed, Path(folder, "gates_routed.sdf"),
            clock_ps, steps, window, seconds, progress, routed_steps=routed_steps,
            beside=beside)
        plain = runs["synthesized"]
        summary["gls"] = gls
        summary.update(gate_level_runs.power(
            folder, top, ports, constraints, routed or synth_netlist,
            "routed" if layout else "synthesized", clock_ps, window,
            plain["steps"] / plain["cycles"], seconds, **wires))
    return _write(folder, summary, seconds, reused, made_by, t0, complete=True)


def _write(folder, summary, seconds, reused, made_by, t0, complete):
    """The summary with the stages' times, as far as the flow has come (``complete``
    False: the gate-level runs and the power are still to come)."""
    summary.update({"complete": complete,
                    "seconds": {k: round(v, 1) for k, v in seconds.items()},
                    "reused": list(reused), "manifest": made_by})
    summary["seconds"]["total"] = round(time.perf_counter() - t0, 1)
    write_atomic(str(Path(folder, "summary.json")), json.dumps(summary, indent=1) + "\n")
    return summary
