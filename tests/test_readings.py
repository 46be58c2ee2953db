"""The paper's open choices (Params.READINGS): each reading's rule, driven through small
scripted observation sequences as in test_learner, the lockstep batch equal to the scalar
learner under each, and the core refusing all but the specification's."""

import pytest

from hdl.core.learner_core import check_params
from model import Params, run
from model.engine.batch import run_many
from model.learner import HOLD, LEARN, TRY
from model.params import READINGS, ParamError
from test_batch import _check_runs
from test_learner import PI, START, end, events, make, set_policy, store, walk


def test_ppc_at_every_failure_fires_again_within_the_episode():
    once, every = make("ppc"), make("ppc", ppc_trigger="failure")
    for lr in (once, every):
        end(lr, False)
        end(lr, False)
        assert events(lr, False) == {"detect", "ppc"}
    assert events(once, False) == set() and events(every, False) == {"ppc"}
    assert events(every, False) == {"ppc"} and every.in_episode


def test_raise_load_keeps_the_table_and_lifts_the_rp_s_actions():
    lr = make(rp_load="raise")
    rp = [(s + 1) % 4 for s in range(25)]
    store(lr, rp)
    load = lr.arith.load
    for s in range(25):                    # values above and below q_load
        lr.q[4 * s:4 * s + 4] = [load + 5 * s, load // 2, 7, -3]
    end(lr, False)
    end(lr, False)
    before = list(lr.q)
    assert events(lr, False) == {"detect", "load"}
    changed = [i for i in range(100) if lr.q[i] != before[i]]
    # only the RP's entries moved, and each to q_load from below (the TD write of the
    # step aside: it lands on the previous decision's entry, at START)
    assert all(i // 4 == START or i % 4 == rp[i // 4] for i in changed), changed
    for s in range(25):
        if s != START:
            assert lr.q[4 * s + rp[s]] == max(before[4 * s + rp[s]], load)
    assert lr.mode == TRY


def test_replace_load_clears_the_table():
    lr = make()
    store(lr, [2] * 25)
    lr.q = [123] * 100
    end(lr, False)
    end(lr, False)
    assert events(lr, False) == {"detect", "load"}
    assert all(lr.q[4 * s + a] == (lr.arith.load if a == 2 else 0)
               for s in range(25) for a in range(4))


def test_window_judge_waits_for_k_trials_under_the_rp():
    for outcomes, verdict in (((True, False, True), "accept"),
                              ((False, True, False), "reject")):
        lr = make(rp_judge="window")
        store(lr, [1] * 25, [3] * 25)
        end(lr, False)
        end(lr, False)
        assert "load" in events(lr, False)
        for ok in outcomes[:-1]:
            assert events(lr, ok) == set() and lr.mode == TRY
        got = events(lr, outcomes[-1])
        assert verdict in got
        assert lr.mode == (HOLD if verdict == "accept" else TRY)   # rejected: the next RP


def test_trial_judge_decides_on_the_first_trial():
    lr = make()
    store(lr, [1] * 25)
    end(lr, False)
    end(lr, False)
    assert "load" in events(lr, False)
    assert events(lr, True) == {"accept"} and lr.mode == HOLD


def _learned(lr, last_trial):
    """S successful trials in learn mode with greedy policy PI, the last one walking
    ``last_trial``; returns the events of the last."""
    for _ in range(lr.params.success_run - 1):
        set_policy(lr, PI)
        events(lr, True)
    walk(lr, last_trial)
    set_policy(lr, PI)
    return events(lr, True)


@pytest.mark.parametrize("domain, outcome", [("all", "add"), ("path", "eliminate"),
                                             ("visited", "eliminate")])
def test_correlation_on_the_domain_of_the_reading(domain, outcome):
    """A stored RP that agrees with the learned policy only on the states the learner went
    through (START and 1, 2, 3): far from it over the grid, the same on the trial's path and
    on the states decided in since learning began."""
    path = [1, 2, 3]
    kept = {START, *path}
    lr = make(corr_domain=domain)
    other = [a if s in kept else (a + 1) % 4 for s, a in enumerate(PI)]
    store(lr, other)
    lr.mode = LEARN
    lr.learn_seen = [False] * 25           # a learning episode beginning now
    assert _learned(lr, path) == {outcome}
    assert lr.n_rps == (2 if outcome == "add" else 1)


def test_the_learning_episode_s_states_begin_anew_on_falling_back_to_learning():
    lr = make(corr_domain="visited")
    store(lr, [1] * 25)
    walk(lr, [5, 6])                       # in HOLD: not a learning episode's states
    end(lr, False)
    end(lr, False)
    assert "load" in events(lr, False)
    assert events(lr, False) == {"reject"} and lr.mode == LEARN
    assert [s for s in range(25) if lr.learn_seen[s]] == [START]   # this step's decision
    walk(lr, [7])
    assert [s for s in range(25) if lr.learn_seen[s]] == [7, START]
    lr.learn_seen = [False] * 25
    assert lr.correlation_domain() == [True] * 25    # an empty set counts as every state


NON_DEFAULT = [(name, v) for name, values in READINGS.items() for v in values[1:]]


@pytest.mark.parametrize("name, value", NON_DEFAULT)
def test_batch_is_the_scalar_model_under_each_reading(name, value, tier):
    steps = tier.pick(quick=4000, long=20000)
    params = Params(**{name: value})
    tasks = [(l, nc, s) for l in ("ppc", "rp") for nc in (250, 1000) for s in range(3)]
    _check_runs(tasks, steps, "fixed", params)
    # the reading is exercised: some run differs from the specification's reading
    here, _, _ = run_many(tasks, steps, params=params, trace=True)
    spec, _, _ = run_many(tasks, steps, trace=True)
    assert any(here.records(i) != spec.records(i) for i in range(len(tasks))), name


def test_every_reading_at_once_in_float_too():
    params = Params(**{name: v for name, v in NON_DEFAULT if v != "visited"})
    tasks = [("rp", nc, s) for nc in (250, 1000) for s in range(2)]
    _check_runs(tasks, 3000, "float", params)
    assert run("rp", 250, 0, 500, "float", params).steps == 500


def test_a_reading_outside_its_values_is_refused_by_name():
    with pytest.raises(ParamError, match=r"corr_domain='near': must be one of all, "
                                         r"visited, path"):
        Params(corr_domain="near")
    assert Params(rp_judge="window", rp_load="raise").readings() == \
        {"rp_load": "raise", "rp_judge": "window"}
    assert Params().readings() == {}


@pytest.mark.parametrize("name, value", NON_DEFAULT)
def test_the_core_refuses_the_model_s_readings(name, value):
    with pytest.raises(ParamError, match=rf"{name}='{value}': the core implements the "
                                         rf"specification's reading"):
        check_params(Params(**{name: value}))
    check_params(Params())
