"""Functional coverage of a cosimulation run: which corners of the core a run reached, as
named bins with hit counts, taken from the golden model as it steps (the core has matched
it step by step, so the corners are the core's too).

:data:`REQUIRED` lists the bins a regression must hit; a run's counts come from
:class:`Coverage` (steps) and :func:`run_bins` (what the run was configured to be).
"""

from collections import Counter

from model.lfsr import Lfsr
from model.trace import Event

from .streams import RECEIVER_MODES

__all__ = ["Coverage", "run_bins", "REQUIRED", "UNREACHABLE", "RESET_BINS"]

#: Burst kinds (and the clear, and a step with its action offered) a reset is aimed into.
RESET_BINS = ("CLEAR", "RUN", "LOAD", "PPC", "CORRELATE", "ADD")

#: Bins every regression must hit.
REQUIRED = (
    tuple(f"event_{name}" for name in Event.NAMES)
    + ("rp_memory_full", "rp_memory_wraps", "saturate_top", "tie_2", "tie_3", "tie_4",
       "explore", "learner_q", "learner_ppc", "learner_rp", "grid_small", "grid_5x5",
       "grid_large", "nc_1", "trial_limit_1", "random_observations")
    + tuple(f"reset_in_{state}" for state in RESET_BINS)
    + tuple(f"receiver_{mode}" for mode in RECEIVER_MODES))

#: Bins no run inside the contract can hit, with the reason; counted all the same.
UNREACHABLE = {
    "saturate_bottom": "a Q value is never negative: rewards are 0 or 1, the table starts "
                       "at 0, q_load is positive, and a TD step from q >= 0 towards a "
                       "target >= 0 with alpha < 1 stays >= 0 (the update datapath's own "
                       "test drives it to both ends)",
}


class _SaturationProbe:
    """The learner's fixed-point arithmetic, counting the TD results it saturates."""

    def __init__(self, arith, counts):
        self._arith = arith
        self._counts = counts
        self.zero, self.load = arith.zero, arith.load

    def update(self, q, reward, max_next, end):
        exact = self._arith.unsaturated(q, reward, max_next, end)
        if exact > self._arith.hi:
            self._counts["saturate_top"] += 1
        elif exact < self._arith.lo:
            self._counts["saturate_bottom"] += 1
        return self._arith.update(q, reward, max_next, end)


class Coverage:
    """Bins hit by the steps of one golden-model learner.

    Call :meth:`watch` on each learner (a reset makes a new one), :meth:`before` before
    each of its steps and :meth:`after` after it with the step's record.
    """

    def __init__(self, params):
        self.params = params
        self.counts = Counter()
        self._draw_bits = params.random_bits
        self._eps = params.epsilon_count
        self._lfsr = None

    def watch(self, learner):
        learner.arith = _SaturationProbe(learner.arith, self.counts)

    def before(self, learner):
        self._lfsr = learner.lfsr.state

    def after(self, learner, record):
        counts = self.counts
        draw = Lfsr(self._lfsr).draw(self._draw_bits)
        state, n_rps, events = record[2], record[9], record[14]
        if draw >> 4 < self._eps:
            counts["explore"] += 1
        else:
            row = learner.q[state * 4:state * 4 + 4]
            ties = row.count(max(row))
            if ties > 1:
                counts[f"tie_{ties}"] += 1
        for i, name in enumerate(Event.NAMES):
            if events >> i & 1:
                counts[f"event_{name}"] += 1
        slots = self.params.rp_slots
        if events & Event.ADD and n_rps == slots:
            # the add that fills the memory, and each one after it that overwrites a slot
            counts["rp_memory_wraps" if learner.rps_built > slots else "rp_memory_full"] += 1


def run_bins(cfg, params, resets_fired):
    """The bins a run hits by what it is: its learner, grid, world, receivers and the
    resets that fired (controller states)."""
    bins = Counter({f"learner_{cfg.learner}": 1})
    n = params.n_states
    bins["grid_5x5" if (params.rows, params.cols) == (5, 5)
         else "grid_small" if n < 25 else "grid_large"] += 1
    if cfg.random_observations is not None:
        bins["random_observations"] += 1
    elif cfg.nc == 1:
        bins["nc_1"] += 1
    if params.trial_limit == 1:
        bins["trial_limit_1"] += 1
    for mode in set(cfg.receivers()):
        bins[f"receiver_{mode}"] += 1
    for state in resets_fired:
        bins[f"reset_in_{state}"] += 1
    if cfg.bad_state_at is not None:
        bins["bad_state"] += 1
    return bins
