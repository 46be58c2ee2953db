"""``make regress [N=1000] [SEED=1] [JOBS=n]``: the constrained-random regression.

N random configurations (:mod:`sim.regress_draw`), deterministic from SEED, each run on the
core's generated Verilog under Icarus Verilog against the golden model, the groups that
share a build spread over local processes (or, with ``--scheduler``, a Dask cluster's
workers: :mod:`model.cluster`; they must share the output folder, as on one machine). A
divergence is shrunk (:mod:`sim.shrink`) to a small configuration that still fails, written
as ``repro-INDEX.json``, which ``make sim CONFIG=that-file`` replays. Writes
``summary.json`` (atomically): a manifest (the command, the project's version and commit,
the tools), the configurations, steps, divergences, generator errors, wall time and the
coverage bins with their hit counts (:mod:`sim.coverage`); the run fails (exit status 1) on
a divergence or a required bin not hit. Bad input (counts that are not positive, an
``--inject`` that names no step of the run, an output folder that cannot be written) is
refused with one line ``error: ...`` and exit code 2 before any simulation.

    python -m sim.regress [--n 1000] [--seed 1] [--jobs N] [--out build/regress]
                          [--scheduler ADDRESS|local]
"""

import argparse
import dataclasses
import json
import os
import random
import shlex
import sys
import time
from collections import Counter
from concurrent.futures import as_completed
from pathlib import Path

from model.cli.options import Parser, add_scheduler, positive
from model.cluster import pool, session
from model.output import OutputError, check_writable, command_line, manifest, write_atomic
from model.params import ParamError

from .coverage import REQUIRED, UNREACHABLE
from .regress_draw import draw_group
from .runner import cosimulate, cosimulate_many
from .shrink import shrink

__all__ = ["draw", "failure", "regress", "coverage_table", "main"]

SIMULATOR = "icarus"


def draw(n, seed, out):
    """The regression's ``n`` configurations as groups ``(focus, configs)``, and the
    generator errors met on the way."""
    rng = random.Random(seed)
    groups, errors, count = [], 0, 0
    while count < n:
        focus, configs, e = draw_group(rng, len(groups), count, out)
        configs = configs[:n - count]
        groups.append((focus, configs))
        errors += e
        count += len(configs)
    return groups, errors


def _index(cfg):
    return int(Path(cfg.out_dir).name)


def failure(cfg, summary):
    """Why a run failed, or None: a mismatch (or a broken stream rule, a stopped core), a
    run that ended short of its steps with no bad observation to end it, an error raised
    with none, or the testbench itself broken."""
    if summary is None:
        return "no summary"
    if summary["testbench_error"]:
        return f"testbench error: {summary['testbench_error']}"
    if summary["mismatches"]:
        return summary["first_mismatch"]
    if cfg.bad_state_at is None:
        if summary["error"] is not None:
            return f"error {summary['error']} with no bad observation"
        if summary["steps"] < cfg.steps:
            return f"stopped after {summary['steps']} of {cfg.steps} steps"
    return None


def _run_group(configs, root):
    """One group in a worker process: ``[(summary or None, failure or None)]``."""
    os.environ.pop("PYTEST_CURRENT_TEST", None)    # the runner's results are read here
    try:
        summaries = cosimulate_many(configs, SIMULATOR, root=root)
    except Exception as e:          # the simulation broke: each config of it fails
        return [(None, f"{type(e).__name__}: {e}")] * len(configs)
    return [(s, failure(c, s)) for c, s in zip(configs, summaries)]


def _shrink_one(cfg, summary, out, root, budget, log):
    def run(candidate):
        candidate = dataclasses.replace(candidate, out_dir=str(out / "shrinking"))
        s = cosimulate(candidate, SIMULATOR, root=root)
        return None if failure(candidate, s) is None else s["steps"]
    failed_at = summary["steps"] if summary else None
    return shrink(cfg, run, failed_at, budget, log)


def regress(n=1000, seed=1, out="build/regress", jobs=None, shrink_budget=40, inject=None,
            log=None, command=None):
    """Run the regression; return its summary (also written to ``out/summary.json``).
    ``inject`` (``{config: step}``) corrupts the model's record at that step of that
    configuration, to show a divergence caught and shrunk; a configuration or step that the
    regression does not have is refused (:class:`ParamError`) before any simulation.
    ``command`` goes into the outputs' manifests (default: the command line that draws the
    same configurations)."""
    log = log or (lambda m: print(m, file=sys.stderr, flush=True))
    inject = inject or {}
    command = command or _command(n, seed, inject)
    _check_inject(inject, n)            # the configurations first: the draw takes a while
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    root = str((out / "builds").resolve())
    start = time.perf_counter()
    groups, generator_errors = draw(n, seed, str(out / "runs"))
    _check_inject(inject, n, groups)    # then the steps of each
    groups = [(focus, [dataclasses.replace(c, corrupt_step=inject[_index(c)])
                       if _index(c) in inject else c for c in configs])
              for focus, configs in groups]
    jobs = jobs or os.cpu_count() or 1
    log(f"regression: {n} configurations in {len(groups)} builds, seed {seed}, "
        f"{jobs} processes")
    results = []            # (index, focus, cfg, summary, failure)
    steps = clocks = 0
    coverage = Counter()
    with pool(jobs) as executor:
        futures = {executor.submit(_run_group, configs, root): (focus, configs)
                   for focus, configs in groups}
        for future in as_completed(futures):
            focus, configs = futures[future]
            for cfg, (summary, why) in zip(configs, future.result()):
                index = _index(cfg)
                results.append((index, focus, cfg, summary, why))
                if summary:
                    steps += summary["steps"]
                    clocks += summary["cycles"]
                    coverage.update(summary["coverage"])
                if why:
                    log(f"  DIVERGENCE in config {index} ({cfg.out_dir}): {why}")
            elapsed = time.perf_counter() - start
            done = len(results)
            log(f"  {done}/{n} configs, {steps} steps, "
                f"{sum(1 for r in results if r[4])} divergences, {elapsed:.0f} s, "
                f"about {elapsed / done * (n - done):.0f} s to go")
    results.sort(key=lambda r: r[0])
    failures = []
    for index, focus, cfg, summary, why in results:
        if not why:
            continue
        entry = {"config": index, "focus": focus, "out_dir": cfg.out_dir, "failure": why}
        if shrink_budget:
            log(f"shrinking config {index}")
            small, runs, kept = _shrink_one(cfg, summary, out, root, shrink_budget, log)
            path = out / f"repro-{index:05d}.json"
            small.write(str(path), {"manifest": manifest(small.make_params(), command,
                                                         simulator=SIMULATOR),
                                    "regression_seed": seed, "config": index,
                                    "failure": why, "shrink_runs": runs,
                                    "simplifications": kept})
            entry["reproducer"] = str(path)
            log(f"  wrote {path}: replay it with make sim CONFIG={path}")
        failures.append(entry)
    missed = [b for b in REQUIRED if not coverage.get(b)]
    summary = {
        "manifest": manifest(None, command), "seed": seed,
        "injected": {str(k): v for k, v in inject.items()},
        "simulator": SIMULATOR, "jobs": jobs,
        "configs": len(results), "builds": len(groups), "steps": steps, "clocks": clocks,
        "divergences": len(failures), "generator_errors": generator_errors,
        "wall_s": round(time.perf_counter() - start, 1),
        "coverage": {b: coverage.get(b, 0) for b in sorted(set(REQUIRED) | set(coverage)
                                                          | set(UNREACHABLE))},
        "bins_missed": missed,
        "unreachable": UNREACHABLE,
        "focus": dict(Counter(r[1] for r in results)),
        "failures": failures,
    }
    write_atomic(str(out / "summary.json"), json.dumps(summary, indent=1) + "\n")
    return summary


def coverage_table(summary, columns=4):
    """The summary's coverage as a Markdown table: each bin with its hit count, required
    bins first, then the others (unreachable ones marked)."""
    cov = summary["coverage"]
    names = [b for b in REQUIRED] + sorted(set(cov) - set(REQUIRED))
    cells = [f"`{b}` {cov.get(b, 0):,}" + (" (unreachable)" if b in UNREACHABLE else "")
             for b in names]
    cells += [""] * (-len(cells) % columns)
    lines = ["| " + " | ".join(["bin: hits"] * columns) + " |",
             "|" + "---|" * columns]
    for i in range(0, len(cells), columns):
        lines.append("| " + " | ".join(cells[i:i + columns]) + " |")
    return "\n".join(lines)


def _command(n, seed, inject=None):
    """The command line that draws the same configurations (and injects the same faults)."""
    words = ["python", "-m", "sim.regress", "--n", str(n), "--seed", str(seed)]
    for config, step in (inject or {}).items():
        words += ["--inject", f"{config}:{step}"]
    return shlex.join(words)


def _check_inject(inject, n, groups=None):
    """Refuse an ``inject`` entry that names no configuration of the ``n``, or (with the
    drawn ``groups``) no step of its configuration: it would corrupt nothing, silently."""
    steps = {_index(c): c.steps for _, configs in groups or () for c in configs}
    for config, step in inject.items():
        if not 0 <= config < n:
            raise ParamError(f"--inject {config}:{step}: there is no configuration {config} "
                             f"(the {n} configurations are 0 to {n - 1})")
        if groups is not None and not 0 <= step < steps[config]:
            raise ParamError(f"--inject {config}:{step}: configuration {config} runs "
                             f"{steps[config]} steps, so STEP must be 0 to "
                             f"{steps[config] - 1}")


def _inject(text):
    """An ``--inject`` on the command line: ``CONFIG:STEP``, two integers 0 or more."""
    try:
        config, step = (int(x) for x in text.split(":"))
    except ValueError:
        config = step = -1
    if config < 0 or step < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not CONFIG:STEP (two integers, 0 or "
                                         f"more)")
    return config, step


def _count(text):
    """A count that may be 0 (``--shrink-budget``)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer 0 or more")
    return value


def main(argv=None):
    ap = Parser(prog="python -m sim.regress", description=__doc__,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=positive, default=1000, help="configurations (default: 1000)")
    ap.add_argument("--seed", type=int, default=1,
                    help="seed of the configurations' draw (default: 1)")
    ap.add_argument("--jobs", type=positive, default=None,
                    help="processes (default: one per core)")
    ap.add_argument("--out", default="build/regress", metavar="DIR",
                    help="output folder (default: build/regress)")
    ap.add_argument("--shrink-budget", type=_count, default=40, metavar="RUNS",
                    help="runs spent shrinking each divergence (default: 40; 0: do not "
                         "shrink)")
    ap.add_argument("--inject", action="append", type=_inject, default=[],
                    metavar="CONFIG:STEP",
                    help="corrupt the model's record at STEP of configuration CONFIG (to "
                         "see a divergence caught and shrunk); repeatable")
    add_scheduler(ap)
    args = ap.parse_args(argv)
    inject = dict(args.inject)
    if len(inject) != len(args.inject):
        ap.error("argument --inject: each configuration at most once")
    command = command_line() if argv is None else shlex.join(["python", "-m", "sim.regress",
                                                              *argv])
    try:
        check_writable(args.out, folder=True)
        with session(args.scheduler, args.jobs):
            s = regress(args.n, args.seed, args.out, args.jobs, args.shrink_budget, inject,
                        command=command)
    except (ParamError, OutputError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(json.dumps({k: s[k] for k in ("configs", "builds", "steps", "divergences",
                                        "generator_errors", "wall_s", "bins_missed")},
                     indent=1))
    print(coverage_table(s))
    print(f"wrote {Path(args.out) / 'summary.json'}", file=sys.stderr)
    return 1 if s["divergences"] or s["bins_missed"] else 0


if __name__ == "__main__":
    sys.exit(main())
