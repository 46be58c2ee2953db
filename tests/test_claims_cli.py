"""``python -m model claims`` (:mod:`model.studies.claims`) end to end: its files, a claim
table from an existing ``fig4.json``, a maze file's world, and bad input refused with one
``error:`` line."""

import json
import os
import statistics

import pytest

from cli_support import refused
from model.__main__ import main
from model.params import Params, ParamError
from model.studies import claims as cl

HOLDS, REFUTED = cl.HOLDS, cl.REFUTED


# --- the command line -------------------------------------------------------------------------
TINY = ["--seeds", "3", "--steps", "1500", "--nc", "100,500", "--fig3-nc", "500",
        "--workers", "1"]


def test_claims_command_end_to_end(tmp_path, capsys):
    out = tmp_path / "c"
    assert main(["claims", *TINY, "--out", str(out)]) == 0
    data = json.loads((out / "claims.json").read_text())
    made = data["manifest"]
    assert made["project"] == "rp-robot-brain" and made["params"] == Params().to_dict()
    assert {"command", "version", "commit", "tools", "overrides", "mazes"} <= set(made)
    assert made["overrides"] == [] and made["mazes"] is None
    ids = [c["id"] for c in data["claims"]]
    assert ids == ["1a", "1b", "2", "3", "4a", "4b", "4c", "5"]
    for c in data["claims"]:
        assert c["verdict"] in cl.VERDICTS and c["claim"] and c["measured"]
        assert c["verdict"] == cl.combine(p["verdict"] for p in c["parts"])
    by = {c["id"]: c for c in data["claims"]}
    for cid in ("1a", "1b", "2", "3"):
        assert [p["nc"] for p in by[cid]["parts"]] == [100, 500]
        assert all(p["n"] == 3 and len(p["per_seed"]) == 3 for p in by[cid]["parts"])
    assert [p["maze"] for p in by["4a"]["parts"]] == list("abcdef")
    for cid, learner in (("4a", "rp"), ("4b", "q"), ("4c", "ppc")):
        runs = data["effective"]["learners"][learner]
        for p in by[cid]["parts"]:
            met = [r[p["maze"]] for r in runs if r[p["maze"]]]
            assert (p["n"], p["effective_seeds"]) == (len(met), sum(map(any, met)))
            assert p["seed0"] == (any(runs[0][p["maze"]]) if runs[0][p["maze"]] else None)
    assert data["effective"]["nc"] == 500 and data["seeds"] == 3
    # the paired figures are the sweep's own runs, seed by seed
    from model import run
    diffs = [run("rp", 500, s, 1500).total_reward - run("q", 500, s, 1500).total_reward
             for s in range(3)]
    part = by["1b"]["parts"][1]
    assert part["per_seed"] == diffs and part["mean"] == pytest.approx(statistics.mean(diffs))
    # claims.md: one bold row per claim, then its parts; the rule and the definition
    md = (out / "claims.md").read_text()
    bold = [line for line in md.splitlines() if line.startswith("| **")]
    assert len(bold) == 8
    for c, line in zip(data["claims"], bold):
        assert line.startswith(f"| **{c['id']}. ") and line.endswith(f"**{c['verdict']}** |")
    text = " ".join(md.split())
    assert ("holds if its 95% interval lies entirely on the claimed side of 0, is refuted if "
            "it lies entirely on the other side, and is not significant if it contains 0"
            in text)
    assert (f"the last {cl.EFFECTIVE_LAST} trials that began and ended within it all "
            f"reached the goal and the median of their lengths is at most "
            f"{cl.EFFECTIVE_FACTOR} times m's shortest path" in text)
    assert "**Fig. 3 itself** (seed 0, Nc = 500)" in text
    assert f"commit {made['commit'] or 'unknown'}" in text
    captured = capsys.readouterr()
    assert captured.out.splitlines()[-1] == f"wrote claims.md, claims.json in {out}"
    assert "claims: 18 runs (q, ppc, rp; 2 Nc x 3 seeds" in captured.err
    assert "claims: 9 runs for claim 4" in captured.err
    # no temporary file left beside the outputs
    assert sorted(os.listdir(out)) == ["claims.json", "claims.md"]


def test_claims_from_an_existing_fig4_json(tmp_path, capsys):
    fig = tmp_path / "fig"
    assert main(["fig4", "--seeds", "2", "--steps", "1000", "--workers", "1",
                 "--out", str(fig)]) == 0
    fig4 = json.loads((fig / "fig4.json").read_text())
    out = tmp_path / "c"
    argv = ["claims", "--seeds", "2", "--steps", "1000", "--nc", "250,5000", "--workers",
            "1", "--out", str(out), "--from", str(fig)]
    assert main(argv) == 0
    data = json.loads((out / "claims.json").read_text())
    part = data["claims"][0]["parts"][1]          # rp-ppc at Nc = 5000, index 5 in fig4
    assert part["nc"] == 5000 and part["mean"] == fig4["paired"]["rp-ppc"]["mean"][5]
    assert "per_seed" not in part
    assert data["source"] == str(fig / "fig4.json")
    capsys.readouterr()
    # another seed count, another parameter, an Nc it does not have: each refused
    with_seeds = [a if a != "2" else "3" for a in argv]
    assert main(with_seeds) == 2
    assert "has seeds 2, not 3 (--seeds)" in capsys.readouterr().err
    assert main(argv + ["--set", "rate_window=5"]) == 2
    assert "made with other parameters (rate_window)" in capsys.readouterr().err
    assert main([*argv[:6], "100,7", *argv[7:]]) == 2
    assert "has no Nc = 7" in capsys.readouterr().err
    assert main([*argv[:-1], str(tmp_path)]) == 2
    assert "cannot read" in capsys.readouterr().err


@pytest.mark.parametrize("argv, part", [
    (["--nc", "100,x"], "argument --nc: '100,x' is not a comma-separated list of positive "
                        "integers"),
    (["--nc", "0"], "argument --nc: '0' is not"),
    (["--seeds", "0"], "argument --seeds: '0' is not a positive integer"),
    (["--fig3-nc", "-3"], "argument --fig3-nc"),
])
def test_bad_options_are_one_error_line(argv, part, tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["claims", *argv, "--out", str(tmp_path)])
    refused(capsys, e.value.code, part)


@pytest.mark.parametrize("argv, part", [
    (["--seeds", "1"], "seeds=1: the claims need at least 2 seeds"),
    (["--nc", "100,100"], "nc=100,100: give each Nc once"),
    (["--set", "alpha=0.1"], "alpha=0.1: not a multiple"),
])
def test_bad_values_are_refused_before_any_work(argv, part, tmp_path, capsys):
    refused(capsys, main(["claims", *argv, "--out", str(tmp_path / "o")]), part)
    assert not (tmp_path / "o" / "claims.json").exists()


def test_an_output_that_cannot_be_written_is_refused_first(tmp_path, capsys):
    (tmp_path / "claims.md").mkdir()
    refused(capsys, main(["claims", *TINY, "--out", str(tmp_path)]),
            f"cannot write {tmp_path / 'claims.md'}: it is a folder")


def test_the_library_refuses_too():
    with pytest.raises(ParamError, match="seeds=1"):
        cl.claims(seeds=1)
    with pytest.raises(ParamError, match="fig3_nc=0"):
        cl.claims(seeds=2, fig3_nc=0)


def test_claims_run_in_a_maze_file_s_world(tmp_path, capsys):
    # two 4x4 mazes named x and y: claim 4 reads the paper's names literally, so the RP
    # system is claimed effective for both (neither is b) and the others for neither
    mazes = tmp_path / "two.txt"
    mazes.write_text("maze x\nS . . .\n. # . .\n. . . .\n. . . G\n\n"
                     "maze y\n. . . S\n. # . .\n. . # .\nG . . .\n")
    out = tmp_path / "c"
    assert main(["claims", *TINY, "--mazes", str(mazes), "--out", str(out)]) == 0
    data = json.loads((out / "claims.json").read_text())
    assert data["manifest"]["mazes"] == str(mazes)
    assert data["manifest"]["params"]["rows"] == 4
    assert data["effective"]["mazes"] == ["x", "y"] and data["effective"]["shortest"] == [6, 6]
    by = {c["id"]: c for c in data["claims"]}
    assert [p["claimed"] for p in by["4a"]["parts"]] == ["effective", "effective"]
    assert [p["claimed"] for p in by["4b"]["parts"]] == ["not effective", "not effective"]
    # the 4x4 learner: 16 Q rows of 4 and RPs of 16 against 6 predictors of 16 x 4 x 16
    words = by["5"]["parts"][0]
    assert words["mmrl"] == 6 * 16 * 4 * 16
    assert words["rp"] == 16 * 4 + 16 * data["rps_used"]
