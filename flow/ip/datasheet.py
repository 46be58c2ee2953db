"""The learner core's datasheet (``docs/datasheet.md``, ``build/ip/datasheet.md``), written
from the sources the hardware is made from: the port map (:func:`flow.portmap.port_map`),
the wrapper's ports (:func:`flow.ip.axis.axis_ports`), the parameters and their ranges
(:data:`model.params.RANGES`), the interface's constants (:mod:`hdl.core.interface`), and
the figures of the last ``make synth`` and ``make asic`` runs (their summaries, read as
they are; a section says so when one is missing).

The text is a list of sections, each a ``## `` heading and its body; the sections marked
:data:`MEASURED` come from the summaries, the others from the sources alone (a test holds
the checked-in datasheet's to these).
"""

from hdl.core.controller import LEARNER_CODES
from hdl.core.interface import ErrorCode
from model.params import RANGES

from flow.report import state_bits

from .axis import RESET_SYNC_STAGES, axis_ports

__all__ = ["MEASURED", "datasheet", "sections"]

#: The headings of the sections whose figures come from the summaries.
MEASURED = ("FPGA resources and Fmax", "LSI figures")


def _table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _state(verilog):
    """The state section's table: the memories and the registers, per module, as
    :func:`flow.report.state_bits` reads them off the Verilog."""
    bits = state_bits(verilog)
    rows = [(f"memory `{name}`", f"{w} x {d}", w * d)
            for name, (w, d) in bits["memories"].items()]
    rows += [(f"registers of `{name}`", "", b) for name, b in bits["registers"].items() if b]
    mem = sum(w * d for w, d in bits["memories"].values())
    reg = sum(bits["registers"].values())
    rows.append(("**total**", f"memories {mem}, registers {reg}", mem + reg))
    return _table(("what", "width x depth", "bits"), rows)


def _ports(pmap):
    rows = []
    for p in axis_ports(pmap):
        what = f"core `{p['core_port']}`"
        if "payload_bits" in p:
            pad = p["width"] - p["payload_bits"]
            what += (f": bits {p['payload_bits'] - 1}:0" + (
                f", {pad} bits of padding above ({'ignored' if p['direction'] == 'input' else '0'})"
                if pad else ""))
        rows.append((f"`{p['name']}`", p["direction"], p["width"], what))
    return _table(("port", "dir", "width", "what"), rows)


def _layouts(pmap):
    out = []
    for p in pmap["ports"]:
        if "layout" not in p:
            continue
        rows = [(f"`{f['name']}`", f"{f['offset'] + f['width'] - 1}:{f['offset']}",
                 f["width"], "signed" if f["signed"] else "")
                for f in p["layout"]["fields"]]
        out.append(f"`{p['name']}` ({p['width']} bits):\n\n"
                   + _table(("field", "bits", "width", ""), rows))
    return "\n\n".join(out)


def _params(params, core_params):
    rows = []
    for name, value in core_params.items():
        bounds = RANGES.get(name)
        if bounds is None:
            text = ""
        elif isinstance(bounds[0], int):
            text = f"{bounds[0]} to {bounds[1]}"
        else:
            text = bounds[0]
        rows.append((f"`{name}`", repr(value), text))
    return _table(("parameter", "value", "range"), rows)


def sections(params, pmap, verilog, summaries, vlnv):
    """The datasheet as ``[(heading, body)]``, for the core of ``verilog`` and its port
    map ``pmap``."""
    n = params.n_states
    timing = pmap["timing"]
    bursts = timing["burst_clocks"]
    enum = {p["name"]: p.get("enum") for p in pmap["ports"]}
    actions = enum["action__payload"]["members"]
    codes = ", ".join(f"{v} {k}" for k, v in LEARNER_CODES.items())
    errors = ", ".join(f"{e.value} {e.name.lower()}" for e in ErrorCode)
    out = [("Identity", "\n".join([
        f"- VLNV `{vlnv}` (FuseSoC); module `{pmap['module']}`, its AXI4-Stream wrapper "
        f"`{pmap['module']}_axis`.",
        f"- Made by `{pmap['generator']['command']}` (Amaranth {pmap['generator']['amaranth']}), "
        f"project version {pmap['generator']['version']}.",
        f"- Grid {params.rows}x{params.cols} ({n} states), {params.rp_slots} RP slots, "
        f"Q in {params.q_width} bits ({params.q_frac} fraction bits).",
        "- Behaviour: `docs/hardware-contract.md`, bit for bit with the golden model "
        "(`model.learner.Learner`, fixed point)."]))]
    out.append(("Ports of the AXI4-Stream wrapper", _ports(pmap) + "\n\n" + "\n".join([
        f"- `aresetn`: active low, asserted at once (asynchronously), released "
        f"{RESET_SYNC_STAGES} `aclk` edges after it rises (a synchroniser); the core's "
        "reset is high meanwhile.",
        "- The streams have no `tlast`, `tkeep`, `tstrb`, `tid`, `tdest` or `tuser`: one "
        "transfer is one observation, action or trace record.",
        "- No `tvalid` depends on a `tready`; `s_axis_obs_tready` depends combinationally "
        "on `m_axis_action_tready` (the next observation is taken on the clock the action "
        "goes) and on `s_axis_obs_tdata`'s state bits (a state past the grid is refused).",
        "- The other ports are the core's own (below), passed through.",
        "- `X_INTERFACE_INFO`/`X_INTERFACE_PARAMETER` on the ports name the interfaces "
        "for Vivado (`xilinx.com:interface:axis:1.0`, the clock with `ASSOCIATED_BUSIF` "
        "and `ASSOCIATED_RESET`, the reset `POLARITY ACTIVE_LOW`)."])))
    core_rows = [(f"`{p['name']}`", p["direction"], p["width"], p["member"] or p.get("role"))
                 for p in pmap["ports"]]
    out.append(("Ports of the core", _table(("port", "dir", "width", "member"), core_rows)
                + "\n\n" + "\n".join([
                    f"- `learner`: {codes}; 3 is refused (error 2).",
                    f"- `error_code`: {errors}" + (f" (`{enum['error_code']['name']}`)"
                                                   if enum.get("error_code") else "") + ".",
                    "- `action__payload`: " + ", ".join(f"{v} {k.lower()}"
                                                        for k, v in actions.items())
                    + " (the port map's enum of the port)."])))
    out.append(("Layouts (lowest bit first)", _layouts(pmap)))
    out.append(("Parameters", _params(params, pmap["params"]) + "\n\n" + "\n".join([
        "- The core also needs `rp_slots >= 1`, alpha, gamma and q_load exact in fixed "
        "point, and the specification's reading of each open choice "
        "(`hdl.core.learner_core.check_params`); `make ip SET=\"NAME=VALUE ...\"` refuses "
        "others with one `error:` line."])))
    out.append(("Reset and start", "\n".join([
        "- Core: `rst`, active high, synchronous; any length from one clock, at any time.",
        f"- After it the core clears the Q-table, {timing['clear_clocks']} clocks (one row a "
        "clock), sampling "
        "`learner` and `seed`; `obs__ready` is high from the last of those edges on, so "
        f"the first observation is taken on edge {n + 1} after the reset (edge 0) at the "
        f"earliest; through the wrapper {RESET_SYNC_STAGES} edges later.",
        "- No output is undefined after the reset, on any clock: the read-back words read "
        "0 past the grid, in lanes of slots that held no RP and for Q rows the clear has "
        "not reached."])))
    burst_rows = [(what, clocks) for what, clocks in bursts.items()]
    out.append(("Latency and throughput (clocks)", "\n".join([
        "- Observation to action: the action is offered "
        f"{timing['action_after_observation_clocks']} clock after the observation is "
        "taken, later by a burst.",
        "- One step per clock when the receivers are always ready and the environment "
        "answers an action on the clock it is transferred.",
        f"- Trace: a buffer of {timing['trace_buffer_records']} records, each offered "
        f"{timing['record_after_action_clocks']} clock after its action's transfer; a "
        "lagging trace receiver stalls the actions once it is full; a reset drops the "
        "records still in it.",
        f"- Read-back: the word {timing['read_back_latency_clocks']} clock after the "
        "address (the word as it was before that edge's write).",
        "- Bursts (clocks a step's action waits; `hdl.core.interface.burst_cycles`):"])
        + "\n\n" + _table(("burst", "clocks"), burst_rows)))
    out.append(("State bits", "Read off the Verilog (`python -m flow.report`):\n\n"
                + _state(verilog)))
    out.append(("Integration notes", "\n".join([
        f"- Errors: {errors}; sticky until reset. After one, `obs__ready` and `idle` stay 0 "
        "(wait for `idle` or `error`); an action already offered and the buffered records "
        "still go out.",
        "- The environment may compute the observation combinationally from the action on "
        "the same clock (a path through it, not a loop: the action comes from registers); "
        "its `action__ready` must then not depend on `obs__ready`.",
        "- A reset drops the records still in the trace buffer.",
        "- Read-back on the edge of a write gives the word from before it; every address "
        "the ports carry is defined (0 past the grid).",
        "- Under Icarus Verilog use `sim/learner_core_icarus.v` (Yosys's time-zero trigger "
        "made to fire); a flow that strips initial values must keep that trigger.",
        "- The trace's `maze` field (the world's, not the core's) names the maze the step's "
        "action moved in, before any switch that step makes.",
        "- The contract: `docs/hardware-contract.md`."])))
    out.append((MEASURED[0], _synth(summaries.get("synth"))))
    out.append((MEASURED[1], _asic(summaries.get("asic"))))
    return out


def _commit(made):
    """The short commit a summary's manifest names."""
    commit = (made or {}).get("commit")
    return commit[:10] if commit else "unknown"


def _synth(summary):
    if summary is None:
        return "No `make synth` summary: run `make synth` and `make ip` again."
    entries = [e for e in summary["data"].get("entries", []) if e.get("design") == "core"]
    rows = [(e.get("device", e.get("target")), e.get("luts", e.get("cells", "")),
             e.get("ffs", ""), e.get("brams", ""), e.get("dsps", ""),
             e.get("fmax_mhz") if e.get("fmax_mhz") is not None else "")
            for e in entries if not e.get("error")]
    return (f"From `{summary['path']}` (made at commit "
            f"{_commit(summary['data'].get('manifest'))}); the core alone.\n\n"
            + _table(("device", "LUTs (cells)", "FFs", "BRAMs", "DSPs", "Fmax MHz"), rows))


def _asic(summary):
    if summary is None:
        return "No `make asic` summary: run `make asic` and `make ip` again."
    rows = []
    for name, d in summary["data"].get("designs", {}).items():
        fmax = d.get("fmax_mhz") or {}
        area = d.get("area_um2") or {}
        rows.append((name, d.get("about", ""), d.get("cells", ""), d.get("flip_flops", ""),
                     area.get("cells", ""),
                     fmax.get("routed", fmax.get("synthesized", "")),
                     "routed" if "routed" in fmax else "synthesized",
                     (d.get("power_mw") or {}).get("total", ""), d.get("nj_per_step", ""),
                     _commit(d.get("manifest"))))
    return (f"From `{summary['path']}`: OSU 0.18 um standard cells (qflow; `docs/lsi.md`), "
            "each build at the commit it was made from.\n\n"
            + _table(("build", "design", "cells", "FFs", "cell area um^2", "Fmax MHz", "timing",
                      "power mW", "nJ/step", "commit"), rows))


def datasheet(params, pmap, verilog, summaries, vlnv):
    """The datasheet's Markdown text. ``summaries`` maps ``synth`` and ``asic`` to
    ``{"path": ..., "data": the summary}`` (each optional)."""
    parts = [f"# Datasheet: {pmap['module']}", "",
             "Generated by `python -m flow.ip` (`make ip`) from the sources and the last "
             "summaries; do not edit.", ""]
    for heading, body in sections(params, pmap, verilog, summaries, vlnv):
        parts += [f"## {heading}", "", body, ""]
    return "\n".join(parts)
