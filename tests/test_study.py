"""The study of the paper's open choices (model.studies.study) against runs made independently."""

import json
import statistics

import pytest

from model import Params, run
from model.__main__ import main
from model.params import READINGS, ParamError
from model.studies.experiments import ci95
from model.studies.plots import study_figure
from model.studies.study import JUDGED, combinations, main_effects, study
from cli_support import refused

SMALL = {"ppc_trigger": ("episode", "failure"), "rp_load": ("replace", "raise")}


def test_combinations_cross_every_reading_the_specification_s_first():
    every = combinations()
    assert len(every) == 3 * 2 * 2 * 2
    assert every[0] == {name: values[0] for name, values in READINGS.items()}
    assert len({tuple(c.items()) for c in every}) == len(every)
    assert combinations(SMALL) == [
        {"ppc_trigger": "episode", "rp_load": "replace"},
        {"ppc_trigger": "episode", "rp_load": "raise"},
        {"ppc_trigger": "failure", "rp_load": "replace"},
        {"ppc_trigger": "failure", "rp_load": "raise"}]
    with pytest.raises(ParamError, match="alpha: not one of the open choices"):
        combinations({"alpha": (0.1,)})
    with pytest.raises(ParamError, match="rp_load: values 'copy'; give some of replace, raise"):
        combinations({"rp_load": ("copy",)})


@pytest.fixture(scope="module")
def small():
    return study(seeds=3, steps=1000, ncs=(250, 1000), fig3_nc=250, workers=1,
                 progress=False, choices=SMALL)


def test_each_combination_is_paired_against_its_own_runs(small):
    """Every combination's differences are the means of the seed-by-seed differences of
    runs made here, one at a time, with that combination's readings (PPC under its trigger,
    Q-learning under none)."""
    for combo in small["combinations"]:
        p = Params(**combo["readings"])
        for i, nc in enumerate((250, 1000)):
            rewards = {l: [run(l, nc, s, 1000, params=p).total_reward for s in range(3)]
                       for l in ("q", "ppc", "rp")}
            for key in ("rp-q", "rp-ppc", "ppc-q"):
                a, b = key.split("-")
                diffs = [x - y for x, y in zip(rewards[a], rewards[b])]
                assert combo["paired"][key]["mean"][i] == statistics.mean(diffs), key
                assert combo["paired"][key]["ci95"][i] == pytest.approx(ci95(diffs))
            built = [run("rp", nc, s, 1000, params=p).rps_built for s in range(3)]
            assert combo["rps"]["mean"][i] == statistics.mean(built)
        assert [c["id"] for c in combo["claims"]] == [*JUDGED, "5"]


def test_reproduces_lists_the_combinations_where_a_claim_holds(small):
    for cid, hits in small["reproduces"].items():
        verdicts = [next(c for c in combo["claims"] if c["id"] == cid)["verdict"]
                    for combo in small["combinations"]]
        assert hits == [i for i, v in enumerate(verdicts) if v == "holds"]


def test_main_effects_average_the_combinations_of_each_value(small):
    effects = main_effects(small["combinations"], SMALL)
    combos = small["combinations"]
    for name, values in SMALL.items():
        for v in values:
            rows = [c for c in combos if c["readings"][name] == v]
            assert len(rows) == 2
            assert effects["by_choice"][name][v]["rp-q"] == [
                statistics.mean(r["paired"]["rp-q"]["mean"][i] for r in rows) for i in (0, 1)]
        overall = [statistics.mean(effects["by_choice"][name][v]["rp-q"]) for v in values]
        assert effects["spread"][name] == max(overall) - min(overall)
    fig = study_figure(small)
    assert len(fig.axes) == 2 * len(SMALL)
    assert len(fig.axes[0].get_lines()) == 2 + 1      # a line per value, and zero


def test_study_command_writes_its_three_files(tmp_path, capsys):
    out = tmp_path / "st"
    assert main(["study", "--seeds", "2", "--steps", "300", "--nc", "250", "--fig3-nc",
                 "250", "--choices", "corr_domain,rp_judge", "--workers", "1",
                 "--out", str(out)]) == 0
    data = json.loads((out / "reconstruction.json").read_text())
    assert len(data["combinations"]) == 6 and data["manifest"]["params"]
    assert data["choices"] == {"corr_domain": ["all", "visited", "path"],
                               "rp_judge": ["trial", "window"]}
    md = (out / "reconstruction.md").read_text()
    assert md.count("\n| corr_domain=") == 6 and "## Main effects" in md
    assert (out / "reconstruction.png").stat().st_size > 0
    text = capsys.readouterr().out
    assert "claim 1a  holds under" in text and "spread of RP - Q by choice" in text


def test_bad_choices_are_one_error_line(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["study", "--choices", "rp_load,alpha", "--out", str(tmp_path)])
    refused(capsys, e.value.code, "argument --choices: 'rp_load,alpha': give open choices, "
                                  "each once, of corr_domain")


@pytest.mark.parametrize("argv, part", [
    (["--seeds", "1"], "seeds=1: the study needs at least 2 seeds"),
    (["--nc", "100,100"], "nc=100,100: give each Nc once"),
    (["--set", "alpha=0.1"], "alpha=0.1: not a multiple"),
])
def test_bad_values_are_refused_before_any_work(argv, part, tmp_path, capsys):
    refused(capsys, main(["study", *argv, "--out", str(tmp_path / "o")]), part)
    assert not (tmp_path / "o" / "reconstruction.json").exists()
