"""Which reading of the paper reproduces it? The open choices (:data:`model.params.READINGS`)
in a full factorial, each combination judged claim by claim (:mod:`model.studies.claims`).

Every combination of the readings runs the RP system over the seeds and Nc of Fig. 4, paired
seed by seed against Q-learning and PPC on the same seeds (a seed gives every learner the
same maze schedule). Q-learning sees none of the readings, so it runs once; PPC sees only
``ppc_trigger`` (it has no RPs), so it runs once per trigger. Claim 4 (Fig. 3's effective
policies) takes one run per learner and seed at Fig. 3's Nc with its trials kept; claim 5
(memory) is counted. The study reports; it does not choose: the defaults stay the
specification's reading.

``python -m model study`` writes ``reconstruction.json``, ``reconstruction.md`` and
``reconstruction.png`` (the main effects).
"""

import itertools
import math
import statistics
import sys
import time

from model.params import READINGS, Params, ParamError
from model.world import check_mazes

from .claims import (DIFFERENCES, HOLDS, check_settings, effective_runs, evaluate,
                     memory_claim, sweep_summary)
from .experiments import FIG4_NC, FIG4_SEEDS, sweep

__all__ = ["combinations", "study", "main_effects", "markdown"]

#: The claims each combination is judged on (claim 5, memory, is counted once: no reading
#: changes the structures).
JUDGED = ("1a", "1b", "2", "3", "4a", "4b", "4c")


def combinations(choices=None):
    """Every combination of the readings, ``[{name: value}, ...]``, the specification's
    (every first value) first. ``choices`` (default :data:`~model.params.READINGS`) maps a
    field to the values to try."""
    choices = READINGS if choices is None else choices
    for name, values in choices.items():
        if name not in READINGS:
            raise ParamError(f"{name}: not one of the open choices "
                             f"({', '.join(READINGS)})")
        bad = [v for v in values if v not in READINGS[name]]
        if bad or not values:
            raise ParamError(f"{name}: values {', '.join(map(repr, bad)) or '(none)'}; "
                             f"give some of {', '.join(READINGS[name])}")
    names = list(choices)
    return [dict(zip(names, vs)) for vs in itertools.product(*choices.values())]


def _strip(claims):
    """The claims table without the per-seed lists (kept small: 100 seeds x 7 Nc x every
    combination)."""
    return [{**c, "parts": [{k: v for k, v in p.items() if k != "per_seed"}
                            for p in c["parts"]]} for c in claims]


def study(seeds=FIG4_SEEDS, steps=20000, mode="fixed", params=None, ncs=FIG4_NC,
          fig3_nc=1000, workers=None, progress=True, mazes=None, choices=None):
    """Run the factorial and judge every combination.

    Parameters
    ----------
    seeds, steps, mode, params, ncs, workers, mazes
        As :func:`model.studies.experiments.sweep` takes them (at least 2 seeds). ``params``'s own
        readings are replaced by each combination's.
    fig3_nc : int
        Nc of claim 4's runs.
    choices : dict, optional
        ``{field: values}`` to cross (default every reading of
        :data:`~model.params.READINGS`).

    Returns
    -------
    dict
        What ``reconstruction.json`` holds: ``combinations`` (per combination its
        ``readings``, ``claims`` (:func:`model.studies.claims.evaluate`'s table), ``paired``
        (mean and interval per Nc of each difference) and ``rps``), ``main_effects``
        (:func:`main_effects`), ``reproduces`` (per claim, the combinations under which it
        holds) and the settings.
    """
    base = Params() if params is None else params
    check_settings("study", seeds, steps, ncs, fig3_nc)
    mazes = check_mazes(mazes, base)
    combos = combinations(choices)
    say = (lambda text: sys.stderr.write(f"study: {text}\n")) if progress \
        else (lambda text: None)
    start = time.monotonic()
    say(f"{len(combos)} combinations of the readings x {seeds} seeds x {len(ncs)} Nc, "
        f"{steps} steps, {mode}: the RP system under each, Q-learning once, PPC once per "
        f"trigger, and claim 4's runs at Nc = {fig3_nc}")

    def with_readings(readings):
        return base.replace(**{**{n: v[0] for n, v in READINGS.items()}, **readings})

    def runs(learner, p):
        res = sweep((learner,), tuple(ncs), seeds, steps, mode, p, workers, False, mazes)
        eff = effective_runs(seeds, fig3_nc, steps, mode, p, mazes, workers, False,
                             learners=(learner,))
        return res, eff

    q = runs("q", with_readings({}))
    ppc = {t: runs("ppc", with_readings({"ppc_trigger": t}))
           for t in {c.get("ppc_trigger", READINGS["ppc_trigger"][0]) for c in combos}}
    say(f"Q-learning and PPC done, {time.monotonic() - start:.1f} s")
    out = []
    for i, readings in enumerate(combos):
        t0 = time.monotonic()
        p = with_readings(readings)
        rp = runs("rp", p)
        trigger = readings.get("ppc_trigger", READINGS["ppc_trigger"][0])
        res = {**q[0], **ppc[trigger][0], **rp[0]}
        summary = sweep_summary(res, list(ncs), seeds)
        effective = {**rp[1], "learners": {**q[1]["learners"], **ppc[trigger][1]["learners"],
                                           **rp[1]["learners"]}}
        rps_used = math.ceil(max(summary["rps"]["mean"]))
        table = evaluate(summary, effective, memory_claim(p, rps_used), rps_used)
        out.append({"readings": readings, "claims": _strip(table),
                    "paired": {k: {"mean": v["mean"], "ci95": v["ci95"]}
                               for k, v in summary["paired"].items()},
                    "rps": {"mean": summary["rps"]["mean"], "ci95": summary["rps"]["ci95"]}})
        verdicts = " ".join(f"{c['id']} {_SHORT[c['verdict']]}" for c in table
                            if c["id"] in JUDGED)
        say(f"{i + 1}/{len(combos)} {_name(readings)}: {verdicts} "
            f"({time.monotonic() - t0:.1f} s, {time.monotonic() - start:.1f} s in all)")
    reproduces = {cid: [i for i, c in enumerate(out)
                        if next(x for x in c["claims"] if x["id"] == cid)["verdict"] == HOLDS]
                  for cid in JUDGED}
    return {"seeds": seeds, "steps": steps, "mode": mode, "nc": list(ncs),
            "fig3_nc": fig3_nc, "choices": {n: list(v) for n, v in
                                            (choices or READINGS).items()},
            "combinations": out, "main_effects": main_effects(out, choices),
            "reproduces": reproduces}


_SHORT = {"holds": "holds", "refuted": "refuted", "not significant": "n.s."}


def _name(readings):
    return ", ".join(f"{n}={v}" for n, v in readings.items()) or "the specification's"


def main_effects(combos, choices=None):
    """Per choice and value, the mean over the combinations with that value of each paired
    difference and of the RPs built, per Nc: ``{choice: {value: {"rp-q": [...], "rp-ppc":
    [...], "rps": [...]}}}``; and ``"spread"``: per choice, the largest difference between
    two of its values of the RP - Q difference averaged over the Nc (how much the choice
    moves the result)."""
    choices = READINGS if choices is None else choices
    out, spread = {}, {}
    for name, values in choices.items():
        out[name] = {}
        for v in values:
            rows = [c for c in combos if c["readings"][name] == v]
            eff = {key: [statistics.mean(r["paired"][key]["mean"][i] for r in rows)
                         for i in range(len(rows[0]["paired"][key]["mean"]))]
                   for _, key, _ in DIFFERENCES}
            eff["rps"] = [statistics.mean(r["rps"]["mean"][i] for r in rows)
                          for i in range(len(rows[0]["rps"]["mean"]))]
            out[name][v] = eff
        overall = [statistics.mean(out[name][v]["rp-q"]) for v in values]
        spread[name] = max(overall) - min(overall)
    return {"by_choice": out, "spread": spread}


def markdown(data, manifest=None):
    """``reconstruction.md``: the verdicts per combination, which combinations reproduce
    each claim, and the main effects."""
    ncs = data["nc"]
    lines = ["# Which reading of the paper reproduces it?", "",
             f"{data['seeds']} seeds, {data['steps']} steps, {data['mode']} point; the RP "
             f"system under every combination of the open choices, paired seed by seed "
             f"against Q-learning and PPC; claim 4 at Nc = {data['fig3_nc']}. Verdicts as "
             f"in `claims.md`: holds or refuted only when the 95% interval is wholly on "
             f"one side. The defaults (first row) are the specification's reading.", "",
             "| readings | " + " | ".join(JUDGED) + " | RP − Q at Nc "
             + ", ".join(map(str, ncs)) + " | RPs built |",
             "|---|" + "---|" * len(JUDGED) + "---|---:|"]
    short = {**_SHORT, "holds": "**holds**"}
    for c in data["combinations"]:
        verdicts = {x["id"]: x["verdict"] for x in c["claims"]}
        diff = c["paired"]["rp-q"]
        rps = c["rps"]["mean"]
        lines.append(f"| {_name(c['readings'])} | "
                     + " | ".join(short[verdicts[cid]] for cid in JUDGED) + " | "
                     + ", ".join(f"{m:+.0f}" for m in diff["mean"]) + " | "
                     + f"{min(rps):.2f} to {max(rps):.2f} |")
    claims = {x["id"]: x["claim"] for x in data["combinations"][0]["claims"]}
    lines += ["", "## Which combinations reproduce each claim", ""]
    for cid in JUDGED:
        hits = data["reproduces"][cid]
        who = "; ".join(_name(data["combinations"][i]["readings"]) for i in hits)
        lines.append(f"- **{cid}. {claims[cid]}**: "
                     + (f"holds under {len(hits)} of {len(data['combinations'])}: {who}"
                        if hits else "holds under none"))
    effects = data["main_effects"]
    lines += ["", "## Main effects", "",
              "The mean, over the combinations with each value, of the paired RP − Q and "
              "RP − PPC differences (averaged over the Nc) and of the RPs built; the spread "
              "is the largest gap in RP − Q between two values of the choice.", "",
              "| choice | value | RP − Q | RP − PPC | RPs built |", "|---|---|---:|---:|---:|"]
    for name, by in effects["by_choice"].items():
        for v, e in by.items():
            lines.append(f"| {name} | {v} | {statistics.mean(e['rp-q']):+.0f} | "
                         f"{statistics.mean(e['rp-ppc']):+.0f} | "
                         f"{statistics.mean(e['rps']):.2f} |")
    most = max(effects["spread"], key=effects["spread"].get)
    lines += ["", "Spread of RP − Q by choice: " + ", ".join(
        f"{n} {s:.0f}" for n, s in sorted(effects["spread"].items(), key=lambda x: -x[1]))
        + f". The choice that moves the result most: **{most}**.", ""]
    if manifest:
        lines += ["## Made by", "", f"`{manifest.get('command', '')}`, version "
                  f"{manifest.get('version', '')}, commit {manifest.get('commit', '')}; "
                  f"`reconstruction.json` holds every figure and the parameters.", ""]
    return "\n".join(lines)
