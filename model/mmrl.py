"""Doya's multiple model-based reinforcement learning (MMRL), tabular: the paper's comparison
(spec 2.4).

Doya, Samejima, Katagiri and Kawato, *Multiple model-based reinforcement learning*, Neural
Computation 14(6), 2002. Software only, in floating point (numpy float64): it is the baseline
for reward and for memory, not part of the core.

``M = Params.mmrl_modules`` modules, each a transition predictor ``P_i(s'|s,a)``
(``n_states x 4 x n_states``) and a Q-table ``Q_i`` (``n_states x 4``). One step takes the
observation ``(s_t, r_t, end_t)`` after the previous decision ``(s_{t-1}, a_{t-1})`` and
does, in this order:

1. **Responsibility** (not on a trial end, see below)::

       lambda_i(t) = lambda_i(t-1)**rho * L_i / sum_j lambda_j(t-1)**rho * L_j
       L_i = max(P_i(s_t | s_{t-1}, a_{t-1}), floor)

   ``rho = mmrl_rho`` is the temporal prior's exponent, ``floor = mmrl_floor`` keeps every
   likelihood above 0. It is computed in the log domain, so no responsibility underflows to
   exactly 0 and stays there.
2. **Predictor learning**, weighted by the new responsibility (not on a trial end)::

       P_i(.|s_{t-1}, a_{t-1}) += eta * lambda_i * (onehot(s_t) - P_i(.|s_{t-1}, a_{t-1}))

   with ``eta = mmrl_eta``; each row stays a distribution.
3. **Q learning**, each module's own TD step weighted by its responsibility::

       Q_i(s_{t-1}, a_{t-1}) += alpha * lambda_i * (target_i - Q_i(s_{t-1}, a_{t-1}))
       target_i = r_t                                  on a trial end,
                  r_t + gamma * max_a Q_i(s_t, a)      otherwise.

4. **Decision**: epsilon-greedy on ``sum_i lambda_i Q_i(s_t, .)`` with one draw of the
   learner's LFSR and the rule of the other learners (:func:`model.learner.select_action`),
   so a seed draws the same random bits.

Choices the source leaves open (all but the first two are parameters):

- **Trial ends**: the observation that ends a trial is already the next trial's start, not
  where ``a_{t-1}`` led. It is not a transition: no predictor learns from it and the
  responsibilities stay as they are; the Q step (target ``r`` alone) is weighted by them.
- **Relocation on a maze switch** (the robot put back at the start when its cell becomes a
  wall or the goal) cannot be told from a move by observations alone: it is learned and
  weighed as a transition.
- **Initial values**: responsibilities ``1/M``, Q-tables 0, predictors uniform ``1/n_states``
  perturbed by a relative ``mmrl_init_noise``: each row is ``(1 + noise*u) / sum``, ``u``
  uniform in [0, 1) from ``numpy.random.default_rng(seed)``. Without noise the modules are
  identical and stay so: nothing breaks their symmetry.
- With one module the responsibility is 1 at every step and MMRL is the ``q`` learner in float
  mode (the same actions and Q-table), with a transition model beside it that nothing uses.

:class:`MMRLBatch` steps many runs in lockstep (numpy over runs and modules), which is how the
experiments run MMRL; :class:`MMRL` is one run of it behind the :class:`~model.learner.Learner`
interface. Both do the same float operations in the same order, so a run's result does not
depend on the batch it is in (``tests/test_mmrl.py``). Whether the modules specialise, and
how the constants move the reward: ``python -m model mmrl``
(:func:`model.studies.experiments.mmrl_modules`,
:func:`model.studies.experiments.mmrl_sensitivity`).
"""

from collections import namedtuple

import numpy as np

from model.engine.batch import WorldBatch, lfsr_draw, select_actions

from .lfsr import seed_state
from .trace import Event

__all__ = ["MMRL", "MMRLBatch", "run_batch", "RunOutcome"]


def _sum_modules(x):
    """``x.sum(axis=1)`` in a fixed order (module 0 first), whatever the batch size."""
    total = x[:, 0].copy()
    for i in range(1, x.shape[1]):
        total += x[:, i]
    return total


class MMRLBatch:
    """MMRL learners of several runs, stepped together.

    Parameters
    ----------
    params : Params
        Uses ``alpha``, ``gamma``, ``epsilon``, ``eps_bits`` and the ``mmrl_*`` fields.
    seeds : sequence of int
        One run per seed: its LFSR starts from :func:`model.lfsr.seed_state` of the seed, its
        predictors' initial noise comes from ``numpy.random.default_rng(seed)``.
    sources : sequence, optional
        One random source per run, each with a method ``draw(k)`` (see
        :class:`model.learner.Learner`), instead of the LFSRs: for studies of the random
        source (:mod:`model.studies.random_source`). None (the default): the LFSRs.

    Attributes
    ----------
    pred : ndarray, shape (runs, M, n_states * 4, n_states)
        Transition predictors: ``pred[r, i, 4*s + a, s2] = P_i(s2 | s, a)``.
    qs : ndarray, shape (runs, M, n_states * 4)
        Q-tables: ``qs[r, i, 4*s + a] = Q_i(s, a)``.
    lam, log_lam : ndarray, shape (runs, M)
        Responsibilities (each row sums to 1) and their logarithms.
    lfsr : ndarray or None
        The runs' LFSR registers (:func:`model.engine.batch.lfsr_draw`), None if ``sources`` were
        given.
    sources : list or None
        The ``sources`` given, each run's, or None: the runs draw from :attr:`lfsr`.
    """

    def __init__(self, params, seeds, sources=None):
        p = params
        r, m, n = len(seeds), p.mmrl_modules, p.n_states
        self.params = p
        self.n_runs, self.n_modules, self.n_states = r, m, n
        self.pred = np.empty((r, m, n * 4, n))
        for k, seed in enumerate(seeds):
            x = 1.0 + p.mmrl_init_noise * np.random.default_rng(seed).random((m, n * 4, n))
            self.pred[k] = x / x.sum(axis=2, keepdims=True)
        self.qs = np.zeros((r, m, n * 4))
        self.lam = np.full((r, m), 1.0 / m)
        self.log_lam = np.log(self.lam)
        if sources is None:
            self.lfsr = np.array([seed_state(seed) for seed in seeds], dtype=np.int64)
            self.sources = None
        else:
            self.lfsr, self.sources = None, list(sources)
            if len(self.sources) != r:
                raise ValueError(f"{len(self.sources)} random sources for {r} runs")
        self.prev_sa = None      # 4*state + action of the last decisions
        self._runs = np.arange(r)
        self._alpha, self._gamma = float(p.alpha), float(p.gamma)
        self._rho, self._eta = float(p.mmrl_rho), float(p.mmrl_eta)
        self._floor = float(p.mmrl_floor)
        self._random_bits = p.random_bits
        self._eps_count = p.epsilon_count
        # flat views: predictor row (r*M + i)*4n + 4s + a, Q row (r*M + i)*n + s
        self._pred_rows = self.pred.reshape(-1, n)
        self._q_rows = self.qs.reshape(-1, 4)
        self._q_flat = self.qs.reshape(-1)
        self._modules = self._runs[:, None] * m + np.arange(m)      # (runs, M): r*M + i

    def _q_row(self, states):
        """Each module's Q row of each run's state, shape (runs, M, 4)."""
        return np.take(self._q_rows, self._modules * self.n_states + states[:, None], axis=0)

    def _q_max(self, states):
        """Each module's greatest Q value in each run's state, shape (runs, M)."""
        q = self._q_row(states)
        return np.maximum(np.maximum(q[..., 0], q[..., 1]), np.maximum(q[..., 2], q[..., 3]))

    def step(self, states, rewards, ends):
        """One observation per run (arrays of ints, floats and bools); returns the actions
        (an integer array). The first call only decides."""
        runs, sa = self._runs, self.prev_sa
        if sa is not None:
            live = np.flatnonzero(~ends)
            if len(live) == len(ends):
                self._learn_transition(runs, sa, states)
                target = rewards[:, None] + self._gamma * self._q_max(states)
            else:
                if len(live):
                    self._learn_transition(live, sa[live], states[live])
                target = np.where(ends[:, None], rewards[:, None],
                                  rewards[:, None] + self._gamma * self._q_max(states))
            entry = self._modules * (4 * self.n_states) + sa[:, None]
            q0 = self._q_flat[entry]
            q0 += self._alpha * self.lam * (target - q0)
            self._q_flat[entry] = q0
        row = self._q_row(states)
        combined = _sum_modules(self.lam[:, :, None] * row)
        if self.sources is None:
            self.lfsr, draws = lfsr_draw(self.lfsr, self._random_bits)
        else:
            draws = np.array([src.draw(self._random_bits) for src in self.sources])
        actions = select_actions(combined, draws, self._eps_count)
        self.prev_sa = states * 4 + actions
        return actions

    def _learn_transition(self, runs, sa, s1):
        """Responsibilities from the likelihood of ``sa -> s1`` in the given runs, then the
        predictors' step toward it."""
        index = self._modules[runs] * (4 * self.n_states) + sa[:, None]     # (runs, M)
        rows = np.take(self._pred_rows, index, axis=0)         # a copy, (runs, M, n_states)
        each = np.arange(len(runs))
        x = self._rho * self.log_lam[runs] + \
            np.log(np.maximum(rows[each, :, s1], self._floor))
        x -= x.max(axis=1, keepdims=True)
        e = np.exp(x)
        total = _sum_modules(e)[:, None]
        lam = e / total
        self.lam[runs] = lam
        self.log_lam[runs] = x - np.log(total)
        k = self._eta * lam
        rows *= (1.0 - k)[:, :, None]
        rows[each, :, s1] += k
        self._pred_rows[index] = rows


class MMRL:
    """One MMRL learner behind the interface of :class:`model.learner.Learner`.

    Parameters
    ----------
    params : Params
    seed : int
        Run seed (see :class:`MMRLBatch`).
    trace : bool
        Keep a record per step in :attr:`records` (the fields of :data:`model.trace.FIELDS`
        but ``maze``; ``r_count``, ``mode``, ``cursor``, ``n_rps`` and ``events`` are 0 and
        ``q_value`` is the combined ``sum_i lambda_i Q_i`` of the entry written) and the
        responsibilities after each step in :attr:`responsibility_records`.
    source : object, optional
        The random source instead of the LFSR (see :class:`MMRLBatch`); None: the LFSR.
    """

    kind = "mmrl"
    mode = "float"

    def __init__(self, params, seed=0, trace=False, source=None):
        self.params = params
        self.batch = MMRLBatch(params, [seed], None if source is None else [source])
        self.n_modules = params.mmrl_modules
        self.tracing = trace
        self.records = []
        self.responsibility_records = []
        self.steps = 0
        self.rps_built = 0
        self.n_rps = 0
        self.event_counts = [0] * Event.WIDTH

    @property
    def pred(self):
        """``P_i(s'|s,a)`` as ``pred[i, s, a, s']`` (a view)."""
        n = self.params.n_states
        return self.batch.pred[0].reshape(self.n_modules, n, 4, n)

    @property
    def qs(self):
        """``Q_i(s,a)`` as ``qs[i, s, a]`` (a view)."""
        return self.batch.qs[0].reshape(self.n_modules, -1, 4)

    @property
    def lam(self):
        """The responsibilities ``lambda_i`` (a view)."""
        return self.batch.lam[0]

    @property
    def q(self):
        """The combined Q-table ``sum_i lambda_i Q_i`` as a flat list, ``q[4*s + a]``."""
        return _sum_modules(self.batch.lam[:, :, None] * self.batch.qs)[0].tolist()

    def step(self, state, reward, end):
        """Take an observation and return the action (see the module docstring)."""
        prev = self.batch.prev_sa
        action = int(self.batch.step(np.array([state]), np.array([float(reward)]),
                                     np.array([bool(end)]))[0])
        if self.tracing:
            if prev is None:
                w = (0, 0, 0, 0.0)
            else:
                s0, a0 = divmod(int(prev[0]), 4)
                w = (1, s0, a0, self.q[4 * s0 + a0])
            self.records.append((self.steps, None, state, int(reward), int(bool(end)), action,
                                 0, 0, 0, 0) + w + (0,))
            self.responsibility_records.append(tuple(self.lam.tolist()))
        self.steps += 1
        return action


#: A run's outcome from :func:`run_batch`: its total reward and its trials, as
#: :class:`model.world.World` keeps them (``(step at which it ended, length, success,
#: maze)``).
RunOutcome = namedtuple("RunOutcome", "total_reward trials")


def run_batch(tasks, steps=20000, params=None, mazes=None, by_maze=False, sources=None):
    """MMRL runs in lockstep, one per ``(nc, seed)`` of ``tasks``, each in its own world
    (the worlds in lockstep too, :class:`model.engine.batch.WorldBatch`).

    Returns a :data:`RunOutcome` per task, in task order; a run's outcome is that of
    :func:`model.run.run` with ``learner="mmrl"`` for the same nc and seed (and ``source``:
    ``sources``, one per task, replace the LFSRs, see :class:`MMRLBatch`). With
    ``by_maze``, also ``(lam_sum, count)``: per run and maze the sum of the
    responsibilities at the decisions taken in that maze, shape (runs, mazes, M), and how
    many there were, shape (runs, mazes).
    """
    from .params import Params
    params = Params() if params is None else params
    world = WorldBatch([nc for nc, _ in tasks], [seed for _, seed in tasks], steps,
                       params.trial_limit, mazes, keep_trials=True)
    agent = MMRLBatch(params, [seed for _, seed in tasks], sources)
    if by_maze:
        runs = np.arange(len(tasks))
        lam_sum = np.zeros((len(tasks), len(world.mazes), params.mmrl_modules))
        count = np.zeros((len(tasks), len(world.mazes)), dtype=int)
    states, rewards, ends = world.observe()
    for _ in range(steps):
        actions = agent.step(states, rewards.astype(float), ends)
        if by_maze:
            lam_sum[runs, world.maze] += agent.lam
            count[runs, world.maze] += 1
        states, rewards, ends = world.step(actions)
    outcomes = [RunOutcome(int(r), t) for r, t in zip(world.total_reward, world.trial_log)]
    return (outcomes, (lam_sum, count)) if by_maze else outcomes
