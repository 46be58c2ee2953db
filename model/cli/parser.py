"""The parser of the golden model's command line, ``python -m model COMMAND`` (``--help``
lists the commands, ``python -m model COMMAND --help`` the options of one), and
:func:`main`, which parses the options and dispatches to the commands of
:mod:`model.cli.commands`."""

import argparse
import sys
import textwrap

from model.cluster import session
from model.maze import MazeError
from model.output import OutputError
from model.params import READINGS, Params, ParamError
from model.run import ALL_LEARNERS
from model.studies import experiments
from model.studies.sweep import ENGINE, ENGINES, set_engine

from .commands import (cmd_claims, cmd_detection, cmd_fig3, cmd_fig4, cmd_figures,
                       cmd_mazes_study, cmd_memory, cmd_mmrl, cmd_run, cmd_sensitivity,
                       cmd_study)
from .options import Parser, add_scheduler, natural, nc_list, positive, reading_list

__all__ = ["HelpFormatter", "parameters_epilog", "build_parser", "main"]

#: Width of the help texts written here: argparse's own without a terminal (80 - 2).
WIDTH = 78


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
    it is (from :class:`~model.params.Params`' docstring, :func:`model.studies.experiments.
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
  python -m model mazes-study --sets 100  the claims under generated maze sets
  python -m model claims --scheduler local   the same on a Dask cluster of local
                                          processes (or --scheduler HOST:PORT)

Every command takes --set NAME=VALUE to change a parameter: python -m model
COMMAND --help lists the names with the paper's symbols (K is rate_window,
Rg rate_threshold, V visit_threshold, S success_run, c_th corr_threshold) and
their defaults. Every command with a world takes --mazes FILE. Bad input ends
in one line, error: ..., with exit code 2."""


NC_HELP = "Nc: steps between maze changes"


def _command(sub, name, func, helptext, description, mmrl=True):
    """A command's parser under ``sub``, its description wrapped, the names ``--set`` takes
    as its epilog."""
    sp = sub.add_parser(name, help=helptext, description=textwrap.fill(description, WIDTH),
                        epilog=parameters_epilog(mmrl), formatter_class=HelpFormatter)
    sp.set_defaults(func=func)
    return sp


def _common(sp, out=None, world=True, mode="", mmrl=True):
    """The options most commands share: ``--mode`` (unless ``mode`` is None; ``mode`` is
    added to its help), ``--set``, ``--mazes`` (with ``world``) and ``--out`` (with
    ``out``, the files it is for)."""
    if mode is not None:
        sp.add_argument("--mode", choices=("fixed", "float"), default="fixed",
                        help="arithmetic: fixed, the hardware's bit-exact fixed point, "
                             "or float" + (mode or (" (MMRL runs in float either way)"
                                                    if mmrl else "")))
    sp.add_argument("--set", action="append", metavar="NAME=VALUE",
                    help="change a parameter (repeatable), e.g. --set rate_window=5 for "
                         "K = 5; the names are listed below")
    sp.add_argument("--engine", choices=ENGINES, default=ENGINE,
                    help="how the runs are run, with the same results: compiled "
                         "(numba, the default), batch (numpy lockstep batches) or "
                         "scalar (the readable model, one run at a time)")
    if world:
        sp.add_argument("--mazes", metavar="FILE",
                        help="maze file, in model/mazes.txt's format; the grid size comes "
                             "from it (default: the six 5x5 mazes)")
    if out:
        sp.add_argument("--out", default="build/figures", metavar="FOLDER",
                        help=f"output folder, for {out}")


def _workers(sp, what="processes (default: one per core)"):
    """``--workers`` and ``--scheduler`` (the commands that sweep)."""
    sp.add_argument("--workers", type=positive, default=None, help=what)
    add_scheduler(sp)


def _fig4_ncs():
    return ", ".join(str(n) for n in experiments.FIG4_NC)


def _add_run(sub):
    sp = _command(sub, "run", cmd_run, "one run of one learner: its summary (JSON), a trace file",
                  "One run of one learner in the world: its summary as JSON on standard "
                  "output (reward, trials, RPs built, events, the oracle's reward).")
    sp.add_argument("--learner", choices=ALL_LEARNERS, default="rp",
                    help="Q-learning (q), partial policy correction (ppc), the RP system "
                         "(rp) or MMRL (mmrl, with --mode float)")
    sp.add_argument("--nc", type=positive, default=1000, help=NC_HELP)
    sp.add_argument("--seed", type=int, default=0, help="seed of the world and the learner")
    sp.add_argument("--steps", type=positive, default=20000, help="learning steps")
    sp.add_argument("--trace", metavar="FILE", help="write the step trace (TSV) to FILE")
    _common(sp, mode=" (MMRL: float only)")


def _add_figures(sub):
    """``fig3``, ``fig4`` and ``figures``."""
    sp = _command(sub, "fig3", cmd_fig3, "Fig. 3: steps per trial over time, one seed",
                  "Fig. 3: each learner's steps per trial over time under the active maze, "
                  "one run each, with the RP system's events (fig3.png, fig3.json).")
    sp.add_argument("--nc", type=positive, default=1000, help=NC_HELP)
    sp.add_argument("--seed", type=int, default=0, help="seed of the runs")
    sp.add_argument("--steps", type=positive, default=20000, help="steps of each run")
    _common(sp, out="fig3.png and fig3.json")

    sp = _command(sub, "fig4", cmd_fig4, "Fig. 4: total reward against Nc, over seeds",
                  f"Fig. 4: each learner's total reward against Nc ({_fig4_ncs()}), mean and "
                  f"95% interval over seeds, the oracle and the RPs built (fig4.png, "
                  f"fig4.json); the table is printed.")
    sp.add_argument("--seeds", type=positive, default=experiments.FIG4_SEEDS,
                    help="seeds per learner and Nc")
    sp.add_argument("--steps", type=positive, default=20000, help="steps of each run")
    _workers(sp)
    _common(sp, out="fig4.png and fig4.json")

    sp = _command(sub, "figures", cmd_figures,
                  "Fig. 3, Fig. 4 and the memory table (make figures)",
                  "Fig. 3, Fig. 4 and the memory table, as make figures makes them: "
                  "fig3.png, fig3.json, fig4.png, fig4.json and memory.md; a summary (the "
                  "Fig. 4 table, the memory) is printed at the end.")
    sp.add_argument("--nc", type=positive, default=1000, help="Nc of Fig. 3")
    sp.add_argument("--seed", type=int, default=0, help="seed of Fig. 3")
    sp.add_argument("--seeds", type=positive, default=experiments.FIG4_SEEDS,
                    help="seeds of Fig. 4")
    sp.add_argument("--steps", type=positive, default=20000, help="steps of every run")
    _workers(sp, "processes for Fig. 4 (default: one per core)")
    _common(sp, out="every file")


def _add_memory_and_sweeps(sub):
    """``memory``, ``sensitivity`` and ``mmrl``."""
    sp = _command(sub, "memory", cmd_memory, "data words and bits each learner holds",
                  "Data words and bits each learner holds, counted from its real structures "
                  "(printed, and memory.md).")
    _common(sp, out="memory.md", world=False, mode=None)

    sp = _command(sub, "sensitivity", cmd_sensitivity,
                  "sweep K, Rg, V, S and c_th one at a time",
                  "The RP system's and PPC's total reward as K, Rg, V, S and c_th move one at "
                  "a time from their defaults (Nc = 250, 1000, 5000; 20000 steps), Q-learning "
                  "as the reference (sensitivity.png, sensitivity.json).", mmrl=False)
    sp.add_argument("--seeds", type=positive, default=10, help="seeds per setting and Nc")
    _workers(sp)
    _common(sp, out="sensitivity.png and sensitivity.json", mmrl=False)

    sp = _command(sub, "mmrl", cmd_mmrl, "MMRL: do its modules specialise, and its constants",
                  "Whether MMRL's modules specialise, and its reward as its constants move "
                  "(Nc = 250, 1000, 5000; float, as MMRL always runs; mmrl.json).")
    sp.add_argument("--seeds", type=positive, default=10, help="seeds per setting and Nc")
    _workers(sp)
    _common(sp, out="mmrl.json", mode=None)


def _claim_options(sp, seeds_help):
    """The options of the commands that judge the claims: seeds, steps, the Nc of claims 1
    to 3 and of claim 4, the workers."""
    sp.add_argument("--seeds", type=positive, default=experiments.FIG4_SEEDS,
                    help=seeds_help)
    sp.add_argument("--steps", type=positive, default=20000, help="steps of each run")
    sp.add_argument("--nc", type=nc_list, default=experiments.FIG4_NC, metavar="LIST",
                    help=f"Nc of claims 1 to 3, comma-separated (default: {_fig4_ncs()})")
    sp.add_argument("--fig3-nc", type=positive, default=1000,
                    help="Nc of claim 4 (Fig. 3)")
    _workers(sp)


def _add_claims(sub):
    """``claims`` and ``study``."""
    sp = _command(sub, "claims", cmd_claims, "the paper's claims, each with a verdict",
                  "The paper's claims, one row each: the claim, the measured figure, its 95% "
                  "interval (paired over seeds), the seeds and a verdict, holds, refuted or "
                  "not significant (claims.md, claims.json; the definitions are in "
                  "claims.md).")
    _claim_options(sp, "seeds per learner and Nc")
    sp.add_argument("--from", dest="source", metavar="FOLDER",
                    help="take claims 1 to 3 from FOLDER/fig4.json (of the same seeds, "
                         "steps, mode, parameters and maze file) instead of a sweep")
    _common(sp, out="claims.md and claims.json", mode=" (MMRL is not run: claim 5 counts "
                                                    "its structures)")

    sp = _command(sub, "study", cmd_study,
                  "which reading of the paper's open choices reproduces it",
                  "The paper's open choices (corr_domain, ppc_trigger, rp_load, rp_judge) "
                  "in a full factorial: the RP system under every combination, paired "
                  "against Q-learning and PPC on the same seeds, each combination judged "
                  "claim by claim; the combinations that reproduce each claim and the main "
                  "effects (reconstruction.md, reconstruction.json, reconstruction.png).")
    _claim_options(sp, "seeds per learner, Nc and combination")
    sp.add_argument("--choices", type=reading_list, default=None, metavar="LIST",
                    help=f"cross only these choices, comma-separated, the others at the "
                         f"specification's reading (default: all, {','.join(READINGS)})")
    _common(sp, out="reconstruction.md, .json and .png", mmrl=False)

    sp = _command(sub, "mazes-study", cmd_mazes_study,
                  "the claims under many generated maze sets, and what moves them",
                  "Is the paper's result a property of its mazes? The claims judged as "
                  "claims judges them under generated sets of six 5x5 mazes (seeded, their "
                  "structure as named factors) and under the project's own; the factors' "
                  "effects on each claim with 95% intervals, the measured features' "
                  "correlations, and the sets under which every claim holds, as maze files "
                  "(mazes_study.md, .json, mazes_effects.png, mazes_spread.png, holding/).",
                  mmrl=False)
    sp.add_argument("--sets", type=positive, default=1000, help="maze sets")
    sp.add_argument("--first-set", type=natural, default=0,
                    help="seed of the first maze set")
    _claim_options(sp, "seeds per learner, Nc and maze set")
    sp.set_defaults(seeds=20)
    _common(sp, out="mazes_study.md, .json, the plots and holding/", world=False,
            mmrl=False)


def _add_detection(sub):
    sp = _command(sub, "detection", cmd_detection, "what detecting a change costs the RP system",
                  "What detecting a change costs the RP system: the steps from a maze change "
                  "to its detection, the RPs tried (JSON on standard output).", mmrl=False)
    sp.add_argument("--nc", type=positive, default=1000, help=NC_HELP)
    sp.add_argument("--seeds", type=positive, default=20, help="seeds")
    sp.add_argument("--steps", type=positive, default=20000, help="steps of each run")
    _common(sp, mmrl=False)


def build_parser():
    """The parser of ``python -m model``: the commands in the order ``--help`` lists them."""
    ap = Parser(prog="python -m model", description=DESCRIPTION, epilog=EPILOG,
                formatter_class=HelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True, metavar="command",
                            title="commands")
    for add in (_add_run, _add_figures, _add_memory_and_sweeps, _add_claims, _add_detection):
        add(sub)
    return ap


def main(argv=None):
    """Parse ``argv`` and run the command: 0, or 2 after one ``error:`` line."""
    args = build_parser().parse_args(argv)
    try:
        set_engine(getattr(args, "engine", ENGINE))
        with session(getattr(args, "scheduler", None), getattr(args, "workers", None)):
            args.func(args)
    except (ParamError, MazeError, OutputError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except OSError as e:    # an output that failed after the checks (a full disk, say)
        print(f"error: {e.filename or 'output'}: {e.strerror}", file=sys.stderr)
        return 2
    return 0
