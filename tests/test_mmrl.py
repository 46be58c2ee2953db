"""Doya's MMRL (model/mmrl.py): responsibilities, the one-module case, a scripted maze
switch, determinism, the batch engine, parameters, and its place in the experiments."""

import numpy as np
import pytest

from model import Learner, Params, ParamError, World, default_mazes, run
from model.__main__ import main
from model.mmrl import MMRL, run_batch
from model.studies.experiments import fig4, memory_table, memory_totals

MAZES = {m.name: m for m in default_mazes()}


def drive(lr, maze, obs, steps):
    """Step ``lr`` through ``steps`` moves in ``maze`` from observation ``obs`` (entering the
    goal ends the trial at the start). Returns the next observation and, per move, the state,
    the action, the observation it led to and the responsibilities after the learner took
    that observation (the last move's are not known yet: None)."""
    moves = []
    for _ in range(steps):
        a = lr.step(*obs)
        if moves:
            moves[-1][3] = lr.lam.copy()
        s2 = maze.move(obs[0], a)
        nxt = (maze.start, 1, True) if s2 == maze.goal else (s2, 0, False)
        moves.append([obs[0], a, nxt, None])
        obs = nxt
    return obs, moves


def know(lr, i, maze):
    """Set module ``i``'s predictor to ``maze``'s transitions (the floor elsewhere)."""
    f, n = lr.params.mmrl_floor, lr.params.n_states
    for s in range(n):
        for a in range(4):
            lr.pred[i, s, a] = f
            lr.pred[i, s, a, maze.move(s, a)] = 1 - (n - 1) * f


def test_responsibilities_are_positive_and_sum_to_one():
    r = run("mmrl", nc=250, seed=3, steps=3000, mode="float", trace=True)
    lams = np.array(r.final.responsibility_records)
    assert lams.shape == (3000, 6)
    assert np.all(lams > 0)
    assert np.allclose(lams.sum(axis=1), 1, rtol=0, atol=1e-12)
    assert np.allclose(r.final.pred.sum(axis=3), 1, rtol=0, atol=1e-12)


def test_one_module_is_q_learning_with_a_learned_model():
    """M = 1: responsibility 1 throughout, the actions and Q-table of the float ``q``
    learner, and a predictor that has learned every transition it saw."""
    p = Params(mmrl_modules=1)
    maze = MAZES["a"]
    world_q, world_m = World(10 ** 6, 0, mazes=[maze]), World(10 ** 6, 0, mazes=[maze])
    q, m = Learner(p, "q", "float", seed=5), MMRL(p, seed=5, trace=True)
    obs_q, obs_m = world_q.observe(), world_m.observe()
    for _ in range(5000):
        a_q, a_m = q.step(*obs_q), m.step(*obs_m)
        assert a_q == a_m
        obs_q, obs_m = world_q.step(a_q), world_m.step(a_m)
    assert m.q == q.q
    assert m.qs[0].ravel().tolist() == q.q
    assert set(lam for (lam,) in m.responsibility_records) == {1.0}
    pred = m.pred[0]
    recs = m.records
    seen = {(x[2], x[5]) for x, y in zip(recs, recs[1:]) if not y[4]}     # state, action, end
    assert len(seen) > 20
    for s, a in seen:
        assert pred[s, a].argmax() == maze.move(s, a)


def test_one_predictor_step_by_hand():
    p = Params(mmrl_modules=2, mmrl_init_noise=0.0)
    lr = MMRL(p, seed=0)
    a = lr.step(12, 0, False)
    know(lr, 0, MAZES["a"])                  # module 0 knows maze a; module 1 is uniform
    s1 = MAZES["a"].move(12, a)
    lr.step(s1, 0, False)
    lik = np.array([1 - 24 * p.mmrl_floor, 1 / 25])
    lam = 0.5 ** p.mmrl_rho * lik
    lam /= lam.sum()
    assert lr.lam == pytest.approx(lam, rel=1e-12)
    k = p.mmrl_eta * lam[1]
    expect = np.full(25, (1 - k) / 25)
    expect[s1] += k
    assert lr.pred[1, 12, a] == pytest.approx(expect, rel=1e-12)


def test_a_trial_end_is_not_a_transition():
    p = Params(mmrl_modules=3)
    lr = MMRL(p, seed=2)
    a0 = lr.step(12, 0, False)
    a1 = lr.step(13, 0, False)
    before = lr.pred.copy(), lr.lam.copy(), lr.qs.copy()
    lr.step(20, 1, True)                     # the start of the next trial, not 13 + a1
    assert np.array_equal(lr.pred, before[0])
    assert np.array_equal(lr.lam, before[1])
    dq = lr.qs[:, 13, a1] - before[2][:, 13, a1]
    assert dq == pytest.approx(p.alpha * before[1] * (1 - before[2][:, 13, a1]), rel=1e-12)
    assert a0 in range(4)


def test_a_scripted_switch_moves_responsibility_within_a_few_steps():
    """Two modules that know mazes a and d. After 500 steps in a the robot is moved to d,
    then back to a, then to d again: each time the right module's responsibility exceeds
    0.99 by the second move that tells the two mazes apart (the other moves carry no
    evidence: the robot may wander a while before it makes one)."""
    lr = MMRL(Params(mmrl_modules=2), seed=1)
    a, d = MAZES["a"], MAZES["d"]
    know(lr, 0, a)
    know(lr, 1, d)
    obs, moves = drive(lr, a, (a.start, 0, False), 500)
    assert min(m[3][0] for m in moves[-100:-1]) > 0.5
    for maze, other, right in ((d, a, 1), (a, d, 0), (d, a, 1)):
        obs, moves = drive(lr, maze, obs, 100)
        telling = [t for t, (s, act, nxt, _) in enumerate(moves[:-1])
                   if not nxt[2] and maze.move(s, act) != other.move(s, act)]
        first = next(t for t, m in enumerate(moves[:-1]) if m[3][right] > 0.99)
        assert first in telling[:2], (maze.name, first, telling[:3])
        assert moves[-2][3][right] > 0.5


def test_same_seed_same_trace():
    def trace(seed):
        r = run("mmrl", nc=100, seed=seed, steps=2000, mode="float", trace=True)
        return r.records, r.final.responsibility_records, r.total_reward

    one, two = trace(4), trace(4)
    assert one == two
    assert trace(5)[0] != one[0]


def test_batch_runs_are_the_single_runs():
    tasks = [(100, 0), (250, 1), (1000, 2), (250, 3)]
    worlds = run_batch(tasks, steps=3000)
    for (nc, seed), w in zip(tasks, worlds):
        r = run("mmrl", nc, seed, 3000, "float")
        assert (w.total_reward, w.trials) == (r.total_reward, r.trials)


def test_mmrl_has_no_fixed_mode():
    with pytest.raises(ParamError, match="learner 'mmrl' with mode='fixed'"):
        run("mmrl", steps=10, mode="fixed")
    assert run("mmrl", steps=10, mode="float").learner == "mmrl"


@pytest.mark.parametrize("changes, field", [
    ({"mmrl_modules": 0}, "mmrl_modules=0"),
    ({"mmrl_modules": 2.0}, "mmrl_modules=2.0"),
    ({"mmrl_rho": 1.5}, "mmrl_rho=1.5"),
    ({"mmrl_rho": -0.1}, "mmrl_rho=-0.1"),
    ({"mmrl_eta": 0}, "mmrl_eta=0"),
    ({"mmrl_eta": 1.5}, "mmrl_eta=1.5"),
    ({"mmrl_floor": 0.0}, "mmrl_floor=0.0"),
    ({"mmrl_floor": 0.04}, "mmrl_floor=0.04"),
    ({"mmrl_init_noise": -1.0}, "mmrl_init_noise=-1.0"),
    ({"mmrl_init_noise": float("nan")}, "mmrl_init_noise=nan"),
])
def test_impossible_mmrl_values_are_refused_by_name(changes, field):
    with pytest.raises(ParamError, match=field.replace(".", r"\.")):
        Params(**changes)


def test_parse_assignment_of_mmrl_fields():
    assert Params.parse_assignment("mmrl_modules=3") == ("mmrl_modules", 3)
    assert Params.parse_assignment("mmrl_rho=0.8") == ("mmrl_rho", 0.8)


def test_memory_counts_mmrl_arrays():
    p = Params()
    table = memory_table(p, {"rp": 2})
    rows = {name: (w, b) for name, w, b in table["mmrl"]}
    assert rows["transition predictors"] == (6 * 25 * 4 * 25, 64)   # the paper's 15,000
    assert rows["Q-tables"] == (600, 64)
    assert rows["responsibilities"] == (6, 64)
    totals = memory_totals(table)
    assert totals["mmrl"]["data_words"] == 15600
    assert totals["rp"]["data_words"] == 150
    assert totals["mmrl"]["bits"] == 64 * (15000 + 600 + 6) + 31 + 7
    one = {name: w for name, w, _ in memory_table(Params(mmrl_modules=1))["mmrl"]}
    assert one["transition predictors"] == 2500


def test_fig4_has_mmrl():
    data = fig4(ncs=(250, 1000), seeds=2, steps=2000, workers=2, progress=False)
    v = data["learners"]["mmrl"]
    assert set(data["learners"]) == {"q", "ppc", "rp", "mmrl"}
    assert v["mode"] == "float" and data["learners"]["rp"]["mode"] == "fixed"
    for j, nc in enumerate((250, 1000)):
        rewards = [run("mmrl", nc, s, 2000, "float").total_reward for s in range(2)]
        assert v["mean"][j] == sum(rewards) / 2
        assert v["oracle_fraction"][j] == pytest.approx(v["mean"][j] / data["oracle"][j])
    assert v["rps"] == [0, 0]


def test_run_command_runs_mmrl(tmp_path, capsys):
    path = tmp_path / "t.tsv"
    assert main(["run", "--learner", "mmrl", "--mode", "float", "--steps", "300",
                 "--trace", str(path)]) == 0
    assert len(path.read_text().splitlines()) == 301
    assert main(["run", "--learner", "mmrl", "--steps", "10"]) == 2
    assert "mode='float'" in capsys.readouterr().err


def test_memory_command_prints_the_ratio(capsys):
    assert main(["memory", "--out", ""]) == 0
    out = capsys.readouterr().out
    assert "| mmrl | transition predictors | 15000 | 64 | 960000 |" in out
    assert "RP system / MMRL" in out


def test_mmrl_diagnostics():
    from model.studies.experiments import mmrl_modules, mmrl_sensitivity
    sens = mmrl_sensitivity(ncs=(250,), seeds=2, steps=2000, workers=2, progress=False,
                            grid={"mmrl_modules": (1, 3)})
    assert sens["sweeps"]["mmrl_modules"][1] == sens["q"]     # one module: Q-learning
    mods = mmrl_modules(ncs=(250,), seeds=2, steps=2000, params=Params(mmrl_modules=1),
                        workers=1)
    assert mods["distinct_owners"] == [1] and mods["owner_responsibility"] == [1.0]
    assert mods["reward"] == sens["q"] and mods["mazes_met"][0] >= 1
