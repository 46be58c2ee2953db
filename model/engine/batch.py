"""Many runs in lockstep: the learners of :mod:`model.learner` and the world of
:mod:`model.world` over numpy arrays, one row per run.

A run here is the run of :func:`model.run.run` with the same learner, Nc, seed and mode, bit
for bit: the same action at every step, the same Q-table after every step, the same trace
record (``tests/test_batch.py`` holds it, record by record). The learners of one batch may
be of different kinds (``"q"``, ``"ppc"``, ``"rp"``) and Nc; they share the parameters and
the arithmetic. The experiments run their sweeps this way (:func:`model.studies.experiments.sweep`);
the scalar :class:`~model.learner.Learner` stays the reference, and the one the hardware
is compared with.

The parts: :mod:`model.engine.learner_batch` (the learners, :class:`LearnerBatch`),
:mod:`model.engine.world_batch` (the worlds, :class:`WorldBatch`),
:mod:`model.engine.batch_ops` (the draws and the action choice on arrays); here the driver,
:func:`run_many`, and their names.
"""

import numpy as np

from model.params import Params, ParamError
from model.world import check_mazes

from .batch_ops import lfsr_draw, row_max, select_actions
from .learner_batch import LearnerBatch, batchable
from .world_batch import WorldBatch

__all__ = ["LearnerBatch", "WorldBatch", "run_many", "lfsr_draw", "select_actions",
           "row_max", "batchable", "REPORT_EVERY"]


#: Steps between two calls of :func:`run_many`'s ``report``.
REPORT_EVERY = 1000


def run_many(tasks, steps=20000, mode="fixed", params=None, mazes=None, trace=False,
             report=None, keep_trials=False):
    """Runs in lockstep, one per ``(learner, nc, seed)`` of ``tasks``; ``learner`` is
    ``"q"``, ``"ppc"``, ``"rp"`` or ``"oracle"`` (:func:`model.studies.experiments.oracle_reward`:
    it walks the active maze's shortest path, and learns nothing).

    Returns the learner batch (None if every task is the oracle's) and the world batch;
    run ``i``'s total reward is ``world.total_reward[i]``, its RPs built
    ``learners.rps_built[i]`` (0 for the oracle), as :func:`model.run.run` (and
    :func:`~model.studies.experiments.oracle_reward`) give them for the same task. With ``trace``,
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
