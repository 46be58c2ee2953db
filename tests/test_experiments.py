import json
import statistics

import pytest

from model import Params, default_mazes
from model.__main__ import main
from model.experiments import ci95, memory_table, memory_totals, oracle_reward, sweep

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
        assert all(len(v[k]) == 7 for k in ("mean", "ci95", "rps"))
    assert len(data["oracle"]) == 7


def test_command_line_errors_name_the_problem(tmp_path, capsys):
    assert main(["run", "--set", "gamma=1.0", "--steps", "10"]) == 2
    assert "gamma=1.0" in capsys.readouterr().err
    bad = tmp_path / "m.txt"
    bad.write_text("maze x\nS . G\n. . . .\n")
    assert main(["run", "--mazes", str(bad), "--steps", "10"]) == 2
    assert "m.txt:3: row has 4 cells, expected 3" in capsys.readouterr().err


def test_run_command_writes_a_trace(tmp_path, capsys):
    path = tmp_path / "t.tsv"
    assert main(["run", "--learner", "ppc", "--steps", "300", "--trace", str(path)]) == 0
    assert len(path.read_text().splitlines()) == 301
    summary = json.loads(capsys.readouterr().out)
    assert summary["steps"] == 300 and summary["learner"] == "ppc"
