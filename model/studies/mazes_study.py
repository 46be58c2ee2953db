"""Is the paper's result a property of its mazes? The claims judged under many generated
maze sets (:mod:`model.mazeset`), and what in a set moves them.

Each set is one task: its six mazes generated from its seed, the sweep of claims 1 to 3
(:func:`model.studies.sweep.sweep`) and claim 4's runs
(:func:`model.studies.claim_data.effective_runs`) on them, judged by
:func:`model.studies.claims.evaluate`, exactly as ``python -m model claims`` judges the
project's own mazes (which the study runs too, as the reference). The tasks run on local
processes or a Dask cluster (:func:`model.studies.sweep.run_jobs`). Then the factors'
effects on each claim (:mod:`model.studies.mazes_effects`) and the sets under which every
claim holds. The defaults and ``model/mazes.txt`` are not changed: this is a study, not a
retune.
"""

import math
import os
import statistics

from model.mazeset import FACTORS, features, generate
from model.params import Params, ParamError
from model.world import check_mazes

from .claim_data import claimed_effective
from .claims import (DIFFERENCES, HOLDS, LEARNERS, check_settings, effective_runs, evaluate,
                     memory_claim, sweep_summary)
from .mazes_effects import correlations, factor_effects
from .study import JUDGED
from .sweep import (FIG4_NC, Progress, check_counts, check_engine, run_jobs, set_engine,
                    sweep)

__all__ = ["SETS", "SEEDS", "OUTCOMES", "set_task", "judge_set", "mazes_study"]

#: Maze sets and seeds per learner and Nc of the study by default (the issue's size).
SETS, SEEDS = 1000, 20


def judge_set(mazes, seeds, steps, mode, params, ncs, fig3_nc):
    """The claims under ``mazes`` as ``python -m model claims`` judges them, in this process:
    ``{"claims": {id: verdict}, "paired": {"a-b": {"mean", "ci95"}}, "rps": {"mean",
    "ci95"}, "effective": {learner: {maze: fraction of seeds}}, "rps_used"}``."""
    res = sweep(LEARNERS, tuple(ncs), seeds, steps, mode, params, 1, False, mazes)
    summary = sweep_summary(res, list(ncs), seeds)
    effective = effective_runs(seeds, fig3_nc, steps, mode, params, mazes, 1, False)
    rps_used = math.ceil(max(summary["rps"]["mean"]))
    table = evaluate(summary, effective, memory_claim(params, rps_used), rps_used)
    found = {l: {m: statistics.mean(any(run[m]) for run in runs if run[m])
                 if any(run[m] for run in runs) else None for m in effective["mazes"]}
             for l, runs in effective["learners"].items()}
    return {"claims": {c["id"]: c["verdict"] for c in table},
            "paired": {k: {"mean": v["mean"], "ci95": v["ci95"]}
                       for k, v in summary["paired"].items()},
            "rps": {"mean": summary["rps"]["mean"], "ci95": summary["rps"]["ci95"]},
            "effective": found, "rps_used": rps_used}


def set_task(task, report):
    """One maze set, on a worker: ``task`` is ``(seed, seeds, steps, mode, params, ncs,
    fig3_nc, engine)``, ``seed`` None for the project's own six mazes. Returns a list of
    one record: the set's seed, factors, families, features and :func:`judge_set`."""
    seed, seeds, steps, mode, params, ncs, fig3_nc, engine = task
    set_engine(engine)
    if seed is None:
        mazes, factors, family = check_mazes(None, params), None, None
    else:
        made = generate(seed)
        mazes, factors, family = made.mazes, made.factors, list(made.family)
    record = {"set": seed, "factors": factors, "family": family,
              "features": features(mazes),
              **judge_set(mazes, seeds, steps, mode, params, ncs, fig3_nc)}
    record["holds_all"] = all(record["claims"][c] == HOLDS for c in record["claims"])
    report(runs_per_set(seeds, ncs) * steps)
    return [record]


def runs_per_set(seeds, ncs):
    """Runs of one set: the sweep of q, PPC and RP over ``ncs`` and claim 4's runs."""
    return len(LEARNERS) * seeds * (len(ncs) + 1)


def _effective(record, learner, claimed):
    """The mean fraction of seeds in which ``learner`` found an effective policy, over the
    mazes the paper says it does (``claimed``) or does not (not ``claimed``) find one for
    (:func:`model.studies.claim_data.claimed_effective`); None if it met none of them."""
    found = [f for maze, f in record["effective"][learner].items()
             if f is not None and claimed_effective(learner, maze) == claimed]
    return statistics.mean(found) if found else None


#: The outcomes whose effects are measured, ``{name: (what, value of a record)}``.
OUTCOMES = {
    **{key: (f"paired {key}, mean over the Nc",
             lambda r, key=key: statistics.mean(r["paired"][key]["mean"]))
       for _, key, _ in DIFFERENCES},
    **{f"{key} worst": (f"paired {key} at its worst Nc (the claim is at every Nc)",
                        lambda r, key=key: min(r["paired"][key]["mean"]))
       for _, key, _ in DIFFERENCES},
    "rps": ("RPs built, mean over the Nc", lambda r: statistics.mean(r["rps"]["mean"])),
    "rp effective": ("RP: fraction of seeds effective, mazes but b (4a: high)",
                     lambda r: _effective(r, "rp", True)),
    "rp effective b": ("RP: fraction of seeds effective for b (4a: low)",
                       lambda r: _effective(r, "rp", False)),
    "q effective others": ("Q: fraction of seeds effective, mazes but a (4b: low)",
                           lambda r: _effective(r, "q", False)),
    **{f"holds {cid}": (f"claim {cid} holds (0 or 1)",
                        lambda r, cid=cid: float(r["claims"][cid] == HOLDS))
       for cid in JUDGED},
    "holds all": ("every claim holds (0 or 1)", lambda r: float(r["holds_all"])),
}


def mazes_study(sets=SETS, seeds=SEEDS, steps=20000, mode="fixed", params=None,
                ncs=FIG4_NC, fig3_nc=1000, workers=None, progress=True, first_set=0,
                engine=None):
    """Judge the claims under ``sets`` generated maze sets (seeds ``first_set`` on) and the
    project's own mazes, then the factors' effects.

    Parameters
    ----------
    sets : int
        Maze sets (at least 1).
    seeds, steps, mode, params, ncs, fig3_nc, workers
        As :func:`model.studies.claims.claims` takes them (at least 2 seeds).
    progress : bool
        The runs done, on standard error.
    first_set : int
        The first set's seed.

    Returns
    -------
    dict
        What ``mazes_study.json`` holds: the settings, ``reference`` (the project's
        mazes), ``sets`` (a record per set, :func:`set_task`), ``verdicts`` (per claim,
        the sets of each verdict), ``effects`` and ``correlations``
        (:mod:`model.studies.mazes_effects`) and ``holding`` (the sets under which every
        claim holds).
    """
    params = Params() if params is None else params
    if mode == "fixed":
        params.check_fixed()
    check_settings("study", seeds, steps, ncs, fig3_nc)
    check_counts(sets=sets)
    if not isinstance(first_set, int) or isinstance(first_set, bool) or first_set < 0:
        raise ParamError(f"first_set={first_set!r}: must be an integer, 0 or more")
    engine = check_engine(engine)
    check_mazes(None, params)               # the study's grid is the paper's, 5x5
    tasks = [(s, seeds, steps, mode, params, tuple(ncs), fig3_nc, engine)
             for s in [None] + list(range(first_set, first_set + sets))]
    total = len(tasks) * runs_per_set(seeds, ncs)
    bar = Progress("mazes-study", total, intro=(
        f"{sets} maze sets and the project's own x {seeds} seeds x {len(ncs)} Nc x q, ppc, "
        f"rp ({steps} steps, {mode}), and claim 4's runs at Nc = {fig3_nc}: {total} runs")) \
        if progress else None
    workers = (os.cpu_count() or 1) if workers is None else workers
    records = sorted(run_jobs(tasks, workers, steps, bar, job=set_task),
                     key=lambda r: -1 if r["set"] is None else r["set"])
    reference, rows = records[0], records[1:]
    values = {name: [f(r) for r in rows] for name, (_, f) in OUTCOMES.items()}
    held = [sum(r["claims"][c] == HOLDS for c in JUDGED) for r in rows]
    return {"sets": rows, "reference": reference, "n_sets": sets, "first_set": first_set,
            "seeds": seeds, "steps": steps, "mode": mode, "nc": list(ncs),
            "fig3_nc": fig3_nc, "factors": {k: list(v) for k, v in FACTORS.items()},
            "outcomes": {k: w for k, (w, _) in OUTCOMES.items()},
            "verdicts": {cid: {v: sum(r["claims"][cid] == v for r in rows)
                               for v in ("holds", "refuted", "not significant")}
                         for cid in reference["claims"]},
            "effects": factor_effects([r["factors"] for r in rows], values, FACTORS),
            "correlations": correlations([r["features"] for r in rows], values),
            "holding": [r["set"] for r in rows if r["holds_all"]],
            "claims_held": {str(k): held.count(k) for k in range(len(JUDGED) + 1)},
            "most_held": [r["set"] for r, k in zip(rows, held) if k == max(held, default=0)]}
