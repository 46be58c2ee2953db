"""``mazes_study.md``: what :func:`model.studies.mazes_study.mazes_study` found, as tables."""

import statistics

from model.mazeset import FEATURES

__all__ = ["markdown"]

_CLAIMS = {"1a": "RP > PPC at every Nc", "1b": "RP > Q at every Nc",
           "2": "PPC > Q at every Nc", "3": "two RPs at every Nc",
           "4a": "Fig. 3: RP effective for all but b", "4b": "Fig. 3: Q for a only",
           "4c": "Fig. 3: PPC for a only", "5": "RP data 1/100 of MMRL's"}


def _interval(t, digits):
    if t["low"] is None:
        return f"{t['effect']:+.{digits}f} (no interval)"
    bold = "**" if t["low"] > 0 or t["high"] < 0 else ""
    return (f"{bold}{t['effect']:+.{digits}f}{bold} [{t['low']:+.{digits}f}, "
            f"{t['high']:+.{digits}f}]")


def _quantiles(values):
    values = sorted(values)
    q = statistics.quantiles(values, n=4) if len(values) > 1 else values * 3
    return f"{values[0]:+.0f} / {q[0]:+.0f} / {q[1]:+.0f} / {q[2]:+.0f} / {values[-1]:+.0f}"


def _verdict_lines(data):
    ref = data["reference"]["claims"]
    lines = ["## The verdicts across the sets", "",
             "Each claim judged per set as `python -m model claims` judges it; the last "
             "column is the project's own mazes (`model/mazes.txt`) under the same runs.", "",
             "| claim | holds | refuted | not significant | `model/mazes.txt` |",
             "|---|---:|---:|---:|---|"]
    for cid, counts in data["verdicts"].items():
        lines.append(f"| {cid}. {_CLAIMS.get(cid, cid)} | {counts['holds']} | "
                     f"{counts['refuted']} | {counts['not significant']} | {ref[cid]} |")
    held = data["holding"]
    counts = data["claims_held"]
    most = max((int(k) for k, n in counts.items() if n), default=0)
    best = data["most_held"]
    lines += ["", f"Sets under which every claim holds: **{len(held)} of {data['n_sets']}**"
              + (f" (seeds {', '.join(map(str, held[:20]))}"
                 f"{', ...' if len(held) > 20 else ''}; written to `holding/`)." if held
                 else "."),
              "", "Claims 1a to 4c (seven) holding per set: "
              + ", ".join(f"{k} in {n} sets" for k, n in counts.items() if n)
              + f"; the most, {most}, under set{'s' if len(best) != 1 else ''} "
              + ", ".join(map(str, best[:10])) + (", ..." if len(best) > 10 else "") + ".",
              ""]
    return lines


def _spread_lines(data):
    rows = data["sets"]
    lines = ["## The paired differences across the sets", "",
             "Per Nc, the mean paired difference of each set (min / lower quartile / median "
             "/ upper quartile / max over the sets), and the project's mazes.", "",
             "| Nc | " + " | ".join(f"{k} over the sets | {k}, mazes.txt"
                                     for k in ("rp-q", "rp-ppc", "ppc-q")) + " |",
             "|---:|" + "---|---:|" * 3]
    for i, nc in enumerate(data["nc"]):
        cells = []
        for key in ("rp-q", "rp-ppc", "ppc-q"):
            cells += [_quantiles([r["paired"][key]["mean"][i] for r in rows]),
                      f"{data['reference']['paired'][key]['mean'][i]:+.0f}"]
        lines.append(f"| {nc} | " + " | ".join(cells) + " |")
    built = [statistics.mean(r["rps"]["mean"]) for r in rows]
    lines += ["", f"RPs built (mean over the Nc): median {statistics.median(built):.2f} over "
                  f"the sets, {min(built):.2f} to {max(built):.2f}; the project's mazes "
                  f"{statistics.mean(data['reference']['rps']['mean']):.2f}.", ""]
    return lines


def _effect_lines(data):
    effects = data["effects"]
    keys = [k for k in data["outcomes"]]
    lines = ["## What moves each claim: the factors' effects", "",
             "Least squares of each outcome on every factor (each level against the "
             "factor's first), 95% intervals from robust (HC1) errors; **bold** where the "
             "interval excludes 0. The factors are drawn independently, so each effect is "
             "that factor's alone. For a 0/1 outcome (a claim holds) an effect is a change "
             "in the chance that it holds.", ""]
    terms = effects[keys[0]]["terms"]
    lines += ["| outcome | intercept | " + " | ".join(f"{t['factor']}={t['level']}"
                                                    for t in terms) + " |",
              "|---|---:|" + "---|" * len(terms)]
    for k in keys:
        digits = 0 if k.startswith(("rp-", "ppc-")) else 2
        e = effects[k]
        if e["constant"]:
            lines.append(f"| {data['outcomes'][k]} | {e['intercept']:+.{digits}f} | "
                         f"the same in every set: no factor moves it here |"
                         + " |" * (len(terms) - 1))
            continue
        lines.append(f"| {data['outcomes'][k]} | {e['intercept']:+.{digits}f} | "
                     + " | ".join(_interval(t, digits) for t in e["terms"]) + " |")
    lines += ["", "## The measured features", "",
              "Pearson's r of each measured feature with the paired differences over the "
              "sets, 95% interval (Fisher); the features move together, so these are "
              "associations, not effects.", "",
              "| feature | " + " | ".join(("rp-q", "rp-ppc", "ppc-q", "rps")) + " |",
              "|---|---|---|---|---|"]
    for f, what in FEATURES.items():
        cells = []
        for k in ("rp-q", "rp-ppc", "ppc-q", "rps"):
            c = data["correlations"][k].get(f)
            cells.append("constant" if c is None else
                         f"{c['r']:+.2f} [{c['low']:+.2f}, {c['high']:+.2f}]")
        lines.append(f"| {f} ({what}) | " + " | ".join(cells) + " |")
    return lines + [""]


def markdown(data, manifest=None):
    """The study as Markdown: the settings, the verdicts across the sets, the paired
    differences, the factors' effects and the features' correlations."""
    lines = ["# Is the paper's result a property of its mazes?", "",
             f"{data['n_sets']} generated maze sets (seeds {data['first_set']} to "
             f"{data['first_set'] + data['n_sets'] - 1}) and the project's own, each with "
             f"{data['seeds']} seeds x Nc = {', '.join(map(str, data['nc']))} x Q-learning, "
             f"PPC and the RP system ({data['steps']} steps, {data['mode']} point) and claim "
             f"4's runs at Nc = {data['fig3_nc']}. The factors of a set: "
             + "; ".join(f"{k} ({', '.join(v)})" for k, v in data["factors"].items())
             + ".", ""]
    lines += _verdict_lines(data) + _spread_lines(data) + _effect_lines(data)
    if manifest:
        lines += ["## Made by", "", f"`{manifest.get('command', '')}`, version "
                  f"{manifest.get('version', '')}, commit {manifest.get('commit', '')}; "
                  f"`mazes_study.json` holds every set's figures.", ""]
    return "\n".join(lines)
