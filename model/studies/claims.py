"""The paper's claims, each measured with a verdict (``python -m model claims``).

Each claim of the paper (spec section 3) becomes a row: the claim in words, the measured
figure, its 95% interval, the number of seeds behind it and a verdict, ``holds``,
``refuted`` or ``not significant``, by one rule (:func:`model.studies.verdicts.verdict`): the
claim holds if the interval lies entirely on the claimed side of its boundary, is refuted
if it lies entirely on the other side, and is not significant if it contains the boundary.
A claim made "at every Nc" (or "for every maze") is the conjunction of its parts
(:func:`model.studies.verdicts.combine`).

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
   learner finds one (:func:`model.studies.claim_data.effective_periods`), with a Wilson score
   interval; boundary 1/2 (the learner finds one in most runs, or in few).
5. The RP system's data are 1/100 of MMRL's: ratios counted from the structures
   (:func:`model.studies.experiments.memory_table`), no seeds; holds if the ratio is at most
   1/100.

The data come from :func:`model.studies.experiments.sweep` (or an existing ``fig4.json``) and,
for claim 4, from one run per learner and seed at Fig. 3's Nc, whose trials are kept
(:mod:`model.studies.claim_data`); ``claims.md`` is written by
:mod:`model.studies.claims_report`. Their names are importable from here too.
"""

import math
from fractions import Fraction

from model.params import Params, ParamError
from model.world import check_mazes

from .claim_data import (DIFFERENCES, EFFECTIVE_FACTOR, EFFECTIVE_LAST, FIG3_NC, LEARNERS,
                         NAMES, TWO, ClaimsSourceError, claimed_effective, effective_periods,
                         effective_runs, fig4_summary, maze_periods, memory_claim,
                         sweep_summary)
from .claims_report import RULES, markdown
from .experiments import FIG4_NC, FIG4_SEEDS, sweep
from .verdicts import (HOLDS, NOT_SIGNIFICANT, REFUTED, VERDICTS, Z95, combine, interval_part,
                       verdict, wilson)

__all__ = ["HOLDS", "REFUTED", "NOT_SIGNIFICANT", "VERDICTS", "EFFECTIVE_LAST",
           "EFFECTIVE_FACTOR", "ClaimsSourceError", "verdict", "combine", "interval_part",
           "wilson", "maze_periods", "effective_periods", "effective_runs", "sweep_summary",
           "fig4_summary", "memory_claim", "evaluate", "claims", "markdown"]
# Names of the modules split out of this one, still used from here.
__all__ += ["Z95", "RULES"]


# -- the claims ------------------------------------------------------------------------------

def _ratio_text(r):
    return f"1/{float(1 / r):.0f}" if r else "0"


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
    """The claims from their data (:mod:`model.studies.claim_data`): :func:`sweep_summary` (or
    :func:`fig4_summary`), :func:`effective_runs` and :func:`memory_claim`.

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
                    "rule": f"paired difference {NAMES[a]} - {NAMES[b]} above 0",
                    "measured": f"{NAMES[a]} - {NAMES[b]}, paired: {_listed(parts, 'nc')}",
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
            claimed = claimed_effective(learner, name)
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
                    "measured": f"{NAMES[learner]} at Nc = {effective['nc']}: "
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
        As :func:`model.studies.experiments.sweep` takes them; at least 2 seeds (an interval needs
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
