"""Fig. 4 on the generated Verilog: ``python -m sim.rtl_fig4`` (``make rtl-fig4``).

The whole sweep (every Nc of :data:`model.studies.experiments.FIG4_NC` x seeds x the core's
learners) runs on the closed loop's Verilator build (:mod:`sim.fastpath`), and every run's
trace is compared record by record with the golden model's (:class:`model.learner.Learner`
in fixed point stepping :class:`hdl.world.reference.WorldReference`, the same closed loop).
The closed loop's world draws its mazes from an LFSR of its own, so these rewards are not
the Python ``World``'s of ``make figures``: the plot sets the hardware beside the golden
model of the same loop.

A batch is one learner at one Nc over every seed, a task on a pool of local processes
(``--jobs``, default one per core; or with ``--scheduler`` a Dask cluster's workers,
:mod:`model.cluster`, which must share the output folder): the golden model's runs (which
start while the main process builds the closed loop), then one process of the native main
for the batch's runs, then the comparisons. A line per finished batch. The world is the six
5x5 mazes, or those of ``--mazes FILE`` (the grid comes from the file). ``--design
multi_loop`` runs the sweep on the multi-learner loop (:class:`hdl.multi.loop.MultiLoop`,
``--slots P`` learners, default 8) instead: its native main takes a batch's runs P at a
time, each learner slot one run, and every run is checked the same way (its records, and
the clock of its last record). Writes ``OUT/fig4_rtl.png``, ``OUT/runs.json`` (every run)
and ``OUT/summary.json`` (atomically): a manifest (the parameters, the ``--set`` overrides,
the maze file, the command, the project's version and commit, the tools), ``runs``,
``steps``, ``mismatches`` (and the first ones), ``rtl_steps_per_s`` (steps over the native
main's wall seconds, per process) and ``rtl_cpu_steps_per_s`` (over its CPU seconds),
``wall_s``, ``build_s``, ``model_s``, the load averages before and after, and per Nc the
mean rewards (and 95% intervals) of hardware and model. A reward here is the rewards the
learner observed in its steps' records (the last action's outcome comes after the last
record). Exit status 1 if any run mismatched; bad input (parameters the core cannot take, a
maze file that cannot be read, an output folder that cannot be written, counts that are not
positive) is refused with one line ``error: ...`` and exit code 2 before anything is built.
"""

import argparse
import concurrent.futures
import json
import multiprocessing
import os
import shlex
import statistics
import sys
import time
from pathlib import Path

from flow.synth_harness import check_design
from model.cli.options import Parser, add_scheduler, positive
from model.cluster import pool, session
from model.maze import MazeError
from model.output import OutputError, atomic_file, check_writable, manifest, write_atomic
from model.params import LEARNERS, ParamError
from model.studies.experiments import FIG4_NC, ci95
from model.studies.sweep import ENGINE, ENGINES, check_engine
from model.world import world_params

from . import fastpath
from .tracefile import golden_records

__all__ = ["run_batch", "sweep", "plot", "main"]


def _wait_for_build(path, poll=0.2):
    """The build the main process announces in ``path`` (JSON, written once it is done)."""
    while not os.path.exists(path):
        time.sleep(poll)
    with open(path, encoding="utf-8") as f:
        info = json.load(f)
    if "error" in info:
        raise RuntimeError(f"the build failed: {info['error']}")
    return info


def run_batch(task):
    """One learner at one Nc over its seeds: the golden model's runs first (they need no
    build, so they run while it is made), then the native main for the batch's runs once the
    build is announced, then the comparisons. Returns the checks and the seconds spent."""
    params, mazes, learner, nc, seeds, steps, trace_dir, keep, announce, engine = task
    t = time.perf_counter()
    wants = [golden_records(params, learner, nc, s, steps, mazes, engine)[0] for s in seeds]
    model_s = time.perf_counter() - t
    info = _wait_for_build(announce)
    native = fastpath.NativeBuild(Path(info["folder"]), Path(info["binary"]), info["key"],
                                  info["build_s"], params, mazes, info["design"],
                                  info["slots"])
    runs = [fastpath.Run(learner, nc, s, steps,
                         os.path.join(trace_dir, f"{learner}-nc{nc}-s{s}.trace"))
            for s in seeds]
    t = time.perf_counter()
    reports = fastpath.simulate(native, runs)
    rtl_wall = time.perf_counter() - t
    t = time.perf_counter()
    checks = []
    for run, rep, want in zip(runs, reports, wants):
        checks.append(fastpath.check(params, run, rep, mazes, want=want))
        if not keep:
            os.unlink(run.path)
    return {"learner": learner, "nc": nc, "checks": checks, "model_s": model_s,
            "rtl_wall_s": rtl_wall, "check_s": time.perf_counter() - t}


def sweep(params, learners=LEARNERS, ncs=FIG4_NC, seeds=20, steps=20000, jobs=None,
          out="build/rtl-fig4", keep=False, mazes=None, report=print,
          make_vars=fastpath.MAKE_VARS, design="closed_loop", slots=None, engine=None):
    """Build the closed loop (``make_vars`` as :func:`sim.fastpath.build` takes them; with
    ``design="multi_loop"`` the multi-learner loop of ``slots`` learners, each slot one run)
    and run every batch on a pool of ``jobs`` processes, the golden model's runs meanwhile;
    ``report`` gets a line per batch. Returns the build and the batches' results in the
    order they finished. ``engine`` is the golden model's (:func:`sim.tracefile.golden_records`;
    default :data:`model.studies.sweep.ENGINE`, the compiled engine)."""
    jobs = jobs or os.cpu_count() or 1
    engine = check_engine(engine)
    trace_dir = os.path.abspath(os.path.join(out, "traces"))
    os.makedirs(trace_dir, exist_ok=True)
    announce = os.path.abspath(os.path.join(out, f".build-{os.getpid()}.json"))
    if os.path.exists(announce):
        os.unlink(announce)
    # the longest batches (the RP system's, the PPC's) first, so that the pool ends together
    tasks = [(params, mazes, l, nc, list(range(seeds)), steps, trace_dir, keep, announce,
              engine) for l in sorted(learners, key=lambda l: -LEARNERS.index(l)) for nc in ncs]
    results = []
    start = time.perf_counter()
    try:
        # spawned, not forked: the main process may hold threads (Amaranth's, the build's)
        context = multiprocessing.get_context("spawn")
        with pool(jobs, mp_context=context) as executor:
            futures = [executor.submit(run_batch, t) for t in tasks]
            try:
                native = fastpath.build(params, mazes, make_vars=make_vars, log=report,
                                        design=design, learners=slots)
            except BaseException as e:
                for fut in futures:     # the batches not yet started need not start
                    fut.cancel()
                write_atomic(announce, json.dumps({"error": str(e)}))
                raise
            write_atomic(announce, json.dumps({"folder": str(native.folder),
                                               "binary": str(native.binary),
                                               "key": native.key, "build_s": native.build_s,
                                               "design": native.design,
                                               "slots": native.learners}))
            report(f"build: {native.folder.name} ({native.build_s:.1f} s"
                   f"{', reused' if not native.build_s else ''}); "
                   f"{time.perf_counter() - start:.0f} s")
            for fut in concurrent.futures.as_completed(futures):
                b = fut.result()
                results.append(b)
                n = sum(c["steps"] for c in b["checks"])
                sim_s = sum(c["sim_s"] or 0 for c in b["checks"])
                cpu_s = sum(c["cpu_s"] or 0 for c in b["checks"])
                bad = sum(c["mismatch"] is not None for c in b["checks"])
                report(f"[{len(results)}/{len(tasks)}] {b['learner']:3s} Nc={b['nc']:<5d} "
                       f"{len(b['checks'])} runs, {bad} mismatches; rtl {sim_s:.2f} s "
                       f"({n / sim_s / 1e6 if sim_s else 0:.2f} M steps/s, "
                       f"{n / cpu_s / 1e6 if cpu_s else 0:.2f} M per CPU s), model "
                       f"{b['model_s']:.1f} s; {time.perf_counter() - start:.0f} s")
    finally:
        if os.path.exists(announce):
            os.unlink(announce)
    return native, results


def _stats(checks, learners, ncs, key):
    out = {}
    for l in learners:
        per = [[c[key] for c in checks if c["learner"] == l and c["nc"] == nc] for nc in ncs]
        out[l] = {"mean": [statistics.mean(v) for v in per], "ci95": [ci95(v) for v in per]}
    return out


def plot(summary, path):
    """Fig. 4 of the hardware's rewards beside the golden model's (two panels, one scale)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from model.studies.plots import COLORS, LABELS
    nc = summary["nc"]
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    design = summary.get("design", "closed_loop").replace("_", " ")
    for ax, key, title in ((axes[0], "rtl", f"{design} on Verilator (generated Verilog)"),
                           (axes[1], "model", "golden model (same closed loop)")):
        for l, v in summary["reward"][key].items():
            ax.errorbar(nc, v["mean"], yerr=v["ci95"], marker="o", capsize=3,
                        color=COLORS.get(l), label=LABELS.get(l, l))
        ax.set_xscale("log")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("Nc (steps between maze draws)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel(f"total reward in {summary['steps_per_run']} steps")
    fig.suptitle(f"Fig. 4 on the RTL: mean and 95% interval over {summary['seeds']} seeds; "
                 f"{summary['runs']} runs, {summary['mismatches']} mismatching the model")
    fig.tight_layout()
    with atomic_file(path) as tmp:      # replaced at once
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = Parser(prog="python -m sim.rtl_fig4", description=__doc__,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="build/rtl-fig4", metavar="DIR",
                    help="output folder (default: build/rtl-fig4)")
    ap.add_argument("--jobs", type=positive, default=None,
                    help="processes (default: one per core)")
    ap.add_argument("--seeds", type=positive, default=20,
                    help="seeds 0 to SEEDS-1 per learner and Nc (default: 20)")
    ap.add_argument("--steps", type=positive, default=20000,
                    help="steps per run (default: 20000)")
    ap.add_argument("--nc", type=fastpath.nc_value, nargs="+", default=list(FIG4_NC),
                    help=f"the Nc of the sweep (default: {' '.join(map(str, FIG4_NC))})")
    ap.add_argument("--learners", nargs="+", default=list(LEARNERS), choices=LEARNERS,
                    help=f"learners (default: {' '.join(LEARNERS)})")
    ap.add_argument("--set", action="append", metavar="NAME=VALUE", default=[],
                    help="override a parameter (repeatable), e.g. --set corr_threshold=0.75")
    ap.add_argument("--mazes", metavar="FILE",
                    help="maze file (default: the six 5x5 mazes); the grid size comes from "
                         "it")
    ap.add_argument("--design", default="closed_loop", choices=fastpath.DESIGNS,
                    help="the closed loop (default), or the multi-learner loop, each of its "
                         "learner slots running one run (hdl.multi.loop)")
    ap.add_argument("--slots", type=positive, default=None,
                    help="multi_loop: its learners P (default: hdl.multi.loop.DEPTH, 8)")
    ap.add_argument("--keep-traces", action="store_true",
                    help="keep every run's trace file (OUT/traces; default: each is removed "
                         "after its check)")
    ap.add_argument("--engine", choices=ENGINES, default=ENGINE,
                    help="the golden model's engine: compiled (the default), batch or "
                         "scalar (batch and scalar both run the scalar learner)")
    add_scheduler(ap)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    load_before = os.getloadavg()
    try:
        for name in ("nc", "learners"):
            values = getattr(args, name)
            if len(set(values)) != len(values):
                raise ParamError(f"--{name} {' '.join(map(str, values))}: each at most once")
        params, mazes = world_params(args.set, args.mazes)
        if args.slots is not None and args.design != "multi_loop":
            raise ParamError(f"--slots {args.slots}: only with --design multi_loop")
        check_design(args.design, params, None, mazes, args.slots)
        check_writable(args.out, folder=True)
    except (ParamError, MazeError, OutputError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    try:
        with session(args.scheduler, args.jobs):
            native, batches = sweep(params, args.learners, args.nc, args.seeds, args.steps,
                                    args.jobs, args.out, args.keep_traces, mazes=mazes,
                                    report=lambda line: print(line, flush=True),
                                    make_vars=fastpath.MAKE_VARS, design=args.design,
                                    slots=args.slots, engine=args.engine)
    except ParamError as e:         # a scheduler that does not answer
        print(f"error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:       # the build or the native main failed: not bad input
        print(f"error: {e}", file=sys.stderr)
        return 1
    checks = [c for b in batches for c in b["checks"]]
    checks.sort(key=lambda c: (LEARNERS.index(c["learner"]), c["nc"], c["seed"]))
    steps = sum(c["steps"] for c in checks)
    sim_s = sum(c["sim_s"] for c in checks)
    cpu_s = sum(c["cpu_s"] for c in checks)
    bad = [c for c in checks if c["mismatch"] is not None]
    command = None if argv is None else shlex.join(["python", "-m", "sim.rtl_fig4", *argv])
    summary = {
        "manifest": manifest(params, command, overrides=list(args.set), mazes=args.mazes),
        "nc": args.nc, "seeds": args.seeds,
        "steps_per_run": args.steps, "learners": args.learners,
        "jobs": args.jobs or os.cpu_count() or 1, "build": native.folder.name,
        "design": native.design, "slots": native.learners,
        "runs": len(checks), "steps": steps, "mismatches": len(bad),
        "first_mismatches": [{k: c[k] for k in ("learner", "nc", "seed", "mismatch")}
                             for c in bad[:10]],
        "rtl_steps_per_s": round(steps / sim_s) if sim_s else None,
        "rtl_cpu_steps_per_s": round(steps / cpu_s) if cpu_s else None,
        "rtl_sim_s": round(sim_s, 2), "rtl_cpu_s": round(cpu_s, 2),
        "build_s": round(native.build_s, 1),
        "model_s": round(sum(b["model_s"] for b in batches), 1),
        "wall_s": None, "load_before": None, "load_after": None,
        "reward": {"rtl": _stats(checks, args.learners, args.nc, "reward"),
                   "model": _stats(checks, args.learners, args.nc, "model_reward")},
    }
    write_atomic(os.path.join(args.out, "runs.json"), json.dumps(checks, indent=0) + "\n")
    plot(summary, os.path.join(args.out, "fig4_rtl.png"))
    wall = time.perf_counter() - t0
    summary["wall_s"] = round(wall, 1)
    # the 1, 5 and 15 minute load averages: this machine may be shared
    summary["load_before"], summary["load_after"] = load_before, os.getloadavg()
    write_atomic(os.path.join(args.out, "summary.json"), json.dumps(summary, indent=1) + "\n")
    print(f"{len(checks)} runs, {steps} steps, {len(bad)} mismatches; rtl "
          f"{summary['rtl_steps_per_s']} steps/s per process "
          f"({summary['rtl_cpu_steps_per_s']} per CPU second); build {native.build_s:.0f} s; "
          f"wall {wall:.0f} s; wrote {args.out}/summary.json, fig4_rtl.png")
    for c in bad[:5]:
        print(f"mismatch: {c['learner']} Nc={c['nc']} seed {c['seed']}: "
              f"{c['mismatch']['text']}", file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
