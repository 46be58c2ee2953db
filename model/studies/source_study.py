"""The random source's effect on learning: paired runs of every learner with the LFSR and
with a strong source (:func:`study`), the same seeds, hence the same maze schedules."""

import math
import os
import statistics

from model.mmrl import run_batch
from model.params import Params, ParamError
from model.run import ALL_LEARNERS, SOFTWARE_LEARNERS

from .experiments import FIG4_NC, Progress, check_counts, ci95, run_jobs
from .sweep import check_engine, engine_run
from .sources import SOURCES, make_source

__all__ = ["MMRL_BATCH", "TRAPPED", "study"]


def _job(job, report):
    """One run of a table learner, or a lockstep batch of MMRL runs (``mmrl_batch``), with
    the source named; returns ``[((learner, nc, seed, source), reward, rps), ...]`` and
    tells ``report`` the run-steps done (:func:`model.studies.experiments.run_jobs`)."""
    if job[0] == "mmrl_batch":
        _, pairs, steps, params, name = job
        sources = None if name == "lfsr" else [make_source(name, s) for _, s in pairs]
        if sources is None and check_engine(None) == "compiled":
            from model.engine.compiled_mmrl import run_batch as compiled_mmrl
            worlds = compiled_mmrl(pairs, steps, params, keep_trials=False)
        else:
            worlds = run_batch(pairs, steps, params, sources=sources)
        report(len(pairs) * steps)
        return [(("mmrl", nc, s, name), w.total_reward, 0) for (nc, s), w in zip(pairs, worlds)]
    learner, nc, seed, steps, mode, params, name = job
    # (the LFSR's runs on the default engine, the compiled one; another source's on the
    # scalar model)
    r = engine_run(learner, nc, seed, steps, mode, params, source=make_source(name, seed))
    report(steps)
    return [((learner, nc, seed, name), r.total_reward, r.rps_built)]


#: MMRL runs per lockstep batch at most (about 0.1 s a run from 100 on, against 2.4 s alone).
MMRL_BATCH = 100

#: A run that collects less reward than this is counted as caught in a trap (stale values
#: that keep the greedy policy circling; at 20,000 steps a run that learns collects 300 and
#: more).
TRAPPED = 100


def study(learners=ALL_LEARNERS, ncs=FIG4_NC, seeds=20, steps=20000, mode="fixed",
          params=None, workers=None, progress=True, strong="pcg64", first_seed=0):
    """Paired runs, the LFSR against the strong source ``strong``, of every learner at every
    Nc with the ``seeds`` seeds from ``first_seed`` on.

    The table learners run in ``mode`` (one :func:`model.run.run` each), MMRL in float (in
    lockstep batches, :func:`model.mmrl.run_batch`, whose runs are :func:`~model.run.run`'s).
    Runs are spread over ``workers`` processes (default: every core; fork context).
    ``progress`` reports on standard error (:class:`model.studies.experiments.Progress`).

    Returns
    -------
    dict
        ``nc``, ``seeds``, ``first_seed``, ``steps``, ``mode``, ``sources``
        (``["lfsr", strong]``) and ``learners``: per learner its ``mode``, ``reward`` and
        ``rps`` (per source, one list of per-seed values per Nc), ``mean`` (per source, per
        Nc), ``diff`` and ``rps_diff``: ``mean`` and ``ci95`` per Nc of the per-seed
        differences (``strong`` minus LFSR) and ``significant`` (the interval excludes 0),
        ``trapped`` (per source, per Nc: the runs under :data:`TRAPPED` reward) and
        ``trapped_alone`` (per Nc: the seeds trapped with the LFSR only, with ``strong``
        only).
    """
    p = Params() if params is None else params
    if mode == "fixed":
        p.check_fixed()
    check_counts(seeds=seeds, steps=steps, workers=workers)
    if not isinstance(first_seed, int) or isinstance(first_seed, bool) or first_seed < 0:
        raise ParamError(f"first_seed={first_seed!r}: must be an integer, 0 or more")
    seed_list = range(first_seed, first_seed + seeds)
    for nc in ncs:
        check_counts(nc=nc)
    for l in learners:
        if l not in ALL_LEARNERS:
            raise ParamError(f"learner {l!r}: must be one of {', '.join(ALL_LEARNERS)}")
    if strong == "lfsr" or strong not in SOURCES:
        raise ParamError(f"strong source {strong!r}: must be one of "
                         f"{', '.join(s for s in SOURCES if s != 'lfsr')}")
    workers = (os.cpu_count() or 1) if workers is None else workers
    names = ("lfsr", strong)
    modes = {l: "float" if l in SOFTWARE_LEARNERS else mode for l in learners}
    # MMRL's batches first (the longest jobs), then one job per table learner's run
    jobs = []
    if "mmrl" in learners:
        pairs = [(nc, s) for nc in ncs for s in seed_list]
        size = min(MMRL_BATCH, math.ceil(len(pairs) / workers))
        jobs += [("mmrl_batch", pairs[i:i + size], steps, p, name)
                 for name in names for i in range(0, len(pairs), size)]
    jobs += [(l, nc, s, steps, modes[l], p, name) for l in learners if l != "mmrl"
             for nc in ncs for s in seed_list for name in names]
    total = 2 * len(learners) * len(ncs) * seeds
    bar = None
    if progress:
        bar = Progress("random_source", total, intro=(
            f"{total} runs ({', '.join(learners)}; {len(ncs)} Nc x {seeds} seeds x "
            f"{' and '.join(names)}, {steps} steps) on {workers} "
            f"process{'es' if workers > 1 else ''}"))
    out = {key: (reward, rps)
           for key, reward, rps in run_jobs(jobs, workers, steps, bar, job=_job)}

    res = {"nc": list(ncs), "seeds": seeds, "first_seed": first_seed, "steps": steps,
           "mode": mode, "sources": list(names), "learners": {}}
    for l in learners:
        reward = {n: [[out[(l, nc, s, n)][0] for s in seed_list] for nc in ncs]
                  for n in names}
        rps = {n: [[out[(l, nc, s, n)][1] for s in seed_list] for nc in ncs]
               for n in names}
        res["learners"][l] = {
            "mode": modes[l], "reward": reward, "rps": rps,
            "mean": {n: [statistics.mean(v) for v in reward[n]] for n in names},
            "diff": _paired(reward[strong], reward["lfsr"]),
            "rps_diff": _paired(rps[strong], rps["lfsr"]),
            "trapped": {n: [sum(r < TRAPPED for r in v) for v in reward[n]] for n in names},
            "trapped_alone": [[sum(a < TRAPPED <= b for a, b in zip(u, v)),
                               sum(b < TRAPPED <= a for a, b in zip(u, v))]
                              for u, v in zip(reward["lfsr"], reward[strong])],
        }
    return res


def _paired(a, b):
    """Per Nc, the mean of the per-seed differences ``a - b``, its 95% interval and
    whether the interval excludes 0."""
    diffs = [[x - y for x, y in zip(u, v)] for u, v in zip(a, b)]
    mean = [statistics.mean(d) for d in diffs]
    half = [ci95(d) for d in diffs]
    return {"mean": mean, "ci95": half,
            "significant": [abs(m) > h for m, h in zip(mean, half)]}
