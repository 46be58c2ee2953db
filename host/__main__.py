"""The host's command line for a board running the learner (``docs/board.md``):

    python -m host --port /dev/ttyUSB1 info
    python -m host --port PORT run   --steps 20000 [--learner rp --seed 0 --nc 1000]
    python -m host --port PORT trace --steps 2000 --out trace.tsv [...]
    python -m host --port PORT step  --steps 2000 [--gym SixMaze-v0 | the model's world]
    python -m host --port PORT dump  [--out dump.json]
    python -m host --port PORT status
    python -m host --port PORT reset     # stop a RUN or a batch under way, and reset
    python -m host --port PORT sweep [--nc 100,200,...] [--seeds 20] [--learners q ppc rp]
                                     [--steps 20000] [--out build/host-sweep] [--check]

``run`` and ``trace`` need the world on the chip (the ECP5 boards), ``step`` the world on
the host (the iCEBreaker), ``sweep`` the many-learner build (``make bitstream
DESIGN=multi``): Fig. 4's runs in batches of the chip's slots, ``OUT/fig4.json`` (as
``python -m model fig4`` writes it, in the chip's world) and ``OUT/fig4.png``; with
``--check`` every run's totals against the golden model's, ``OUT/check.json``, exit 1 on a
mismatch. ``--port`` takes a device or a pyserial URL (``socket://``,
``loop://``). Bad input and a port that cannot be opened are one ``error:`` line, exit 2;
a link failure (no answer, a refusal) exit 1.
"""

import argparse
import json
import os
import sys

from hdl.core.controller import LEARNER_CODES
from hdl.world.reference import WorldReference, world_seed_state
from model.cli.options import Parser, nc_list, positive
from model.lfsr import seed_state
from model.output import OutputError, check_writable, manifest, write_atomic
from model.params import LEARNERS, Params, ParamError
from model.studies.experiments import FIG4_NC
from model.trace import FIELD_NAMES, MODE_NAMES, write_trace

from .link import Link, LinkError, open_port

COMMANDS = ("info", "run", "trace", "step", "dump", "status", "reset", "sweep")


def parse(argv):
    ap = Parser(prog="python -m host", description=__doc__.split("\n\n")[0],
                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--port", required=True, help="serial device or pyserial URL")
    ap.add_argument("--baud", type=positive, default=115200, help="default 115200")
    ap.add_argument("--timeout", type=float, default=10.0, help="seconds per answer")
    sub = ap.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        s = sub.add_parser(name)
        if name in ("run", "trace", "step"):
            s.add_argument("--steps", type=positive, default=2000)
            s.add_argument("--learner", choices=LEARNERS, default="rp")
            s.add_argument("--seed", type=int, default=0)
            s.add_argument("--nc", type=positive, default=1000)
        if name in ("trace", "dump"):
            s.add_argument("--out", help="output file (trace: TSV; dump: JSON)",
                           required=name == "trace")
        if name == "sweep":
            s.add_argument("--nc", type=nc_list, default=FIG4_NC,
                           help=f"Nc values (default {','.join(map(str, FIG4_NC))})")
            s.add_argument("--seeds", type=positive, default=20, help="seeds 0 to N-1")
            s.add_argument("--learners", nargs="+", default=list(LEARNERS), choices=LEARNERS)
            s.add_argument("--steps", type=positive, default=20000)
            s.add_argument("--out", default="build/host-sweep", metavar="DIR")
            s.add_argument("--check", action="store_true",
                           help="compare every run's totals with the golden model's")
        if name == "step":
            s.add_argument("--gym", metavar="ENV_ID",
                           help="a Gymnasium environment id (default: the model's six-maze "
                                "world, as the chip's would be)")
    return ap.parse_args(argv)


def main(argv=None):
    args = parse(argv)
    params = Params()
    try:
        if args.command == "sweep":
            check_writable(args.out, folder=True)
        elif getattr(args, "out", None):
            check_writable(args.out)
        if max(args.nc if args.command == "sweep" else [getattr(args, "nc", 1)]) >= 1 << 32:
            raise ParamError(f"nc={args.nc}: at most 2**32 - 1")
        port = open_port(args.port, args.baud)
    except (ParamError, OutputError, LinkError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    link = Link(port, params, timeout=args.timeout)
    try:
        if args.command == "reset":
            dropped = link.stop()
            link.check()
            print(f"reset ({dropped} frames of what ran before dropped)")
            return 0
        info = link.check()
        where = "on the chip" if info["world_on_chip"] else "on the host"
        many = (info["slots"] or 1) > 1
        if many and args.command not in ("info", "sweep"):
            raise LinkError(f"this board carries {info['slots']} learners (the many-learner "
                            f"build): use sweep")
        if args.command == "sweep" and not many:
            raise LinkError("this board carries one learner: use run (or trace, step)")
        if args.command == "sweep":
            return _sweep(args, link, params)
        if args.command == "info":
            print(json.dumps(info))
        elif args.command == "status":
            s = link.status()
            s["mode"] = MODE_NAMES[s["mode"]] if s["mode"] < 3 else s["mode"]
            print(json.dumps(s))
        elif args.command == "dump":
            q, rp = link.dump()
            text = json.dumps({"q": q, "rp": rp, "status": link.status()})
            if args.out:
                write_atomic(args.out, text)
                print(f"wrote {args.out}")
            else:
                print(text)
        else:
            link.config(LEARNER_CODES[args.learner], seed_state(args.seed),
                        world_seed_state(args.seed), args.nc)
            link.reset()
            if args.command in ("run", "trace"):
                if not info["world_on_chip"]:
                    raise LinkError("this board has the world on the host: use step")
                trace = args.command == "trace"
                done, records = 0, []
                chunk = max(1, min(args.steps, 10000 if not trace else 500))
                while done < args.steps:
                    n = min(chunk, args.steps - done)
                    got, total, reward = link.run(n, trace=trace)
                    records += got
                    done += n
                    print(f"\r{done:,} of {args.steps:,} steps", end="", file=sys.stderr,
                          flush=True)
                print(file=sys.stderr)
                if trace:
                    write_trace(args.out, records)
            else:
                if info["world_on_chip"]:
                    raise LinkError("this board has the world on the chip: use run")
                if args.gym:
                    import gymnasium as gym

                    from model.gym_env import register
                    from .gym_adapter import drive
                    register()
                    env = gym.make(args.gym)
                    _, _, records = drive(env, link, args.steps,
                                          continuing=args.gym.startswith("SixMaze"),
                                          seed=args.seed)
                else:
                    world = WorldReference(args.nc, args.seed, params.trial_limit)
                    obs = world.observe()
                    for i in range(args.steps):
                        action, _ = link.step(*obs)
                        obs = world.step(action)
                        if i % 500 == 499:
                            print(f"\r{i + 1:,} of {args.steps:,} steps", end="",
                                  file=sys.stderr, flush=True)
                    print(file=sys.stderr)
            s = link.status()
            rps = f"{s['n_rps']} RP{'' if s['n_rps'] == 1 else 's'}"
            print(f"{args.learner}, Nc = {args.nc}, seed {args.seed}, world {where}: "
                  f"{s['steps']:,} steps, total reward {s['reward']:,}, {rps}, "
                  f"mode {MODE_NAMES[s['mode']] if s['mode'] < 3 else s['mode']}; "
                  f"{s['frames_ok']} frames answered, {s['frames_bad']} refused")
            if args.command == "trace":
                print(f"wrote {args.out} ({len(FIELD_NAMES)} fields a record)")
    except LinkError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    finally:
        link.close()
    return 0


def _sweep(args, link, params):
    """``sweep``: the runs on the chip, fig4.json and its plot, the check."""
    from model.studies.plots import plot_fig4
    from .sweep import compare, fig4_data, run_batches
    runs = [(l, nc, s) for l in args.learners for nc in args.nc for s in range(args.seeds)]
    print(f"sweep: {len(runs)} runs of {args.steps:,} steps on {link.slots} slots",
          file=sys.stderr)
    results, figures = run_batches(link, runs, args.steps,
                                   report=lambda m: print(m, file=sys.stderr, flush=True))
    data = fig4_data(params, results, args.learners, args.nc, args.seeds, args.steps)
    data["chip"] = {"slots": link.slots, **figures}
    data["manifest"] = manifest(params, port=args.port)
    path = os.path.join(args.out, "fig4.json")
    write_atomic(path, json.dumps(data, indent=1) + "\n")
    plot_fig4(data, os.path.join(args.out, "fig4.png"))
    print(f"wrote {path} and fig4.png: {len(runs)} runs, {figures['batches']} batches, "
          f"{figures['clocks']:,} chip clocks, {figures['wall_s']:.1f} s")
    if not args.check:
        return 0
    check = compare(params, results, args.steps)
    write_atomic(os.path.join(args.out, "check.json"), json.dumps(check, indent=1) + "\n")
    print(f"check against the golden model: {check['runs']} runs, {check['mismatches']} "
          f"mismatches")
    for t in check["first"]:
        print(f"    {t}")
    return 1 if check["mismatches"] else 0


if __name__ == "__main__":
    sys.exit(main())
