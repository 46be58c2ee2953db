"""The plots: what each figure shows, read back from its matplotlib artists (small runs and
made-up data, so that the file stays fast)."""

import os

import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.container import ErrorbarContainer

from model.studies import experiments
from model.studies.plots import EVENT_STYLE, fig3_figure, fig4_figure, plot_fig4, sensitivity_figure

NC = [100, 250, 500, 1000, 2000, 5000, 10000]


@pytest.fixture(scope="module")
def fig3_data():
    """A short Fig. 3 whose RP run has every kind of event but accept (seed 0, Nc = 300)."""
    return experiments.fig3(nc=300, seed=0, steps=3000, learners=("q", "rp"))


@pytest.fixture(scope="module")
def fig3_drawn(fig3_data):
    """Fig. 3 of :func:`fig3_data` (built once: a figure takes a second), given two more
    things to handle: the maze the world draws on its last step, for a step never taken
    (Nc divides the steps), and maze names of its own."""
    steps = fig3_data["steps"]
    other = (fig3_data["switches"][-1][1] + 1) % 6
    data = {**fig3_data, "switches": fig3_data["switches"] + [[steps, other]],
            "maze_names": list("uvwxyz")}
    return fig3_figure(data)


@pytest.fixture(scope="module")
def fig4_drawn():
    return fig4_figure(fig4_data())


@pytest.fixture(scope="module")
def sensitivity_drawn():
    return sensitivity_figure(sensitivity_data())


def fig4_data():
    """Fig. 4's data as :func:`model.studies.experiments.fig4` returns it, made up: the learners'
    means lie close together, as they do at small Nc."""
    learners = {}
    for k, l in enumerate(("q", "ppc", "rp", "mmrl")):
        learners[l] = {"mode": "float" if l == "mmrl" else "fixed",
                       "mean": [500 + 10 * k + i for i in range(7)],
                       "ci95": [150.0] * 7,
                       "rps": [1.0 + 0.1 * i for i in range(7)] if l == "rp" else [0] * 7,
                       "rps_ci95": [0.2] * 7 if l == "rp" else [0.0] * 7,
                       "oracle_fraction": [0.2] * 7}
    return {"nc": NC, "seeds": 20, "steps": 20000, "mode": "fixed", "learners": learners,
            "oracle": [2600.0] * 7}


def sensitivity_data():
    """The sensitivity sweep's data as :func:`model.studies.experiments.sensitivity` returns it,
    made up, for three of its constants and two Nc (a smaller figure, drawn faster)."""
    names = ("rate_window", "rate_threshold", "corr_threshold")
    ncs = [250, 5000]
    sweeps = {name: {v: {"ppc": [400.0 + j for j in range(2)],
                         "rp": [600.0 + j for j in range(2)],
                         "ci95": {"ppc": [100.0] * 2, "rp": [120.0] * 2}}
                     for v in experiments.SENSITIVITY[name]} for name in names}
    return {"nc": ncs, "seeds": 10, "steps": 20000, "sweeps": sweeps,
            "q": {"mean": [550.0, 1300.0], "ci95": [90.0] * 2},
            "defaults": {"rate_window": 3, "rate_threshold": 0.5, "corr_threshold": 0.6},
            "symbols": {"rate_window": "K", "rate_threshold": "Rg", "corr_threshold": "c_th"}}


def errorbars(ax):
    return [c for c in ax.containers if isinstance(c, ErrorbarContainer)]


def overlaps(a, b):
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def rendered_boxes(fig):
    """The figure drawn, then the display boxes of its legends and of its axes' plotting
    areas."""
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw(renderer)
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    return ([lg.get_window_extent(renderer) for lg in legends],
            [ax.get_window_extent(renderer) for ax in fig.axes])


# --- Fig. 4 -------------------------------------------------------------------------------

def test_fig4_error_bars_of_the_learners_sit_side_by_side(fig4_drawn):
    ax = fig4_drawn.axes[0]
    bars = errorbars(ax)
    assert len(bars) == 4
    xs = [bar.lines[0].get_xdata() for bar in bars]
    for i, nc in enumerate(NC):
        at = [x[i] for x in xs]
        assert len(set(at)) == 4, (nc, at)              # four different places
        assert all(0.8 * nc < x < 1.25 * nc for x in at)   # all near their Nc
        assert sorted(at) == at                           # in the legend's order
    # each bar has its interval, drawn at the point's own x
    for bar, x in zip(bars, xs):
        assert bar.has_yerr
        segments = bar.lines[2][0].get_segments()
        assert [s[0][0] for s in segments] == pytest.approx(list(x))


def test_fig4_rps_built_have_intervals(fig4_drawn):
    fig = fig4_drawn
    bars = errorbars(fig.axes[1])
    assert len(bars) == 1                                 # only the RP system builds RPs
    (bar,) = bars
    assert bar.has_yerr
    lengths = [s[1][1] - s[0][1] for s in bar.lines[2][0].get_segments()]
    assert lengths == pytest.approx([0.4] * 7)
    # at the RP system's x, as in the panel above
    rp_x = errorbars(fig.axes[0])[2].lines[0].get_xdata()
    assert list(bar.lines[0].get_xdata()) == pytest.approx(list(rp_x))


def test_fig4_legends_cover_no_plotting_area(fig4_drawn):
    legends, areas = rendered_boxes(fig4_drawn)
    assert legends
    assert not any(overlaps(lg, area) for lg in legends for area in areas)


# --- Fig. 3 -------------------------------------------------------------------------------

def test_fig3_marks_the_rp_system_s_events(fig3_data, fig3_drawn):
    events = fig3_data["learners"]["rp"]["event_steps"]
    assert {"detect", "load", "add", "eliminate"} <= set(events)
    assert "event_steps" not in fig3_data["learners"]["q"]
    ends = {t[0] for t in fig3_data["learners"]["rp"]["trials"]}
    assert all(step in ends for steps in events.values() for step in steps)  # at trial ends
    fig = fig3_drawn
    by_title = {ax.get_title(): ax for ax in fig.axes if ax.get_title()}
    rp = next(ax for t, ax in by_title.items() if t.startswith("RP system"))
    q = next(ax for t, ax in by_title.items() if t.startswith("Q-learning"))
    marks = {line.get_label().removeprefix("event: "): line for line in rp.get_lines()
             if line.get_label().startswith("event: ")}
    assert set(marks) == set(events)
    for name, line in marks.items():
        assert list(line.get_xdata()) == events[name]
        assert all(y > 100 for y in line.get_ydata())    # in the band above the trials
        assert line.get_marker() == EVENT_STYLE[name][0]
    assert not [line for line in q.get_lines() if line.get_label().startswith("event: ")]
    # the figure's legend names them
    texts = {t.get_text() for lg in fig.legends for t in lg.get_texts()}
    assert {EVENT_STYLE[n][2] for n in events} <= texts


def test_fig3_maze_line_ends_at_the_last_step_without_a_jump(fig3_data, fig3_drawn):
    steps = fig3_data["steps"]
    # fig3 leaves out the draw on the last step (Nc divides the steps: the world draws a
    # maze for a step never taken) ...
    assert all(start < steps for start, _ in fig3_data["switches"])
    last = fig3_data["switches"][-1][1]
    # ... and given it, the plot still ends flat in the maze of the last step
    (line,) = fig3_drawn.axes[0].get_lines()
    x, y = list(line.get_xdata()), list(line.get_ydata())
    assert max(x) == steps and x[-1] == steps and x[-2] < steps
    assert y[-1] == y[-2] == last
    # every switch is a riser at its step: no run of the line goes back in time
    assert all(b >= a for a, b in zip(x, x[1:]))


def test_fig3_maze_names_come_from_the_data(fig3_drawn):
    assert [t.get_text() for t in fig3_drawn.axes[0].get_yticklabels()] == list("uvwxyz")


# --- sensitivity --------------------------------------------------------------------------

def test_sensitivity_plot_has_intervals_the_defaults_and_q_learning(sensitivity_drawn):
    data = sensitivity_data()
    fig = sensitivity_drawn
    panels = [ax for ax in fig.axes if errorbars(ax)]
    assert len(panels) == 3 * 2                         # a panel per constant and Nc
    for ax in panels:
        bars = errorbars(ax)
        assert len(bars) == 2 and all(b.has_yerr for b in bars)
        ppc_x, rp_x = (list(b.lines[0].get_xdata()) for b in bars)
        assert all(a < b for a, b in zip(ppc_x, rp_x))  # side by side, not on each other
        # Q-learning's reference: one dashed horizontal line at its mean
        dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
        assert len(dashed) == 1
        assert set(dashed[0].get_ydata()) <= {550.0, 1300.0}
    # the default of each constant is shaded: one span, around the default's position
    titles = {ax.get_title(): ax for ax in fig.axes[:3]}
    assert set(titles) == {"K (rate_window)", "Rg (rate_threshold)", "c_th (corr_threshold)"}
    for title, ax in titles.items():
        name = title.split("(")[1].rstrip(")")
        values = list(data["sweeps"][name])
        spans = [p for p in ax.patches if p.get_facecolor()[:3] != (1, 1, 1)
                 and abs(p.get_width() - 0.8) < 1e-9]
        assert len(spans) == 1
        assert spans[0].get_x() + 0.4 == pytest.approx(values.index(data["defaults"][name]))


def test_sensitivity_legend_covers_nothing(sensitivity_drawn):
    legends, areas = rendered_boxes(sensitivity_drawn)
    assert len(legends) == 1
    assert not any(overlaps(lg, area) for lg in legends for area in areas)


def test_sensitivity_data_has_what_the_plot_needs():
    data = experiments.sensitivity(ncs=(200,), seeds=2, steps=600, workers=1, progress=False,
                                   grid={"rate_window": (2, 3), "corr_threshold": (0.6, 0.8)})
    assert data["defaults"] == {"rate_window": 3, "corr_threshold": 0.6}
    assert data["symbols"] == {"rate_window": "K", "corr_threshold": "c_th"}
    assert len(data["q"]["mean"]) == len(data["q"]["ci95"]) == 1
    for by_value in data["sweeps"].values():
        for r in by_value.values():
            assert set(r) == {"ppc", "rp", "ci95"} and set(r["ci95"]) == {"ppc", "rp"}
            assert all(len(v) == 1 for v in (r["ppc"], r["rp"], *r["ci95"].values()))


# --- files --------------------------------------------------------------------------------

def test_a_plot_is_written_at_once(tmp_path):
    """(``python -m model figures`` writes the others: tests/test_experiments.py.)"""
    path = tmp_path / "fig4.png"
    path.write_text("old")
    plot_fig4(fig4_data(), path)
    assert os.listdir(tmp_path) == ["fig4.png"]          # no temporary file left
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fig4_draws_the_paired_differences_around_zero():
    data = fig4_data()
    data["paired"] = {"rp-q": {"mean": [-100.0 + 100 * i for i in range(7)],
                               "ci95": [80.0] * 7},
                      "ppc-q": {"mean": [-50.0] * 7, "ci95": [40.0] * 7}}
    fig = fig4_figure(data)
    assert len(fig.axes) == 3
    panel = fig.axes[1]
    bars = errorbars(panel)
    assert len(bars) == 2
    assert sorted(len(b.lines[0].get_xdata()) for b in bars) == [7, 7]
    zero = [line for line in panel.get_lines() if list(line.get_ydata()) == [0, 0]]
    assert zero, "no zero line"
    assert {t.get_text() for t in panel.get_legend().get_texts()} == {"RP - Q", "PPC - Q"}
