"""What the paper's claims are measured from (:mod:`model.studies.claims` judges them).

The claims' definitions (the differences of claims 1 and 2, "two RPs", what the paper says
of Fig. 3), and their data: claims 1 to 3 from a sweep (:func:`sweep_summary`) or an
existing ``fig4.json`` (:func:`fig4_summary`), claim 4 from runs whose maze periods end
with an effective policy or not (:func:`effective_runs`), claim 5 from the learners'
structures (:func:`memory_claim`).
"""

import json
import os
import statistics
from fractions import Fraction

from model.params import Params, ParamError
from model.world import check_mazes

from .experiments import (Progress, ci95, memory_table, memory_totals, paired_differences,
                          trial_runs)

__all__ = ["EFFECTIVE_LAST", "EFFECTIVE_FACTOR", "FIG3_NC", "DIFFERENCES", "LEARNERS", "TWO",
           "NAMES", "ClaimsSourceError", "claimed_effective", "maze_periods",
           "effective_periods", "effective_runs", "sweep_summary", "fig4_summary",
           "memory_claim"]

#: Trials at the end of a maze period that decide whether it ends with an effective policy.
EFFECTIVE_LAST = 5
#: How much longer than the shortest path the median of those trials may be.
EFFECTIVE_FACTOR = 1.5
#: Fig. 3's Nc.
FIG3_NC = 1000
#: The differences of claims 1 and 2, ``(id, "a-b", claim)``: a earns more than b.
DIFFERENCES = (
    ("1a", "rp-ppc", "The RP system earns more total reward than PPC at every Nc"),
    ("1b", "rp-q", "The RP system earns more total reward than Q-learning at every Nc"),
    ("2", "ppc-q", "PPC earns more total reward than Q-learning at every Nc"),
)
#: The learners of claims 1 to 4 (MMRL enters claim 5 only, by its structures).
LEARNERS = ("q", "ppc", "rp")
#: "Two RPs": a mean in this open interval (two, once rounded).
TWO = (1.5, 2.5)
#: The learners' names in the claims' text.
NAMES = {"q": "Q-learning", "ppc": "PPC", "rp": "RP system", "mmrl": "MMRL"}


class ClaimsSourceError(ParamError):
    """A ``--from`` folder whose ``fig4.json`` cannot be used; the message says why."""


# -- claim 4: effective policies -------------------------------------------------------------

def maze_periods(switches, steps):
    """The maze periods of a run: ``[(first, last, maze)]``, maze ``maze`` active from the
    step after step ``first`` to step ``last`` (steps counted from 1, as the world's trial
    records count them). Consecutive draws of the same maze are one period; a draw at or
    after ``steps`` is for no step of the run and left out."""
    periods = []
    for t, m in switches:
        if t >= steps or periods and periods[-1][2] == m:
            continue
        if periods:
            periods[-1][1] = t
        periods.append([t, steps, m])
    return [tuple(p) for p in periods]


def effective_periods(trials, switches, steps, shortest, last=EFFECTIVE_LAST,
                      factor=EFFECTIVE_FACTOR):
    """Whether each maze period of a run ends with an effective policy.

    A period of maze m ends with an effective policy if its last ``last`` trials (of those
    that began and ended within the period: a trial under way at the switch is not
    counted) all reached the goal and the median of their lengths is at most ``factor``
    times m's shortest path from its start. A learner *finds an effective policy for m* in
    a run if at least one of m's periods ends with one.

    Parameters
    ----------
    trials : list of (int, int, bool or int, int)
        The run's trials, ``(step it ended, length, success, maze)``
        (:attr:`model.run.RunResult.trials`), in order.
    switches : list of (int, int)
        ``(step, maze)`` of each draw (:attr:`model.run.RunResult.switches`).
    steps : int
        Steps of the run.
    shortest : sequence of int
        Each maze's shortest path from its start, by maze index.
    last, factor
        The definition's constants (:data:`EFFECTIVE_LAST`, :data:`EFFECTIVE_FACTOR`).

    Returns
    -------
    list of (int, bool)
        ``(maze, effective)`` per period, in order.
    """
    out = []
    i = 0
    for first, end, m in maze_periods(switches, steps):
        inside = []
        while i < len(trials) and trials[i][0] <= end:
            t_end, length = trials[i][0], trials[i][1]
            if t_end - length >= first:
                inside.append(trials[i])
            i += 1
        tail = inside[-last:]
        out.append((m, len(tail) == last and all(t[2] for t in tail)
                    and statistics.median(t[1] for t in tail) <= factor * shortest[m]))
    return out


def effective_runs(seeds, nc=FIG3_NC, steps=20000, mode="fixed", params=None, mazes=None,
                   workers=None, progress=True, learners=LEARNERS):
    """Claim 4's data: for every learner and seed, one run at ``nc`` and whether each of
    its maze periods ends with an effective policy (:func:`effective_periods`).

    Returns
    -------
    dict
        ``{"nc", "steps", "seeds", "last", "factor", "mazes", "shortest", "learners"}``;
        ``learners[l][seed][maze name]`` is the list of that maze's periods' outcomes in
        the run (empty if the maze was never active).
    """
    params = Params() if params is None else params
    mazes = check_mazes(mazes, params)
    workers = (os.cpu_count() or 1) if workers is None else workers
    tasks = [(l, nc, s) for l in learners for s in range(seeds)]
    bar = None
    if progress:
        bar = Progress(progress if isinstance(progress, str) else "claims", len(tasks),
                       intro=f"{len(tasks)} runs for claim 4 ({', '.join(learners)}; "
                             f"Nc = {nc} x {seeds} seeds, {steps} steps, {mode}), their "
                             f"trials kept")
    names = [m.name for m in mazes]
    shortest = [m.shortest_path_length() for m in mazes]
    out = {l: [None] * seeds for l in learners}
    runs = trial_runs(tasks, steps, mode, params, mazes, workers, bar)
    for (learner, _, seed), (trials, switches) in runs.items():
        by = {name: [] for name in names}
        for m, ok in effective_periods(trials, switches, steps, shortest):
            by[names[m]].append(bool(ok))
        out[learner][seed] = by
    return {"nc": nc, "steps": steps, "seeds": seeds, "last": EFFECTIVE_LAST,
            "factor": EFFECTIVE_FACTOR, "mazes": names,
            "shortest": [m.shortest_path_length() for m in mazes], "learners": out}


def claimed_effective(learner, maze):
    """What the paper says of Fig. 3: the RP system finds an effective policy for every
    maze but b, Q-learning and PPC for maze a only."""
    return maze != "b" if learner == "rp" else maze == "a"


# -- claims 1 to 3: the sweep ----------------------------------------------------------------

def sweep_summary(res, ncs, seeds):
    """The paired differences and RPs built of claims 1 to 3 from a
    :func:`model.studies.experiments.sweep` of q, ppc and rp: ``{"nc", "seeds", "paired": {"a-b":
    {"mean", "ci95", "per_seed"}}, "rps": {"mean", "ci95", "per_seed"}}``, one entry per
    Nc (``per_seed``: a list per Nc)."""
    paired = paired_differences(res, LEARNERS, ncs)
    for key, block in paired.items():
        a, b = key.split("-")
        block["per_seed"] = [[ra - rb for (ra, _), (rb, _) in zip(res[(a, nc)], res[(b, nc)])]
                             for nc in ncs]
    built = [[n for _, n in res[("rp", nc)]] for nc in ncs]
    return {"nc": list(ncs), "seeds": seeds, "paired": paired,
            "rps": {"mean": [statistics.mean(v) for v in built],
                    "ci95": [ci95(v) for v in built], "per_seed": built}}


def fig4_summary(path, ncs, seeds, steps, mode, params, mazes_file=None):
    """What :func:`sweep_summary` gives, read from a ``fig4.json`` (``python -m model
    fig4``), once it is checked to be of the same seeds, steps, mode, parameters and maze
    file; the Nc asked for must be among its own.

    Raises
    ------
    ClaimsSourceError
        Naming the file and what does not match.
    """
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except OSError as e:
        raise ClaimsSourceError(f"--from: cannot read {path}: {e.strerror}") from None
    except ValueError as e:
        raise ClaimsSourceError(f"--from: {path} is not JSON ({e})") from None
    try:
        made = data["manifest"]
        file_ncs = list(data["nc"])
        mine = {"seeds": data["seeds"], "steps": data["steps"], "mode": data["mode"]}
        paired = data["paired"]
        rp = data["learners"]["rp"]
        rps, rps_ci = rp["rps"], rp["rps_ci95"]
    except (KeyError, TypeError):
        raise ClaimsSourceError(f"--from: {path} is not a fig4.json with a paired block "
                                f"(python -m model fig4 writes one)") from None
    asked = {"seeds": seeds, "steps": steps, "mode": mode}
    for name, v in asked.items():
        if mine[name] != v:
            raise ClaimsSourceError(f"--from: {path} has {name} {mine[name]}, not {v} "
                                    f"(--{name}); give --{name} {mine[name]}, or run "
                                    f"without --from")
    if made.get("params") != json.loads(json.dumps(params.to_dict())):
        theirs = made.get("params") or {}
        diff = sorted(k for k, v in params.to_dict().items() if theirs.get(k) != v)
        raise ClaimsSourceError(f"--from: {path} was made with other parameters "
                                f"({', '.join(diff) or 'unknown'}); give the same --set, "
                                f"or run without --from")
    if made.get("mazes") != mazes_file:
        raise ClaimsSourceError(f"--from: {path} was made with maze file "
                                f"{made.get('mazes') or '(the six mazes)'}, not "
                                f"{mazes_file or '(the six mazes)'}")
    missing = [nc for nc in ncs if nc not in file_ncs]
    if missing:
        raise ClaimsSourceError(f"--from: {path} has no Nc = "
                                f"{', '.join(map(str, missing))} (it has "
                                f"{', '.join(map(str, file_ncs))})")
    lost = [key for _, key, _ in DIFFERENCES if key not in paired]
    if lost:
        raise ClaimsSourceError(f"--from: {path} has no paired {', '.join(lost)}")
    at = [file_ncs.index(nc) for nc in ncs]
    return {"nc": list(ncs), "seeds": seeds,
            "paired": {key: {"mean": [paired[key]["mean"][i] for i in at],
                             "ci95": [paired[key]["ci95"][i] for i in at]}
                       for _, key, _ in DIFFERENCES},
            "rps": {"mean": [rps[i] for i in at], "ci95": [rps_ci[i] for i in at]}}


# -- claim 5: memory -------------------------------------------------------------------------

def memory_claim(params=None, rps_used=2):
    """Claim 5's figures: the RP system's data words and bits against MMRL's, counted by
    :func:`model.studies.experiments.memory_table` with ``rps_used`` RPs counted as used.

    Returns
    -------
    list of dict
        One per count: ``{"count", "rp", "mmrl", "ratio"}`` (``ratio`` exact, a
        :class:`~fractions.Fraction`): data words against MMRL's predictor entries (the
        paper's count), data words against every learned table of MMRL's (predictors and
        Q-tables), bits held against bits held.
    """
    table = memory_table(params, {"rp": rps_used})
    totals = memory_totals(table)
    pred = next(w for name, w, _ in table["mmrl"] if name == "transition predictors")
    rp, mm = totals["rp"], totals["mmrl"]
    rows = [("data words, against MMRL's predictor entries (the paper's count)",
             rp["data_words"], pred),
            ("data words, against MMRL's predictors and Q-tables", rp["data_words"],
             mm["data_words"]),
            ("bits held", rp["bits"], mm["bits"])]
    return [{"count": c, "rp": a, "mmrl": b, "ratio": Fraction(a, b)} for c, a, b in rows]
