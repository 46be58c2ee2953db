"""``python -m flow.asic [--design core-small|core|closed-loop|lfsr] [--clock-ns N]
[--set NAME=VALUE] [--steps N] [--routed-steps N] [--abc-delay PS] [--no-layout] [--fast F]
[--seed S] [--density D] [--via-stack N] [--stage3] [--out build/asic]``:
the LSI flow of a design (see :mod:`flow.asic.run` and docs/lsi.md), its summary in
``OUT/DESIGN/summary.json``, and every design's in ``OUT/summary.json`` and
``OUT/summary.md``."""

import argparse
import json
import sys
from pathlib import Path

from model.cli.options import positive
from model.output import OutputError, check_writable, write_atomic
from model.params import ParamError

from .designs import DESIGNS, design_params
from .project import PlaceOptions
from .run import FIG3_STEPS, run
from .summary import merge_summary, summary_markdown
from .tools import FlowError


#: The placement's and the routing's defaults.
PLACE = PlaceOptions()


def _positive_float(text):
    try:
        value = float(text)
    except ValueError:
        value = 0.0
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive number")
    return value


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m flow.asic", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--design", default="core-small", choices=list(DESIGNS))
    ap.add_argument("--out", default="build/asic")
    ap.add_argument("--clock-ns", type=_positive_float, default=None,
                    help="run the routed gate-level simulation and the power at this "
                         "period (default: the shortest the routed timing meets)")
    ap.add_argument("--set", action="append", metavar="NAME=VALUE", default=[],
                    help="override a parameter of the design (repeatable)")
    ap.add_argument("--steps", type=positive, default=FIG3_STEPS,
                    help="steps of the synthesized netlist's gate-level run (the Fig. 3 "
                         "run's 20,000)")
    ap.add_argument("--routed-steps", type=positive, default=None,
                    help="steps of the routed netlist's run with its delays, the first of "
                         "the same run (default: all of --steps)")
    ap.add_argument("--fast", type=positive, default=PLACE.fast,
                    help="graywolf's effort divided by this (1: its default, hours)")
    ap.add_argument("--seed", type=int, default=None,
                    help="graywolf's random seed (default the design's: " + ", ".join(
                        f"{name} {d.seed}" for name, d in DESIGNS.items()) + ")")
    ap.add_argument("--abc-delay", type=positive, default=None, metavar="PS",
                    help="synthesize with ABC's area mapping under this delay target in ps and "
                         "cell sizing (default: qflow's script, which maps for delay)")
    ap.add_argument("--no-layout", dest="layout", action="store_false",
                    help="stop after the synthesis: its timing, its gate-level run and the "
                         "power from it (no placement or routing)")
    ap.add_argument("--density", type=float, default=None,
                    help="the cells' share of the rows before placement (qflow's "
                         "initial_density; default the design's: " + ", ".join(
                             f"{name} {d.density}" for name, d in DESIGNS.items()) + ")")
    ap.add_argument("--via-stack", type=positive, default=PLACE.via_stack,
                    help="vias qrouter may stack at a point (default qflow's "
                         f"{PLACE.via_stack} for these cells)")
    ap.add_argument("--stage3", action="store_true",
                    help="run qrouter's stage 3 once every net is routed (each net routed "
                         "again for shorter wires; hours on the paper-sized core)")
    args = ap.parse_args(argv)
    try:
        design_params(args.design, args.set)
        if args.density is not None and not 0.1 <= args.density <= 1.0:
            raise ParamError(f"--density {args.density}: must be from 0.1 to 1")
        if args.routed_steps is not None and args.routed_steps > args.steps:
            raise ParamError(f"--routed-steps {args.routed_steps}: the routed run is the "
                             f"first steps of the synthesized run's {args.steps}")
        check_writable(args.out, folder=True)
        density = DESIGNS[args.design].density if args.density is None else args.density
        seed = DESIGNS[args.design].seed if args.seed is None else args.seed
        place = PlaceOptions(fast=args.fast, seed=seed, density=density,
                             via_stack=args.via_stack, stage3=args.stage3)
        entry = run(args.design, args.out, clock_ns=args.clock_ns, assignments=args.set,
                    place=place, steps=args.steps, routed_steps=args.routed_steps,
                    layout=args.layout,
                    abc_delay_ps=args.abc_delay,
                    progress=lambda text: print(text, flush=True))
    except (ParamError, FlowError, OutputError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    everything = merge_summary(args.out)
    write_atomic(str(Path(args.out, "summary.json")), json.dumps(everything, indent=1) + "\n")
    write_atomic(str(Path(args.out, "summary.md")), summary_markdown(everything))
    print(summary_markdown({"designs": {args.design: entry}}), end="")
    print(f"wrote {Path(args.out, 'summary.json')} and summary.md")
    failed = entry.get("gls", {}).get("failed") or not entry.get("lvs_match", True) \
        or entry.get("drc_errors")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
