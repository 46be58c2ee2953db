"""The random source's outputs: ``random_source.md`` (:func:`markdown`) and the summary
printed by ``python -m model.studies.random_source`` (:func:`print_summary`)."""

import math
import sys

from .lfsr_draws import SHOWN_LAGS
from .source_study import TRAPPED
from .sources import SOURCES

__all__ = ["SHORT", "paired_rows", "markdown", "print_summary"]

#: Short names of the learners in the tables.
SHORT = {"q": "Q-learning", "ppc": "PPC", "rp": "RP system", "mmrl": "MMRL"}


def _cell(mean, half, sig, digits=0):
    mean = mean if round(mean, digits) else 0.0         # no "-0"
    text = f"{mean:+.{digits}f} ± {half:.{digits}f}"
    return f"**{text}**" if sig else text


def paired_rows(res, bold=True):
    """The paired table: a header and one row per learner (reward) and per learner with RPs
    (RPs built), each cell ``mean ± interval`` (bold where significant if ``bold``)."""
    header = ["strong − LFSR"] + [str(nc) for nc in res["nc"]]
    rows = []
    for l, v in res["learners"].items():
        d = v["diff"]
        rows.append([f"{SHORT.get(l, l)} ({v['mode']}), reward"] +
                    [_cell(m, h, s and bold) for m, h, s in
                     zip(d["mean"], d["ci95"], d["significant"])])
    for l, v in res["learners"].items():
        if any(any(x) for n in res["sources"] for x in v["rps"][n]):
            d = v["rps_diff"]
            rows.append([f"{SHORT.get(l, l)}, RPs built"] +
                        [_cell(m, h, s and bold, 2) for m, h, s in
                         zip(d["mean"], d["ci95"], d["significant"])])
    return header, rows


def _verdict(res):
    """A sentence: how many of the paired intervals exclude 0, and which."""
    cells = [(l, nc, what) for l, v in res["learners"].items()
             for what in ("diff", "rps_diff") for i, nc in enumerate(res["nc"])
             if v[what]["significant"][i]]
    n = sum(len(res["nc"]) for _ in res["learners"]) * 2
    if not cells:
        return (f"None of the {n} paired intervals (reward and RPs built, every learner "
                f"and Nc) excludes 0.")
    which = ", ".join(f"{SHORT.get(l, l)} {'RPs' if w == 'rps_diff' else 'reward'} at "
                      f"Nc = {nc}" for l, nc, w in cells)
    return (f"{len(cells)} of the {n} paired intervals exclude 0 ({which}); at 95% about "
            f"{n * 0.05:.1f} would by chance.")


def _fmt(x, digits=4):
    return "—" if x is None else (f"{x}" if isinstance(x, int) else f"{x:.{digits}f}")


def markdown(data):
    """``random_source.md``: the characterisation and the paired table, short."""
    c, res, run_ = data["characterisation"], data["study"], data["run"]
    ind = c["independent"]
    n, eps = c["measured"]["lfsr"]["draws"], c["epsilon"]
    lines = [
        "# The random source: the LFSR's 8-bit draw against PCG64", "",
        f"{run_['date']}; `{data['manifest']['command']}`; {run_['workers']} "
        f"worker{'s' if run_['workers'] > 1 else ''}, "
        f"{run_['elapsed_s']:.0f} s; load average (1 min) {run_['load_before'][0]:.2f} "
        f"before, {run_['load_after'][0]:.2f} after, {run_['cpus']} CPUs.", "",
        f"## The draws ({c['random_bits']} bits, epsilon = {c['epsilon']:g})", "",
        f"Every draw is the XOR of the draws 28 and 31 before it: "
        f"{'yes' if c['xor_28_31'] else 'no'}.", "",
        "Draws t − lag and t: exact over the LFSR's period; measured over "
        f"{n:,} draws of each source (the measured frequencies' standard errors, for "
        f"independent draws: {math.sqrt((1 - eps) / n):.4f} for the explore frequency, "
        f"{math.sqrt(0.1875 / n) / eps:.4f} for the action frequencies given both "
        "explore).", "",
    ]
    # no "|" in the labels: it would split a Markdown table's cell
    stats = [("explore_given_explore", "P(explore at t, given explore at t − lag)"),
             ("same_action_given_both", "P(same random action, given both explore)"),
             ("earlier_up_given_both", "P(the earlier's random action is up, given both "
              "explore)"),
             ("action_pairs_given_both", "random-action pairs possible when both explore"),
             ("tv_decision", "the two decisions' distance from independence (total "
              "variation)")]
    shown = [str(lag) for lag in SHOWN_LAGS if str(lag) in c["exact"]]
    header = ["statistic", "independent"] + [f"lag {lag}: exact / LFSR / PCG64"
                                            for lag in shown]
    lines += ["| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    for key, label in stats:
        cells = [label, _fmt(ind[key])]
        for lag in shown:
            ex = c["exact"][lag][key]
            ms = [c["measured"][n]["pairs"].get(lag, {}).get(key) for n in SOURCES]
            cells.append(" / ".join([_fmt(ex)] + [_fmt(m) for m in ms]) if key in (
                "explore_given_explore", "same_action_given_both", "earlier_up_given_both")
                else _fmt(ex))
        lines.append("| " + " | ".join(cells) + " |")
    dep = [lag for lag, v in c["exact"].items() if v["rank"] < 2 * c["random_bits"]]
    lines += ["", f"Lags (1 to {max(int(x) for x in c['exact'])}) whose two draws carry a "
              f"linear relation: {', '.join(dep) or 'none'}."]
    if c["triples"]:
        lines += ["", f"Triples of draws t − b, t − a, t whose explore decisions are not "
                  f"independent (b < {max(t['b'] for t in c['triples']) + 1}): "
                  "P(explore at t | explore at both others), exact / LFSR / PCG64 "
                  f"(independent: {ind['explore_given_explore']:.4f}):", ""]
        for t in c["triples"]:
            key = f"{t['a']},{t['b']}"
            ms = [c["measured"][n]["triples"].get(key) for n in SOURCES]
            lines.append(f"- a = {t['a']}, b = {t['b']}: {_fmt(t['explore_given_both'])} / "
                         + " / ".join(_fmt(m) for m in ms))
    header, rows = paired_rows(res)
    last = res["first_seed"] + res["seeds"] - 1
    lines += ["", f"## Paired runs ({res['seeds']} seeds, {res['first_seed']} to {last}, "
              f"{res['steps']:,} steps)", "",
              "Per learner and Nc, mean ± 95% interval (Student's t) of the seed-by-seed "
              "difference, PCG64 minus LFSR, of total reward (and of RPs built); bold where "
              "the interval excludes 0. A seed gives both runs the same maze schedule.", "",
              "| " + " | ".join(header) + " |", "|---" + "|---:" * (len(header) - 1) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    lines += ["", _verdict(res), "",
              f"Runs under {TRAPPED} reward (caught in a trap), LFSR / PCG64, and in "
              "brackets the seeds trapped with one source only (LFSR only / PCG64 only):", "",
              "| trapped runs | " + " | ".join(str(nc) for nc in res["nc"]) + " |",
              "|---" + "|---:" * len(res["nc"]) + "|"]
    for l, v in res["learners"].items():
        t = v["trapped"]
        lines.append(f"| {SHORT.get(l, l)} | " + " | ".join(
            f"{a} / {b} ({x} / {y})" for a, b, (x, y) in
            zip(t["lfsr"], t[res["sources"][1]], v["trapped_alone"])) + " |")
    lines.append("")
    return "\n".join(lines)


def print_summary(data, out=None):
    """The characterisation's main figures and the paired table, on ``out`` (standard
    output)."""
    out = sys.stdout if out is None else out
    c = data["characterisation"]
    print(f"draws of {c['random_bits']} bits: w[t] = w[t-28] ^ w[t-31] for every draw: "
          f"{'yes' if c['xor_28_31'] else 'no'}", file=out)
    for lag in SHOWN_LAGS:
        v = c["exact"].get(str(lag))
        if v:
            print(f"lag {lag}: P(explore | explore) {v['explore_given_explore']:.4f}, "
                  f"P(same action | both explore) {v['same_action_given_both']:.4f}, "
                  f"P(earlier up | both explore) {v['earlier_up_given_both']:.4f}", file=out)
    header, rows = paired_rows(data["study"], bold=False)
    widths = [max(len(r[i]) for r in [header] + rows) for i in range(len(header))]
    for r in [header] + rows:
        print("  ".join(f"{x:<{w}}" if i == 0 else f"{x:>{w}}"
                        for i, (x, w) in enumerate(zip(r, widths))).rstrip(), file=out)
    print(_verdict(data["study"]), file=out)
