"""The lockstep batch (model.engine.batch) against the scalar model, record by record."""

import random

import numpy as np
import pytest

from model import Params, default_mazes, run
from model.engine.batch import LearnerBatch, batchable, lfsr_draw, run_many, select_actions
from model.learner import select_action
from model.lfsr import Lfsr
from model.params import ParamError
from model.studies.experiments import oracle_reward, sweep, trial_runs
from model.trace import Event


def _check_runs(tasks, steps, mode="fixed", params=None, mazes=None):
    """Every task's batched trace, totals and final tables equal the scalar run's; returns
    the events the scalar runs had, summed."""
    learners, world, seen = run_many(tasks, steps, mode, params, mazes, trace=True)
    events = np.zeros(Event.WIDTH, dtype=int)
    for i, (learner, nc, seed) in enumerate(tasks):
        ref = run(learner, nc, seed, steps, mode, params, mazes, trace=True)
        got = learners.records(i, seen[i])
        for k, (a, b) in enumerate(zip(got, ref.records)):
            assert a == b, (learner, nc, seed, k)
        assert len(got) == len(ref.records)
        assert world.total_reward[i] == ref.total_reward
        assert world.trials[i] == len(ref.trials)
        assert learners.rps_built[i] == ref.rps_built
        assert learners.q[i].tolist() == ref.final.q
        snap = ref.final.snapshot()
        assert learners.rp[i, :snap["n_rps"]].tolist() == snap["rp"]
        assert learners.lfsr[i] == snap["lfsr"]
        assert learners.event_counts[i].tolist() == ref.final.event_counts
        events += ref.final.event_counts
    return events


@pytest.mark.parametrize("mode", ["fixed", "float"])
def test_batch_is_the_scalar_model_record_by_record(mode, tier):
    steps = tier.pick(quick=4000, long=20000)
    seeds = range(tier.pick(quick=3, long=8))
    ncs = tier.pick(quick=(250, 1000), long=(100, 250, 1000, 5000))
    tasks = [(l, nc, s) for l in ("q", "ppc", "rp") for nc in ncs for s in seeds]
    events = _check_runs(tasks, steps, mode)
    # the runs went through every path of a trial end
    assert all(events), dict(zip(Event.NAMES, events))


def test_batch_follows_other_parameters_and_mazes(tier):
    """A one-slot RP memory that fills and is replaced, floor rounding, a longer window,
    epsilon 0, no RP memory, three mazes of the six."""
    steps = tier.pick(quick=3000, long=20000)
    three = default_mazes()[:3]
    one_slot = Params(rp_slots=1, corr_threshold=0.9, success_run=3, rounding="floor")
    for params, mazes in ((one_slot, None),
                          (Params(rate_window=5, epsilon=0, visit_threshold=1), three),
                          (Params(rp_slots=0), three)):
        tasks = [(l, nc, s) for l in ("ppc", "rp") for nc in (300, 700) for s in (3, 4)]
        _check_runs(tasks, steps, "fixed", params, mazes)
    learners, _, _ = run_many(tasks, steps, params=one_slot)
    assert learners.rps_built.max() > 1        # an RP replaced the one stored


def test_oracle_rows_walk_the_shortest_path():
    tasks = [("oracle", nc, s) for nc in (100, 1000) for s in range(3)] + [("rp", 100, 0)]
    learners, world, _ = run_many(tasks, 3000)
    for i, (_, nc, seed) in enumerate(tasks[:-1]):
        assert world.total_reward[i] == oracle_reward(nc, seed, 3000)
        assert learners.rps_built[i] == 0
    assert world.total_reward[-1] == run("rp", 100, 0, 3000).total_reward
    only, world, _ = run_many(tasks[:2], 3000)
    assert only is None and world.total_reward.tolist() == [oracle_reward(100, 0, 3000),
                                                            oracle_reward(100, 1, 3000)]


def test_lfsr_draws_are_the_scalar_lfsr_s():
    rng = random.Random(1)
    states = [rng.randrange(1, 1 << 31) for _ in range(50)]
    for k in (1, 4, 8, 13, 28):
        lfsrs = [Lfsr(s) for s in states]
        regs = np.array(states, dtype=np.int64)
        for _ in range(20):
            regs, draws = lfsr_draw(regs, k)
            assert draws.tolist() == [lf.draw(k) for lf in lfsrs]
            assert regs.tolist() == [lf.state for lf in lfsrs]
    with pytest.raises(ValueError, match="1 to 28 bits"):
        lfsr_draw(regs, 29)


def test_select_actions_is_select_action_for_every_tie_and_draw():
    """Every pattern of tied maxima (values 0 and 1 in four entries), every 8-bit draw,
    around an exploration count of 3."""
    rows = [[(m >> a) & 1 for a in range(4)] for m in range(1, 16)]
    rows += [[5, -2, 5, 0], [-1, -1, -3, -1]]
    grid = [(row, d) for row in rows for d in range(256)]
    got = select_actions(np.array([r for r, _ in grid]), np.array([d for _, d in grid]), 3)
    assert got.tolist() == [select_action(r, d, 3) for r, d in grid]


def test_sweep_gives_the_scalar_runs_results():
    """The sweep's batches (two workers) give each run's result of model.run.run."""
    ncs, seeds, steps = (100, 1000), 3, 2000
    res = sweep(("q", "ppc", "rp", "oracle"), ncs, seeds, steps, progress=False, workers=2)
    for nc in ncs:
        for s in range(seeds):
            for l in ("q", "ppc", "rp"):
                r = run(l, nc, s, steps)
                assert res[(l, nc)][s] == (r.total_reward, r.rps_built), (l, nc, s)
            assert res[("oracle", nc)][s] == (oracle_reward(nc, s, steps), 0)


def test_too_wide_a_format_runs_one_run_at_a_time():
    wide = Params(q_width=32, q_frac=30, coef_frac=16, alpha=0.5)
    assert batchable(Params(), "fixed") and not batchable(wide, "fixed")
    assert batchable(wide, "float")
    with pytest.raises(ParamError, match="does not fit 64-bit integers"):
        LearnerBatch(wide, ["q"], [0])
    res = sweep(("q",), (100,), 1, 500, params=wide, progress=False, workers=1)
    assert res[("q", 100)] == [(run("q", 100, 0, 500, params=wide).total_reward, 0)]


@pytest.mark.parametrize("call, message", [
    (lambda: run_many([("rp", 100, 0)], steps=0), "steps=0: must be a positive integer"),
    (lambda: run_many([("sarsa", 100, 0)], steps=10), "learner 'sarsa'"),
    (lambda: LearnerBatch(Params(), ["q"], [0], mode="double"), "mode 'double'"),
])
def test_bad_arguments_are_refused_by_name(call, message):
    with pytest.raises(ParamError, match=message):
        call()


def test_trial_runs_are_the_runs_trials_and_switches():
    """The batches that keep trials (claim 4's) give model.run.run's trials and switches,
    the draw on the last step included (Nc 500 divides 3000)."""
    tasks = [(l, nc, s) for l in ("q", "rp") for nc in (500, 700) for s in (0, 1)]
    got = trial_runs(tasks, 3000, workers=2)
    for task in tasks:
        r = run(*task, steps=3000)
        assert got[task] == (r.trials, r.switches), task
