"""PNG plots of the experiments (matplotlib, no display needed)."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .output import atomic_file  # noqa: E402

__all__ = ["plot_fig3", "plot_fig4", "plot_sensitivity"]

LABELS = {"q": "Q-learning", "ppc": "partial policy correction", "rp": "RP system (proposed)",
          "mmrl": "MMRL (Doya)", "oracle": "oracle (shortest path)"}
COLORS = {"q": "tab:blue", "ppc": "tab:orange", "rp": "tab:green", "mmrl": "tab:purple",
          "oracle": "black"}


def _label(learner, info, data):
    """The learner's label, with its arithmetic when it is not the figure's (MMRL)."""
    mode = info.get("mode", data["mode"])
    return LABELS.get(learner, learner) + (f", {mode}" if mode != data["mode"] else "")


def plot_fig3(data, path, maze_names="abcdef"):
    """Fig. 3: the active maze, then steps per trial over time for each learner."""
    learners = list(data["learners"])
    fig, axes = plt.subplots(len(learners) + 1, 1, figsize=(10, 2 + 2 * len(learners)),
                             sharex=True)
    steps = data["steps"]
    sw = data["switches"]
    xs, ys = [], []
    for i, (start, maze) in enumerate(sw):
        end = sw[i + 1][0] if i + 1 < len(sw) else steps
        xs += [start, end]
        ys += [maze, maze]
    ax = axes[0]
    ax.plot(xs, ys, color="black")
    ax.set_yticks(range(len(maze_names)), list(maze_names))
    ax.set_ylabel("maze")
    ax.set_title(f"Fig. 3: Nc = {data['nc']}, seed {data['seed']}, {data['mode']} mode")
    for ax, l in zip(axes[1:], learners):
        trials = data["learners"][l]["trials"]
        ok = [(t[0], t[1]) for t in trials if t[2]]
        bad = [(t[0], t[1]) for t in trials if not t[2]]
        ax.plot([t[0] for t in trials], [t[1] for t in trials], color=COLORS.get(l),
                lw=0.6)
        if bad:
            ax.plot(*zip(*bad), "x", color="red", ms=3, label="failed trial")
        if ok:
            ax.plot(*zip(*ok), ".", color=COLORS.get(l), ms=2, label="reached goal")
        info = data["learners"][l]
        ax.set_ylabel("steps / trial")
        ax.set_title(f"{_label(l, info, data)}: total reward {info['total_reward']}"
                     + (f", RPs built {info['rps_built']}" if l != "mmrl" else ""), fontsize=9)
        ax.set_ylim(0, 105)
    axes[-1].set_xlabel("step")
    axes[1].legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    with atomic_file(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def plot_fig4(data, path):
    """Fig. 4: total reward against Nc (mean and 95% interval), the oracle, RPs built."""
    nc = data["nc"]
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1]})
    ax.plot(nc, data["oracle"], "--", color="black", label=LABELS["oracle"])
    for l, v in data["learners"].items():
        ax.errorbar(nc, v["mean"], yerr=v["ci95"], marker="o", capsize=3,
                    color=COLORS.get(l), label=_label(l, v, data))
        if any(v["rps"]):
            ax2.plot(nc, v["rps"], marker="o", color=COLORS.get(l), label=LABELS.get(l, l))
    ax.set_xscale("log")
    ax.set_ylabel(f"total reward in {data['steps']} steps")
    ax.set_title(f"Fig. 4: mean and 95% interval over {data['seeds']} seeds "
                 f"({data['mode']} mode)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax2.set_ylabel("RPs built")
    ax2.set_xlabel("Nc (steps between maze changes)")
    ax2.grid(alpha=0.3)
    ax2.set_ylim(bottom=0)
    fig.tight_layout()
    with atomic_file(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def plot_sensitivity(data, path):
    """Mean total reward of PPC and RP as each reconstructed constant moves."""
    sweeps = data["sweeps"]
    fig, axes = plt.subplots(1, len(sweeps), figsize=(3.2 * len(sweeps), 3.4), sharey=True)
    axes = [axes] if len(sweeps) == 1 else axes
    for ax, (name, by_value) in zip(axes, sweeps.items()):
        values = list(by_value)
        for l in ("ppc", "rp"):
            for j, nc in enumerate(data["nc"]):
                ax.plot([str(v) for v in values], [by_value[v][l][j] for v in values],
                        marker="o", color=COLORS[l], alpha=0.4 + 0.6 * j / len(data["nc"]),
                        label=f"{l}, Nc={nc}")
        ax.set_title(name, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(f"mean total reward ({data['seeds']} seeds)")
    axes[-1].legend(fontsize=6)
    fig.tight_layout()
    with atomic_file(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
