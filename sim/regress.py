"""``make regress [N=1000] [SEED=1] [JOBS=n]``: the constrained-random regression.

N random configurations (:mod:`sim.regress_draw`), deterministic from SEED, each run on the
core's generated Verilog under Icarus Verilog against the golden model, the groups that
share a build spread over local processes. A divergence is shrunk (:mod:`sim.shrink`) to a
small configuration that still fails, written as ``repro-INDEX.json``, which ``make sim
CONFIG=that-file`` replays. Writes ``summary.json``: the configurations, steps,
divergences, generator errors, wall time and the coverage bins with their hit counts
(:mod:`sim.coverage`); the run fails on a divergence or a required bin not hit.

    python -m sim.regress [--n 1000] [--seed 1] [--jobs N] [--out build/regress]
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
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from model.output import write_atomic
from model.output import project_version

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
            log=None):
    """Run the regression; return its summary (also written to ``out/summary.json``).
    ``inject`` (``{config: step}``) corrupts the model's record at that step of that
    configuration, to show a divergence caught and shrunk."""
    log = log or (lambda m: print(m, file=sys.stderr, flush=True))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    root = str((out / "builds").resolve())
    start = time.perf_counter()
    groups, generator_errors = draw(n, seed, str(out / "runs"))
    inject = inject or {}
    groups = [(focus, [dataclasses.replace(c, corrupt_step=inject[_index(c)])
                       if _index(c) in inject else c for c in configs])
              for focus, configs in groups]
    jobs = jobs or os.cpu_count() or 1
    log(f"regression: {n} configurations in {len(groups)} builds, seed {seed}, "
        f"{jobs} processes")
    results = []            # (index, focus, cfg, summary, failure)
    steps = clocks = 0
    coverage = Counter()
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(_run_group, configs, root): (focus, configs)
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
            small.write(str(path), {"made_by": _command(n, seed), "version": project_version(),
                                    "regression_seed": seed, "config": index,
                                    "failure": why, "shrink_runs": runs,
                                    "simplifications": kept})
            entry["reproducer"] = str(path)
            log(f"  wrote {path}: replay it with make sim CONFIG={path}")
        failures.append(entry)
    missed = [b for b in REQUIRED if not coverage.get(b)]
    summary = {
        "made_by": _command(n, seed), "version": project_version(), "seed": seed,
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


def _command(n, seed):
    return shlex.join(["python", "-m", "sim.regress", "--n", str(n), "--seed", str(seed)])


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m sim.regress", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1000, help="configurations (default 1000)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=None, help="processes (default: one per core)")
    ap.add_argument("--out", default="build/regress")
    ap.add_argument("--shrink-budget", type=int, default=40,
                    help="runs spent shrinking each divergence (0: do not shrink)")
    ap.add_argument("--inject", action="append", default=[], metavar="CONFIG:STEP",
                    help="corrupt the model's record at STEP of configuration CONFIG (to "
                         "see a divergence caught and shrunk); repeatable")
    args = ap.parse_args(argv)
    if args.n < 1 or (args.jobs is not None and args.jobs < 1):
        print("error: --n and --jobs must be positive", file=sys.stderr)
        return 2
    try:
        inject = dict(tuple(int(x) for x in text.split(":")) for text in args.inject)
    except ValueError:
        print(f"error: --inject {args.inject}: each must be CONFIG:STEP, two integers",
              file=sys.stderr)
        return 2
    s = regress(args.n, args.seed, args.out, args.jobs, args.shrink_budget, inject)
    print(json.dumps({k: s[k] for k in ("configs", "builds", "steps", "divergences",
                                        "generator_errors", "wall_s", "bins_missed")},
                     indent=1))
    print(coverage_table(s))
    print(f"wrote {Path(args.out) / 'summary.json'}", file=sys.stderr)
    return 1 if s["divergences"] or s["bins_missed"] else 0


if __name__ == "__main__":
    sys.exit(main())
