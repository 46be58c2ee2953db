"""The constrained-random regression: its quick tier on the generated Verilog, the shrinker,
the replayable configuration files, and a divergence caught, shrunk and replayed."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from model.params import ParamError
from sim.config import CosimConfig, FILE_FORMAT
from sim.coverage import REQUIRED, UNREACHABLE
from sim.regress import coverage_table, draw, regress
from sim.regress_draw import maze_text, random_maze
from sim.shrink import shrink

#: The seed of the regression's tiers: its first 30 configurations reach every required
#: bin, its first 7 (two builds: the plain and the resets focus) the bins below.
QUICK_SEED = 6
QUICK_BINS = ("event_detect", "event_load", "event_accept", "event_reject", "event_add",
              "event_eliminate", "event_ppc", "rp_memory_full", "rp_memory_wraps", "tie_2",
              "tie_3", "tie_4", "explore", "random_observations", "reset_in_CLEAR",
              "reset_in_LOAD", "reset_in_PPC", "reset_in_CORRELATE", "reset_in_ADD")


def test_quick_regression_on_the_generated_verilog(tmp_path, tier):
    n = tier.pick(quick=7, long=30)
    s = regress(n=n, seed=QUICK_SEED, out=tmp_path, jobs=2, log=lambda m: None)
    assert (s["configs"], s["divergences"], s["generator_errors"]) == (n, 0, 0), \
        s["failures"]
    assert s["bins_missed"] == [b for b in REQUIRED if not s["coverage"].get(b)]
    if tier.long:
        assert s["bins_missed"] == [], s["coverage"]
        assert all(s["coverage"][b] > 0 for b in REQUIRED)
    else:
        assert all(s["coverage"].get(b) for b in QUICK_BINS), s["coverage"]
    assert set(UNREACHABLE) <= set(s["coverage"])
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved == json.loads(json.dumps(s))
    assert saved["manifest"]["command"].startswith("python -m sim.regress")
    assert saved["manifest"]["version"]
    assert saved["steps"] > 1000 * n and saved["wall_s"] > 0
    table = coverage_table(s)
    assert all(f"`{b}` {s['coverage'].get(b, 0):,}" in table for b in REQUIRED)
    assert "`saturate_bottom` 0 (unreachable)" in table


def test_draws_are_deterministic_valid_and_cover_the_parameters():
    a, errors = draw(200, 11, "runs")
    b, _ = draw(40, 11, "runs")         # the same seed draws the same, however many
    assert a[:len(b) - 1] == b[:-1] and errors == 0
    configs = [c for _, group in a for c in group]
    assert len(configs) == 200
    for _, group in a:      # a group shares its parameters (one build)
        assert len({json.dumps(c.params, sort_keys=True) for c in group}) == 1
    params = [c.make_params() for c in configs]
    for p in params:
        p.check_fixed()
        assert p.rp_slots >= 1
    sizes = {p.n_states for p in params}
    assert min(sizes) <= 6 and max(sizes) >= 120
    assert {p.rounding for p in params} == {"nearest", "floor"}
    assert min(p.q_width for p in params) <= 3 and max(p.q_width for p in params) >= 30
    assert min(c.seed for c in configs) < 0 < max(c.seed for c in configs)
    assert {c.learner for c in configs} == {"q", "ppc", "rp"}
    assert any(c.nc == 1 for c in configs) and any(p.trial_limit == 1 for p in params)
    assert any(c.mazes and c.mazes.count("maze ") == 8 for c in configs)


def test_random_mazes_are_solvable_and_round_trip_through_the_file_format():
    import random
    from model.maze import parse_mazes
    rng = random.Random(3)
    for rows, cols in ((2, 2), (3, 7), (16, 16)):
        mazes = [random_maze(rng, f"m{i}", rows, cols, 0.4) for i in range(8)]
        back = parse_mazes(maze_text(mazes), rows=rows, cols=cols)
        assert back == tuple(mazes)
        assert all(m.shortest_path_length() is not None for m in back)


BIG = CosimConfig(learner="rp", nc=40, seed=-5, steps=3000, stalls=True,
                  action_receiver="stretches", trace_receiver="toggle",
                  params={"q_width": 7, "q_frac": 5, "rp_slots": 3, "coef_frac": 4,
                          "alpha": 0.25, "gamma": 0.5},
                  resets=[{"after": 10, "in": "ANY"}, {"after": 5, "in": "RUN"}])


def test_shrink_keeps_what_the_failure_needs_and_drops_the_rest():
    # a stand-in for a simulation: fails past step 300 when q_width is 7
    calls = []

    def run(cfg):
        calls.append(cfg)
        fails = cfg.steps > 300 and cfg.params.get("q_width") == 7
        return 300 if fails else None

    small, runs, kept = shrink(BIG, run, failed_at=300, budget=100)
    assert runs == len(calls) and runs < 100
    assert small.steps == 301 and small.resets == [] and not small.stalls
    assert (small.action_receiver, small.trace_receiver) == (None, None)
    assert small.nc == 301
    # q_frac stays (5 fits q_width 7, the default 22 does not); the rest at its default
    assert small.params == {"q_width": 7, "q_frac": 5}
    assert kept[0] == "steps up to the failure and one more"


def test_shrink_stops_at_its_budget():
    small, runs, _ = shrink(BIG, lambda cfg: 10, failed_at=None, budget=3)
    assert runs == 3 and small != BIG


def test_config_files_round_trip_and_bad_ones_are_refused_clearly(tmp_path):
    path = tmp_path / "c.json"
    BIG.write(str(path), {"why": "a test"})
    doc = json.loads(path.read_text())
    assert doc["format"] == FILE_FORMAT and doc["about"] == {"why": "a test"}
    assert CosimConfig.read(str(path)) == BIG
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ParamError, match="bad.json: not JSON"):
        CosimConfig.read(str(bad))
    bad.write_text(json.dumps({"config": {}}))
    with pytest.raises(ParamError, match="not a cosimulation config"):
        CosimConfig.read(str(bad))
    bad.write_text(json.dumps({"format": FILE_FORMAT, "config": {"stepz": 3}}))
    with pytest.raises(ParamError, match=r"unknown fields \['stepz'\]"):
        CosimConfig.read(str(bad))
    with pytest.raises(ParamError, match="cannot read config file"):
        CosimConfig.read(str(tmp_path / "missing.json"))


def test_configs_that_cannot_run_are_refused_with_the_reason():
    with pytest.raises(ParamError, match="the default mazes are 5x5"):
        CosimConfig(params={"rows": 4, "cols": 6})
    with pytest.raises(ValueError, match="mazes:6: maze .a. has more than 4 rows"):
        CosimConfig(params={"rows": 4}, mazes="maze a\n" + "S....\n...G.\n" + ".....\n" * 3)
    with pytest.raises(ParamError, match=r"resets\[0\]"):
        CosimConfig(resets=[{"after": 3, "in": "NOWHERE"}])
    with pytest.raises(ParamError, match="p_end=2"):
        CosimConfig(random_observations={"seed": 1, "p_end": 2})


def test_a_divergence_is_caught_shrunk_and_replayed(tmp_path):
    # the model's record corrupted at step 40 of configuration 1: the regression must
    # report it, shrink it and write a file that make sim CONFIG=... replays, failing
    # (one shrinking run, the steps cut to the failure: it keeps the build)
    s = regress(n=2, seed=QUICK_SEED, out=tmp_path, jobs=1, shrink_budget=1,
                inject={1: 40}, log=lambda m: None)
    assert s["divergences"] == 1
    (entry,) = s["failures"]
    assert entry["config"] == 1 and "first mismatch at step 40" in entry["failure"]
    repro = CosimConfig.read(entry["reproducer"])
    assert repro.corrupt_step == 40 and repro.steps == 41
    about = json.loads(Path(entry["reproducer"]).read_text())["about"]
    assert about["simplifications"][0] == "steps up to the failure"
    out = tmp_path / "replay"
    done = subprocess.run([sys.executable, "-m", "sim", "--config", entry["reproducer"],
                           "--sim", "icarus", "--out", str(out)],
                          capture_output=True, text=True)
    assert done.returncode == 1, done.stderr[-2000:]
    assert "MISMATCH: first mismatch at step 40" in done.stderr
    assert json.loads((out / "summary.json").read_text())["steps"] == 41
