"""The study across maze sets (model.studies.mazes_study): each set judged as python -m model
claims judges its mazes, the factors' effects recovered from data made to hold them, and its
command line."""

import json
import random

import pytest

from model.__main__ import main
from model.mazeset import generate
from model.studies.claims import claims
from model.studies.mazes_effects import correlations, factor_effects
from model.studies.mazes_study import mazes_study
from cli_support import refused

SMALL = {"seeds": 2, "steps": 1500, "ncs": (100, 1000), "fig3_nc": 500}


@pytest.fixture(scope="module")
def small():
    return mazes_study(sets=2, first_set=5, workers=1, progress=False, **SMALL)


def _verdicts(data):
    return {c["id"]: c["verdict"] for c in data["claims"]}


def test_each_set_is_judged_as_claims_judges_its_mazes(small):
    kw = dict(seeds=2, steps=1500, ncs=(100, 1000), fig3_nc=500, workers=1, progress=False)
    assert _verdicts(claims(**kw)) == small["reference"]["claims"]
    row = small["sets"][1]
    assert row["set"] == 6
    mine = claims(mazes=generate(6).mazes, **kw)
    assert _verdicts(mine) == row["claims"]
    want = [p["mean"] for p in next(c for c in mine["claims"] if c["id"] == "1b")["parts"]]
    assert row["paired"]["rp-q"]["mean"] == want
    assert row["factors"] == generate(6).factors
    assert small["holding"] == [r["set"] for r in small["sets"] if r["holds_all"]]
    assert sum(small["verdicts"]["3"].values()) == 2 == sum(small["claims_held"].values())


def test_the_factors_effects_are_recovered_and_their_intervals_cover_95_percent():
    """Data made with known effects (and noise that grows with one factor, for the robust
    errors): the estimates are near them, and over 300 draws about 95% of the intervals
    hold the true effect."""
    rng = random.Random(1)
    levels = {"f": ("no", "yes"), "g": ("x", "y", "z")}
    truth = {("f", "yes"): 5.0, ("g", "y"): 0.0, ("g", "z"): -2.0}
    covered = {key: 0 for key in truth}
    draws = 300
    for _ in range(draws):
        rows = [{"f": rng.choice(levels["f"]), "g": rng.choice(levels["g"])}
                for _ in range(120)]
        ys = [3 + sum(v for (f, lv), v in truth.items() if r[f] == lv)
              + rng.gauss(0, 2 if r["f"] == "yes" else 1) for r in rows]
        fit = factor_effects(rows, {"y": ys}, levels)["y"]
        for t in fit["terms"]:
            key = (t["factor"], t["level"])
            assert abs(t["effect"] - truth[key]) < 2
            covered[key] += t["low"] <= truth[key] <= t["high"]
    for key, n in covered.items():
        assert 0.91 < n / draws < 0.985, (key, n)


def test_an_effect_without_data_for_an_interval_has_none():
    fit = factor_effects([{"f": "no"}, {"f": "yes"}], {"y": [1.0, 2.0]},
                         {"f": ("no", "yes")})["y"]
    assert fit["terms"][0]["effect"] == pytest.approx(1.0) and fit["terms"][0]["low"] is None


def test_correlations_of_features():
    feats = [{"a": i, "b": 1} for i in range(10)]
    c = correlations(feats, {"y": [2 * i + 1 for i in range(10)]})["y"]
    assert c["a"]["r"] == pytest.approx(1) and c["b"] is None


def test_the_command_writes_its_files(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["mazes-study", "--sets", "2", "--seeds", "2", "--steps", "1000", "--nc",
                 "100,1000", "--fig3-nc", "500", "--workers", "1", "--out", str(out)]) == 0
    data = json.loads((out / "mazes_study.json").read_text())
    assert [r["set"] for r in data["sets"]] == [0, 1] and "manifest" in data
    md = (out / "mazes_study.md").read_text()
    assert "| 1b. RP > Q at every Nc |" in md
    assert (out / "mazes_effects.png").stat().st_size and (out / "mazes_spread.png").exists()
    assert "claim 3" in capsys.readouterr().out


@pytest.mark.parametrize("argv, part", [
    (["--sets", "0"], "'0' is not a positive integer"),
    (["--seeds", "1"], "at least 2 seeds"),
    (["--first-set", "-1"], "'-1' is not an integer, 0 or more"),
    (["--scheduler", "host:99999"], "port 1 to 65535"),
    (["--nc", "100,100"], "give each Nc once"),
])
def test_bad_input_is_one_error_line(argv, part, capsys, tmp_path):
    try:
        code = main(["mazes-study", "--out", str(tmp_path / "o"), *argv])
    except SystemExit as e:             # argparse's refusals
        code = e.code
    refused(capsys, code, part)
