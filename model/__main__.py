"""Command line: ``python -m model COMMAND`` (``--help`` lists them)."""

import argparse
import json
import math
import os
import sys

from . import experiments
from .maze import MazeError, load_mazes
from .params import Params, ParamError
from .run import ALL_LEARNERS, run
from .output import OutputError, check_writable, manifest, write_atomic
from .trace import write_trace
from .world import check_mazes, grid_overrides


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, ``error: ...``, and exit code 2."""

    def error(self, message):
        self.exit(2, f"error: {message} (see {self.prog} --help)\n")


def positive(text):
    """An option's value that must be a positive integer (counts of steps, seeds, ...)."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive integer")
    return value


def _params(args):
    """The parameters of a command: ``--set`` overrides and, with ``--mazes``, the grid
    size of the maze file (a ``--set rows=``/``cols=`` that disagrees is refused). Without
    ``--mazes`` the world's six mazes are 5x5, so a command with a world refuses another
    grid (:func:`model.world.check_mazes`)."""
    sets = dict(Params.parse_assignment(a) for a in args.set or [])
    mazes = _mazes(args)
    if mazes:
        sets = grid_overrides(sets, mazes, args.mazes)
    p = Params().replace(**sets)
    if hasattr(args, "mazes"):
        check_mazes(mazes, p)
    return p


def _mazes(args):
    """The mazes of ``--mazes`` (read once per command), or ``None`` for the six."""
    if not getattr(args, "mazes", None):
        return None
    if getattr(args, "_mazes", None) is None:
        args._mazes = load_mazes(args.mazes)
    return args._mazes


def _write_json(path, data, params, args):
    """Write ``data`` with a manifest of what made it (the parameters, the ``--set``
    overrides, the maze file, the command, version, commit and tools), at once."""
    check_writable(path)
    data = {**data, "manifest": manifest(params, overrides=list(args.set or []),
                                         mazes=getattr(args, "mazes", None))}
    write_atomic(path, json.dumps(data, indent=1) + "\n")
    print(f"wrote {path}")


def _memory_markdown(params, rps):
    table = experiments.memory_table(params, rps)
    totals = experiments.memory_totals(table)
    lines = ["| learner | structure | words | bits/word | bits |", "|---|---|---:|---:|---:|"]
    for k, rows in table.items():
        for name, words, bits in rows:
            lines.append(f"| {k} | {name} | {words} | {bits} | {words * bits} |")
    lines += ["", "| learner | data words (learned tables) | bits held |", "|---|---:|---:|"]
    for k, t in totals.items():
        lines.append(f"| {k} | {t['data_words']} | {t['bits']} |")
    if "rp" in totals and "mmrl" in totals:
        rp, mm = totals["rp"], totals["mmrl"]
        pred = next(w for name, w, _ in table["mmrl"] if name == "transition predictors")
        lines += ["", f"RP system / MMRL: data words {rp['data_words']} / {mm['data_words']} "
                  f"= 1/{mm['data_words'] / rp['data_words']:.0f} (MMRL's predictors "
                  f"alone, the paper's count: {rp['data_words']} / {pred} = "
                  f"1/{pred / rp['data_words']:.0f}); bits {rp['bits']} / {mm['bits']} = "
                  f"1/{mm['bits'] / rp['bits']:.0f}."]
    return "\n".join(lines) + "\n"


def cmd_run(args):
    p = _params(args)
    mazes = _mazes(args)
    if args.trace:
        check_writable(args.trace)
    r = run(args.learner, args.nc, args.seed, args.steps, args.mode, p, mazes,
            trace=bool(args.trace))
    if args.trace:
        write_trace(args.trace, r.records)
        print(f"wrote {args.trace} ({len(r.records)} records)", file=sys.stderr)
    s = r.summary()
    s["oracle_reward"] = experiments.oracle_reward(args.nc, args.seed, args.steps, p, mazes)
    print(json.dumps(s, indent=1))


def cmd_fig3(args):
    from .plots import plot_fig3
    p = _params(args)
    check_writable(args.out, folder=True)
    data = experiments.fig3(args.nc, args.seed, args.steps, args.mode, p, mazes=_mazes(args))
    _write_json(os.path.join(args.out, "fig3.json"), data, p, args)
    plot_fig3(data, os.path.join(args.out, "fig3.png"))
    print(f"wrote {os.path.join(args.out, 'fig3.png')}")


def cmd_fig4(args):
    from .plots import plot_fig4
    p = _params(args)
    check_writable(args.out, folder=True)
    data = experiments.fig4(seeds=args.seeds, steps=args.steps, mode=args.mode, params=p,
                            workers=args.workers, mazes=_mazes(args))
    _write_json(os.path.join(args.out, "fig4.json"), data, p, args)
    plot_fig4(data, os.path.join(args.out, "fig4.png"))
    print(f"wrote {os.path.join(args.out, 'fig4.png')}")
    for l, v in data["learners"].items():
        print(f"{l:4s} " + " ".join(f"{m:7.1f}" for m in v["mean"])
              + (f"  ({v['mode']})" if v["mode"] != data["mode"] else ""))
    print("orac " + " ".join(f"{m:7.1f}" for m in data["oracle"]))
    return data


def cmd_memory(args, rps=None):
    text = _memory_markdown(_params(args), rps)
    path = os.path.join(args.out, "memory.md") if args.out else None
    if path:
        check_writable(path)
    print(text)
    if path:
        write_atomic(path, text)
        print(f"wrote {path}")


def cmd_sensitivity(args):
    from .plots import plot_sensitivity
    p = _params(args)
    check_writable(args.out, folder=True)
    data = experiments.sensitivity(seeds=args.seeds, mode=args.mode, params=p,
                                   workers=args.workers, mazes=_mazes(args))
    plot_sensitivity(data, os.path.join(args.out, "sensitivity.png"))
    data["sweeps"] = {k: {str(v): r for v, r in by.items()} for k, by in data["sweeps"].items()}
    _write_json(os.path.join(args.out, "sensitivity.json"), data, p, args)


def cmd_detection(args):
    data = experiments.detection_cost(args.nc, args.seeds, args.steps, args.mode,
                                      _params(args), _mazes(args))
    print(json.dumps(data, indent=1))


def cmd_mmrl(args):
    p = _params(args)
    mazes = _mazes(args)
    check_writable(args.out, folder=True)
    data = {"modules": experiments.mmrl_modules(seeds=args.seeds, params=p,
                                                workers=args.workers, mazes=mazes),
            "sensitivity": experiments.mmrl_sensitivity(seeds=args.seeds, params=p,
                                                        workers=args.workers, mazes=mazes)}
    sens = data["sensitivity"]
    sens["sweeps"] = {k: {str(v): r for v, r in by.items()} for k, by in sens["sweeps"].items()}
    _write_json(os.path.join(args.out, "mmrl.json"), data, p, args)
    m = data["modules"]
    print("Nc                     " + " ".join(f"{nc:7d}" for nc in m["nc"]))
    print("MMRL reward            " + " ".join(f"{v:7.1f}" for v in m["reward"]))
    print("Q-learning (float)     " + " ".join(f"{v:7.1f}" for v in sens["q"]))
    print("distinct owners        " + " ".join(f"{v:7.2f}" for v in m["distinct_owners"]))
    print("mazes met              " + " ".join(f"{v:7.2f}" for v in m["mazes_met"]))
    print("owner responsibility   " + " ".join(f"{v:7.2f}" for v in m["owner_responsibility"]))
    for name, by in sens["sweeps"].items():
        for v, r in by.items():
            print(f"{name + '=' + v:23s}" + " ".join(f"{x:7.1f}" for x in r))


def cmd_figures(args):
    cmd_fig3(args)
    data = cmd_fig4(args)
    # RPs counted as used: the most the RP system built on average at any Nc, rounded up.
    used = math.ceil(max(data["learners"]["rp"]["rps"]))
    cmd_memory(args, {"rp": used})


def main(argv=None):
    ap = Parser(prog="python -m model", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)

    def common(sp, out=True, world=True):
        sp.add_argument("--mode", choices=("fixed", "float"), default="fixed",
                        help="arithmetic (default fixed, the hardware's)")
        sp.add_argument("--set", action="append", metavar="NAME=VALUE",
                        help="override a parameter (repeatable), e.g. --set alpha=0.25")
        if world:
            sp.add_argument("--mazes", metavar="FILE",
                            help="maze file (default: the six 5x5 mazes); the grid size "
                                 "comes from it")
        if out:
            sp.add_argument("--out", default="build/figures", help="output folder")

    sp = sub.add_parser("run", help="one run: summary (and a trace file)")
    sp.add_argument("--learner", choices=ALL_LEARNERS, default="rp",
                    help="learner (mmrl: float mode only)")
    sp.add_argument("--nc", type=positive, default=1000)
    sp.add_argument("--seed", type=int, default=0)
    sp.add_argument("--steps", type=positive, default=20000)
    sp.add_argument("--trace", metavar="FILE", help="write the step trace (TSV)")
    common(sp, out=False)
    sp.set_defaults(func=cmd_run)

    for name, func, helptext in (("fig3", cmd_fig3, "Fig. 3: steps per trial over time"),
                                 ("fig4", cmd_fig4, "Fig. 4: total reward against Nc"),
                                 ("figures", cmd_figures, "Fig. 3, Fig. 4 and the memory "
                                                          "table")):
        sp = sub.add_parser(name, help=helptext)
        sp.add_argument("--nc", type=positive, default=1000, help="Nc of Fig. 3")
        sp.add_argument("--seed", type=int, default=0, help="seed of Fig. 3")
        sp.add_argument("--steps", type=positive, default=20000)
        sp.add_argument("--seeds", type=positive, default=20, help="seeds of Fig. 4")
        sp.add_argument("--workers", type=positive, default=None, help="processes (default: all "
                                                                   "cores)")
        common(sp)
        sp.set_defaults(func=func)

    sp = sub.add_parser("memory", help="data words and bits of each learner")
    common(sp, world=False)
    sp.set_defaults(func=cmd_memory)

    sp = sub.add_parser("sensitivity", help="sweep K, Rg, V, S and c_th one at a time")
    sp.add_argument("--seeds", type=positive, default=10)
    sp.add_argument("--workers", type=positive, default=None)
    common(sp)
    sp.set_defaults(func=cmd_sensitivity)

    sp = sub.add_parser("mmrl", help="MMRL: do its modules specialise, and its constants")
    sp.add_argument("--seeds", type=positive, default=10)
    sp.add_argument("--workers", type=positive, default=None)
    common(sp)
    sp.set_defaults(func=cmd_mmrl)

    sp = sub.add_parser("detection", help="what detecting a change costs the RP system")
    sp.add_argument("--nc", type=positive, default=1000)
    sp.add_argument("--seeds", type=positive, default=20)
    sp.add_argument("--steps", type=positive, default=20000)
    common(sp, out=False)
    sp.set_defaults(func=cmd_detection)

    args = ap.parse_args(argv)
    try:
        args.func(args)
    except (ParamError, MazeError, OutputError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except OSError as e:    # an output that failed after the checks (a full disk, say)
        print(f"error: {e.filename or 'output'}: {e.strerror}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
