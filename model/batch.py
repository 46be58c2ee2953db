"""Many runs in lockstep: the learners of :mod:`model.learner` and the world of
:mod:`model.world` over numpy arrays, one row per run.

A run here is the run of :func:`model.run.run` with the same learner, Nc, seed and mode, bit
for bit: the same action at every step, the same Q-table after every step, the same trace
record (``tests/test_batch.py`` holds it, record by record). The learners of one batch may
be of different kinds (``"q"``, ``"ppc"``, ``"rp"``) and Nc; they share the parameters and
the arithmetic. The experiments run their sweeps this way (:func:`model.experiments.sweep`);
the scalar :class:`~model.learner.Learner` stays the reference, and the one the hardware
is compared with.

Every step does the scalar learner's work in its order (the TD update, the trial end, the
decision) on all runs at once; the work of a trial end that only some runs reach (an RP
load, partial policy correction, an RP added or eliminated) is done on those runs' rows
only.
"""

import random

import numpy as np

from .learner import HOLD, LEARN, TRY
from .lfsr import MASK, MAX_DRAW, TAP, WIDTH, seed_state
from .params import LEARNERS, Params, ParamError, exact
from .trace import Event, TraceRecord
from .world import check_mazes

__all__ = ["LearnerBatch", "WorldBatch", "run_many", "lfsr_draw", "select_actions",
           "batchable"]


def lfsr_draw(states, k):
    """:meth:`model.lfsr.Lfsr.draw` on an array of LFSR registers: returns the new
    registers and the ``k``-bit draws."""
    if not 1 <= k <= MAX_DRAW:
        raise ValueError(f"an LFSR draw takes 1 to {MAX_DRAW} bits, not {k}")
    new = ((states >> (WIDTH - k)) ^ (states >> (TAP - k))) & ((1 << k) - 1)
    return ((states << k) | new) & MASK, new


_EVENT_BITS = np.arange(Event.WIDTH)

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


class WorldBatch:
    """The worlds of several runs (:class:`model.world.World`), stepped together.

    Parameters
    ----------
    ncs, seeds : sequence of int
        One run per pair: its maze period and its seed. A run's maze draws are those of
        ``World(nc, seed, ...)``, from ``random.Random(seed)``.
    steps : int
        Steps the runs will take (the maze schedule is drawn for them up front).
    trial_limit : int
    mazes : sequence of Maze, optional
        Default: the six mazes.
    keep_trials : bool
        Keep each run's trials in :attr:`trial_log`.

    Attributes
    ----------
    maze, state : ndarray
        Active maze and robot cell of each run.
    total_reward, trials : ndarray
        Rewards (goals reached) and trials ended so far, per run.
    trial_log : list of list, or None
        With ``keep_trials``: per run, its trials as :attr:`model.world.World.trials`
        keeps them, ``(step at which it ended, length, success, maze)``.
    """

    def __init__(self, ncs, seeds, steps, trial_limit=100, mazes=None, keep_trials=False):
        self.mazes = check_mazes(mazes)
        n_mazes = len(self.mazes)
        self.ncs = np.array(ncs, dtype=np.int64)
        if len(self.ncs) != len(seeds):
            raise ValueError("one seed per nc is needed")
        self.trial_limit = trial_limit
        # next cell of (maze, cell, action) at 4 * (maze * n_states + cell) + action
        self.next = np.array([m.transitions() for m in self.mazes], dtype=np.int64).ravel()
        self._maze_base = 4 * self.mazes[0].n_states
        self.goal = np.array([m.goal for m in self.mazes], dtype=np.int64)
        self.start = np.array([m.start for m in self.mazes], dtype=np.int64)
        self.blocked = np.zeros((n_mazes, self.mazes[0].n_states), dtype=bool)
        for i, m in enumerate(self.mazes):
            self.blocked[i, sorted(m.walls)] = True
            self.blocked[i, m.goal] = True
        # the first maze, then one draw every nc steps (the last on step `steps`)
        draws = 1 + steps // int(self.ncs.min())
        self.schedule = np.zeros((len(seeds), draws), dtype=np.int64)
        for r, (nc, seed) in enumerate(zip(ncs, seeds)):
            rng = random.Random(seed)
            self.schedule[r, :1 + steps // nc] = [rng.randrange(n_mazes)
                                                  for _ in range(1 + steps // nc)]
        self._runs = np.arange(len(seeds))
        self.total_steps = steps
        self.maze = self.schedule[:, 0].copy()
        self.state = self.start[self.maze]
        self.steps = 0
        self.trial_steps = np.zeros(len(seeds), dtype=np.int64)
        self.total_reward = np.zeros(len(seeds), dtype=np.int64)
        self.trials = np.zeros(len(seeds), dtype=np.int64)
        self.trial_log = [[] for _ in seeds] if keep_trials else None

    def switches(self, run):
        """Run ``run``'s maze draws as :attr:`model.world.World.switches` lists them after
        the run's steps: ``(step from which the maze is active, maze)``, the first at step
        0, the last on the run's last step if Nc divides it."""
        nc = int(self.ncs[run])
        return [(k * nc, int(self.schedule[run, k])) for k in range(1 + self.total_steps // nc)]

    def observe(self):
        """The observations before the first action: ``(states, rewards, ends)``."""
        n = len(self.state)
        return self.state.copy(), np.zeros(n, dtype=np.int64), np.zeros(n, dtype=bool)

    def step(self, actions):
        """Take one action per run and return the next observations (as arrays)."""
        maze = self.maze
        s = self.next[(maze * self._maze_base + self.state * 4) + actions]
        self.steps += 1
        self.trial_steps += 1
        goal = s == self.goal[maze]
        end = goal | (self.trial_steps >= self.trial_limit)
        reward = goal.astype(np.int64)
        self.total_reward += reward
        self.trials += end
        if self.trial_log is not None:
            for r in np.flatnonzero(end).tolist():
                self.trial_log[r].append((self.steps, int(self.trial_steps[r]),
                                          int(reward[r]), int(maze[r])))
        self.trial_steps[end] = 0
        switch = self.steps % self.ncs == 0
        if switch.any():
            sw = np.flatnonzero(switch)
            maze = self.maze = maze.copy()
            maze[sw] = self.schedule[sw, self.steps // self.ncs[sw]]
            moved = switch & self.blocked[maze, s]
            s = np.where(moved, self.start[maze], s)
        ended = np.flatnonzero(end)
        s[ended] = self.start[maze[ended]]
        self.state = s
        return s, reward, end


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


#: Steps between two calls of :func:`run_many`'s ``report``.
REPORT_EVERY = 1000


def run_many(tasks, steps=20000, mode="fixed", params=None, mazes=None, trace=False,
             report=None, keep_trials=False):
    """Runs in lockstep, one per ``(learner, nc, seed)`` of ``tasks``; ``learner`` is
    ``"q"``, ``"ppc"``, ``"rp"`` or ``"oracle"`` (:func:`model.experiments.oracle_reward`:
    it walks the active maze's shortest path, and learns nothing).

    Returns the learner batch (None if every task is the oracle's) and the world batch;
    run ``i``'s total reward is ``world.total_reward[i]``, its RPs built
    ``learners.rps_built[i]`` (0 for the oracle), as :func:`model.run.run` (and
    :func:`~model.experiments.oracle_reward`) give them for the same task. With ``trace``,
    ``learners.records(i, mazes=world_mazes[i])`` where ``world_mazes`` is the third value
    returned (the active maze per step and run; None without trace). ``report``, if
    given, is called with the run-steps done since its last call, every
    :data:`REPORT_EVERY` steps and at the end. With ``keep_trials``, the world keeps each
    run's trials (:attr:`WorldBatch.trial_log`).
    """
    params = Params() if params is None else params
    if not isinstance(steps, int) or isinstance(steps, bool) or steps < 1:
        raise ParamError(f"steps={steps!r}: must be a positive integer")
    mazes = check_mazes(mazes, params)
    tasks = list(tasks)
    world = WorldBatch([nc for _, nc, _ in tasks], [s for _, _, s in tasks], steps,
                       params.trial_limit, mazes, keep_trials)
    oracle = np.array([l == "oracle" for l, _, _ in tasks])
    learners = None
    if not oracle.all():
        kinds = [("q" if l == "oracle" else l) for l, _, _ in tasks]
        learners = LearnerBatch(params, kinds, [s for _, _, s in tasks], mode, trace)
    if oracle.any():
        best = np.array([[(m.optimal_actions(s) or (0,))[0] for s in range(m.n_states)]
                         for m in mazes], dtype=np.int64)
    seen = [] if trace else None
    states, rewards, ends = world.observe()
    for t in range(steps):
        if report and t and t % REPORT_EVERY == 0:
            report(REPORT_EVERY * len(tasks))
        if trace:
            seen.append(world.maze.copy())
        if learners is not None:
            actions = learners.step(states, rewards, ends)
            if oracle.any():
                actions = np.where(oracle, best[world.maze, states], actions)
        else:
            actions = best[world.maze, states]
        states, rewards, ends = world.step(actions)
    if report:
        report((steps - (steps - 1) // REPORT_EVERY * REPORT_EVERY) * len(tasks))
    if trace:
        seen = np.array(seen).T.tolist()
    return learners, world, seen
