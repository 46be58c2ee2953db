"""The plots of the study across maze sets (:mod:`model.studies.mazes_study`): the factors'
effects on the paired differences, and each difference's spread over the sets per Nc."""

from matplotlib.figure import Figure

from .plots import save

__all__ = ["effects_figure", "spread_figure", "plot_mazes_study"]

_PANELS = (("rp-q", "RP − Q (mean over the Nc)"), ("rp-ppc", "RP − PPC"),
           ("ppc-q", "PPC − Q"), ("rps", "RPs built"))


def effects_figure(data):
    """Each factor level's effect (against its factor's first level) on the paired
    differences and the RPs built, with its 95% interval: one panel per outcome."""
    fig = Figure(figsize=(12, 4.5))
    axes = fig.subplots(1, len(_PANELS), sharey=True)
    for ax, (key, title) in zip(axes, _PANELS):
        terms = data["effects"][key]["terms"]
        ys = range(len(terms))
        for y, t in zip(ys, terms):
            if t["low"] is not None:
                ax.plot([t["low"], t["high"]], [y, y], color="tab:blue", lw=2)
            ax.plot(t["effect"], y, "o", color="tab:blue")
        ax.axvline(0, color="black", lw=0.8)
        ax.set_yticks(list(ys), [f"{t['factor']}={t['level']}" for t in terms])
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    fig.suptitle(f"Effects of the maze sets' factors, {data['n_sets']} sets x "
                 f"{data['seeds']} seeds: estimate and 95% interval")
    fig.tight_layout()
    return fig


def spread_figure(data):
    """Per Nc, the spread over the sets of each set's mean paired difference (box plots),
    the project's own mazes marked."""
    keys = ("rp-q", "rp-ppc", "ppc-q")
    fig = Figure(figsize=(12, 4.5))
    axes = fig.subplots(1, len(keys), sharey=True)
    ncs = data["nc"]
    for ax, key in zip(axes, keys):
        per = [[r["paired"][key]["mean"][i] for r in data["sets"]] for i in range(len(ncs))]
        ax.boxplot(per, showfliers=False)
        ax.set_xticks(range(1, len(ncs) + 1), [str(nc) for nc in ncs])
        ax.plot(range(1, len(ncs) + 1), data["reference"]["paired"][key]["mean"], "D",
                color="tab:red", label="model/mazes.txt")
        ax.axhline(0, color="black", lw=0.8)
        ax.set_title(key.upper().replace("-", " − "), fontsize=10)
        ax.set_xlabel("Nc")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("mean paired difference of total reward")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Paired differences over {data['n_sets']} maze sets (boxes: quartiles, "
                 f"whiskers 1.5 IQR)")
    fig.tight_layout()
    return fig


def plot_mazes_study(data, effects_path, spread_path):
    """Write :func:`effects_figure` and :func:`spread_figure` as PNGs, each at once."""
    save(effects_figure(data), effects_path)
    save(spread_figure(data), spread_path)
