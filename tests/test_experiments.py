import io
import json
import re
import statistics

import pytest

from model import Params, default_mazes, run
from model.__main__ import main
from model.studies.experiments import (Progress, ci95, memory_table, memory_totals, oracle_reward,
                                       sweep)

MAZES = {m.name: m for m in default_mazes()}


def test_oracle_walks_the_shortest_path():
    for name in "abe":
        m = MAZES[name]
        assert oracle_reward(20000, 0, 20000, mazes=[m]) == 20000 // m.shortest_path_length()


def test_oracle_bounds_every_learner():
    res = sweep(("q", "rp", "oracle"), ncs=(500,), seeds=3, steps=5000, progress=False,
                workers=1)
    for s in range(3):
        assert res[("oracle", 500)][s][0] >= max(res[(l, 500)][s][0] for l in ("q", "rp"))


def test_ci95_by_hand():
    assert ci95([1.0, 3.0]) == pytest.approx(12.706 * statistics.stdev([1, 3]) / 2 ** 0.5)
    assert ci95([5.0]) == 0.0


@pytest.mark.parametrize("learner", ["q", "ppc", "rp"])
def test_fixed_mode_takes_the_float_modes_actions_at_first(learner):
    """The 24-bit fixed point follows floating point action for action until rounding
    first tips a choice (after 1,646 to 11,125 steps on these seeds at Nc = 1000); the
    long tier's Fig. 4 test compares the totals of the whole sweep."""
    for seed in range(8):
        fixed = run(learner, 1000, seed, 1500, mode="fixed", trace=True).records
        float_ = run(learner, 1000, seed, 1500, mode="float", trace=True).records
        assert [r.action for r in fixed] == [r.action for r in float_], seed


@pytest.mark.long
def test_fixed_mode_matches_float_mode_on_fig4():
    """The fixed-point mode's Fig. 4 totals (summed over every Nc, 20 seeds) are within 5 %
    of the float mode's for each learner."""
    totals = {}
    for mode in ("float", "fixed"):
        res = sweep(("q", "ppc", "rp"), seeds=20, mode=mode, progress=False)
        totals[mode] = {l: sum(r for (ll, _), v in res.items() if ll == l for r, _ in v)
                        for l in ("q", "ppc", "rp")}
    for l in ("q", "ppc", "rp"):
        assert totals["fixed"][l] == pytest.approx(totals["float"][l], rel=0.05), l


def test_memory_table_counts_the_real_structures():
    p = Params()
    table = memory_table(p, {"rp": 2})
    totals = memory_totals(table)
    rows = {name: (w, b) for name, w, b in table["rp"]}
    assert rows["Q-table"] == (100, p.q_width)
    assert rows["RP memory (allocated)"] == (p.rp_slots * 25, 2)
    assert rows["RP memory (used)"] == (50, 2)
    assert totals["rp"]["data_words"] == 150      # the paper's count: 100 + 2 x 25
    assert totals["q"]["data_words"] == 100
    assert totals["rp"]["bits"] > totals["ppc"]["bits"] > totals["q"]["bits"]


def test_figures_command_writes_the_plots_and_fig4_json(tmp_path, capsys):
    out = tmp_path / "fig"
    assert main(["figures", "--out", str(out), "--seeds", "2", "--steps", "2000",
                 "--workers", "1"]) == 0
    for name in ("fig3.png", "fig4.png", "fig3.json", "memory.md"):
        assert (out / name).stat().st_size > 0
    data = json.loads((out / "fig4.json").read_text())
    assert data["nc"] == [100, 250, 500, 1000, 2000, 5000, 10000]
    assert set(data["learners"]) == {"q", "ppc", "rp", "mmrl"}
    for v in data["learners"].values():
        assert all(len(v[k]) == 7 for k in ("mean", "ci95", "rps", "rps_ci95"))
    assert len(data["oracle"]) == 7
    fig3 = json.loads((out / "fig3.json").read_text())
    assert all(start < 2000 for start, _ in fig3["switches"])     # none after the run
    assert set(fig3["learners"]["rp"]["event_steps"]) <= set(fig3["learners"]["rp"]["events"])

    captured = capsys.readouterr()
    # each phase says what it does and how long it took
    err = captured.err.splitlines()
    assert re.fullmatch(r"fig3: 4 runs \(q, ppc, rp, mmrl; Nc = 1000, seed 0, 2000 steps, "
                        r"fixed\) \.\.\. \d+\.\d s", err[0]), err[0]
    assert err[2].startswith("fig4: 70 runs (q, ppc, rp, mmrl and the oracle; 7 Nc x 2 "
                             "seeds, 2000 steps, fixed) on 1 process, on the compiled "
                             "engine; MMRL's 14 in 1"), err
    assert re.fullmatch(r"fig4: 70/70 runs, \d+\.\d s", err[-2]), err
    # the summary: one row per Nc, mean and interval per learner, the RPs built
    lines = captured.out.splitlines()
    assert lines[0] == ("Fig. 4: total reward in 2000 steps, mean ± 95% interval over 2 "
                        "seeds (fixed mode)")
    assert lines[1].split() == ["Nc", "Q-learning", "PPC", "RP", "system", "MMRL", "(float)",
                                "oracle", "RPs", "built", "(RP", "system)"]
    for i, nc in enumerate(data["nc"]):
        cells = lines[2 + i].split()
        assert cells[0] == str(nc)
        rp = data["learners"]["rp"]
        assert cells[7:10] == [f"{rp['mean'][i]:.0f}", "±", f"{rp['ci95'][i]:.0f}"]
        assert cells[-3:] == [f"{rp['rps'][i]:.2f}", "±", f"{rp['rps_ci95'][i]:.2f}"]
    assert "data words" in captured.out and "bits held" in captured.out
    assert lines[-1].startswith(f"wrote fig3.png, fig3.json, fig4.png, fig4.json, memory.md "
                                f"in {out} (")


def test_progress_into_a_file_is_lines_not_carriage_returns():
    stream = io.StringIO()
    bar = Progress("fig4", 3, stream=stream, intro="3 runs", every=0.0)
    for _ in range(3):
        bar.tick()
    lines = stream.getvalue().split("\n")
    assert "\r" not in stream.getvalue()
    assert lines[0] == "fig4: 3 runs"
    assert [line.split(",")[0] for line in lines[1:-1]] == ["fig4: 1/3 runs", "fig4: 2/3 runs",
                                                           "fig4: 3/3 runs"]


def test_command_line_errors_name_the_problem(tmp_path, capsys):
    assert main(["run", "--set", "gamma=1.0", "--steps", "10"]) == 2
    assert "gamma=1.0" in capsys.readouterr().err
    bad = tmp_path / "m.txt"
    bad.write_text("maze x\nS . G\n. . . .\n")
    assert main(["run", "--mazes", str(bad), "--steps", "10"]) == 2
    assert "m.txt:3: row has 4 cells, expected 3" in capsys.readouterr().err
    # refused before any phase line is begun, so that the error stays one line
    for command in ("fig3", "fig4", "figures"):
        assert main([command, "--set", "alpha=0.1", "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: alpha=0.1: not a multiple") and err.count("\n") == 1, err


def test_run_command_writes_a_trace(tmp_path, capsys):
    path = tmp_path / "t.tsv"
    assert main(["run", "--learner", "ppc", "--steps", "300", "--trace", str(path)]) == 0
    assert len(path.read_text().splitlines()) == 301
    summary = json.loads(capsys.readouterr().out)
    assert summary["steps"] == 300 and summary["learner"] == "ppc"


def test_detection_cost_counts_only_switches_the_run_lives_through():
    # steps == nc: the world's only draw after the first is for the step after the last
    from model.studies.experiments import detection_cost
    out = detection_cost(nc=300, seeds=5, steps=300)
    assert out["switches_to_another_maze"] == 0 == out["detected_within_period"]


def test_a_seed_gives_every_learner_the_same_maze_schedule():
    # common random numbers: the world's draws are the seed's, whatever the learner does
    for nc, seed in ((100, 0), (250, 7), (1000, 3)):
        schedules = {l: run(l, nc, seed, 3000, mode="float" if l == "mmrl" else "fixed")
                     .switches for l in ("q", "ppc", "rp", "mmrl")}
        assert len({tuple(s) for s in schedules.values()}) == 1, (nc, seed)
        assert len(schedules["q"]) == 3000 // nc + 1


def test_fig4_pairs_each_seed_s_runs():
    from model.studies.experiments import fig4
    data = fig4(ncs=(100, 500), seeds=3, steps=1500, learners=("q", "ppc", "rp"),
                workers=1, progress=False)
    assert set(data["paired"]) == {"rp-q", "rp-ppc", "ppc-q"}     # no MMRL in this sweep
    for i, nc in enumerate((100, 500)):
        diffs = [run("rp", nc, s, 1500).total_reward - run("q", nc, s, 1500).total_reward
                 for s in range(3)]
        assert data["paired"]["rp-q"]["mean"][i] == pytest.approx(statistics.mean(diffs))
        assert data["paired"]["rp-q"]["ci95"][i] == pytest.approx(ci95(diffs))
