"""The learner's random source examined: does the LFSR's 8-bit draw change anything?

The core draws ``k = Params.random_bits`` [8] bits per step from a 31-bit Fibonacci LFSR
(:mod:`model.lfsr`, ``s[n] = s[n-31] XOR s[n-28]``). Drawn 8 bits at a time the draws are
far from independent: 8 is a power of two, so the stream also obeys
``s[n] = s[n-248] XOR s[n-224]`` (the recurrence squared three times) and every draw is the
XOR of the draws 28 and 31 before it, ``w[t] = w[t-28] XOR w[t-31]``, bit for bit; shorter
lags carry linear relations too (draw ``t``'s exploration bits are an XOR of bits of draw
``t-4``). This is measured in two parts:

- :func:`characterise` (:mod:`model.studies.lfsr_draws`): the dependence itself, exactly over the
  LFSR's full period (every draw bit is a linear function of the 31 state bits, so the
  joint distribution of any two draws is uniform on a subspace, which is enumerated),
  beside frequencies measured over a long stream of the LFSR and of a strong generator.
- :func:`study` (:mod:`model.studies.source_study`): paired runs of every learner with the LFSR
  and with a strong generator (:class:`~model.studies.sources.Pcg64Source`, numpy's PCG64) with
  the same seeds, hence the same maze schedules: per learner and Nc the mean of the
  seed-by-seed differences of total reward (strong minus LFSR) and its Student's t 95%
  interval, and the same for the RPs built.

``python -m model.studies.random_source`` (this module: the command line) runs both and writes
``random_source.json`` (with a manifest) and ``random_source.md``
(:mod:`model.studies.source_report`); ``--help`` lists its options. The names of those modules
are importable from here too.
"""

import argparse
import datetime
import json
import os
import sys
import time

from model.cli.options import Parser, natural, positive
from model.output import OutputError, check_writable, manifest, write_atomic
from model.params import Params, ParamError
from model.run import ALL_LEARNERS

from .experiments import FIG4_NC, ci95
from .lfsr_draws import (_stream, characterise, exact_pairs, exact_triples, measured,
                         symbolic_draws)
from .source_report import markdown, paired_rows, print_summary
from .source_study import MMRL_BATCH, TRAPPED, study
from .sources import SOURCES, Pcg64Source, make_source
from .sweep import ENGINE, ENGINES, set_engine

__all__ = ["Pcg64Source", "SOURCES", "make_source", "symbolic_draws", "characterise",
           "study", "main"]
# Names of the modules split out of this one, still used from here (the tests take ci95
# and _stream from here too).
__all__ += ["exact_pairs", "exact_triples", "measured", "MMRL_BATCH", "TRAPPED", "paired_rows",
            "markdown", "ci95", "_stream"]


def _seeds(text):
    value = positive(text)
    if value < 2:
        raise argparse.ArgumentTypeError(f"{text!r}: an interval needs at least 2 seeds")
    return value


def _learners(text):
    names = [x for x in text.split(",") if x]
    bad = [x for x in names if x not in ALL_LEARNERS]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"{text!r}: give a comma-separated list of "
                                         f"{', '.join(ALL_LEARNERS)}")
    return names


def build_parser():
    ncs = " ".join(str(n) for n in FIG4_NC)
    p = Parser(prog="python -m model.studies.random_source", description=(
        "The learner's random source examined: how the LFSR's draws depend on each other "
        "(exact and measured), then paired runs of every learner with the LFSR and with "
        "PCG64 (same seeds, same maze schedules): the mean difference of total reward and "
        "of RPs built, with its 95% interval. Writes random_source.json and "
        "random_source.md into --out."))
    p.add_argument("--seeds", type=_seeds, default=20, help="seeds per learner and Nc [20]")
    p.add_argument("--first-seed", type=natural, default=0,
                   help="the first seed; the runs take --seeds seeds from it [0]")
    p.add_argument("--steps", type=positive, default=20000, help="steps of each run [20000]")
    p.add_argument("--nc", type=positive, nargs="+", default=list(FIG4_NC),
                   help=f"the Nc to run [{ncs}]")
    p.add_argument("--learners", type=_learners, default=list(ALL_LEARNERS),
                   help=f"comma-separated [{','.join(ALL_LEARNERS)}]")
    p.add_argument("--workers", type=positive, default=None,
                   help="processes [every core]")
    p.add_argument("--out", default=os.path.join("build", "figures"),
                   help="output folder [build/figures]")
    p.add_argument("--engine", choices=ENGINES, default=ENGINE,
                   help="the LFSR's runs on: compiled [default], batch or scalar (the "
                        "strong source's run on the scalar model)")
    return p


def main(argv=None):
    """The command line; returns the exit code (2 for bad input, with one ``error:`` line)."""
    args = build_parser().parse_args(argv)
    try:
        set_engine(args.engine)
        check_writable(args.out, folder=True)
        params = Params()
        start, load_before = time.monotonic(), os.getloadavg()
        date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        c = characterise(params)
        res = study(args.learners, args.nc, args.seeds, args.steps, "fixed", params,
                    args.workers, first_seed=args.first_seed)
        workers = args.workers or os.cpu_count() or 1
        data = {"characterisation": c, "study": res,
                "run": {"date": date, "elapsed_s": time.monotonic() - start,
                        "workers": workers, "cpus": os.cpu_count(),
                        "load_before": list(load_before), "load_after": list(os.getloadavg())},
                "manifest": manifest(params)}
        paths = [os.path.join(args.out, f) for f in ("random_source.json", "random_source.md")]
        write_atomic(paths[0], json.dumps(data, indent=1) + "\n")
        write_atomic(paths[1], markdown(data))
        print_summary(data)
        print(f"wrote {paths[0]} and {paths[1]}")
    except (ParamError, OutputError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"error: {e.filename or 'output'}: {e.strerror}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
