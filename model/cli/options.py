"""What every command line of the project shares: an argument parser whose errors are one
line, and the option types (a positive integer, a list of Nc, a list of open choices, a
Dask scheduler's address), and the ``--scheduler`` option itself."""

import argparse

from model.cluster import check_address
from model.params import READINGS, ParamError

__all__ = ["Parser", "positive", "natural", "nc_list", "reading_list", "scheduler",
           "add_scheduler", "SCHEDULER_HELP"]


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


def natural(text):
    """An option's value that must be an integer, 0 or more (a first seed, say)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer, 0 or more")
    return value


def reading_list(text):
    """An option's value that must be a comma-separated list of open choices
    (:data:`model.params.READINGS`), each once."""
    names = text.split(",")
    bad = [n for n in names if n not in READINGS]
    if bad or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(
            f"{text!r}: give open choices, each once, of {', '.join(READINGS)}")
    return names


def nc_list(text):
    """An option's value that must be a comma-separated list of positive integers."""
    try:
        values = tuple(int(v) for v in text.split(","))
    except ValueError:
        values = ()
    if not values or min(values) < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of "
                                         f"positive integers")
    return values


def scheduler(text):
    """An option's value that must be ``local`` or a Dask scheduler's address
    (:func:`model.cluster.check_address`)."""
    try:
        return check_address(text)
    except ParamError as e:
        raise argparse.ArgumentTypeError(str(e).removeprefix("--scheduler ")) from None


SCHEDULER_HELP = ("run the independent seeded tasks on the Dask scheduler at ADDRESS "
                  "([tcp://]HOST:PORT), or with local on a Dask cluster of local processes "
                  "started for the command (default: local processes, no Dask); the "
                  "results are the same")


def add_scheduler(parser):
    """``--scheduler ADDRESS`` on ``parser`` (:data:`SCHEDULER_HELP`)."""
    parser.add_argument("--scheduler", type=scheduler, default=None, metavar="ADDRESS",
                        help=SCHEDULER_HELP)
