"""The sweeps, studies and golden traces on each engine (--engine compiled|batch|scalar):
the same results whichever runs them."""

import pytest

from model import Params, run
from model.__main__ import main
from model.maze import parse_mazes
from model.params import ParamError
from model.studies.sweep import ENGINES, check_engine, engine_run, sweep, trial_runs


def test_a_sweep_is_the_same_on_every_engine():
    learners = ("q", "ppc", "rp", "mmrl", "oracle")
    got = {e: sweep(learners, (100, 1000), 2, 1500, progress=False, workers=w, engine=e)
           for e, w in (("compiled", 1), ("batch", 1), ("scalar", 1))}
    assert got["compiled"] == got["batch"] == got["scalar"]
    assert got["compiled"][("rp", 100)][0] == (run("rp", 100, 0, 1500).total_reward,
                                               run("rp", 100, 0, 1500).rps_built)


def test_a_format_too_wide_for_the_batch_runs_on_the_compiled_engine():
    wide = Params(q_width=32, q_frac=30, coef_frac=16, alpha=0.5, gamma=0.9375)
    res = sweep(("q", "rp"), (100,), 2, 1500, params=wide, progress=False, workers=1)
    assert res[("q", 100)][1] == (run("q", 100, 1, 1500, params=wide).total_reward, 0)
    assert res == sweep(("q", "rp"), (100,), 2, 1500, params=wide, progress=False,
                        workers=1, engine="scalar")


def test_trial_runs_are_the_same_on_the_compiled_engine():
    tasks = [(l, nc, s) for l in ("q", "rp") for nc in (500, 700) for s in (0, 1)]
    assert trial_runs(tasks, 3000, workers=2, engine="compiled") == \
        trial_runs(tasks, 3000, workers=1, engine="batch")


def test_fig3_and_detection_use_the_engine(monkeypatch):
    from model.studies import sweep as sweep_module
    from model.studies.experiments import detection_cost, fig3
    got = {}
    for engine in ("compiled", "scalar"):
        monkeypatch.setattr(sweep_module, "ENGINE", engine)
        got[engine] = (fig3(steps=3000), detection_cost(250, 2, 3000))
    assert got["compiled"] == got["scalar"]
    assert engine_run("rp", 250, 1, 500).final.__class__.__name__ == "Learner"


def test_golden_records_are_the_same_on_both_engines():
    from sim.tracefile import golden_records
    mazes = parse_mazes("maze a\nS . .\n. # .\n. . G\nmaze b\nS . #\n. . .\n# . G\n")
    p = Params(rows=3, cols=3, trial_limit=20, rp_slots=2, success_run=2)
    for kind, nc, seed in (("rp", 30, 2), ("ppc", 7, -1), ("q", 1, 5)):
        want, world = golden_records(p, kind, nc, seed, 1500, mazes, engine="scalar")
        got, run_ = golden_records(p, kind, nc, seed, 1500, mazes, engine="compiled")
        assert (got == want).all() and got.dtype == want.dtype
        assert run_.switches == world.switches and run_.trials == world.trials
        assert run_.total_reward == world.total_reward


def test_an_engine_outside_the_three_is_refused():
    assert check_engine(None) in ENGINES
    with pytest.raises(ParamError, match="engine 'fast': must be one of compiled, batch"):
        check_engine("fast")


def test_the_command_line_takes_the_engine(capsys):
    assert main(["run", "--steps", "500", "--engine", "scalar"]) == 0
    scalar = capsys.readouterr().out
    assert main(["run", "--steps", "500"]) == 0
    assert capsys.readouterr().out == scalar
    with pytest.raises(SystemExit) as stop:
        main(["run", "--engine", "fast"])
    assert stop.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and "fast" in err[0]
