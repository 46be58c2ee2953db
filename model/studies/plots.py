"""PNG plots of the experiments (matplotlib's object interface: no display, no pyplot state).

Each plot has a function that builds its :class:`~matplotlib.figure.Figure` from the data
an experiment returns (:func:`fig3_figure`, :func:`fig4_figure`,
:func:`sensitivity_figure`), which the tests inspect, and one that writes it as a PNG,
replacing the file at once (:func:`plot_fig3`, :func:`plot_fig4`, :func:`plot_sensitivity`).
"""

import math

from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from model.output import atomic_file

__all__ = ["LABELS", "COLORS", "EVENT_STYLE", "fig3_figure", "fig4_figure",
           "sensitivity_figure", "plot_fig3", "plot_fig4", "plot_sensitivity", "study_figure",
           "plot_study", "save"]

LABELS = {"q": "Q-learning", "ppc": "partial policy correction", "rp": "RP system (proposed)",
          "mmrl": "MMRL (Doya)", "oracle": "oracle (shortest path)"}
SHORT = {"q": "Q", "ppc": "PPC", "rp": "RP", "mmrl": "MMRL"}
#: Fig. 4's paired differences: the line of a - b in a's colour, its markers in b's, and
#: a style of its own where a is the same.
PAIR_STYLE = {"rp-q": "-", "rp-ppc": "--", "rp-mmrl": ":", "ppc-q": "-"}
COLORS = {"q": "tab:blue", "ppc": "tab:orange", "rp": "tab:green", "mmrl": "tab:purple",
          "oracle": "black"}

#: How Fig. 3 marks each learner event (:data:`model.trace.Event.NAMES`): marker, colour,
#: and what the event is, for the legend.
EVENT_STYLE = {
    "detect": ("v", "black", "detect: R fell below Rg"),
    "load": ("|", "tab:blue", "load an RP"),
    "accept": ("^", "tab:green", "accept the loaded RP"),
    "reject": ("x", "tab:brown", "reject the loaded RP"),
    "add": ("P", "darkgreen", "add the learned policy"),
    "eliminate": ("X", "tab:gray", "eliminate it (too close)"),
    "ppc": ("s", "tab:orange", "partial policy correction"),
}

#: Horizontal offset between the learners' points in Fig. 4, in decades of Nc.
FIG4_OFFSET = 0.03


def _label(learner, info, data):
    """The learner's label, with its arithmetic when it is not the figure's (MMRL)."""
    mode = info.get("mode", data["mode"])
    return LABELS.get(learner, learner) + (f", {mode}" if mode != data["mode"] else "")


def save(fig, path, dpi=110):
    """Write ``fig`` as a PNG to ``path`` at once (:func:`model.output.atomic_file`)."""
    with atomic_file(path) as tmp:
        fig.savefig(tmp, dpi=dpi)


# -- Fig. 3 --------------------------------------------------------------------------------

def _maze_line(switches, steps):
    """The active maze as a step line: x and y of its corners. Switches at or after the
    last step are left out: the world draws a maze on its last step for a step the run
    never takes, which drawn would be a jump at the end."""
    sw = [(start, maze) for start, maze in switches if start < steps]
    xs, ys = [], []
    for i, (start, maze) in enumerate(sw):
        end = sw[i + 1][0] if i + 1 < len(sw) else steps
        xs += [start, end]
        ys += [maze, maze]
    return xs, ys


def fig3_figure(data, maze_names=None):
    """Fig. 3: the active maze, then steps per trial over time for each learner, with the
    events of the learners that detect changes (detection, RP load, accept, reject, add,
    eliminate, PPC) in a band above their trials, one row per event that happened.

    ``maze_names`` defaults to the data's ``maze_names``, else ``"abcdef"``.
    """
    learners = list(data["learners"])
    names = maze_names or data.get("maze_names") or "abcdef"
    steps = data["steps"]
    events = {l: {k: v for k, v in data["learners"][l].get("event_steps", {}).items() if v}
              for l in learners}
    heights = [1.0] + [1.0 + 0.09 * len(events[l]) for l in learners]
    fig = Figure(figsize=(10, 1.2 + 2.0 * sum(heights)))
    axes = fig.subplots(len(learners) + 1, 1, sharex=True,
                        gridspec_kw={"height_ratios": heights})
    xs, ys = _maze_line(data["switches"], steps)
    ax = axes[0]
    ax.plot(xs, ys, color="black", lw=1.2)
    ax.set_yticks(range(len(names)), list(names))
    ax.set_ylim(-0.5, len(names) - 0.5)
    ax.set_ylabel("maze")
    ax.set_title(f"Fig. 3: Nc = {data['nc']}, seed {data['seed']}, {data['mode']} mode "
                 f"({steps} steps)")
    # the steps at which the maze changes (a draw of the same maze changes nothing)
    changes = [x for x, y, y0 in zip(xs[2::2], ys[2::2], ys[::2]) if y != y0]
    used = {}
    for ax, l in zip(axes[1:], learners):
        info = data["learners"][l]
        trials = info["trials"]
        for x in changes:       # to read the trials against
            ax.axvline(x, color="0.8", lw=0.6, zorder=0)
        ax.plot([t[0] for t in trials], [t[1] for t in trials], color=COLORS.get(l), lw=0.6)
        bad = [(t[0], t[1]) for t in trials if not t[2]]
        ok = [(t[0], t[1]) for t in trials if t[2]]
        if bad:
            used["failed"] = ax.plot(*zip(*bad), "x", color="red", ms=3)[0]
        if ok:
            ax.plot(*zip(*ok), ".", color=COLORS.get(l), ms=2)
        title = f"{_label(l, info, data)}: total reward {info['total_reward']}"
        if l == "rp":
            title += f", RPs built {info['rps_built']}"
        ax.set_title(title, fontsize=9)
        ax.set_ylabel("steps / trial")
        rows = list(events[l])
        top = 100 if not rows else 104 + 9 * len(rows)
        ax.set_ylim(0, top + 4)
        ax.set_yticks([0, 25, 50, 75, 100])
        if rows:
            ax.axhline(103, color="0.6", lw=0.5)
            for j, name in enumerate(rows):
                marker, color, text = EVENT_STYLE.get(name, ("o", "black", name))
                y = 108 + 9 * j
                ax.plot(events[l][name], [y] * len(events[l][name]), marker, color=color,
                        ms=5 if marker != "|" else 7, ls="none", label=f"event: {name}")
                used[name] = Line2D([], [], marker=marker, color=color, ls="none",
                                    label=text)
            right = ax.twinx()
            right.set_ylim(ax.get_ylim())
            right.set_yticks([108 + 9 * j for j in range(len(rows))], rows, fontsize=7)
            right.tick_params(length=0)
    axes[-1].set_xlabel("step")
    axes[-1].set_xlim(0, steps)
    handles = []
    if "failed" in used:
        handles.append(Line2D([], [], marker="x", color="red", ls="none",
                              label="failed trial (the step limit reached)"))
    handles.append(Line2D([], [], marker=".", color="0.3", ls="none", label="reached the goal"))
    handles.append(Line2D([], [], color="0.8", lw=0.6, label="maze change"))
    handles += [used[n] for n in EVENT_STYLE if n in used]
    fig.legend(handles=handles, loc="lower center", ncol=min(4, len(handles)), fontsize=8,
               frameon=False, bbox_to_anchor=(0.5, 0.0))
    legend_rows = math.ceil(len(handles) / 4)
    fig.tight_layout(rect=(0, (0.1 + 0.22 * legend_rows) / fig.get_figheight(), 1, 1))
    return fig


def plot_fig3(data, path, maze_names=None):
    """Write Fig. 3 (:func:`fig3_figure`) to ``path``."""
    save(fig3_figure(data, maze_names), path)


# -- Fig. 4 --------------------------------------------------------------------------------

def _offsets(n):
    """Factors that spread ``n`` series around each Nc on a log axis, by
    :data:`FIG4_OFFSET` decades apart, centred."""
    return [10 ** ((i - (n - 1) / 2) * FIG4_OFFSET) for i in range(n)]


def fig4_figure(data):
    """Fig. 4: total reward against Nc (mean and 95% interval; each learner's points moved
    a little sideways so that the intervals do not hide each other), the oracle, and the
    RPs built (mean and 95% interval) and, where the data has them, the paired differences
    (seed by seed, with their 95% intervals and the zero line)."""
    nc = data["nc"]
    learners = list(data["learners"])
    paired = data.get("paired") or {}
    if paired:
        fig = Figure(figsize=(10, 9.5))
        ax, axp, ax2 = fig.subplots(3, 1, sharex=True,
                                    gridspec_kw={"height_ratios": [3, 1.6, 1]})
        axp.axhline(0, color="black", lw=0.8)
        for (name, d), k in zip(paired.items(), _offsets(len(paired))):
            a, b = name.split("-")
            axp.errorbar([n * k for n in nc], d["mean"], yerr=d["ci95"], marker="o", ms=4,
                         capsize=3, color=COLORS.get(a), mfc=COLORS.get(b), mec=COLORS.get(a),
                         ls=PAIR_STYLE.get(name, "-"),
                         label=f"{SHORT.get(a, a)} - {SHORT.get(b, b)}")
        axp.set_ylabel("paired difference\n(same seeds)")
        axp.grid(alpha=0.3)
        axp.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    else:
        fig = Figure(figsize=(10, 7))
        ax, ax2 = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    ax.plot(nc, data["oracle"], "--", color="black", label=LABELS["oracle"])
    for l, k in zip(learners, _offsets(len(learners))):
        v = data["learners"][l]
        x = [n * k for n in nc]
        ax.errorbar(x, v["mean"], yerr=v["ci95"], marker="o", ms=5, capsize=3,
                    color=COLORS.get(l), label=_label(l, v, data))
        if any(v["rps"]):
            ax2.errorbar(x, v["rps"], yerr=v.get("rps_ci95"), marker="o", ms=5, capsize=3,
                         color=COLORS.get(l), label=LABELS.get(l, l))
    ax.set_xscale("log")
    ax.set_ylabel(f"total reward in {data['steps']} steps")
    ax.set_title(f"Fig. 4: mean and 95% interval over {data['seeds']} seeds "
                 f"({data['mode']} mode)")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    ax.grid(alpha=0.3)
    ax2.set_ylabel("RPs built")
    ax2.set_xlabel("Nc (steps between maze changes)")
    ax2.grid(alpha=0.3)
    ax2.set_ylim(bottom=0)
    if ax2.get_legend_handles_labels()[0]:
        ax2.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    ax2.set_xticks(nc, [str(n) for n in nc])
    ax2.minorticks_off()
    fig.tight_layout()
    return fig


def plot_fig4(data, path):
    """Write Fig. 4 (:func:`fig4_figure`) to ``path``."""
    save(fig4_figure(data), path)


# -- sensitivity ---------------------------------------------------------------------------

def sensitivity_figure(data):
    """The sensitivity sweep (:func:`model.studies.experiments.sensitivity`): one row of panels
    per Nc, one column per constant; in each, PPC's and the RP system's mean total reward
    with its 95% interval at each value, Q-learning's (which none of these constants
    moves) as a reference line with its interval as a band, and the default value shaded.
    """
    sweeps = data["sweeps"]
    ncs = data["nc"]
    q = data.get("q")
    defaults = data.get("defaults", {})
    symbols = data.get("symbols", {})
    fig = Figure(figsize=(2.9 * len(sweeps) + 0.6, 2.3 * len(ncs) + 1.1))
    axes = fig.subplots(len(ncs), len(sweeps), sharey="row", squeeze=False)
    learners = ("ppc", "rp")
    for col, (name, by_value) in enumerate(sweeps.items()):
        values = list(by_value)
        pos = range(len(values))
        default = defaults.get(name)
        for row, nc in enumerate(ncs):
            ax = axes[row][col]
            for i, v in enumerate(values):
                if default is not None and str(v) == str(default):
                    ax.axvspan(i - 0.4, i + 0.4, color="gold", alpha=0.18, lw=0, zorder=0)
            if q:
                m, c = q["mean"][row], q["ci95"][row]
                ax.axhspan(m - c, m + c, color=COLORS["q"], alpha=0.1, lw=0, zorder=0)
                ax.axhline(m, color=COLORS["q"], ls="--", lw=1)
            for k, l in enumerate(learners):
                dx = (k - (len(learners) - 1) / 2) * 0.14
                ci = [by_value[v].get("ci95", {}).get(l, [0] * len(ncs))[row] for v in values]
                ax.errorbar([p + dx for p in pos], [by_value[v][l][row] for v in values],
                            yerr=ci, marker="o", ms=4, capsize=2.5, lw=1.2,
                            color=COLORS[l])
            ax.set_xticks(list(pos), [str(v) for v in values])
            ax.set_xlim(-0.5, len(values) - 0.5)
            ax.grid(alpha=0.3, axis="y")
            if row == 0:
                symbol = symbols.get(name)
                ax.set_title(f"{symbol} ({name})" if symbol else name, fontsize=9)
            if col == 0:
                ax.set_ylabel(f"Nc = {nc}\nmean total reward", fontsize=9)
    for row in axes:        # all drawn: an interval may reach below 0, no reward does
        row[0].set_ylim(bottom=0)
    handles = [Line2D([], [], color=COLORS[l], marker="o", label=f"{LABELS[l]}, 95% interval")
               for l in learners]
    if q:
        handles.append(Line2D([], [], color=COLORS["q"], ls="--",
                              label=f"{LABELS['q']} (reference; band: 95% interval)"))
    if defaults:
        handles.append(Patch(color="gold", alpha=0.3, label="default value"))
    fig.suptitle(f"Sensitivity: one constant moved at a time, {data['seeds']} seeds"
                 + (f", {data['steps']} steps" if "steps" in data else ""), fontsize=10)
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8,
               frameon=False)
    fig.tight_layout(rect=(0, 0.5 / fig.get_figheight(), 1, 1))
    return fig


def plot_sensitivity(data, path):
    """Write the sensitivity plot (:func:`sensitivity_figure`) to ``path``."""
    save(sensitivity_figure(data), path)


# -- the study of the readings ---------------------------------------------------------------

def study_figure(data):
    """The main effects of the study of the paper's open choices
    (:func:`model.studies.study.study`): one column per choice; in the top row the paired
    RP - Q difference against Nc, in the bottom row the RPs built, each line the mean over
    the combinations with one value of the choice (the specification's reading solid)."""
    effects = data["main_effects"]["by_choice"]
    ncs = data["nc"]
    fig = Figure(figsize=(3.2 * len(effects) + 0.4, 5.4))
    axes = fig.subplots(2, len(effects), sharex=True, sharey="row", squeeze=False)
    for col, (name, by) in enumerate(effects.items()):
        top, bottom = axes[0][col], axes[1][col]
        for k, (value, e) in enumerate(by.items()):
            style = "-" if k == 0 else ("--", ":", "-.")[(k - 1) % 3]
            top.plot(ncs, e["rp-q"], marker="o", ms=3.5, ls=style, label=value)
            bottom.plot(ncs, e["rps"], marker="o", ms=3.5, ls=style, label=value)
        top.axhline(0, color="black", lw=0.8)
        bottom.axhline(2, color="gray", lw=0.8, ls="--")
        top.set_title(name, fontsize=9)
        top.legend(fontsize=7, frameon=False)
        for ax in (top, bottom):
            ax.set_xscale("log")
            ax.grid(alpha=0.3)
        bottom.set_xlabel("Nc", fontsize=9)
    axes[0][0].set_ylabel("RP − Q, paired\n(mean over combinations)", fontsize=9)
    axes[1][0].set_ylabel("RPs built\n(dashed: the paper's 2)", fontsize=9)
    fig.suptitle(f"The paper's open choices: main effects over "
                 f"{len(data['combinations'])} combinations, {data['seeds']} seeds",
                 fontsize=10)
    fig.tight_layout()
    return fig


def plot_study(data, path):
    """Write the study's main effects (:func:`study_figure`) to ``path``."""
    save(study_figure(data), path)
