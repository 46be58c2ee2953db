"""``python -m flow.ip [--out build/ip] [--set NAME=VALUE ...] [--steps N] [--lint]
[--synth FILE] [--asic FILE] [--datasheet PATH]``: the learner core as IP.

Writes into ``--out``: ``learner_core.v``, ``learner_core.ports.json`` and
``learner_core_inst.v`` (as ``python -m flow.generate``), ``learner_core_axis.v`` (the
AXI4-Stream wrapper), ``learner_core.core`` (FuseSoC CAPI2: targets ``default``, ``sim``,
``lint``), ``learner_core.vlt`` (the core's Verilator waivers), ``sim/`` (the simulation
target's testbench, the core for Icarus and the golden model's run of ``--steps`` steps),
``datasheet.md`` and ``manifest.json``. The datasheet takes its measured figures from
``--synth`` and ``--asic`` (the last ``make synth`` and ``make asic`` summaries, or the LSI
summary ``python -m flow.asic.summary`` publishes) when they exist; ``--datasheet PATH``
writes it there too (``docs/datasheet.md``).
"""

import argparse
import json
import os
import shlex
import sys

from hdl.core.learner_core import check_params
from model.output import OutputError, check_writable, write_atomic
from model.params import Params, ParamError

from .build import lint_wrapper, write_ip


def _summary(path):
    """``{"path", "data"}`` of a summary file, None when there is none; an unreadable one
    is an error."""
    if not os.path.exists(path):
        return None
    try:
        with open(path, encoding="utf-8") as f:
            return {"path": path, "data": json.load(f)}
    except (OSError, ValueError) as e:
        raise ParamError(f"{path}: not a readable summary ({e})") from None


#: Where the figures are, in order: the last run's, then the copy the docs keep.
SYNTH_SUMMARIES = ("build/synth/summary.json", "docs/data/synth_summary.json")
LSI_SUMMARIES = ("build/asic/summary.json", "docs/data/lsi_summary.json")


def _first_summary(path, defaults):
    if path is not None:
        return _summary(path)
    return next((s for s in map(_summary, defaults) if s is not None), None)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m flow.ip", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="build/ip")
    ap.add_argument("--set", action="append", metavar="NAME=VALUE", default=[],
                    help="override a parameter (repeatable)")
    ap.add_argument("--steps", type=int, default=2000,
                    help="steps of the FuseSoC simulation target's run (default 2000)")
    ap.add_argument("--synth", default=None,
                    help="the FPGA summary (default build/synth/summary.json, else the "
                         "copy in docs/data/synth_summary.json)")
    ap.add_argument("--asic", default=None,
                    help="the LSI summary (default build/asic/summary.json, else the "
                         "published docs/data/lsi_summary.json)")
    ap.add_argument("--datasheet", metavar="PATH", help="write the datasheet there too")
    ap.add_argument("--lint", action="store_true",
                    help="Verilator -Wall on the wrapper with the core")
    args = ap.parse_args(argv)
    command = shlex.join(["python", "-m", "flow.ip", *(w for a in args.set for w in ("--set", a)),
                          *(["--steps", str(args.steps)] if args.steps != 2000 else [])])
    try:
        if args.steps < 1:
            raise ParamError(f"--steps {args.steps}: must be a positive integer")
        params = Params().replace(**dict(Params.parse_assignment(a) for a in args.set))
        check_params(params)
        summaries = {k: s for k, s in (("synth", _first_summary(args.synth, SYNTH_SUMMARIES)),
                                       ("asic", _first_summary(args.asic, LSI_SUMMARIES)))
                     if s is not None}
        check_writable(args.out, folder=True)
        if args.datasheet:
            check_writable(args.datasheet)
        paths = write_ip(args.out, params, command, steps=args.steps, summaries=summaries)
    except (ParamError, OutputError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for path in paths:
        print(f"wrote {path}")
    if args.datasheet:
        with open(os.path.join(args.out, "datasheet.md"), encoding="utf-8") as f:
            write_atomic(args.datasheet, f.read())
        print(f"wrote {args.datasheet}")
    if args.lint:
        rc = lint_wrapper(os.path.join(args.out, "learner_core.v"),
                          os.path.join(args.out, "learner_core_axis.v"), "learner_core_axis")
        print("wrapper lint: clean" if rc == 0 else f"wrapper lint: verilator exited with {rc}")
        return 1 if rc else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
