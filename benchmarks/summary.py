"""The figures that matter, in one table: learning steps per second on each FPGA target
(Fmax from ``make synth`` times the steps per clock over the Fig. 3 run, stalls off: for
the core, measured in cosimulation; for the closed loop, counted from its golden run's
events with :func:`hdl.world.closed_loop.loop_cycles`, which the tests hold to the simulated
clock count), the core's state in bits, cosimulation steps per second per simulator, and
the model's steps per second, and the wall time of the default Fig. 4 sweep (``make
figures``' seeds, ``model.studies.experiments.FIG4_SEEDS``, on every core). Every figure comes
with the machine (cores, CPU) and its
load averages before and after, since a shared machine's timings vary with what else runs.
Writes ``build/bench/summary.json`` (with a manifest) and ``build/bench/summary.md``;
asserts nothing.

    python benchmarks/summary.py [--synth build/synth/summary.json]
"""

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(__file__))

from model_speed import steps_per_second  # noqa: E402

from hdl.world.closed_loop import loop_cycles  # noqa: E402
from flow.generate import core_verilog  # noqa: E402
from hdl.world.reference import WorldReference  # noqa: E402
from model.learner import Learner  # noqa: E402
from model.trace import FIELD_NAMES  # noqa: E402
from flow.report import state_bits  # noqa: E402
from model import LEARNERS, Params  # noqa: E402
from model.studies.experiments import FIG4_SEEDS, fig4  # noqa: E402
from model.output import manifest, write_atomic  # noqa: E402
from sim.config import CosimConfig  # noqa: E402
from sim.runner import cosimulate  # noqa: E402


def loop_steps_per_clock(cfg):
    """Steps per clock of the closed loop over the run ``cfg`` names (its world's draws)."""
    params = Params()
    agent = Learner(params, cfg.learner, "fixed", cfg.seed, trace=True)
    world = WorldReference(cfg.nc, cfg.seed, params.trial_limit)
    obs = world.observe()
    for _ in range(cfg.steps):
        obs = world.step(agent.step(*obs))
    events = FIELD_NAMES.index("events")
    return cfg.steps / loop_cycles(params, [r[events] for r in agent.records])


def machine():
    """The machine the figures come from: cores, CPU model, load averages now."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f
                       if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return {"cores": os.cpu_count(), "cpu": cpu, "load": [round(x, 2) for x in os.getloadavg()]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--synth", default="build/synth/summary.json")
    ap.add_argument("--out", default="build/bench")
    args = ap.parse_args()
    out = {"machine_before": machine()}
    with tempfile.TemporaryDirectory() as root:
        cosim = {}
        for simulator, steps in (("verilator", 20000), ("icarus", 5000)):
            cfg = CosimConfig(steps=steps, out_dir=str(Path(root, simulator)))
            s = cosimulate(cfg, simulator, root="build/sim")
            cosim[simulator] = {"steps": s["steps"], "cycles": s["cycles"],
                                "steps_per_s": s["steps_per_s"], "mismatches": s["mismatches"]}
            print(f"cosimulation on {simulator}: {s['steps_per_s']:,} steps/s", file=sys.stderr)
    fig3 = cosim["verilator"]
    per_clock = {"core": fig3["steps"] / fig3["cycles"],
                 "closed_loop": loop_steps_per_clock(CosimConfig(steps=20000))}
    out["steps_per_clock"] = {k: round(v, 4) for k, v in per_clock.items()}
    out["cosim_steps_per_s"] = {k: v["steps_per_s"] for k, v in cosim.items()}
    bits = state_bits(core_verilog(Params()))
    out["state_bits"] = {"memory": sum(w * d for w, d in bits["memories"].values()),
                         "registers": sum(bits["registers"].values())}
    out["model_steps_per_s"] = {f"{l}/{mode}": round(steps_per_second(l, mode, repeat=3))
                                for mode in ("fixed", "float") for l in LEARNERS}
    print(f"the default Fig. 4 sweep ({FIG4_SEEDS} seeds, every core) ...", file=sys.stderr,
          flush=True)
    start = time.perf_counter()
    fig4(progress=False)
    out["fig4_sweep_s"] = round(time.perf_counter() - start, 1)
    out["machine_after"] = machine()
    targets = []
    if os.path.exists(args.synth):
        synth = json.load(open(args.synth, encoding="utf-8"))
        for e in synth["entries"]:
            if e.get("fmax_mhz"):
                targets.append({"design": e["design"], "device": e["device"],
                                "fmax_mhz": e["fmax_mhz"],
                                "steps_per_s": round(e["fmax_mhz"] * 1e6
                                                     * per_clock[e["design"]])})
    else:
        print(f"{args.synth} not found: run make synth for the FPGA figures", file=sys.stderr)
    out["fpga"] = targets

    lines = ["| figure | value |", "|---|---:|"]
    for t in targets:
        lines.append(f"| learning steps/s, {t['design']}, {t['device']} ({t['fmax_mhz']} MHz) "
                     f"| {t['steps_per_s'] / 1e6:.1f} M |")
    lines.append(f"| steps per clock, core (Fig. 3 run, cosimulated) "
                 f"| {per_clock['core']:.3f} |")
    lines.append(f"| steps per clock, closed loop (Fig. 3 run, its own world) "
                 f"| {per_clock['closed_loop']:.3f} |")
    sb = out["state_bits"]
    lines.append(f"| core state, bits (memory + registers) | {sb['memory'] + sb['registers']:,} "
                 f"({sb['memory']:,} + {sb['registers']}) |")
    for k, v in out["cosim_steps_per_s"].items():
        lines.append(f"| cosimulation steps/s, {k} | {v:,} |")
    for k, v in out["model_steps_per_s"].items():
        lines.append(f"| model steps/s, {k} | {v:,} |")
    lines.append(f"| Fig. 4 sweep, default ({FIG4_SEEDS} seeds, {os.cpu_count()} processes), "
                 f"wall "
                 f"| {out['fig4_sweep_s']} s |")
    before, after = out["machine_before"], out["machine_after"]
    lines.append(f"| machine | {before['cores']} cores, {before['cpu']} |")
    lines.append(f"| load average (1, 5, 15 min), before and after "
                 f"| {', '.join(map(str, before['load']))}; {', '.join(map(str, after['load']))} |")
    text = "\n".join(lines) + "\n"
    out["manifest"] = manifest(Params())
    os.makedirs(args.out, exist_ok=True)
    write_atomic(os.path.join(args.out, "summary.json"), json.dumps(out, indent=1) + "\n")
    write_atomic(os.path.join(args.out, "summary.md"), text)
    print(text)


if __name__ == "__main__":
    main()
