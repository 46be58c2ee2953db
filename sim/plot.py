"""The cosimulated Fig. 3 run beside the model's: steps per trial over time, from the two
trace files the testbench writes."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from model.output import atomic_file  # noqa: E402
from model.trace import read_trace  # noqa: E402

__all__ = ["trial_lengths", "plot_cosim"]


def trial_lengths(records):
    """``(step, length, success)`` of every trial end the learner saw."""
    out, last = [], 0
    for r in records:
        if r.end:
            out.append((r.step, r.step - last, r.reward))
            last = r.step
    return out


def plot_cosim(core_trace, model_trace, path, title):
    core, model = read_trace(core_trace), read_trace(model_trace)
    fig, axes = plt.subplots(3, 1, figsize=(10, 6.5), sharex=True)
    axes[0].plot([r.step for r in model], [r.maze for r in model], color="black", lw=0.8)
    axes[0].set_yticks(range(6), list("abcdef"))
    axes[0].set_ylabel("maze")
    axes[0].set_title(title)
    for ax, records, label, color in ((axes[1], core, "core (cosimulated)", "tab:green"),
                                      (axes[2], model, "golden model", "tab:gray")):
        trials = trial_lengths(records)
        ax.plot([t[0] for t in trials], [t[1] for t in trials], color=color, lw=0.6)
        bad = [(t[0], t[1]) for t in trials if not t[2]]
        if bad:
            ax.plot(*zip(*bad), "x", color="red", ms=3)
        ax.set_ylabel("steps / trial")
        ax.set_title(f"{label}: {sum(t[2] for t in trials)} goals in {len(records)} steps",
                     fontsize=9)
    axes[-1].set_xlabel("step")
    fig.tight_layout()
    with atomic_file(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
