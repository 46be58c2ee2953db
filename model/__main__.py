"""Command line of the golden model: ``python -m model COMMAND`` (``--help`` lists the
commands, ``python -m model COMMAND --help`` the options of one)."""

import argparse
import json
import math
import os
import sys
import textwrap
import time

from . import experiments
from .maze import MazeError, load_mazes
from .cli import Parser, nc_list, positive, reading_list
from .params import READINGS, Params, ParamError
from .run import ALL_LEARNERS, run
from .output import OutputError, check_writable, manifest, write_atomic
from .trace import write_trace
from .world import world_params


def _params(args):
    """The parameters of a command: ``--set`` overrides and, with ``--mazes``, the grid
    size of the maze file (a ``--set rows=``/``cols=`` that disagrees is refused). Without
    ``--mazes`` the world's six mazes are 5x5, so a command with a world refuses another
    grid (:func:`model.world.check_mazes`)."""
    p, mazes = world_params(args.set or [], getattr(args, "mazes", None),
                            world=hasattr(args, "mazes"))
    args._mazes = mazes
    return p


def _mazes(args):
    """The mazes of ``--mazes`` (read once per command), or ``None`` for the six."""
    if not getattr(args, "mazes", None):
        return None
    if getattr(args, "_mazes", None) is None:
        args._mazes = load_mazes(args.mazes)
    return args._mazes


def _write_json(path, data, params, args, quiet=False):
    """Write ``data`` with a manifest of what made it (the parameters, the ``--set``
    overrides, the maze file, the command, version, commit and tools), at once; say so
    unless ``quiet``."""
    check_writable(path)
    data = {**data, "manifest": manifest(params, overrides=list(args.set or []),
                                         mazes=getattr(args, "mazes", None))}
    write_atomic(path, json.dumps(data, indent=1) + "\n")
    if not quiet:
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


#: Width of the help texts written here: argparse's own without a terminal (80 - 2).
WIDTH = 78

#: Short names of the learners in printed tables.
SHORT = {"q": "Q-learning", "ppc": "PPC", "rp": "RP system", "mmrl": "MMRL"}


class _Phase:
    """A long phase of a command on standard error: ``what ...`` when it starts, the time
    it took when it ends (``fig3: 4 runs (...) ... 4.1 s``)."""

    def __init__(self, what):
        self.what = what

    def __enter__(self):
        sys.stderr.write(f"{self.what} ... ")
        sys.stderr.flush()
        self.start = time.monotonic()
        return self

    def __exit__(self, kind, *_):
        sys.stderr.write(f"{time.monotonic() - self.start:.1f} s\n" if kind is None
                         else "failed\n")
        sys.stderr.flush()


def _table(header, rows):
    """Lines of a table: ``header`` and each row's cells right-aligned in columns as wide
    as their widest cell, the first column left-aligned."""
    widths = [max(len(str(r[i])) for r in [header] + rows) for i in range(len(header))]
    return ["  ".join(f"{c:<{w}}" if i == 0 else f"{c:>{w}}"
                      for i, (c, w) in enumerate(zip(r, widths))).rstrip()
            for r in [header] + rows]


def _fig4_table(data):
    """Fig. 4 as printed lines, one row per Nc: each learner's mean total reward and 95%
    interval, the oracle's reward and the RPs built (mean and 95% interval)."""
    learners = data["learners"]
    header = ["Nc"] + [SHORT.get(l, l) + (f" ({v['mode']})" if v["mode"] != data["mode"]
                                          else "") for l, v in learners.items()] + ["oracle"]
    built = [l for l, v in learners.items() if any(v["rps"])]
    header += [f"RPs built ({SHORT.get(l, l)})" for l in built]
    rows = []
    for i, nc in enumerate(data["nc"]):
        row = [str(nc)] + [f"{v['mean'][i]:.0f} ± {v['ci95'][i]:.0f}" for v in learners.values()]
        row.append(f"{data['oracle'][i]:.0f}")
        row += [f"{learners[l]['rps'][i]:.2f} ± {learners[l]['rps_ci95'][i]:.2f}" for l in built]
        rows.append(row)
    return [f"Fig. 4: total reward in {data['steps']} steps, mean ± 95% interval over "
            f"{data['seeds']} seeds ({data['mode']} mode)"] + _table(header, rows)


def _memory_summary(params, rps):
    """The memory table's totals as printed lines: data words and bits per learner."""
    totals = experiments.memory_totals(experiments.memory_table(params, rps))
    used = ", ".join(f"{n} RP{'s' if n != 1 else ''} counted as used by {SHORT.get(k, k)}"
                     for k, n in rps.items())
    return [f"Memory ({used}):"] + _table(
        ["", *(SHORT.get(k, k) for k in totals)],
        [["data words", *(str(t["data_words"]) for t in totals.values())],
         ["bits held", *(str(t["bits"]) for t in totals.values())]])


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


def _fig3(args, files):
    """Fig. 3 with its phases on standard error; the files written are added to ``files``."""
    from .plots import plot_fig3
    p = _params(args)
    if args.mode == "fixed":
        p.check_fixed()     # refused before a phase line is begun: the error is one line
    check_writable(args.out, folder=True)
    learners = experiments.ALL_LEARNERS
    with _Phase(f"fig3: {len(learners)} runs ({', '.join(learners)}; Nc = {args.nc}, "
                f"seed {args.seed}, {args.steps} steps, {args.mode})"):
        data = experiments.fig3(args.nc, args.seed, args.steps, args.mode, p,
                                mazes=_mazes(args))
    with _Phase("fig3: plot and data"):
        _write_json(os.path.join(args.out, "fig3.json"), data, p, args, quiet=True)
        plot_fig3(data, os.path.join(args.out, "fig3.png"))
    files += ["fig3.png", "fig3.json"]
    return data


def _fig4(args, files):
    """Fig. 4 with its progress on standard error; the files written are added to ``files``."""
    from .plots import plot_fig4
    p = _params(args)
    check_writable(args.out, folder=True)
    data = experiments.fig4(seeds=args.seeds, steps=args.steps, mode=args.mode, params=p,
                            workers=args.workers, mazes=_mazes(args), progress="fig4")
    with _Phase("fig4: plot and data"):
        _write_json(os.path.join(args.out, "fig4.json"), data, p, args, quiet=True)
        plot_fig4(data, os.path.join(args.out, "fig4.png"))
    files += ["fig4.png", "fig4.json"]
    return data


def _wrote(folder, files):
    print(f"wrote {', '.join(files)} in {folder}")


def cmd_fig3(args):
    files = []
    data = _fig3(args, files)
    for l, v in data["learners"].items():
        counts = {k: n for k, n in v["events"].items() if n}
        print(f"{SHORT.get(l, l):10s} total reward {v['total_reward']:5d}"
              + (f", RPs built {v['rps_built']}" if l == "rp" else "")
              + (", events: " + ", ".join(f"{k} {n}" for k, n in counts.items())
                 if counts else ""))
    _wrote(args.out, files)


def cmd_fig4(args):
    files = []
    data = _fig4(args, files)
    print("\n".join(_fig4_table(data)))
    _wrote(args.out, files)


def cmd_memory(args, rps=None, quiet=False):
    text = _memory_markdown(_params(args), rps)
    path = os.path.join(args.out, "memory.md") if args.out else None
    if path:
        check_writable(path)
    if not quiet:
        print(text)
    if path:
        write_atomic(path, text)
        if not quiet:
            print(f"wrote {path}")
    return text


def cmd_sensitivity(args):
    from .plots import plot_sensitivity
    p = _params(args)
    check_writable(args.out, folder=True)
    data = experiments.sensitivity(seeds=args.seeds, mode=args.mode, params=p,
                                   workers=args.workers, mazes=_mazes(args))
    plot_sensitivity(data, os.path.join(args.out, "sensitivity.png"))
    print(f"RP system, mean ± 95% interval over {data['seeds']} seeds ({args.mode} mode)")
    first = 24
    print(f"{'Nc':<{first}}" + "".join(f"{nc:>12}" for nc in data["nc"]))
    q = data["q"]
    print(f"{'Q-learning (reference)':<{first}}"
          + "".join(f"{f'{m:.0f} ± {c:.0f}':>12}" for m, c in zip(q["mean"], q["ci95"])))
    for name, by in data["sweeps"].items():
        symbol = data["symbols"].get(name, name)
        for v, r in by.items():
            mark = " (default)" if str(v) == str(data["defaults"][name]) else ""
            print(f"{f'{symbol} = {v}{mark}':<{first}}" + "".join(
                f"{f'{m:.0f} ± {c:.0f}':>12}" for m, c in zip(r["rp"], r["ci95"]["rp"])))
    data["sweeps"] = {k: {str(v): r for v, r in by.items()} for k, by in data["sweeps"].items()}
    _write_json(os.path.join(args.out, "sensitivity.json"), data, p, args, quiet=True)
    _wrote(args.out, ["sensitivity.png", "sensitivity.json"])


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


def cmd_claims(args):
    from . import claims
    p = _params(args)
    if args.mode == "fixed":
        p.check_fixed()
    md, js = (os.path.join(args.out, name) for name in ("claims.md", "claims.json"))
    for path in (md, js):
        check_writable(path)
    source = os.path.join(args.source, "fig4.json") if args.source else None
    data = claims.claims(args.seeds, args.steps, args.mode, p, args.nc, args.fig3_nc,
                         args.workers, "claims", _mazes(args), source, args.mazes)
    _write_json(js, data, p, args, quiet=True)
    made = manifest(p, overrides=list(args.set or []), mazes=args.mazes)
    write_atomic(md, claims.markdown(data, made))
    print(f"The paper's claims ({data['seeds']} seeds, {data['steps']} steps, {args.mode}):")
    for c in data["claims"]:
        print(f"{c['id']:<3} {c['verdict']:<16} {c['claim']}\n{'':21}{c['measured']}")
    _wrote(args.out, ["claims.md", "claims.json"])


def cmd_study(args):
    from . import study
    from .plots import plot_study
    p = _params(args)
    if args.mode == "fixed":
        p.check_fixed()
    names = ("reconstruction.md", "reconstruction.json", "reconstruction.png")
    md, js, png = (os.path.join(args.out, name) for name in names)
    for path in (md, js, png):
        check_writable(path)
    choices = None if args.choices is None else {n: READINGS[n] for n in args.choices}
    data = study.study(args.seeds, args.steps, args.mode, p, args.nc, args.fig3_nc,
                       args.workers, True, _mazes(args), choices)
    _write_json(js, data, p, args, quiet=True)
    write_atomic(md, study.markdown(data, manifest(p, overrides=list(args.set or []),
                                                   mazes=args.mazes)))
    plot_study(data, png)
    print(f"The paper's open choices ({len(data['combinations'])} combinations, "
          f"{data['seeds']} seeds, {data['steps']} steps, {args.mode}):")
    for cid, hits in data["reproduces"].items():
        print(f"  claim {cid:<3} holds under {len(hits)} of {len(data['combinations'])}")
    spread = data["main_effects"]["spread"]
    print("  spread of RP - Q by choice: " + ", ".join(
        f"{n} {s:.0f}" for n, s in sorted(spread.items(), key=lambda x: -x[1])))
    _wrote(args.out, list(names))


def cmd_figures(args):
    start = time.monotonic()
    files = []
    _fig3(args, files)
    data = _fig4(args, files)
    # RPs counted as used: the most the RP system built on average at any Nc, rounded up.
    used = math.ceil(max(data["learners"]["rp"]["rps"]))
    cmd_memory(args, {"rp": used}, quiet=True)
    files.append("memory.md")
    print("\n".join(_fig4_table(data)))
    print()
    print("\n".join(_memory_summary(_params(args), {"rp": used})))
    print(f"wrote {', '.join(files)} in {args.out} ({time.monotonic() - start:.1f} s)")


# -- the parser ----------------------------------------------------------------------------

class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Help texts with each option's default (unless it has none, or its text says it),
    descriptions and epilogs as written (:func:`build_parser` wraps them), and the
    commands listed without argparse's line of their metavar above them."""

    def add_argument(self, action):
        super().add_argument(action)
        if action.nargs == argparse.PARSER:     # the commands are indented 2 more
            longest = max(len(name) for name in action.choices)
            self._action_max_length = max(self._action_max_length,
                                          longest + self._current_indent + 4)

    def _format_action(self, action):
        text = super()._format_action(action)
        if action.nargs == argparse.PARSER:
            text = text.split("\n", 1)[1]
        return text

    def _get_help_string(self, action):
        text = action.help or ""
        if "%(default)" in text or "default:" in text or not action.option_strings \
                or action.default is None or action.default is False \
                or action.default == argparse.SUPPRESS:
            return text
        return text + " (default: %(default)s)"


def parameters_epilog(mmrl=True, width=WIDTH):
    """The names ``--set`` takes: each with its symbol in the paper, its default and what
    it is (from :class:`~model.params.Params`' docstring, :func:`model.experiments.
    param_docs`); fields documented together (``rows, cols``) are listed together. Without
    ``mmrl``, MMRL's own fields are left out."""
    defaults = Params()
    groups = []
    for name, (symbol, desc) in experiments.param_docs(keep_together="\0").items():
        if name.startswith("mmrl_") and not mmrl:
            continue
        if groups and groups[-1][2] == desc and groups[-1][1] == symbol:
            groups[-1][0].append(name)
        else:
            groups.append([[name], symbol, desc])
    lines = ["parameters --set takes (NAME = default  [its symbol in the paper]):"]
    for names, symbol, desc in groups:
        first = desc.split(". ")[0].rstrip(".")
        default = ", ".join(str(getattr(defaults, n)) for n in names)
        head = f"  {', '.join(names)} = {default}" + (f"  [{symbol}]" if symbol else "")
        text = first[0].upper() + first[1:] if first else ""
        lines += textwrap.wrap(text, width, initial_indent=f"{head:<30} ",
                               subsequent_indent=" " * 31) or [head]
    return "\n".join(lines).replace("\0", " ")


DESCRIPTION = textwrap.fill(
    "The golden model of the module-based learning system of Ono, Sasaki and Iwata: a "
    "robot in a world of mazes that change every Nc steps, learning with Q-learning (q), "
    "partial policy correction (ppc), the RP system, which keeps a few representation "
    "policies (rp), or Doya's MMRL (mmrl, a software baseline). It runs one learner, the "
    "paper's Fig. 3 and Fig. 4, the memory table and the studies around them, in the "
    "hardware's bit-exact fixed point or in floating point.", WIDTH)

EPILOG = """\
examples:
  python -m model figures                 Fig. 3, Fig. 4 and the memory table in
                                          build/figures (what make figures runs)
  python -m model run --learner rp --nc 1000 --seed 3 --trace build/trace.tsv
  python -m model fig3 --nc 250 --seed 4
  python -m model fig4 --seeds 40 --set corr_threshold=0.8
  python -m model memory
  python -m model sensitivity --seeds 10
  python -m model mmrl
  python -m model detection --nc 1000
  python -m model claims                  the paper's claims, each with a verdict

Every command takes --set NAME=VALUE to change a parameter: python -m model
COMMAND --help lists the names with the paper's symbols (K is rate_window,
Rg rate_threshold, V visit_threshold, S success_run, c_th corr_threshold) and
their defaults. Every command with a world takes --mazes FILE. Bad input ends
in one line, error: ..., with exit code 2."""


def build_parser():
    """The parser of ``python -m model``."""
    ap = Parser(prog="python -m model", description=DESCRIPTION, epilog=EPILOG,
                formatter_class=HelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True, metavar="command",
                            title="commands")

    def command(name, func, helptext, description, mmrl=True):
        sp = sub.add_parser(name, help=helptext, description=textwrap.fill(description, WIDTH),
                            epilog=parameters_epilog(mmrl), formatter_class=HelpFormatter)
        sp.set_defaults(func=func)
        return sp

    def common(sp, out=None, world=True, mode="", mmrl=True):
        if mode is not None:
            sp.add_argument("--mode", choices=("fixed", "float"), default="fixed",
                            help="arithmetic: fixed, the hardware's bit-exact fixed point, "
                                 "or float" + (mode or (" (MMRL runs in float either way)"
                                                        if mmrl else "")))
        sp.add_argument("--set", action="append", metavar="NAME=VALUE",
                        help="change a parameter (repeatable), e.g. --set rate_window=5 for "
                             "K = 5; the names are listed below")
        if world:
            sp.add_argument("--mazes", metavar="FILE",
                            help="maze file, in model/mazes.txt's format; the grid size comes "
                                 "from it (default: the six 5x5 mazes)")
        if out:
            sp.add_argument("--out", default="build/figures", metavar="FOLDER",
                            help=f"output folder, for {out}")

    nc_help = "Nc: steps between maze changes"
    sp = command("run", cmd_run, "one run of one learner: its summary (JSON), a trace file",
                 "One run of one learner in the world: its summary as JSON on standard "
                 "output (reward, trials, RPs built, events, the oracle's reward).")
    sp.add_argument("--learner", choices=ALL_LEARNERS, default="rp",
                    help="Q-learning (q), partial policy correction (ppc), the RP system "
                         "(rp) or MMRL (mmrl, with --mode float)")
    sp.add_argument("--nc", type=positive, default=1000, help=nc_help)
    sp.add_argument("--seed", type=int, default=0, help="seed of the world and the learner")
    sp.add_argument("--steps", type=positive, default=20000, help="learning steps")
    sp.add_argument("--trace", metavar="FILE", help="write the step trace (TSV) to FILE")
    common(sp, mode=" (MMRL: float only)")

    sp = command("fig3", cmd_fig3, "Fig. 3: steps per trial over time, one seed",
                 "Fig. 3: each learner's steps per trial over time under the active maze, "
                 "one run each, with the RP system's events (fig3.png, fig3.json).")
    sp.add_argument("--nc", type=positive, default=1000, help=nc_help)
    sp.add_argument("--seed", type=int, default=0, help="seed of the runs")
    sp.add_argument("--steps", type=positive, default=20000, help="steps of each run")
    common(sp, out="fig3.png and fig3.json")

    ncs = ", ".join(str(n) for n in experiments.FIG4_NC)
    sp = command("fig4", cmd_fig4, "Fig. 4: total reward against Nc, over seeds",
                 f"Fig. 4: each learner's total reward against Nc ({ncs}), mean and 95% "
                 f"interval over seeds, the oracle and the RPs built (fig4.png, fig4.json); "
                 f"the table is printed.")
    sp.add_argument("--seeds", type=positive, default=experiments.FIG4_SEEDS,
                    help="seeds per learner and Nc")
    sp.add_argument("--steps", type=positive, default=20000, help="steps of each run")
    sp.add_argument("--workers", type=positive, default=None,
                    help="processes (default: one per core)")
    common(sp, out="fig4.png and fig4.json")

    sp = command("figures", cmd_figures, "Fig. 3, Fig. 4 and the memory table (make figures)",
                 "Fig. 3, Fig. 4 and the memory table, as make figures makes them: "
                 "fig3.png, fig3.json, fig4.png, fig4.json and memory.md; a summary (the "
                 "Fig. 4 table, the memory) is printed at the end.")
    sp.add_argument("--nc", type=positive, default=1000, help="Nc of Fig. 3")
    sp.add_argument("--seed", type=int, default=0, help="seed of Fig. 3")
    sp.add_argument("--seeds", type=positive, default=experiments.FIG4_SEEDS,
                    help="seeds of Fig. 4")
    sp.add_argument("--steps", type=positive, default=20000, help="steps of every run")
    sp.add_argument("--workers", type=positive, default=None,
                    help="processes for Fig. 4 (default: one per core)")
    common(sp, out="every file")

    sp = command("memory", cmd_memory, "data words and bits each learner holds",
                 "Data words and bits each learner holds, counted from its real structures "
                 "(printed, and memory.md).")
    common(sp, out="memory.md", world=False, mode=None)

    sp = command("sensitivity", cmd_sensitivity, "sweep K, Rg, V, S and c_th one at a time",
                 "The RP system's and PPC's total reward as K, Rg, V, S and c_th move one at "
                 "a time from their defaults (Nc = 250, 1000, 5000; 20000 steps), Q-learning "
                 "as the reference (sensitivity.png, sensitivity.json).", mmrl=False)
    sp.add_argument("--seeds", type=positive, default=10, help="seeds per setting and Nc")
    sp.add_argument("--workers", type=positive, default=None,
                    help="processes (default: one per core)")
    common(sp, out="sensitivity.png and sensitivity.json", mmrl=False)

    sp = command("mmrl", cmd_mmrl, "MMRL: do its modules specialise, and its constants",
                 "Whether MMRL's modules specialise, and its reward as its constants move "
                 "(Nc = 250, 1000, 5000; float, as MMRL always runs; mmrl.json).")
    sp.add_argument("--seeds", type=positive, default=10, help="seeds per setting and Nc")
    sp.add_argument("--workers", type=positive, default=None,
                    help="processes (default: one per core)")
    common(sp, out="mmrl.json", mode=None)

    def claim_options(sp, seeds_help):
        """The options of the commands that judge the claims: seeds, steps, the Nc of
        claims 1 to 3 and of claim 4, the workers."""
        sp.add_argument("--seeds", type=positive, default=experiments.FIG4_SEEDS,
                        help=seeds_help)
        sp.add_argument("--steps", type=positive, default=20000, help="steps of each run")
        sp.add_argument("--nc", type=nc_list, default=experiments.FIG4_NC, metavar="LIST",
                        help=f"Nc of claims 1 to 3, comma-separated (default: {ncs})")
        sp.add_argument("--fig3-nc", type=positive, default=1000,
                        help="Nc of claim 4 (Fig. 3)")
        sp.add_argument("--workers", type=positive, default=None,
                        help="processes (default: one per core)")

    sp = command("claims", cmd_claims, "the paper's claims, each with a verdict",
                 "The paper's claims, one row each: the claim, the measured figure, its 95% "
                 "interval (paired over seeds), the seeds and a verdict, holds, refuted or "
                 "not significant (claims.md, claims.json; the definitions are in "
                 "claims.md).")
    claim_options(sp, "seeds per learner and Nc")
    sp.add_argument("--from", dest="source", metavar="FOLDER",
                    help="take claims 1 to 3 from FOLDER/fig4.json (of the same seeds, "
                         "steps, mode, parameters and maze file) instead of a sweep")
    common(sp, out="claims.md and claims.json", mode=" (MMRL is not run: claim 5 counts "
                                                   "its structures)")

    sp = command("study", cmd_study, "which reading of the paper's open choices reproduces it",
                 "The paper's open choices (corr_domain, ppc_trigger, rp_load, rp_judge) "
                 "in a full factorial: the RP system under every combination, paired against "
                 "Q-learning and PPC on the same seeds, each combination judged claim by "
                 "claim; the combinations that reproduce each claim and the main effects "
                 "(reconstruction.md, reconstruction.json, reconstruction.png).")
    claim_options(sp, "seeds per learner, Nc and combination")
    sp.add_argument("--choices", type=reading_list, default=None, metavar="LIST",
                    help=f"cross only these choices, comma-separated, the others at the "
                         f"specification's reading (default: all, {','.join(READINGS)})")
    common(sp, out="reconstruction.md, .json and .png", mmrl=False)

    sp = command("detection", cmd_detection, "what detecting a change costs the RP system",
                 "What detecting a change costs the RP system: the steps from a maze change "
                 "to its detection, the RPs tried (JSON on standard output).", mmrl=False)
    sp.add_argument("--nc", type=positive, default=1000, help=nc_help)
    sp.add_argument("--seeds", type=positive, default=20, help="seeds")
    sp.add_argument("--steps", type=positive, default=20000, help="steps of each run")
    common(sp, mmrl=False)
    return ap


def main(argv=None):
    args = build_parser().parse_args(argv)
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
