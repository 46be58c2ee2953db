import pytest

from model import Learner, Params, ParamError, World, run


def test_defaults_are_valid_and_derived_values():
    p = Params().check_fixed()
    assert p.n_states == 25 and p.state_bits == 5
    assert p.rate_count_threshold == 2      # R < 0.5 of 3 trials: at most one success
    assert p.corr_match_threshold == 15     # c < 0.6 of 25 states: at most 14 matches
    assert p.epsilon_count == 1 and p.random_bits == 8
    assert p.fixed_coefficient("alpha") == 32 and p.fixed_coefficient("gamma") == 224


@pytest.mark.parametrize("changes, field", [
    ({"gamma": 1.0}, "gamma=1.0"),
    ({"gamma": 1.5}, "gamma=1.5"),
    ({"alpha": 0}, "alpha=0"),
    ({"rate_window": 0}, "rate_window=0"),
    ({"rate_threshold": 0}, "rate_threshold=0"),
    ({"q_width": 8, "q_frac": 7}, "q_width=8"),
    ({"q_frac": -1}, "q_frac=-1"),
    ({"epsilon": 0.1}, "epsilon=0.1"),
    ({"success_run": 0}, "success_run=0"),
    ({"visit_threshold": 1.5}, "visit_threshold=1.5"),
    ({"corr_threshold": 1.2}, "corr_threshold=1.2"),
    ({"rounding": "up"}, "rounding='up'"),
    ({"alpha": float("nan")}, "alpha=nan"),
])
def test_impossible_values_are_refused_by_name(changes, field):
    with pytest.raises(ParamError, match=field.replace("(", r"\(").replace(".", r"\.")):
        Params(**changes)


def test_fixed_mode_refuses_inexact_constants():
    p = Params(alpha=0.1)
    Learner(p, "q", "float")  # float mode can hold it
    with pytest.raises(ParamError, match=r"alpha=0\.1: not a multiple of 2\*\*-8"):
        Learner(p, "q", "fixed")
    with pytest.raises(ParamError, match="q_load=0.3"):
        Params(q_load=0.3).check_fixed()


def test_bad_run_arguments():
    with pytest.raises(ParamError, match="learner 'sarsa'"):
        Learner(Params(), "sarsa")
    with pytest.raises(ParamError, match="arithmetic mode 'double'"):
        Learner(Params(), "q", "double")
    with pytest.raises(ParamError, match="nc=0"):
        World(0)
    with pytest.raises(ParamError, match="steps=0"):
        run("q", steps=0)
    with pytest.raises(ParamError, match="unknown parameter"):
        Params().replace(lr=0.5)


def test_parse_assignment():
    assert Params.parse_assignment("alpha=0.25") == ("alpha", 0.25)
    assert Params.parse_assignment("rate_window=5") == ("rate_window", 5)
    with pytest.raises(ParamError, match="not a valid int"):
        Params.parse_assignment("rate_window=x")
    with pytest.raises(ParamError, match="expected NAME=VALUE"):
        Params.parse_assignment("speed=3")
