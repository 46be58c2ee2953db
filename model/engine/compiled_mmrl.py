"""MMRL (:mod:`model.mmrl`) on the compiled engine: runs in lockstep, as
:class:`model.mmrl.MMRLBatch` steps them, bit for bit its results.

A step's float operations are the batch's, in its order; the logarithms and exponentials
are numpy's own (``np.log``, ``np.exp`` on contiguous float64 arrays), called between the
kernels, since numpy's vectorised ones and the C library's that compiled code calls differ
in the last bit now and then. The rest of a step (the likelihoods, the responsibilities'
shift and sum, the predictors' and Q-tables' steps, the decision and the world) is numba
kernels over every run.
"""

import numpy as np
from numba import njit

from ..mmrl import MMRLBatch, RunOutcome
from ..params import Params
from ..trace import Event, TraceRecord
from ..world import check_mazes
from . import compiled_kernel as K
from .compiled_config import Draws, FreshWorld, kernel_config, tables
from .compiled_kernel import lfsr_draw, prefetch, select_action
from .compiled_world import maze_step

__all__ = ["run_batch", "MMRLRun"]

#: The logarithm and exponential of every step: numpy's, as :class:`model.mmrl.MMRLBatch`
#: takes them.
_log, _exp = np.log, np.exp


@njit(cache=True)
def shift_responsibilities(rho, log_lam, log_lik, x):
    """``x = rho * log(lambda) + log(L)``, less its maximum over the modules, per run."""
    for r in range(x.shape[0]):
        for i in range(x.shape[1]):
            x[r, i] = rho * log_lam[r, i] + log_lik[r, i]
        top = x[r, 0]
        for i in range(1, x.shape[1]):
            if x[r, i] > top:
                top = x[r, i]
        for i in range(x.shape[1]):
            x[r, i] -= top


@njit(cache=True)
def sum_modules(e, total):
    """``total[r] = e[r, 0] + e[r, 1] + ...``, in module order."""
    for r in range(e.shape[0]):
        s = e[r, 0]
        for i in range(1, e.shape[1]):
            s += e[r, i]
        total[r] = s


@njit(cache=True)
def mmrl_step(cfg, fcfg, pred, qs, lam, log_lam, x, e, total, log_total, lfsr, prev_sa,
              wregs, moves, goal, start, blocked, schedules, trial_logs, lik, records,
              values, t):
    """Every run's step from the observation in ``wregs[r, OBS_*]`` (``pred[r, 4*s + a, i,
    s']`` is module ``i``'s ``P(s'|s, a)``; ``x``, ``e``,
    ``total``, ``log_total``: this observation's shifted log-likelihoods, their
    exponentials, sums and the sums' logarithms): the responsibilities and predictors
    learn the transition (not on a trial end), each module's Q step, the decision and the
    world's step; then ``lik``, the next observation's likelihoods. Run 0's record
    goes to ``records[t]`` if ``records`` has rows."""
    m = qs.shape[1]
    n = pred.shape[3]
    alpha, gamma, eta = fcfg[0], fcfg[1], fcfg[2]
    combined = np.empty(4)
    pf, qf = pred.reshape(-1), qs.reshape(-1)
    for r in range(qs.shape[0]):
        state, reward, end = wregs[r, K.OBS_STATE], wregs[r, K.OBS_REWARD], wregs[r, K.OBS_END]
        sa = prev_sa[r]
        if sa >= 0:
            if not end:             # the transition sa -> state is learned
                for i in range(m):
                    lam[r, i] = e[r, i] / total[r]
                    log_lam[r, i] = x[r, i] - log_total[r]
                    k = eta * lam[r, i]
                    keep = 1.0 - k
                    for s in range(n):      # (indices from 0 up: the loop is vectorised)
                        pred[r, sa, i, s] *= keep
                    pred[r, sa, i, state] += k
            for i in range(m):
                if end:
                    target = float(reward)
                else:
                    target = reward + gamma * max(max(qs[r, i, state * 4], qs[r, i, state * 4 + 1]),
                                                  max(qs[r, i, state * 4 + 2], qs[r, i, state * 4 + 3]))
                q0 = qs[r, i, sa]
                qs[r, i, sa] = q0 + alpha * lam[r, i] * (target - q0)
        b = state * 4
        for a in range(4):
            c = lam[r, 0] * qs[r, 0, b + a]
            for i in range(1, m):
                c += lam[r, i] * qs[r, i, b + a]
            combined[a] = c
        lfsr[r], draw = lfsr_draw(lfsr[r], cfg[K.RANDOM_BITS])
        action = select_action(combined, 0, draw, cfg[K.EPS_COUNT], 1)
        prev_sa[r] = b + action
        if r == 0 and records.shape[0] > 0:
            mmrl_record(records[t], values, t, wregs[0], state, reward, end, action, sa,
                        lam[0], qs[0])
        state, reward, end = maze_step(cfg, wregs, r, state, action, moves, goal, start,
                                       blocked, schedules, trial_logs)
        wregs[r, K.OBS_STATE], wregs[r, K.OBS_REWARD], wregs[r, K.OBS_END] = \
            state, reward, end
        # what the run's next step reads, on its way while the other runs step (the
        # predictors of every run do not fit the caches): its decision's predictor rows
        # and the next state's Q rows
        block = ((r * 4 * n + prev_sa[r]) * m) * n
        for j in range(block, block + m * n, 8):
            prefetch(pf, j)
        for i in range(m):
            prefetch(qf, (r * m + i) * 4 * n + state * 4)
    for r in range(qs.shape[0]):    # the likelihoods of the transitions just made
        for i in range(m):
            lik[r, i] = max(pred[r, prev_sa[r], i, wregs[r, K.OBS_STATE]], fcfg[3])


@njit(cache=True)
def mmrl_record(rec, values, t, wreg, state, reward, end, action, sa, lam, qs):
    """:class:`model.mmrl.MMRL`'s trace record of a step: the entry written ``sa`` (-1:
    none) and its combined value ``sum_i lambda_i Q_i``."""
    rec[0] = wreg[K.W_STEPS]
    rec[1] = wreg[K.MAZE]
    rec[2] = state
    rec[3] = reward
    rec[4] = end
    rec[5] = action
    if sa >= 0:
        rec[10] = 1
        rec[11] = sa // 4
        rec[12] = sa % 4
        v = lam[0] * qs[0, sa]
        for i in range(1, qs.shape[0]):
            v += lam[i] * qs[i, sa]
        values[t] = v


class _Lockstep:
    """MMRL runs of one parameter set in lockstep: :class:`model.mmrl.MMRLBatch`'s
    arrays (its initial predictors and LFSRs) and a world per run."""

    def __init__(self, params, worlds, seeds, steps, keep_trials):
        self.params, self.steps = params, steps
        batch = MMRLBatch(params, seeds)
        # the predictors as (run, 4*s + a, module, s'): a step's rows of every module side
        # by side in memory
        self.pred_rows = np.ascontiguousarray(batch.pred.transpose(0, 2, 1, 3))
        self.qs, self.lam, self.log_lam = batch.qs, batch.lam, batch.log_lam
        self.lfsr = batch.lfsr.copy()
        r, m = len(seeds), params.mmrl_modules
        self.cfg = kernel_config(params, "q", "float")[0]
        self.fcfg = np.array([params.alpha, params.gamma, params.mmrl_eta,
                              params.mmrl_floor], dtype=np.float64)
        self.tables = tables(check_mazes(worlds[0].mazes, params))
        self.draws = [Draws(w) for w in worlds]
        width = 1 + max(steps // w.nc for w in worlds)
        self.schedules = np.zeros((r, width), dtype=np.int64)
        for k, (w, d) in enumerate(zip(worlds, self.draws)):
            row = d.upto(steps // w.nc)
            self.schedules[k, :len(row)] = row
        self.wregs = np.zeros((r, K.N_WREG), dtype=np.int64)
        self.wregs[:, K.MAZE] = [w.maze for w in worlds]
        self.wregs[:, K.PERIOD] = [w.nc for w in worlds]
        self.wregs[:, K.STATE] = self.wregs[:, K.OBS_STATE] = [w.state for w in worlds]
        self.trial_logs = np.zeros((r, steps if keep_trials else 0, 4), dtype=np.int64)
        self.prev_sa = np.full(r, -1, dtype=np.int64)
        self.x, self.e, self.lik = (np.zeros((r, m)) for _ in range(3))
        self.log_lik = np.zeros((r, m))
        self.total, self.log_total = np.ones(r), np.zeros(r)

    def run(self, records=None, values=None):
        """Every step; run 0's records into ``records`` and ``values`` if given."""
        t = self.tables
        rho = float(self.params.mmrl_rho)
        records = np.zeros((0, K.N_FIELDS), np.int64) if records is None else records
        values = np.zeros(0) if values is None else values
        # (names bound once: a step is a few microseconds of calls)
        lik, log_lik, x, e, total, log_total, log_lam = self.lik, self.log_lik, self.x, \
            self.e, self.total, self.log_total, self.log_lam
        log, exp, shift, add = _log, _exp, shift_responsibilities, sum_modules
        head = (self.cfg, self.fcfg, self.pred_rows, self.qs, self.lam, log_lam, x, e, total,
                log_total, self.lfsr, self.prev_sa, self.wregs, t.moves, t.goal, t.start,
                t.blocked, self.schedules, self.trial_logs, lik, records, values)
        step = mmrl_step
        step(*head, 0)
        for k in range(1, self.steps):
            log(lik, out=log_lik)
            shift(rho, log_lam, log_lik, x)
            exp(x, out=e)
            add(e, total)
            log(total, out=log_total)
            step(*head, k)

    @property
    def pred(self):
        """The predictors as :attr:`model.mmrl.MMRLBatch.pred` holds them (a copy)."""
        return self.pred_rows.transpose(0, 2, 1, 3).copy()

    def trials(self, r):
        return [tuple(x) for x in self.trial_logs[r, :self.wregs[r, K.TRIALS]].tolist()]


#: Runs stepped together at most: their predictors (120 kB a run of the six 5x5 mazes'
#: defaults) should stay in the caches; more runs go in several groups, one after another.
GROUP = 128


def run_batch(tasks, steps=20000, params=None, mazes=None, keep_trials=True):
    """:func:`model.mmrl.run_batch` (without ``by_maze`` and ``sources``) on the compiled
    engine: a :data:`model.mmrl.RunOutcome` per ``(nc, seed)`` of ``tasks``, in task
    order, the runs in lockstep groups of at most :data:`GROUP`, of equal size; without
    ``keep_trials`` the outcomes' trials are empty lists."""
    params = Params() if params is None else params
    mazes = check_mazes(mazes, params)
    tasks = list(tasks)
    out = []
    size = -(-len(tasks) // max(1, -(-len(tasks) // GROUP)))    # groups of equal size
    for first in range(0, len(tasks), size):
        group = tasks[first:first + size]
        worlds = [FreshWorld(nc, seed, params.trial_limit, mazes) for nc, seed in group]
        lockstep = _Lockstep(params, worlds, [seed for _, seed in group], steps,
                             keep_trials)
        lockstep.run()
        out += [RunOutcome(int(lockstep.wregs[k, K.TOTAL_REWARD]),
                           lockstep.trials(k) if keep_trials else [])
                for k in range(len(group))]
    return out


class MMRLRun:
    """One MMRL run on the compiled engine, for :func:`model.engine.compiled.run`: the
    result's attributes of :class:`model.mmrl.MMRL` and its world."""

    rps_built = 0
    n_rps = 0
    event_counts = [0] * Event.WIDTH

    def __init__(self, params, seed, world, trace):
        self.world = world
        self.lockstep = None
        self.seed, self.params = seed, params

    def advance(self, steps, trace=False):
        """All the run's steps (one call only); with ``trace``, their records."""
        lock = self.lockstep = _Lockstep(self.params, [self.world], [self.seed], steps, True)
        if not trace:
            lock.run()
            return None
        records = np.zeros((steps, K.N_FIELDS), dtype=np.int64)
        values = np.zeros(steps)
        lock.run(records, values)
        rows = records.tolist()
        for row, v in zip(rows, values.tolist()):
            row[13] = v
        return [TraceRecord._make(row) for row in rows]

    @property
    def total_reward(self):
        return int(self.lockstep.wregs[0, K.TOTAL_REWARD])

    @property
    def trials(self):
        return self.lockstep.trials(0)

    @property
    def switches(self):
        nc = self.world.nc
        steps = int(self.lockstep.wregs[0, K.W_STEPS])
        return [(k * nc, m) for k, m in enumerate(self.lockstep.draws[0].drawn[:1 + steps // nc])]

    @property
    def q(self):
        """The combined Q-table ``sum_i lambda_i Q_i`` (:attr:`model.mmrl.MMRL.q`)."""
        lam, qs = self.lockstep.lam[0], self.lockstep.qs[0]
        total = lam[0] * qs[0]
        for i in range(1, len(lam)):
            total += lam[i] * qs[i]
        return total.tolist()
