"""Running the cocotb testbench of the AXI4-Stream wrapper (:mod:`sim.axis_tb`) under
Verilator: the core's Verilog and the wrapper (:func:`flow.ip.axis.axis_wrapper`) built
once per parameters and kept, then a run of the golden model's configuration.
``python -m sim.axis_run [--steps 2000] [--learner rp] [--nc 1000] [--seed 0]
[--set NAME=VALUE] [--out build/axis]`` prints the summary's figures; exit code 1 on a
mismatch."""

import argparse
import hashlib
import json
import os
import sys
from pathlib import Path

from cocotb_tools.runner import get_runner

from eda.lock import build_lock
from eda.verilator import verilator_env
from flow import generate
from flow.ip.axis import axis_wrapper
from model.cli.options import positive
from model.output import OutputError, check_writable, manifest, write_atomic
from model.params import LEARNERS, Params, ParamError

from .axis_tb import AXIS_ENV
from .runner import NO_COCOTB_WAVES, QUICK_BUILD_ENV, QUICK_MAKE_FLAGS, _environ

__all__ = ["TOPLEVEL", "axis_cosimulate", "main"]

TOPLEVEL = "learner_core_axis"


def _build(params, root):
    """The Verilator build of the wrapper and the core for ``params`` (kept by the text of
    both); returns the runner and the build folder."""
    out = generate.build(params, "learner_core")
    files = {"learner_core.v": out.verilog, f"{TOPLEVEL}.v": axis_wrapper(out.port_map)}
    key = hashlib.sha256("".join(files.values()).encode()).hexdigest()[:12]
    quick = os.environ.get(QUICK_BUILD_ENV) == "1"
    build_dir = Path(root, f"build-axis-verilator-{key}{'-quick' if quick else ''}").resolve()
    os.environ.update(verilator_env())
    runner = get_runner("verilator")
    with build_lock(build_dir):
        if not (build_dir / "built").exists():
            print(f"building the wrapper for Verilator in {build_dir} ...", file=sys.stderr,
                  flush=True)
            build_dir.mkdir(parents=True, exist_ok=True)
            for name, text in files.items():
                (build_dir / name).write_text(text)
            env = dict(NO_COCOTB_WAVES)
            if quick:
                env["MAKEFLAGS"] = " ".join([os.environ.get("MAKEFLAGS", ""),
                                             *QUICK_MAKE_FLAGS]).strip()
            with _environ(**env):
                runner.build(sources=[build_dir / name for name in files],
                             hdl_toplevel=TOPLEVEL, build_dir=build_dir,
                             build_args=["-Wno-fatal"] + ([] if quick else ["-O3"]),
                             timescale=("1ns", "1ps"), always=True,
                             log_file=build_dir / "build.log")
            (build_dir / "built").write_text("")
    return runner, build_dir


def axis_cosimulate(params, out_dir, steps, learner="rp", nc=1000, seed=0, pause_seed=1,
                    root="build/sim", corrupt_step=None, reset_after=None):
    """Run ``steps`` steps of the golden model's run of ``learner``, ``nc``, ``seed``
    through the wrapper's streams (:mod:`sim.axis_tb`; ``corrupt_step``: the model's
    record of that step corrupted; ``reset_after``: ``aresetn`` pulled low after that many
    actions, a new run after it); return the summary it wrote (a mismatch is in it), with a
    manifest."""
    runner, build_dir = _build(params, root)
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    summary_path = out / "summary.json"
    summary_path.unlink(missing_ok=True)
    cfg = {"params": params.to_dict(), "learner": learner,
           "nc": nc, "seed": seed, "steps": steps, "pause_seed": pause_seed, "out": str(out),
           "corrupt_step": corrupt_step, "reset_after": reset_after}
    try:
        with _environ(**NO_COCOTB_WAVES):
            runner.test(test_module="sim.axis_tb", hdl_toplevel=TOPLEVEL,
                        hdl_toplevel_lang="verilog", build_dir=build_dir, test_dir=out,
                        extra_env={AXIS_ENV: json.dumps(cfg)}, timescale=("1ns", "1ps"),
                        results_xml=str(out / "results.xml"), log_file=out / "sim.log")
    except SystemExit:
        pass        # a failed test ends cocotb's runner so; the summary says
    if not summary_path.exists():
        raise RuntimeError(f"the testbench wrote no {summary_path}; see {out / 'sim.log'}")
    summary = json.loads(summary_path.read_text())
    summary["manifest"] = manifest(params, simulator="verilator")
    write_atomic(str(summary_path), json.dumps(summary, indent=1) + "\n")
    return summary


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m sim.axis_run", description=__doc__)
    ap.add_argument("--steps", type=positive, default=2000)
    ap.add_argument("--learner", choices=LEARNERS, default="rp")
    ap.add_argument("--nc", type=positive, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--set", action="append", metavar="NAME=VALUE", default=[])
    ap.add_argument("--out", default="build/axis")
    args = ap.parse_args(argv)
    try:
        params = Params().replace(**dict(Params.parse_assignment(a) for a in args.set))
        check_writable(args.out, folder=True)
        s = axis_cosimulate(params, args.out, args.steps, args.learner, args.nc, args.seed)
    except (ParamError, OutputError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"{s['steps']} steps through the AXI4-Stream wrapper (cocotbext-axi, every stream "
          f"paused {s['pause']:.0%} of the clocks): {s['mismatches']} mismatches, total "
          f"reward {s['total_reward']}, {s['wall_s']} s; {os.path.join(args.out, 'summary.json')}")
    if s["first_mismatch"]:
        print(s["first_mismatch"])
    return 1 if s["mismatches"] else 0


if __name__ == "__main__":
    sys.exit(main())
