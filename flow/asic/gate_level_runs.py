"""The LSI flow's gate-level simulations against the golden model, and the power and energy
per learning step from the routed run's own switching activity.

Two runs of the Fig. 3 run, each with the cosimulation's testbench (:mod:`sim.cosim`:
every trace record checked against the golden model, every output checked for X on every
clock after the reset): the synthesized netlist without delays, and the routed netlist with
the routed delays (the SDF OpenSTA wrote) at the clock period of the timing. The routed run
dumps the nets of a window of steps as VCD; their toggles and time high, given to OpenSTA
pin by pin, are the activity of ``report_power``.
"""

import hashlib
import json
import multiprocessing
import time
from pathlib import Path

from model.output import write_atomic
from sim import gate_level
from sim.config import CosimConfig
from sim.runner import cosimulate_many

from .activity import activity_tcl, liberty_outputs, toggle_counts, wire_loads
from .netlist import instances, net_drivers
from .power_parts import parse_instance_power, power_by_part
from .timing import parse_power, run_sta, sta_script
from .tools import CELL_MODELS, LIBERTY, FlowError

__all__ = ["gate_level_run", "SynthesizedRunBeside", "simulate", "power", "energy_per_step"]

#: The run the gate-level simulations make: the Fig. 3 run (its length is the caller's).
FIG3 = {"learner": "rp", "nc": 1000, "seed": 0}


def _file_sha(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest() if path else None


#: The clock of a run without delays (any period gives the same run; 10 ns as make sim's).
ZERO_DELAY_CLOCK_PS = 10_000


def gate_level_run(folder, name, params, netlist, steps, sdf=None,
                   clock_ps=ZERO_DELAY_CLOCK_PS,
                   window=None, progress=print):
    """One gate-level run of the Fig. 3 run (``steps`` steps) on ``netlist``, with the
    delays of ``sdf`` at ``clock_ps``, dumping ``window`` (first and last step) as VCD.
    Returns the testbench's summary; a run made before from the same inputs is read back
    (``gls/NAME/result.json``)."""
    out = Path(folder, "gls", name)
    key = hashlib.sha256(json.dumps([_file_sha(netlist), _file_sha(sdf), clock_ps, steps,
                                     window, params.to_dict()]).encode()).hexdigest()
    done = out / "result.json"
    if done.exists():
        kept = json.loads(done.read_text())
        if kept.get("key") == key and (window is None or (out / gate_level.DUMP_FILE).exists()):
            return kept["summary"]
    progress(f"  gate-level run, {name} netlist: {steps:,} steps under Icarus (the "
             f"paper-sized core's synthesized netlist ran 70 steps a second on an idle "
             f"machine, 8 to 13 at a load of 7; with delays it is slower) ...")
    prebuilt = gate_level.build(netlist, CELL_MODELS, Path(folder, "gls"), sdf=sdf,
                                clock_ps=clock_ps, dump=window is not None)
    cfg = CosimConfig(**FIG3, steps=steps, params=params.to_dict(), out_dir=str(out),
                      x_check=True)
    summary = cosimulate_many([cfg], "icarus", prebuilt=prebuilt, log_dir=str(out),
                              wave_steps=window)[0]
    summary.pop("manifest", None)
    summary["clock_ps"] = clock_ps
    write_atomic(str(done), json.dumps({"key": key, "summary": summary}, indent=1) + "\n")
    return summary


def _timed_run(*args):
    t = time.perf_counter()
    summary = gate_level_run(*args, progress=print)
    return time.perf_counter() - t, summary


class SynthesizedRunBeside:
    """The synthesized netlist's gate-level run (no delays, no dump) in a process of its
    own, started while the layout's stages run: they are one tool at a time, each on one
    core. Its result is kept in ``gls/synthesized/`` as every run's is; :meth:`result`
    waits for it, :meth:`stop` ends it (the layout failed)."""

    def __init__(self, folder, params, netlist, steps):
        self._pool = multiprocessing.get_context("fork").Pool(1)
        self._pending = self._pool.apply_async(
            _timed_run, (folder, "synthesized", params, netlist, steps))
        self._pool.close()

    def result(self):
        """``(seconds, summary)`` of the run, once it has ended; its error if it failed."""
        try:
            return self._pending.get()
        finally:
            self._pool.join()

    def stop(self):
        self._pool.terminate()
        self._pool.join()


def energy_per_step(power_mw, period_ns, clocks, steps):
    """nJ per learning step: power x period x clocks per step."""
    return power_mw * period_ns * clocks / steps * 1e-3


def _gls_entry(summary):
    return {k: summary.get(k) for k in ("steps", "mismatches", "first_mismatch", "error",
                                        "testbench_error", "cycles", "wall_s",
                                        "steps_per_s")}


def simulate(folder, params, synth_netlist, routed_netlist, routed_sdf, clock_ps, steps,
             window, seconds, progress=print, routed_steps=None, beside=None):
    """The gate-level runs: the synthesized netlist without delays for ``steps`` steps, and
    the routed one with its SDF at ``clock_ps`` for the first ``routed_steps`` of them
    (at most ``steps``, as :func:`flow.asic.run.run` gives it; None ``routed_netlist``: no
    layout, and the synthesized run dumps the window instead). ``beside``: the synthesized run started beside the layout
    (:class:`SynthesizedRunBeside`), waited for here. Returns the summary's ``gls`` entry
    and the runs' summaries."""
    routed_steps = steps if routed_steps is None else routed_steps
    if beside is not None:
        seconds["gls_synthesized"], plain = beside.result()
    else:
        t = time.perf_counter()
        plain = gate_level_run(folder, "synthesized", params, synth_netlist, steps,
                               window=None if routed_netlist else window, progress=progress)
        seconds["gls_synthesized"] = time.perf_counter() - t
    gls = {"synthesized": {**_gls_entry(plain), "delays": "none (zero-delay)"}}
    runs = {"synthesized": plain}
    if routed_netlist is not None:
        t = time.perf_counter()
        runs["routed"] = gate_level_run(folder, "routed", params, routed_netlist, routed_steps,
                                        sdf=routed_sdf, clock_ps=clock_ps, window=window,
                                        progress=progress)
        seconds["gls_routed"] = time.perf_counter() - t
        gls["routed"] = {**_gls_entry(runs["routed"]), "delays": "SDF of the routed layout",
                         "clock_ns": clock_ps / 1000}
    length = {"synthesized": steps, "routed": routed_steps}
    bad = [n for n, s in runs.items()
           if s["mismatches"] or s["testbench_error"] or s["steps"] != length[n]]
    if bad:
        gls["failed"] = bad         # the summary says what happened; the caller reports it
    return gls, runs


#: The activity of every net where no simulation gives one (a design no testbench drives):
#: transitions per clock and duty.
DEFAULT_ACTIVITY = (0.1, 0.5)


def power(folder, top, ports, constraints, netlist, dumped, clock_ps, window,
          steps_per_clock, seconds, sdf_in=None, rc=None):
    """Power and energy per step at ``clock_ps`` from the VCD of run ``dumped``
    (``gls/NAME/``: its transitions per clock of its own clock, which for a run without
    delays is :data:`ZERO_DELAY_CLOCK_PS`) on ``netlist``, or with ``dumped`` None from
    :data:`DEFAULT_ACTIVITY` on every net: with ``sdf_in`` and ``rc`` (the routed delays and
    qrouter's RC file) the wires' delays and loads, else the cells' own."""
    t = time.perf_counter()
    cells, outputs = instances(Path(netlist).read_text()), liberty_outputs(LIBERTY.read_text())
    drivers = net_drivers(cells, outputs)
    if dumped is not None:
        bits, span_ps = toggle_counts(Path(folder, "gls", dumped, gate_level.DUMP_FILE))
        kept = json.loads(Path(folder, "gls", dumped, "result.json").read_text())["summary"]
        dump_clock_ps = kept.get("clock_ps", ZERO_DELAY_CLOCK_PS if rc is None else clock_ps)
        clocks = span_ps / dump_clock_ps if span_ps else 0
        if not clocks:
            raise FlowError(f"the {dumped} run's dump holds no clocks")
        inputs = [n for n, (d, w, _) in ports.items() if d == "input"]
        input_bits = [f"{n}[{i}]" if ports[n][1] > 1 else n for n in inputs
                      for i in range(ports[n][1])]
        tcl, counts = activity_tcl(bits, clocks, drivers, input_bits)
    else:
        clocks = (window[1] - window[0] + 1) / steps_per_clock
        tcl = (f"set_power_activity -global -activity {DEFAULT_ACTIVITY[0]} "
               f"-duty {DEFAULT_ACTIVITY[1]}\n")
        counts = {"nets_from_simulation": 0, "nets_defaulted": len(drivers)}
    if rc is not None:
        # the routed wires' capacitance on their nets (OpenSTA has their delays from the
        # SDF, not their loads, which the switching power needs)
        net_of = {pin: net for net, pin in drivers.items()}
        loads = wire_loads(Path(rc).read_text())
        tcl += "".join(f"set_load {c:.6g} [get_nets {{{net_of[pin]}}}]\n"
                       for pin, c in sorted(loads.items()) if pin in net_of)
        counts["nets_with_wire_load"] = sum(1 for pin in loads if pin in net_of)
    Path(folder, "activity.tcl").write_text(tcl)
    period_ns = clock_ps / 1000
    script = sta_script(Path(netlist).name, top, ports, constraints, sdf_in=sdf_in,
                        search=(period_ns, period_ns), activity="activity.tcl",
                        reports="power")
    run_sta(folder, script, "power")
    groups = parse_power(Path(folder, "power_power.txt").read_text())
    parts = power_by_part(parse_instance_power(Path(folder, "power_instances.txt").read_text()),
                          cells, outputs)
    seconds["power"] = time.perf_counter() - t
    total = groups["total"]
    source = ("the routed gate-level run (SDF delays, glitches included)" if rc is not None
              else "the synthesized gate-level run (zero-delay: no glitches; no wires, "
                   "the design is not routed)")
    if dumped is None:
        described = (f"no simulation: OpenSTA's global default of {DEFAULT_ACTIVITY[0]} "
                     f"transitions per clock and duty {DEFAULT_ACTIVITY[1]} on every net "
                     f"(a guess, not a measurement); energy per step at the Fig. 3 run's "
                     f"{steps_per_clock:.4f} steps per clock")
    else:
        described = (f"toggle counts of every net in {source}, steps {window[0]} to "
                     f"{window[1]} of the Fig. 3 run ({clocks:.0f} clocks), given to "
                     f"OpenSTA pin by pin; {counts['nets_defaulted']} driven nets not in "
                     f"the dump left at OpenSTA's default activity")
    out = {
        "power_mw": {k: round(total[k], 4) for k in ("internal", "switching", "leakage",
                                                    "total")},
        "power_by_group_mw": {g: round(v["total"], 4) for g, v in groups.items()},
        "power_by_part_mw": parts,
        "activity_source": described,
        "activity_nets": counts,
        "power_clock_ns": period_ns,
        "nj_per_step": round(energy_per_step(total["total"], period_ns, clocks,
                                             window[1] - window[0] + 1), 4),
        "steps_per_clock": round(steps_per_clock, 4),
        "steps_per_s": round(steps_per_clock * 1e12 / clock_ps),
    }
    return out
