"""The paper's claims, each measured with a verdict (``python -m model claims``).

Each claim of the paper (spec section 3) becomes a row: the claim in words, the measured
figure, its 95% interval, the number of seeds behind it and a verdict, ``holds``,
``refuted`` or ``not significant``, by one rule (:func:`verdict`): the claim holds if the
interval lies entirely on the claimed side of its boundary, is refuted if it lies entirely
on the other side, and is not significant if it contains the boundary. A claim made "at
every Nc" (or "for every maze") is the conjunction of its parts (:func:`combine`).

The claims:

1. (1a, 1b) The RP system earns more total reward than PPC, and than Q-learning, at every
   Nc: the paired difference of total reward, seed by seed (a seed gives every learner
   the same maze schedule), with Student's t interval; boundary 0.
2. PPC earns more than Q-learning at every Nc: the same.
3. The RP system builds only two RPs at every Nc: the mean number of RPs built, with
   Student's t interval; "two" is "more than 1.5 and fewer than 2.5" (two once rounded),
   so the part holds if the interval lies inside (1.5, 2.5), is refuted if it lies
   entirely below 1.5 or above 2.5, and is not significant if it straddles either.
4. (4a to 4c) In Fig. 3 (Nc = 1000) the RP system finds an effective policy for every
   maze but b, Q-learning and PPC for maze a only: the fraction of seeds in which a
   learner finds one (:func:`effective_periods`), with a Wilson score interval; boundary
   1/2 (the learner finds one in most runs, or in few).
5. The RP system's data are 1/100 of MMRL's: ratios counted from the structures
   (:func:`model.experiments.memory_table`), no seeds; holds if the ratio is at most
   1/100.

The data come from :func:`model.experiments.sweep` (or an existing ``fig4.json``) and,
for claim 4, from one run per learner and seed at Fig. 3's Nc, whose trials are kept.
"""

import json
import math
import os
import statistics
from fractions import Fraction

from .experiments import (FIG4_NC, FIG4_SEEDS, Progress, ci95, memory_table, memory_totals,
                          paired_differences, sweep, trial_runs)
from .params import Params, ParamError
from .world import check_mazes

__all__ = ["HOLDS", "REFUTED", "NOT_SIGNIFICANT", "VERDICTS", "EFFECTIVE_LAST",
           "EFFECTIVE_FACTOR", "ClaimsSourceError", "verdict", "combine", "interval_part",
           "wilson", "maze_periods", "effective_periods", "effective_runs", "sweep_summary",
           "fig4_summary", "memory_claim", "evaluate", "claims", "markdown"]

HOLDS, REFUTED, NOT_SIGNIFICANT = "holds", "refuted", "not significant"
VERDICTS = (HOLDS, REFUTED, NOT_SIGNIFICANT)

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
#: Two-sided 95% quantile of the normal distribution (Wilson's interval).
Z95 = 1.959964

_NAMES = {"q": "Q-learning", "ppc": "PPC", "rp": "RP system", "mmrl": "MMRL"}


class ClaimsSourceError(ParamError):
    """A ``--from`` folder whose ``fig4.json`` cannot be used; the message says why."""


# -- the verdict rule ----------------------------------------------------------------------

def verdict(low, high, bound=0.0, above=True):
    """The verdict on "the quantity is above ``bound``" (below, without ``above``) from its
    95% interval ``[low, high]``.

    Returns
    -------
    str
        ``"holds"`` if the interval lies entirely on the claimed side of ``bound``,
        ``"refuted"`` if entirely on the other side, ``"not significant"`` if it contains
        ``bound`` (an interval that ends exactly on it contains it).
    """
    if low > high:
        raise ValueError(f"interval [{low}, {high}]: low above high")
    if not above:
        low, high, bound = -high, -low, -bound
    if low > bound:
        return HOLDS
    if high < bound:
        return REFUTED
    return NOT_SIGNIFICANT


def combine(verdicts):
    """The verdict on a conjunction ("at every Nc") from its parts' verdicts: ``"holds"``
    if every part holds, ``"refuted"`` if any part is refuted, else ``"not significant"``."""
    verdicts = list(verdicts)
    if not verdicts:
        raise ValueError("a claim needs at least one part")
    for v in verdicts:
        if v not in VERDICTS:
            raise ValueError(f"{v!r} is not a verdict")
    if REFUTED in verdicts:
        return REFUTED
    if all(v == HOLDS for v in verdicts):
        return HOLDS
    return NOT_SIGNIFICANT


def interval_part(mean, half, n, bound=0.0, above=True):
    """One part of a claim on a mean: ``mean`` with 95% half-width ``half`` over ``n``
    seeds, judged against ``bound`` (:func:`verdict`)."""
    low, high = mean - half, mean + half
    return {"mean": mean, "ci95": half, "low": low, "high": high, "n": n,
            "verdict": verdict(low, high, bound, above)}


def wilson(k, n, z=Z95):
    """Wilson's score interval ``(low, high)`` of a proportion, ``k`` of ``n``; ``(0, 1)``
    with no observation."""
    if not 0 <= k <= n:
        raise ValueError(f"{k} of {n}: not a proportion")
    if n == 0:
        return 0.0, 1.0
    p = k / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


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


def _claimed_effective(learner, maze):
    """What the paper says of Fig. 3: the RP system finds an effective policy for every
    maze but b, Q-learning and PPC for maze a only."""
    return maze != "b" if learner == "rp" else maze == "a"


# -- claims 1 to 3: the sweep ----------------------------------------------------------------

def sweep_summary(res, ncs, seeds):
    """The paired differences and RPs built of claims 1 to 3 from a
    :func:`model.experiments.sweep` of q, ppc and rp: ``{"nc", "seeds", "paired": {"a-b":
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
    :func:`model.experiments.memory_table` with ``rps_used`` RPs counted as used.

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


def _ratio_text(r):
    return f"1/{float(1 / r):.0f}" if r else "0"


# -- the claims ------------------------------------------------------------------------------

def _signed(x, digits=0):
    return f"{x:+.{digits}f}"


def _listed(parts, key, at="at"):
    """``"holds at 100, 250; not significant at 500"``: the parts' ``key`` by verdict."""
    groups = []
    for v in VERDICTS:
        names = [str(p[key]) for p in parts if p["verdict"] == v]
        if names:
            groups.append(f"{v} {at} {', '.join(names)}")
    return "; ".join(groups)


def evaluate(summary, effective, memory, rps_used):
    """The claims from their data: :func:`sweep_summary` (or :func:`fig4_summary`),
    :func:`effective_runs` and :func:`memory_claim`.

    Returns
    -------
    list of dict
        One per claim, in order: ``{"id", "claim", "rule", "measured", "interval",
        "seeds", "verdict", "parts"}``, ``measured`` and ``interval`` as text; each part
        has its ``label``, ``measured``, ``interval``, ``seeds``, ``verdict`` and its
        figures.
    """
    ncs, n = summary["nc"], summary["seeds"]
    out = []
    for cid, key, text in DIFFERENCES:
        block = summary["paired"][key]
        parts = []
        for i, nc in enumerate(ncs):
            part = {"label": f"Nc = {nc}", "nc": nc,
                    **interval_part(block["mean"][i], block["ci95"][i], n)}
            if "per_seed" in block:
                part["per_seed"] = block["per_seed"][i]
            part["measured"] = f"{_signed(part['mean'])} ± {part['ci95']:.0f}"
            part["interval"] = f"[{_signed(part['low'])}, {_signed(part['high'])}]"
            parts.append(part)
        a, b = key.split("-")
        out.append({"id": cid, "claim": text,
                    "rule": f"paired difference {_NAMES[a]} - {_NAMES[b]} above 0",
                    "measured": f"{_NAMES[a]} - {_NAMES[b]}, paired: {_listed(parts, 'nc')}",
                    "interval": "per Nc", "seeds": n,
                    "verdict": combine(p["verdict"] for p in parts), "parts": parts})

    parts = []
    for i, nc in enumerate(ncs):
        mean, half = summary["rps"]["mean"][i], summary["rps"]["ci95"][i]
        over = interval_part(mean, half, n, TWO[0])
        under = interval_part(mean, half, n, TWO[1], above=False)
        part = {"label": f"Nc = {nc}", "nc": nc, **over,
                "verdict": combine([over["verdict"], under["verdict"]]),
                "contains_2": over["low"] <= 2 <= over["high"]}
        if "per_seed" in summary["rps"]:
            part["per_seed"] = summary["rps"]["per_seed"][i]
        part["measured"] = f"{mean:.2f} ± {half:.2f}"
        # three decimals: a bound of 1.4987 is not 1.50
        part["interval"] = f"[{part['low']:.3f}, {part['high']:.3f}]"
        parts.append(part)
    means = [p["mean"] for p in parts]
    out.append({"id": "3", "claim": "The RP system builds only two RPs at every Nc",
                "rule": f"mean RPs built inside ({TWO[0]}, {TWO[1]})",
                "measured": f"mean {min(means):.2f} to {max(means):.2f} RPs; "
                            f"{_listed(parts, 'nc')}",
                "interval": "per Nc", "seeds": n,
                "verdict": combine(p["verdict"] for p in parts), "parts": parts})

    names = effective["mazes"]
    claims4 = (("4a", "rp", "Fig. 3: the RP system finds an effective policy for every maze "
                            "but b"),
               ("4b", "q", "Fig. 3: Q-learning finds an effective policy for maze a only"),
               ("4c", "ppc", "Fig. 3: PPC finds an effective policy for maze a only"))
    for cid, learner, text in claims4:
        runs = effective["learners"][learner]
        parts = []
        for name in names:
            met = [r[name] for r in runs if r[name]]
            k = sum(any(periods) for periods in met)
            low, high = wilson(k, len(met))
            claimed = _claimed_effective(learner, name)
            first = runs[0][name] if runs else []
            parts.append({
                "label": f"maze {name}", "maze": name,
                "claimed": "effective" if claimed else "not effective",
                "effective_seeds": k, "n": len(met),
                "fraction": k / len(met) if met else None, "low": low, "high": high,
                "seed0": any(first) if first else None,
                "measured": f"{k}/{len(met)} seeds",
                "interval": f"[{low:.2f}, {high:.2f}]", "seeds": len(met),
                "verdict": verdict(low, high, 0.5, above=claimed)
                if met else NOT_SIGNIFICANT})
        out.append({"id": cid, "claim": text,
                    "rule": "fraction of seeds (those that met the maze) with an effective "
                            "policy above 1/2 where claimed, below 1/2 elsewhere",
                    "measured": f"{_NAMES[learner]} at Nc = {effective['nc']}: "
                                f"{_listed(parts, 'maze', 'for')}",
                    "interval": "per maze (Wilson)", "seeds": effective["seeds"],
                    "verdict": combine(p["verdict"] for p in parts), "parts": parts})

    parts = []
    for row in memory:
        ok = row["ratio"] <= Fraction(1, 100)
        parts.append({"label": row["count"], "rp": row["rp"], "mmrl": row["mmrl"],
                      "ratio": float(row["ratio"]),
                      "measured": f"{row['rp']:,} / {row['mmrl']:,} = "
                                  f"{_ratio_text(row['ratio'])}",
                      "interval": "none (counted)", "seeds": None,
                      "verdict": HOLDS if ok else REFUTED})
    out.append({"id": "5", "claim": "The RP system's data are 1/100 of MMRL's (the paper: "
                                    "150 words against 15,000)",
                "rule": "ratio at most 1/100 (counted from the structures, no seeds)",
                "measured": ", ".join(f"{_ratio_text(r['ratio'])} ({c})" for r, c in zip(
                    memory, ("words, the paper's count", "words with MMRL's Q-tables",
                             "bits"))) + f"; {rps_used} RP{'' if rps_used == 1 else 's'} counted as used",
                "interval": "none (counted)", "seeds": None,
                "verdict": combine(p["verdict"] for p in parts), "parts": parts})
    return out


def check_settings(what, seeds, steps, ncs, fig3_nc):
    """Refuse, naming it, a count that is not a positive integer, fewer than 2 seeds (an
    interval needs two) or an Nc given twice; ``what`` (``"claims"``) names the job."""
    for name, v in (("seeds", seeds), ("steps", steps), ("fig3_nc", fig3_nc),
                    *(("nc", nc) for nc in ncs)):
        if not isinstance(v, int) or isinstance(v, bool) or v < 1:
            raise ParamError(f"{name}={v!r}: must be a positive integer")
    if seeds < 2:
        raise ParamError(f"seeds={seeds}: the {what} need{'s' if what == 'study' else ''} "
                         f"at least 2 seeds (an interval needs two)")
    if not ncs or len(set(ncs)) != len(ncs):
        raise ParamError(f"nc={','.join(map(str, ncs))}: give each Nc once, at least one")


def claims(seeds=FIG4_SEEDS, steps=20000, mode="fixed", params=None, ncs=FIG4_NC,
           fig3_nc=FIG3_NC, workers=None, progress=True, mazes=None, source=None, mazes_file=None):
    """Every claim of the paper, measured (:func:`evaluate`): what ``claims.json`` holds.

    Parameters
    ----------
    seeds, steps, mode, params, ncs, workers, mazes
        As :func:`model.experiments.sweep` takes them; at least 2 seeds (an interval needs
        two).
    fig3_nc : int
        Nc of claim 4's runs (Fig. 3's).
    progress : bool or str
        Progress on standard error; a string is what its lines start with.
    source : str, optional
        A ``fig4.json`` to take claims 1 to 3 from instead of a sweep
        (:func:`fig4_summary`); ``mazes_file`` is the maze file it must have been made
        with (None: the six).
    """
    params = Params() if params is None else params
    if mode == "fixed":
        params.check_fixed()
    check_settings("claims", seeds, steps, ncs, fig3_nc)
    mazes = check_mazes(mazes, params)
    if source is not None:
        summary = fig4_summary(source, list(ncs), seeds, steps, mode, params, mazes_file)
    else:
        res = sweep(LEARNERS, tuple(ncs), seeds, steps, mode, params, workers,
                    progress and (progress if isinstance(progress, str) else "claims"),
                    mazes)
        summary = sweep_summary(res, list(ncs), seeds)
    effective = effective_runs(seeds, fig3_nc, steps, mode, params, mazes, workers,
                               progress)
    # RPs counted as used: the most the RP system built on average at any Nc, rounded up
    # (as python -m model figures counts them for memory.md)
    rps_used = math.ceil(max(summary["rps"]["mean"]))
    memory = memory_claim(params, rps_used)
    return {"seeds": seeds, "steps": steps, "mode": mode, "nc": list(ncs),
            "fig3_nc": fig3_nc, "source": source, "rps_used": rps_used,
            "claims": evaluate(summary, effective, memory, rps_used),
            "effective": effective}


# -- claims.md -------------------------------------------------------------------------------

RULES = f"""\
**Verdicts.** A claim on a difference holds if its 95% interval lies entirely on the
claimed side of 0, is refuted if it lies entirely on the other side, and is not
significant if it contains 0 (an interval that ends on 0 contains it). Claims 3 and 4 use
the same rule with their own boundaries (below). A claim made at every Nc (or for every
maze) is the conjunction of its parts: it holds if every part holds, is refuted if any
part is refuted, and is otherwise not significant. Each part is a 95% interval of its own,
so a conjunction of seven parts that holds has each part at 95%; a refutation by any one
of seven parts is more likely to be a false alarm than one interval alone (up to 7 x 2.5%
if every part were exactly on its boundary).

**Claims 1 and 2** (paired): a seed gives every learner the same maze schedule, so each
seed gives one difference of total reward; the figure is their mean and the interval
Student's t over the seeds.

**Claim 3** ("two RPs"): the mean number of RPs built over the seeds, with Student's t
interval. "Two" is read as two once rounded: the part holds if the interval lies inside
({TWO[0]}, {TWO[1]}), is refuted if it lies entirely below {TWO[0]} or above {TWO[1]}, and
is not significant if it straddles either bound. Whether the interval contains 2 itself is
given too.

**Claim 4** (effective policies, Fig. 3's Nc). A maze period (the steps between two draws
of different mazes) of maze m *ends with an effective policy* if the last
{EFFECTIVE_LAST} trials that began and ended within it all reached the goal and the median
of their lengths is at most {EFFECTIVE_FACTOR} times m's shortest path from its start. A
learner *finds an effective policy for m* in a run if at least one of m's periods ends
with one. The figure is the fraction of seeds, among those whose run met m, in which the
learner finds one, with Wilson's score interval; the boundary is 1/2: where the paper says
the learner finds an effective policy, the part holds if the interval lies above 1/2 (it
finds one in most runs), and where it says it does not, if the interval lies below 1/2.
The paper's figure is one run, seed 0: its outcome is given per maze as well.

**Claim 5** (memory): counted from the learners' structures (`python -m model memory`),
with the RPs counted as used the most the RP system built on average at any Nc, rounded
up; it has no seeds and no interval. It holds if the RP system's share is at most 1/100.
"""


def _cell(text):
    return str(text).replace("|", "\\|")


def markdown(data, manifest=None):
    """``claims.md``: the verdicts, one row per claim followed by its parts, the outcome
    of Fig. 3's own run (seed 0), the definitions and the verdict rule, and what made it."""
    eff = data["effective"]
    lines = ["# The paper's claims, measured", "",
             f"{data['seeds']} seeds, {data['steps']} steps, {data['mode']} point for "
             f"Q-learning, PPC and the RP system; Nc = "
             f"{', '.join(map(str, data['nc']))} for claims 1 to 3"
             + (f" (from {data['source']})" if data.get("source") else "")
             + f", Nc = {eff['nc']} for claim 4.", "",
             "| claim | measured | 95% interval | seeds | verdict |",
             "|---|---|---|---:|---|"]
    for c in data["claims"]:
        seeds = c["seeds"] if c["seeds"] is not None else "none"
        lines.append(f"| **{c['id']}. {_cell(c['claim'])}** | {_cell(c['measured'])} | "
                     f"{c['interval']} | {seeds} | **{c['verdict']}** |")
        for p in c["parts"]:
            label = p["label"]
            if "claimed" in p:
                label += f" ({p['claimed']} claimed)"
            seeds = p["seeds"] if p.get("seeds") is not None else p.get("n", "none")
            if seeds is None:
                seeds = "none"
            lines.append(f"| &nbsp;&nbsp;{_cell(label)} | {_cell(p['measured'])} | "
                         f"{p['interval']} | {seeds} | {p['verdict']} |")
    lines += ["", f"**Fig. 3 itself** (seed 0, Nc = {eff['nc']}): does each learner find "
                  f"an effective policy for each maze?", "",
              "| learner | " + " | ".join(eff["mazes"]) + " |",
              "|---|" + "---|" * len(eff["mazes"])]
    for learner, runs in eff["learners"].items():
        cells = []
        for name in eff["mazes"]:
            periods = runs[0][name]
            got = "not met" if not periods else "yes" if any(periods) else "no"
            want = "yes" if _claimed_effective(learner, name) else "no"
            cells.append(got + ("" if got in (want, "not met") else f" (paper: {want})"))
        lines.append(f"| {_NAMES[learner]} | " + " | ".join(cells) + " |")
    lines += ["", "Shortest paths from the start: " + ", ".join(
        f"{n} {d}" for n, d in zip(eff["mazes"], eff["shortest"])) + ".", "",
        "## Definitions and the verdict rule", "", RULES]
    if manifest:
        lines += ["## Made by", "",
                  f"`{manifest['command']}`, {manifest['project']} {manifest['version']}, "
                  f"commit {manifest['commit'] or 'unknown'}; claims.json holds every "
                  f"figure and the parameters.", ""]
    return "\n".join(lines)
