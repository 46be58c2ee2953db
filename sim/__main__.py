"""``python -m sim``: cosimulate the generated Verilog against the golden model.

With no arguments: the paper's Fig. 3 configuration (RP learner, Nc = 1000, 20,000 steps,
seed 0) on Verilator where it works, Icarus otherwise. Writes ``build/sim/summary.json``,
both traces, the simulator's log and a plot of the run.
"""

import argparse
import json
import os
import sys

from model.params import LEARNERS, Params, ParamError

from .config import SIMULATORS, CosimConfig
from .plot import plot_cosim
from .runner import cosimulate, default_simulator
from .streams import RECEIVER_MODES


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m sim", description=__doc__)
    ap.add_argument("--learner", choices=LEARNERS, default="rp")
    ap.add_argument("--nc", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--sim", choices=SIMULATORS, default=os.environ.get("SIM") or None,
                    help="simulator (default: $SIM, else Verilator where it works)")
    ap.add_argument("--stalls", action="store_true",
                    help="hold observations back and refuse actions at random")
    ap.add_argument("--action-receiver", choices=RECEIVER_MODES, default=None,
                    help="how the action's receiver raises ready (default: random with "
                         "--stalls, else ready)")
    ap.add_argument("--trace-receiver", choices=RECEIVER_MODES, default=None,
                    help="how the trace's receiver raises ready (likewise)")
    ap.add_argument("--bad-state-at", type=int, default=None, metavar="STEP",
                    help="offer a state outside the grid at this step: the core must "
                         "refuse it and raise error")
    ap.add_argument("--waves", action="store_true", help="record a waveform")
    ap.add_argument("--out", default="build/sim")
    ap.add_argument("--set", action="append", metavar="NAME=VALUE", default=[],
                    help="override a parameter (repeatable)")
    ap.add_argument("--corrupt-step", type=int, default=None,
                    help="corrupt the model's record at this step (the check must fail)")
    ap.add_argument("--config", metavar="FILE", default=None,
                    help="replay a configuration file (one written by make regress, say); "
                         "the options above then do not apply, but --out, --sim, --waves")
    args = ap.parse_args(argv)
    try:
        if args.config:
            cfg = CosimConfig.read(args.config)
            cfg = CosimConfig(**{**cfg.to_dict(), "out_dir": args.out})
        else:
            overrides = dict(Params.parse_assignment(a) for a in args.set)
            cfg = CosimConfig(learner=args.learner, nc=args.nc, seed=args.seed,
                              steps=args.steps, stalls=args.stalls, out_dir=args.out,
                              params=overrides, corrupt_step=args.corrupt_step,
                              action_receiver=args.action_receiver,
                              trace_receiver=args.trace_receiver,
                              bad_state_at=args.bad_state_at)
    except (ParamError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    simulator = args.sim or default_simulator()
    print(f"cosimulating {cfg.learner}, Nc={cfg.nc}, seed {cfg.seed}, {cfg.steps} steps on "
          f"{simulator}{' with stalls' if cfg.stalls else ''}", file=sys.stderr)
    summary = cosimulate(cfg, simulator, waves=args.waves, root=args.out, quiet=False)
    wrote = "the traces"
    if cfg.random_observations is None:
        plot = os.path.join(args.out, "fig3_cosim.png")
        plot_cosim(os.path.join(args.out, "trace_core.tsv"),
                   os.path.join(args.out, "trace_model.tsv"), plot,
                   f"cosimulation on {simulator}: {cfg.learner}, Nc = {cfg.nc}, "
                   f"seed {cfg.seed}")
        wrote += f" and {plot}"
    print(json.dumps(summary, indent=1))
    print(f"wrote {os.path.join(args.out, 'summary.json')}, {wrote}", file=sys.stderr)
    if summary["mismatches"]:
        print(f"MISMATCH: {summary['first_mismatch']} (the whole report is in the "
              f"simulator's output above)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
