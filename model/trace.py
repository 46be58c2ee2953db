"""The step trace, defined once: its fields, their order and widths, and its file format.

One record per learner step: the observation the core took, the action it gave, and what
the step changed. The hardware's trace stream and the golden model's records are both
built from :data:`FIELDS`; the cosimulation compares them field by field.
"""

import csv
from collections import namedtuple

from .output import atomic_file

__all__ = ["FIELDS", "FIELD_NAMES", "CORE_FIELDS", "TraceRecord", "Event", "MODE_NAMES",
           "MAZE_BITS", "MAX_MAZES", "event_names", "field_width", "write_trace",
           "read_trace"]

#: Width of the ``maze`` field, the world's index of the active maze: fixed, as every width
#: here is a function of the parameters alone. Five bits is the widest that keeps the
#: default record in three 32-bit words of the native trace file (94 + 2 = 96 bits,
#: :mod:`sim.tracefile`); eight would make every record a word longer. The model's own
#: trace (TSV) holds any index; the hardware closed loop (:class:`hdl.world.closed_loop.ClosedLoop`)
#: refuses more than :data:`MAX_MAZES` mazes.
MAZE_BITS = 5

#: The most mazes the trace's ``maze`` field can name.
MAX_MAZES = 1 << MAZE_BITS


class Event:
    """Bits of the ``events`` field."""
    DETECT = 1 << 0     # a detection episode began (R fell below Rg)
    LOAD = 1 << 1       # an RP was loaded into the Q-table
    ACCEPT = 1 << 2     # the trial under a loaded RP succeeded: the RP is kept in use
    REJECT = 1 << 3     # the trial under a loaded RP failed
    ADD = 1 << 4        # the learned policy was added to the RP memory
    ELIMINATE = 1 << 5  # the learned policy was too close to a stored RP and dropped
    PPC = 1 << 6        # partial policy correction reset greedy actions

    NAMES = ("detect", "load", "accept", "reject", "add", "eliminate", "ppc")
    WIDTH = 7


#: Learner modes (the ``mode`` field).
MODE_NAMES = ("learn", "try", "hold")


def event_names(mask):
    return [name for i, name in enumerate(Event.NAMES) if mask >> i & 1]


# (name, width as a function of Params, signed, produced by the core, meaning)
FIELDS = (
    ("step", lambda p: 32, False, True, "learner step, from 0"),
    ("maze", lambda p: MAZE_BITS, False, False, "active maze (the world's, not the core's)"),
    ("state", lambda p: p.state_bits, False, True, "observed state"),
    ("reward", lambda p: 1, False, True, "observed reward"),
    ("end", lambda p: 1, False, True, "the observation ends a trial"),
    ("action", lambda p: 2, False, True, "action chosen"),
    ("r_count", lambda p: p.rate_window.bit_length(), False, True,
     "successes among the last K trials, after this step"),
    ("mode", lambda p: 2, False, True, "learner mode after this step (MODE_NAMES)"),
    ("cursor", lambda p: p.rp_index_bits, False, True, "RP cursor after this step"),
    ("n_rps", lambda p: p.rp_count_bits, False, True, "RPs stored after this step"),
    ("q_write", lambda p: 1, False, True, "a TD update was written this step"),
    ("q_state", lambda p: p.state_bits, False, True, "state of the Q entry written"),
    ("q_action", lambda p: 2, False, True, "action of the Q entry written"),
    ("q_value", lambda p: p.q_width, True, True, "new value of the Q entry written"),
    ("events", lambda p: Event.WIDTH, False, True, "Event bits of this step"),
)

FIELD_NAMES = tuple(f[0] for f in FIELDS)
CORE_FIELDS = tuple(f[0] for f in FIELDS if f[3])
TraceRecord = namedtuple("TraceRecord", FIELD_NAMES)


def field_width(name, params):
    for f in FIELDS:
        if f[0] == name:
            return f[1](params)
    raise KeyError(name)


def write_trace(path, records):
    """Write records as tab-separated values with a header line of :data:`FIELD_NAMES`;
    the file is replaced at once (:func:`model.output.atomic_file`)."""
    with atomic_file(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, delimiter="\t", lineterminator="\n")
        w.writerow(FIELD_NAMES)
        w.writerows(records)


def read_trace(path):
    """Read a trace written by :func:`write_trace` back into :class:`TraceRecord` tuples."""
    with open(path, newline="", encoding="utf-8") as f:
        rows = csv.reader(f, delimiter="\t")
        header = tuple(next(rows, ()))
        if header != FIELD_NAMES:
            raise ValueError(f"{path}: not a trace file (header {header!r})")
        out = []
        for row in rows:
            values = [int(v) if v.lstrip("-").isdigit() else float(v) for v in row]
            out.append(TraceRecord(*values))
        return out
