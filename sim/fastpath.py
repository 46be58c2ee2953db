"""The native fast path: the closed loop's generated Verilog under Verilator, driven by a
small C++ main (``sim/native/loop_main.cpp``) with no Python per step, each run's trace
written to a file (:mod:`sim.tracefile`) and compared record by record with the golden
model's.

The builds are :mod:`sim.native_build`'s (its names are re-exported here): one build
serves every run of a parameter set and maze set. This module runs them: a run
(:class:`Run`) gives the main the learner, both seeds, Nc and the steps on one line; its
trace file is then checked against the golden model's records, and its clocks against
:func:`expected_clocks`.

    python -m sim.fastpath [--learner rp] [--nc 1000] [--seed 0] [--steps 20000]
                           [--set NAME=VALUE] [--mazes FILE] [--trace FILE]

builds (or reuses) the closed loop of the parameters and mazes (default: the six 5x5 mazes;
the grid of a maze file), runs one run and prints its check. Bad input is refused with one
line ``error: ...`` and exit code 2 before anything is built.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass

import numpy as np

from flow.synth_harness import check_design
from hdl.core.learner_core import LEARNER_CODES, step_burst_cycles
from hdl.multi.loop import START_CLOCKS, burst_rounds
from hdl.world.closed_loop import START_CYCLES
from hdl.world.maze_world import NC_BITS
from hdl.world.reference import world_seed_state
from model.cli.options import Parser, positive
from model.lfsr import seed_state
from model.maze import MazeError
from model.output import OutputError, check_writable
from model.params import LEARNERS, ParamError
from model.trace import FIELD_NAMES
from model.world import world_params

from .native_build import (DESIGNS, MAIN, MAKE_VARS, QUICK_MAKE_VARS, TOP, VERILATOR_FLAGS,
                           WRAPPER, NativeBuild, build, cached_loop_verilog, loop_verilog)
from .tracefile import Mismatch, first_mismatch, golden_records, read_trace

__all__ = ["MAIN", "WRAPPER", "TOP", "DESIGNS", "VERILATOR_FLAGS", "MAKE_VARS",
           "QUICK_MAKE_VARS", "NativeBuild", "loop_verilog", "cached_loop_verilog", "build",
           "Run", "simulate", "expected_clocks", "check", "run_and_check", "nc_value", "main"]


@dataclass(frozen=True)
class Run:
    """One run: the learner (``q``, ``ppc``, ``rp``), Nc, the run's seed (both LFSR seeds
    come from it, as in :func:`sim.tracefile.golden_records`), the steps, and where its trace
    goes."""
    learner: str
    nc: int
    seed: int
    steps: int
    path: str

    def line(self):
        if self.learner not in LEARNERS:
            raise ParamError(f"learner {self.learner!r}: must be one of {', '.join(LEARNERS)}")
        if not isinstance(self.nc, int) or not 1 <= self.nc < 1 << NC_BITS:
            raise ParamError(f"nc={self.nc!r}: must be an integer from 1 to "
                             f"2**{NC_BITS} - 1")
        if not isinstance(self.steps, int) or self.steps < 1:
            raise ParamError(f"steps={self.steps!r}: must be a positive integer")
        path = os.path.abspath(self.path)
        if any(c.isspace() or c in '"\\' for c in path):
            raise ParamError(f"trace path {path!r}: no blanks, quotes or backslashes")
        return (f"{LEARNER_CODES[self.learner]} {seed_state(self.seed)} "
                f"{world_seed_state(self.seed)} {self.nc} {self.steps} {path}\n")


def simulate(native, runs):
    """Run ``runs`` (:class:`Run`) on the build in one process; returns, per run, the main's
    report (``steps`` written, ``clocks``, ``sim_s``, ``cpu_s``, ``status``)."""
    text = "".join(r.line() for r in runs)
    for r in runs:
        os.makedirs(os.path.dirname(os.path.abspath(r.path)), exist_ok=True)
    proc = subprocess.run([str(native.binary)], input=text, capture_output=True, text=True)
    if proc.returncode not in (0, 1):
        raise RuntimeError(f"{native.binary} exited with {proc.returncode}: {proc.stderr}")
    reports = [json.loads(line) for line in proc.stdout.splitlines() if line.strip()]
    if len(reports) != len(runs):
        raise RuntimeError(f"{native.binary}: {len(reports)} reports for {len(runs)} runs: "
                           f"{proc.stderr}")
    return reports


def expected_clocks(params, events, report=None):
    """:func:`hdl.world.closed_loop.loop_cycles` of an array of the records' ``events``; for a
    run of the multi-learner loop (a ``report`` with its ``slot``), the clock of its last
    record, :data:`hdl.multi.loop.START_CLOCKS` ``+ slot + P * (rounds - 1)`` with
    :func:`hdl.multi.loop.learner_rounds`."""
    values, counts = np.unique(np.asarray(events), return_counts=True)
    if report is not None and "slot" in report:
        rounds = params.n_states + len(events) + sum(
            int(c) * burst_rounds(params, int(e)) for e, c in zip(values, counts))
        return START_CLOCKS + report["slot"] + report["learners"] * (rounds - 1)
    bursts = sum(int(c) * step_burst_cycles(params, int(e), lookahead=True)
                 for e, c in zip(values, counts))
    return params.n_states + START_CYCLES + len(events) + bursts


def check(params, run, report=None, mazes=None, want=None):
    """Compare a run's trace file with the golden model's records of the same run (or
    ``want``); with the main's ``report``, its clocks with :func:`expected_clocks` too.

    Returns a dict: the run's ``learner``, ``nc``, ``seed``, ``steps`` (records read), the
    hardware's and the model's ``reward`` (the rewards observed in the records: the last
    action's outcome comes after the last record), ``mismatch`` (``None`` or the first
    :class:`~sim.tracefile.Mismatch` as a dict), and from the report ``clocks``, ``sim_s``
    and ``cpu_s``."""
    _, got = read_trace(run.path)
    if want is None:
        want, _ = golden_records(params, run.learner, run.nc, run.seed, run.steps, mazes)
    bad = first_mismatch(got, want)
    clocks = report["clocks"] if report else None
    if bad is None and report is not None:
        if report["status"] != "ok":
            bad = Mismatch(len(got), "records", len(got), run.steps)
        else:
            expect = expected_clocks(params, want[:, FIELD_NAMES.index("events")], report)
            if clocks != expect:
                bad = Mismatch(len(got) - 1, "clocks", clocks, expect)
    reward = FIELD_NAMES.index("reward")
    return {"learner": run.learner, "nc": run.nc, "seed": run.seed, "steps": len(got),
            "reward": int(got[:, reward].sum()), "model_reward": int(want[:, reward].sum()),
            "mismatch": None if bad is None else {**bad.__dict__, "text": str(bad)},
            "clocks": clocks, "sim_s": report["sim_s"] if report else None,
            "cpu_s": report["cpu_s"] if report else None}


def run_and_check(native, runs, keep=True):
    """Simulate ``runs`` on ``native``, then check each against the golden model; the trace
    files are removed after their check unless ``keep``. Returns the checks' dicts."""
    reports = simulate(native, runs)
    out = []
    for run, rep in zip(runs, reports):
        out.append(check(native.params, run, rep, native.mazes))
        if not keep:
            os.unlink(run.path)
    return out


def nc_value(text):
    """An ``--nc`` on the command line: an integer from 1 to ``2**NC_BITS - 1``, the
    closed loop's ``nc`` input."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if not 1 <= value < 1 << NC_BITS:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer from 1 to "
                                         f"2**{NC_BITS} - 1")
    return value


def main(argv=None):
    ap = Parser(prog="python -m sim.fastpath",
                description="One run of the closed loop (the core and the hardware maze "
                            "world) on the native fast path, Verilator and a C++ main, its "
                            "trace checked record by record against the golden model's. "
                            "Builds are kept under build/fastpath and reused. Exit status 1 "
                            "on a mismatch, 2 on bad input.")
    ap.add_argument("--learner", default="rp", choices=LEARNERS,
                    help="learner (default: rp)")
    ap.add_argument("--nc", type=nc_value, default=1000,
                    help="steps between maze draws, 1 to 2**32 - 1 (default: 1000)")
    ap.add_argument("--seed", type=int, default=0,
                    help="the run's seed; both LFSR seeds come from it (default: 0)")
    ap.add_argument("--steps", type=positive, default=20000, help="steps (default: 20000)")
    ap.add_argument("--set", action="append", metavar="NAME=VALUE", default=[],
                    help="override a parameter (repeatable), e.g. --set rp_slots=4")
    ap.add_argument("--mazes", metavar="FILE",
                    help="maze file (default: the six 5x5 mazes); the grid size comes from "
                         "it")
    ap.add_argument("--trace", metavar="FILE",
                    help="keep the run's trace file here (default: a temporary file, removed)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        path = args.trace or os.path.join(tmp, "run.trace")
        try:
            params, mazes = world_params(args.set, args.mazes)
            check_design("closed_loop", params, None, mazes)
            if args.trace:
                check_writable(args.trace)
            run = Run(args.learner, args.nc, args.seed, args.steps, path)
            run.line()          # the run's own checks (the trace path's characters)
        except (ParamError, MazeError, OutputError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        try:
            native = build(params, mazes, make_vars=MAKE_VARS,
                           log=lambda m: print(m, file=sys.stderr))
            result, = run_and_check(native, [run])
        except RuntimeError as e:    # the build or the native main failed: not bad input
            print(f"error: {e}", file=sys.stderr)
            return 1
    print(json.dumps(result, indent=1))
    return 1 if result["mismatch"] else 0


if __name__ == "__main__":
    sys.exit(main())
