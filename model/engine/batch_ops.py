"""The scalar model's small operations on arrays of runs, one element (or row) per run:
the LFSR draw and the action choice of the lockstep batches (:mod:`model.engine.batch`,
:mod:`model.mmrl`)."""

import numpy as np

from model.lfsr import MASK, MAX_DRAW, TAP, WIDTH

__all__ = ["lfsr_draw", "row_max", "select_actions"]


def lfsr_draw(states, k):
    """:meth:`model.lfsr.Lfsr.draw` on an array of LFSR registers: returns the new
    registers and the ``k``-bit draws."""
    if not 1 <= k <= MAX_DRAW:
        raise ValueError(f"an LFSR draw takes 1 to {MAX_DRAW} bits, not {k}")
    new = ((states >> (WIDTH - k)) ^ (states >> (TAP - k))) & ((1 << k) - 1)
    return ((states << k) | new) & MASK, new


#: ``_FIRST_TIED[4*mask + o]``: the first action from ``o`` on (``o, o+1, ...`` mod 4)
#: whose bit is set in the 4-bit ``mask`` (the actions of the row's maximum).
_FIRST_TIED = np.array([next(((o + j) & 3 for j in range(4) if mask >> ((o + j) & 3) & 1), 0)
                        for mask in range(16) for o in range(4)], dtype=np.int64)


def row_max(rows):
    """The maximum of each row of a (runs, 4) array (faster than ``rows.max(axis=1)``)."""
    return np.maximum(np.maximum(rows[:, 0], rows[:, 1]), np.maximum(rows[:, 2], rows[:, 3]))


def select_actions(rows, draws, epsilon_count):
    """:func:`model.learner.select_action` on every run: ``rows`` of shape (runs, 4), one
    draw per run."""
    best = row_max(rows)
    tied = (rows[:, 0] == best) + (rows[:, 1] == best) * 2 + (rows[:, 2] == best) * 4 \
        + (rows[:, 3] == best) * 8
    greedy = _FIRST_TIED[tied * 4 + ((draws >> 2) & 3)]
    return np.where((draws >> 4) < epsilon_count, draws & 3, greedy)

