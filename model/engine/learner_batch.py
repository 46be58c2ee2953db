"""The learners of several runs in lockstep (:class:`LearnerBatch`), over numpy arrays, and
whether a parameter set fits them (:func:`batchable`).

Every step does the scalar learner's work in its order (the TD update, the trial end, the
decision) on all runs at once; the work of a trial end that only some runs reach (an RP
load, partial policy correction, an RP added or eliminated) is done on those runs' rows
only.
"""

import numpy as np

from model.learner import HOLD, LEARN, TRY
from model.lfsr import seed_state
from model.params import LEARNERS, ParamError, exact
from model.trace import Event, TraceRecord

from .batch_ops import lfsr_draw, row_max, select_actions

__all__ = ["LearnerBatch", "batchable"]

_EVENT_BITS = np.arange(Event.WIDTH)


def _fixed_bound(params):
    """The largest magnitude the fixed-point TD step reaches before its shift."""
    a, g = params.fixed_coefficient("alpha"), params.fixed_coefficient("gamma")
    cf = params.coef_frac
    big = 1 << (params.q_width - 1)
    return a * (((1 << params.q_frac) << cf) + g * big + (big << cf))


def batchable(params, mode):
    """Whether :class:`LearnerBatch` can run ``params`` in ``mode``: in fixed point, the TD
    step must fit 64-bit integers (it does for every width up to 32 bits with up to 14
    coefficient fraction bits, and the default format by far)."""
    return mode == "float" or _fixed_bound(params) < 1 << 62


class LearnerBatch:
    """Learners of several runs (:class:`model.learner.Learner`), stepped together.

    Parameters
    ----------
    params : Params
    kinds : sequence of str
        ``"q"``, ``"ppc"`` or ``"rp"`` per run.
    seeds : sequence of int
        Run seeds; each run's LFSR starts from :func:`model.lfsr.seed_state` of its seed.
    mode : str
        ``"fixed"`` or ``"float"``, for every run.
    trace : bool
        Keep every step's record fields (see :meth:`records`).

    Attributes
    ----------
    q : ndarray, shape (runs, n_states * 4)
        The Q-tables, ``q[r, 4*s + a]``: integers in units of ``2**-q_frac`` in fixed point.
    rp : ndarray, shape (runs, rp_slots, n_states)
        The RP memories.
    n_rps, cursor, write_slot, rps_built : ndarray
        Per run, as the scalar learner's attributes.
    event_counts : ndarray, shape (runs, Event.WIDTH)
    """

    def __init__(self, params, kinds, seeds, mode="fixed", trace=False):
        for k in kinds:
            if k not in LEARNERS:
                raise ParamError(f"learner {k!r}: must be one of {', '.join(LEARNERS)}")
        if len(kinds) != len(seeds):
            raise ValueError("one seed per learner is needed")
        if mode not in ("fixed", "float"):
            raise ParamError(f"arithmetic mode {mode!r}: must be fixed or float")
        p = self.params = params
        if mode == "fixed":
            p.check_fixed()
            if not batchable(p, mode):
                raise ParamError(f"q_width={p.q_width}, coef_frac={p.coef_frac}: the TD step "
                                 f"does not fit 64-bit integers; run these one at a time "
                                 f"(model.run.run)")
        self.arith = mode
        r, n = len(seeds), p.n_states
        self.n_runs, self.n_states = r, n
        self._runs = np.arange(r)
        kinds = np.array(kinds)
        self.detect = kinds != "q"
        self.use_rp = (kinds == "rp") & (p.rp_slots > 0)
        if mode == "fixed":
            self.zero, self.load, dtype = 0, p.fixed_q_load(), np.int64
            self._a, self._g = p.fixed_coefficient("alpha"), p.fixed_coefficient("gamma")
            self._cf, self._one = p.coef_frac, 1 << p.q_frac
            self._shift = 2 * p.coef_frac
            self._half = 1 << (self._shift - 1) if p.rounding == "nearest" else 0
            self._lo, self._hi = -(1 << (p.q_width - 1)), (1 << (p.q_width - 1)) - 1
        else:
            self.zero, self.load, dtype = 0.0, float(p.q_load), np.float64
            self._alpha, self._gamma = p.alpha, p.gamma
        self.q = np.zeros((r, n * 4), dtype=dtype)
        self.rp = np.zeros((r, p.rp_slots, n), dtype=np.int64)
        z = lambda: np.zeros(r, dtype=np.int64)  # noqa: E731
        self.n_rps, self.write_slot, self.cursor = z(), z(), z()
        self.window, self.filled, self.r_count = z(), z(), z()
        self.consec, self.mode, self.tries = z(), z(), z()
        self.in_episode = np.zeros(r, dtype=bool)
        self.ppc_done = np.zeros(r, dtype=bool)
        self.visits = np.zeros((r, n), dtype=np.int64)
        self.lfsr = np.array([seed_state(s) for s in seeds], dtype=np.int64)
        self.prev = None            # 4*state + action of the last decisions
        self.steps = 0
        self.rps_built = z()
        self.event_counts = np.zeros((r, Event.WIDTH), dtype=np.int64)
        self.tracing = trace
        self._trace = []
        # the parameters a step reads, computed once (some are properties of Params)
        self._k, self._k_mask = p.rate_window, (1 << p.rate_window) - 1
        self._threshold, self._success_run = p.rate_count_threshold, p.success_run
        self._visit_threshold, self._random_bits = p.visit_threshold, p.random_bits
        self._eps_count, self._corr_threshold = p.epsilon_count, p.corr_match_threshold
        c_th = exact(p.corr_threshold)
        self._corr_num, self._corr_den = c_th.numerator, c_th.denominator
        self._window_judge = p.rp_judge == "window"
        self._every_failure = p.ppc_trigger == "failure"
        self._replace_on_load = p.rp_load == "replace"
        self._seen_domain = p.corr_domain == "visited"
        self.learn_seen = np.zeros((r, n), dtype=bool)
        self._state_index = np.arange(n) * 4
        self._row_base = self._runs * (n * 4)       # each run's Q-table in the flat array
        self._visit_base = self._runs * n

    # -- one step of every run -------------------------------------------------------------

    def step(self, states, rewards, ends):
        """One observation per run (integer arrays, ``ends`` boolean); returns the actions.
        The observations must be within the contract (the batch does not check them: the
        world it runs in makes them)."""
        q, prev = self.q.reshape(-1), self.prev
        q_rows = self.q.reshape(-1, 4)               # row run*n_states + state
        cell = self._visit_base + states
        events = written = None
        if prev is not None:
            entry = self._row_base + prev
            v = self._update(q[entry], rewards, row_max(np.take(q_rows, cell, axis=0)), ends)
            q[entry] = v
            written = v
            if ends.any():
                events = self._trial_end(np.flatnonzero(ends), rewards > 0)
        self.lfsr, draws = lfsr_draw(self.lfsr, self._random_bits)
        actions = select_actions(np.take(q_rows, cell, axis=0), draws, self._eps_count)
        visits = self.visits.reshape(-1)
        visits[cell] = np.minimum(visits[cell] + 1, self._visit_threshold)
        if self._seen_domain:
            seen = self.learn_seen.reshape(-1)
            seen[cell] |= self.mode == LEARN
        if self.tracing:
            self._trace.append((states, rewards, ends, actions, self.r_count.copy(),
                                self.mode.copy(), self.cursor.copy(), self.n_rps.copy(),
                                None if prev is None else (prev, written), events))
        self.prev = states * 4 + actions
        self.steps += 1
        return actions

    def _update(self, q, reward, max_next, end):
        """The TD step of :mod:`model.arith` on every run."""
        if self.arith == "float":
            target = np.where(end, reward, reward + self._gamma * max_next)
            return q + self._alpha * (target - q)
        cf = self._cf
        t = (reward * self._one) << cf
        t = t + np.where(end, 0, self._g * max_next)
        v = q + ((self._a * (t - (q << cf)) + self._half) >> self._shift)
        return np.minimum(np.maximum(v, self._lo), self._hi)

    # -- trial end -------------------------------------------------------------------------

    def _trial_end(self, ended, success):
        """The scalar learner's ``_trial_end`` on the runs ``ended`` (indices); returns the
        Event bits of every run (0 where none)."""
        k = self._k
        success = success[ended]
        window = self.window[ended]
        leaving = (window >> (k - 1)) & 1
        self.window[ended] = ((window << 1) | success) & self._k_mask
        count = self.r_count[ended] + success - leaving
        self.r_count[ended] = count
        filled = np.minimum(self.filled[ended] + 1, k)
        self.filled[ended] = filled
        below = (filled == k) & (count < self._threshold)
        consec = np.where(success, np.minimum(self.consec[ended] + 1, self._success_run), 0)
        self.consec[ended] = consec
        events = np.zeros(self.n_runs, dtype=np.int64)
        act = self.detect[ended]
        if act.any():
            runs, success = ended[act], success[act]
            settled = consec[act] >= self._success_run
            mode = self.mode[runs]
            trying = mode == TRY
            other = ~trying & below[act]
            bits = np.zeros(len(runs), dtype=np.int64)
            if (trying | other).any():         # under an RP, or R below Rg
                if self._window_judge:         # an RP judged by R once K trials followed
                    judged, keep = filled[act] == k, ~below[act]
                else:                          # by the one trial that followed
                    judged, keep = True, success
                bits = self._detection(runs, success, mode, trying & judged, keep, other)
            decide = settled & self.use_rp[runs] & (mode == LEARN)
            if decide.any():
                bits[decide] |= self._add_or_eliminate(runs[decide])
                self.mode[runs[decide]] = HOLD
            self.in_episode[runs[settled]] = False
            marked = bits != 0
            if marked.any():
                events[runs] = bits
                self.event_counts[runs[marked]] += (bits[marked, None] >> _EVENT_BITS) & 1
        self.visits[ended] = 0
        return events

    def _detection(self, runs, success, mode, judged, keep, other):
        """The detection part of a trial end on ``runs`` (all of which detect changes):
        accept or reject a loaded RP (``judged``: the runs under one that is judged now,
        ``keep``: whether it is kept), begin an episode, load the next RP or fall back to
        learning with partial policy correction. ``mode`` (the runs' modes) is updated in
        place; returns the Event bits."""
        accept = judged & keep
        reject = judged & ~keep
        fresh = other & ~self.in_episode[runs]
        self.in_episode[runs[fresh]] = True
        self.tries[runs[fresh]] = 0
        self.ppc_done[runs[fresh]] = False
        more = self.tries[runs] < self.n_rps[runs]
        load = (reject | other) & more
        learn = (reject | other) & ~more
        correct = other & learn & ~success
        if not self._every_failure:
            correct &= ~self.ppc_done[runs]
        mode[accept] = HOLD
        mode[learn] = LEARN
        mode[load] = TRY
        self.mode[runs] = mode
        if self._seen_domain:                  # a learning episode begins anew
            self.learn_seen[runs[learn]] = False
        if correct.any():
            self._correct(runs[correct])
            self.ppc_done[runs[correct]] = True
        if load.any():
            self._load_next(runs[load])
        return (Event.ACCEPT * accept) | (Event.REJECT * reject) | (Event.DETECT * fresh) \
            | (Event.PPC * correct) | (Event.LOAD * load)

    def _load_next(self, runs):
        """Load each run's next newer RP into its Q-table and clear R
        (:meth:`Learner._load_next`); the caller, :meth:`_detection`, has set their mode
        to TRY."""
        cursor = (self.cursor[runs] + 1) % self.n_rps[runs]
        self.cursor[runs] = cursor
        self.tries[runs] += 1
        entries = (runs[:, None], self._state_index + self.rp[runs, cursor])
        if self._replace_on_load:
            self.q[runs] = self.zero
            self.q[entries] = self.load
        else:
            self.q[entries] = np.maximum(self.q[entries], self.load)
        self.window[runs] = 0
        self.filled[runs] = 0
        self.r_count[runs] = 0

    def _correct(self, runs):
        """Partial policy correction (:meth:`Learner._correct`) on each run."""
        greedy = self.q[runs].reshape(len(runs), self.n_states, 4).argmax(axis=2)
        i, s = np.nonzero(self.visits[runs] >= self._visit_threshold)
        self.q[runs[i], s * 4 + greedy[i, s]] = self.zero

    def _add_or_eliminate(self, runs):
        """Add each run's learned policy to its RP memory or eliminate it
        (:meth:`Learner._add_or_eliminate`); returns the Event bit of each of ``runs``."""
        p = self.params
        pi = self.q[runs].reshape(len(runs), self.n_states, 4).argmax(axis=2)
        same = pi[:, None, :] == self.rp[runs]                          # (runs, slots, n)
        if p.corr_domain == "all":
            close = same.sum(axis=2) >= self._corr_threshold
        else:
            domain = self.learn_seen[runs] if p.corr_domain == "visited" \
                else self.visits[runs] > 0
            domain[~domain.any(axis=1)] = True              # empty: every state
            matches = (same & domain[:, None, :]).sum(axis=2)
            # matches / size >= c_th, exactly: c_th = num / den
            close = matches * self._corr_den >= \
                self._corr_num * domain.sum(axis=1)[:, None]
        stored = np.arange(p.rp_slots) < self.n_rps[runs][:, None]
        new = ~(close & stored).any(axis=1)
        add = runs[new]
        slot = self.write_slot[add]
        self.rp[add, slot] = pi[new]
        self.n_rps[add] = np.minimum(self.n_rps[add] + 1, p.rp_slots)
        self.write_slot[add] = (slot + 1) % p.rp_slots
        self.cursor[add] = slot
        self.rps_built[add] += 1
        return np.where(new, Event.ADD, Event.ELIMINATE)

    # -- inspection ------------------------------------------------------------------------

    def records(self, run, mazes=None):
        """The trace of run ``run`` as :meth:`model.run.run` gives it with ``trace=True``:
        one :class:`~model.trace.TraceRecord` per step (``mazes``: the active maze at each
        step, None without). Needs ``trace=True``."""
        if not self.tracing:
            raise ValueError("the batch keeps no trace: build it with trace=True")
        out = []
        for t, (s, r, e, a, count, mode, cursor, n_rps, w, ev) in enumerate(self._trace):
            if w is None:
                write = (0, 0, 0, self.zero)
            else:
                prev, value = w
                write = (1, int(prev[run]) // 4, int(prev[run]) % 4, value[run].item())
            out.append(TraceRecord(
                t, None if mazes is None else mazes[t], int(s[run]), int(r[run]),
                int(e[run]), int(a[run]), int(count[run]), int(mode[run]),
                int(cursor[run]), int(n_rps[run]), *write,
                0 if ev is None else int(ev[run])))
        return out
