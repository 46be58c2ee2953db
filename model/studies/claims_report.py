"""``claims.md``: the paper's claims as measured (:func:`model.studies.claims.claims`), with the
definitions and the verdict rule."""

from .claim_data import EFFECTIVE_FACTOR, EFFECTIVE_LAST, NAMES, TWO, claimed_effective

__all__ = ["RULES", "markdown"]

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
            want = "yes" if claimed_effective(learner, name) else "no"
            cells.append(got + ("" if got in (want, "not met") else f" (paper: {want})"))
        lines.append(f"| {NAMES[learner]} | " + " | ".join(cells) + " |")
    lines += ["", "Shortest paths from the start: " + ", ".join(
        f"{n} {d}" for n, d in zip(eff["mazes"], eff["shortest"])) + ".", "",
        "## Definitions and the verdict rule", "", RULES]
    if manifest:
        lines += ["## Made by", "",
                  f"`{manifest['command']}`, {manifest['project']} {manifest['version']}, "
                  f"commit {manifest['commit'] or 'unknown'}; claims.json holds every "
                  f"figure and the parameters.", ""]
    return "\n".join(lines)
