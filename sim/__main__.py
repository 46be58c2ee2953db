"""``python -m sim``: cosimulate the generated Verilog against the golden model.

With no arguments: the paper's Fig. 3 configuration (RP learner, Nc = 1000, 20,000 steps,
seed 0) on Verilator where it works, Icarus otherwise. Writes ``build/sim/summary.json``,
both traces, the simulator's log and a plot of the run.
"""

import dataclasses
import os
import sys

from model.cli.options import Parser
from model.output import check_writable
from model.params import LEARNERS, ParamError
from model.world import world_settings

from .config import SIMULATORS, CosimConfig
from .plot import plot_cosim
from .runner import cosimulate, default_simulator
from .streams import RECEIVER_MODES
from .waves import parse_window


def main(argv=None):
    ap = Parser(prog="python -m sim", description=__doc__)
    ap.add_argument("--learner", choices=LEARNERS, default="rp")
    ap.add_argument("--nc", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--sim", choices=SIMULATORS, default=None,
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
    ap.add_argument("--waves", action="store_true",
                    help="record a waveform (OUT/waves.fst, OUT/waves.gtkw): the streams, the "
                         "trace record's fields and the core's other ports")
    ap.add_argument("--wave-steps", metavar="FIRST:LAST", default=None,
                    help="record only those steps (implies --waves)")
    ap.add_argument("--waves-all", action="store_true",
                    help="record every net of the core too (implies --waves)")
    ap.add_argument("--out", default="build/sim")
    ap.add_argument("--set", action="append", metavar="NAME=VALUE", default=[],
                    help="override a parameter (repeatable)")
    ap.add_argument("--corrupt-step", type=int, default=None,
                    help="corrupt the model's record at this step (the check must fail)")
    ap.add_argument("--mazes", metavar="FILE", default=None,
                    help="maze file (default: the six 5x5 mazes); the grid size comes from it")
    ap.add_argument("--config", metavar="FILE", default=None,
                    help="replay a configuration file (one written by make regress, say); "
                         "the options above then do not apply, but --out, --sim and the "
                         "--waves options")
    args = ap.parse_args(argv)
    try:
        cfg = _config(ap, args)
        simulator = _simulator(args.sim)
        window = parse_window(args.wave_steps, cfg.steps) if args.wave_steps else None
        check_writable(args.out, folder=True)
    except ValueError as e:      # ParamError, MazeError, OutputError
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"cosimulating {cfg.learner}, Nc={cfg.nc}, seed {cfg.seed}, {cfg.steps} steps on "
          f"{simulator}{' with stalls' if cfg.stalls else ''}", file=sys.stderr)
    try:
        summary = cosimulate(cfg, simulator, waves=args.waves, root=args.out, quiet=False,
                             wave_steps=window, waves_all=args.waves_all)
    except ParamError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    wrote = ["summary.json", "trace_core.tsv", "trace_model.tsv"]
    if cfg.random_observations is None:
        plot = os.path.join(args.out, "fig3_cosim.png")
        plot_cosim(os.path.join(args.out, "trace_core.tsv"),
                   os.path.join(args.out, "trace_model.tsv"), plot,
                   f"cosimulation on {simulator}: {cfg.learner}, Nc = {cfg.nc}, "
                   f"seed {cfg.seed}")
        wrote.append("fig3_cosim.png")
    if summary.get("waves"):
        wrote += [os.path.basename(summary["waves"]), "waves.gtkw"]
    print(summary_lines(summary, args.out, wrote))
    if summary["testbench_error"]:
        print(f"TESTBENCH ERROR (not a verdict on the core): {summary['testbench_error']} "
              f"(the traceback is in the simulator's output above)", file=sys.stderr)
        return 1
    if summary["mismatches"]:
        print(f"MISMATCH: {summary['first_mismatch']} (the whole report is in the "
              f"simulator's output above)", file=sys.stderr)
        return 1
    return 0


def summary_lines(s, out, wrote):
    """The few lines a run ends with: the verdict, the run's figures, where the files are
    (``summary.json`` has everything)."""
    verdict = (f"{s['mismatches']} mismatches" if not s["testbench_error"]
               else "testbench error")
    rps = f"{s['rps']} RP{'' if s['rps'] == 1 else 's'}"
    lines = [f"{s['learner']}, Nc = {s['nc']}, seed {s['seed']}: {s['steps']:,} steps on "
             f"{s['simulator']}, {verdict}",
             f"  total reward {s['total_reward']:,}, {rps}, {s['cycles']:,} clocks "
             f"({s['steps'] / max(s['cycles'], 1):.3f} steps per clock); {s['wall_s']} s "
             f"simulated ({s['steps_per_s']:,} steps/s), build {s['build_s']} s"]
    if s.get("error"):
        lines.append(f"  the core raised error {s['error']}")
    lines.append(f"  in {out}: {', '.join(wrote)}")
    return "\n".join(lines)


#: Options that a configuration file replaces (``--config``): given with it, they are refused.
_RUN_OPTIONS = ("learner", "nc", "seed", "steps", "stalls", "action_receiver",
                "trace_receiver", "bad_state_at", "set", "corrupt_step", "mazes")


def _config(ap, args):
    """The run's :class:`CosimConfig` from the options, or from ``--config``."""
    if args.config:
        given = [name for name in _RUN_OPTIONS if getattr(args, name) != ap.get_default(name)]
        if given:
            names = ", ".join("--" + n.replace("_", "-") for n in given)
            raise ParamError(f"{names}: not with --config {args.config} (the file gives the "
                             f"run; only --out, --sim and the --waves options apply)")
        try:
            cfg = CosimConfig.read(args.config)
        except (TypeError, ValueError) as e:    # TypeError: params not a dict, say
            # the file named in every message (its fields' errors name only the field)
            raise ParamError(str(e) if str(args.config) in str(e)
                             else f"{args.config}: {e}") from None
        return dataclasses.replace(cfg, out_dir=args.out)
    world = world_settings(args.set, args.mazes)
    cfg = CosimConfig(learner=args.learner, nc=args.nc, seed=args.seed, steps=args.steps,
                      stalls=args.stalls, out_dir=args.out, params=world.overrides,
                      corrupt_step=args.corrupt_step, action_receiver=args.action_receiver,
                      trace_receiver=args.trace_receiver, bad_state_at=args.bad_state_at,
                      mazes=world.maze_text)
    for name in ("corrupt_step", "bad_state_at"):
        v = getattr(args, name)
        if v is not None and not 0 <= v < args.steps:
            # a step the run never reaches would do nothing, silently
            raise ParamError(f"--{name.replace('_', '-')} {v}: must be a step of the run, "
                             f"0 to {args.steps - 1}")
    return cfg


def _simulator(option):
    """The simulator: ``--sim``, else ``$SIM``, else the default; checked either way."""
    if option:
        return option
    env = os.environ.get("SIM")
    if env:
        if env not in SIMULATORS:
            raise ParamError(f"SIM={env}: must be one of {', '.join(SIMULATORS)}")
        return env
    return default_simulator()


if __name__ == "__main__":
    sys.exit(main())
