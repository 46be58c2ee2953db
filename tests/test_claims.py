"""The paper's claims (``model.studies.claims``, ``python -m model claims``): the verdict rule, the
effective-policy measure, the memory ratio and the command line."""

import math
import statistics

import pytest

from model.params import Params
from model.studies import claims as cl
from model.studies.experiments import ci95

HOLDS, REFUTED, NS = cl.HOLDS, cl.REFUTED, cl.NOT_SIGNIFICANT


# --- the verdict rule -----------------------------------------------------------------------

@pytest.mark.parametrize("low, high, bound, above, expected", [
    (0.5, 3.0, 0.0, True, HOLDS),
    (1e-9, 3.0, 0.0, True, HOLDS),
    (0.0, 3.0, 0.0, True, NS),          # an interval that ends on the bound contains it
    (-3.0, 0.0, 0.0, True, NS),
    (-3.0, -1e-9, 0.0, True, REFUTED),
    (-1.0, 1.0, 0.0, True, NS),
    (-3.0, -1.0, 0.0, False, HOLDS),    # claimed below
    (1.0, 3.0, 0.0, False, REFUTED),
    (0.5, 0.5, 0.5, False, NS),         # a point on the bound
    (0.51, 0.9, 0.5, True, HOLDS),
    (0.1, 0.49, 0.5, True, REFUTED),
    (0.1, 0.49, 0.5, False, HOLDS),
])
def test_verdict_at_and_around_the_boundary(low, high, bound, above, expected):
    assert cl.verdict(low, high, bound, above) == expected


def test_verdict_refuses_an_upside_down_interval():
    with pytest.raises(ValueError, match="low above high"):
        cl.verdict(2.0, 1.0)


@pytest.mark.parametrize("parts, expected", [
    ([HOLDS] * 7, HOLDS),
    ([HOLDS] * 6 + [NS], NS),
    ([HOLDS] * 6 + [REFUTED], REFUTED),
    ([NS, REFUTED, HOLDS], REFUTED),
    ([NS], NS),
])
def test_a_claim_at_every_nc_holds_only_if_every_part_holds(parts, expected):
    assert cl.combine(parts) == expected


def test_combine_refuses_no_parts_and_unknown_verdicts():
    with pytest.raises(ValueError):
        cl.combine([])
    with pytest.raises(ValueError, match="'maybe' is not a verdict"):
        cl.combine([HOLDS, "maybe"])


def summary_of(diffs_by_key, rps):
    """A sweep summary (``sweep_summary``'s form) from per-seed values, one list per Nc."""
    ncs = list(range(100, 100 * (len(rps) + 1), 100))
    seeds = len(rps[0])
    paired = {key: {"mean": [statistics.mean(d) for d in lists],
                    "ci95": [ci95(d) for d in lists]}
              for key, lists in diffs_by_key.items()}
    return {"nc": ncs, "seeds": seeds, "paired": paired,
            "rps": {"mean": [statistics.mean(v) for v in rps], "ci95": [ci95(v) for v in rps]}}


def effective_of(learners, names=("a", "b")):
    return {"nc": 1000, "seeds": 3, "mazes": list(names), "shortest": [8, 12],
            "learners": learners}


def test_claims_from_hand_made_seeds():
    # three seeds, two Nc: rp-ppc is +10 +/- a little at both (holds); rp-q is clearly
    # negative at the second (refuted, so the claim at every Nc is refuted); ppc-q is
    # 1, 2, 3 (t interval 2 +/- 4.303/sqrt(3) = 2 +/- 2.48: contains 0)
    s = summary_of({"rp-ppc": [[9, 10, 11], [10, 10, 10]],
                    "rp-q": [[9, 10, 11], [-10, -11, -12]],
                    "ppc-q": [[1, 2, 3], [1, 2, 3]]},
                   rps=[[2, 2, 2], [1, 1, 2]])
    runs = [{"a": [True], "b": [False]}, {"a": [False, True], "b": []},
            {"a": [True], "b": [False, False]}]
    out = cl.evaluate(s, effective_of({"rp": runs, "q": runs, "ppc": runs}),
                      cl.memory_claim(), 2)
    by = {c["id"]: c for c in out}
    assert [c["id"] for c in out] == ["1a", "1b", "2", "3", "4a", "4b", "4c", "5"]
    assert [p["verdict"] for p in by["1a"]["parts"]] == [HOLDS, HOLDS]
    assert by["1a"]["verdict"] == HOLDS
    assert [p["verdict"] for p in by["1b"]["parts"]] == [HOLDS, REFUTED]
    assert by["1b"]["verdict"] == REFUTED
    ppc_q = by["2"]["parts"][0]
    assert ppc_q["mean"] == 2 and ppc_q["ci95"] == pytest.approx(4.303 / math.sqrt(3))
    assert ppc_q["verdict"] == NS and by["2"]["verdict"] == NS
    # RPs: 2, 2, 2 is exactly two (a zero-width interval inside (1.5, 2.5)); 1, 1, 2 has
    # mean 1.33 and a t interval of +/- 1.43 that straddles 1.5
    assert [p["verdict"] for p in by["3"]["parts"]] == [HOLDS, NS]
    assert by["3"]["parts"][0]["contains_2"] and by["3"]["parts"][1]["contains_2"]
    # effective policies: maze a in 3 of 3 seeds (Wilson [0.44, 1]: contains 1/2), maze b
    # met in 2 seeds, never effective
    a, b = by["4a"]["parts"]
    assert (a["effective_seeds"], a["n"], b["effective_seeds"], b["n"]) == (3, 3, 0, 2)
    assert a["verdict"] == NS and a["low"] < 0.5
    assert by["5"]["verdict"] == HOLDS and by["5"]["seeds"] is None


def test_pairing_is_what_makes_a_small_lead_hold():
    # the totals of two learners overlap wholly seed to seed, but one is ahead by exactly
    # 1 in every seed: paired, the lead holds
    a, b = [100, 400, 250, 900], [99, 399, 249, 899]
    diffs = [x - y for x, y in zip(a, b)]
    s = summary_of({"rp-ppc": [diffs], "rp-q": [diffs], "ppc-q": [diffs]}, rps=[[2, 2, 2, 2]])
    runs = [{"a": [True], "b": [False]}] * 4
    out = cl.evaluate(s, effective_of({"rp": runs, "q": runs, "ppc": runs}),
                      cl.memory_claim(), 2)
    assert out[0]["parts"][0]["verdict"] == HOLDS
    unpaired = ci95(a) + ci95(b)
    assert statistics.mean(a) - statistics.mean(b) - unpaired < 0     # unpaired: nothing


def test_two_rps_is_two_once_rounded():
    def rps_verdict(values):
        s = summary_of({k: [[1, 2, 3]] for k in ("rp-ppc", "rp-q", "ppc-q")}, [values])
        runs = [{"a": [True], "b": [False]}] * len(values)
        return cl.evaluate(s, effective_of({"rp": runs, "q": runs, "ppc": runs}),
                           cl.memory_claim(), 2)[3]["parts"][0]
    assert rps_verdict([2] * 10)["verdict"] == HOLDS
    one = rps_verdict([1] * 9 + [2])              # 1.1 +/- 0.23: below 1.5
    assert one["verdict"] == REFUTED and not one["contains_2"]
    assert rps_verdict([3] * 10)["verdict"] == REFUTED
    assert rps_verdict([1, 2] * 5)["verdict"] == NS     # 1.5 +/- 0.38


def test_wilson_interval_by_hand():
    # k = n: the upper end is 1 and the lower n / (n + z^2)
    low, high = cl.wilson(20, 20)
    assert high == 1.0 and low == pytest.approx(20 / (20 + cl.Z95 ** 2))
    low, high = cl.wilson(10, 20)
    assert low == pytest.approx(1 - high) and low == pytest.approx(0.299, abs=1e-3)
    assert cl.wilson(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        cl.wilson(3, 2)


# --- the effective-policy measure -------------------------------------------------------------

def trials_of(period_starts, lengths_by_period, successes=None):
    """Trials laid end to end from each period's start: ``(end step, length, success,
    maze)`` with the maze left 0 (the measure takes the maze from the switches)."""
    out = []
    for k, (start, lengths) in enumerate(zip(period_starts, lengths_by_period)):
        t = start
        for j, n in enumerate(lengths):
            t += n
            ok = successes[k][j] if successes else n < 100
            out.append((t, n, ok, 0))
    return out


def test_maze_periods_merge_redraws_and_drop_the_last_draw():
    switches = [(0, 2), (100, 2), (200, 0), (300, 1)]
    assert cl.maze_periods(switches, 300) == [(0, 200, 2), (200, 300, 0)]
    assert cl.maze_periods([(0, 1)], 50) == [(0, 50, 1)]


def test_effective_periods_on_hand_made_trials():
    shortest = [8, 12]
    switches = [(0, 0), (100, 1), (200, 0)]
    # period 0 (maze 0, steps 1-100): a long trial, then 5 of 8 to 10 steps (median 9 <=
    # 12): effective. Period 1 (maze 1, shortest 12): 5 of 19 (> 18): not effective.
    # Period 2 (maze 0 again): 4 good trials only: not effective (too few).
    p0 = [50, 8, 10, 9, 8, 10]
    p1 = [19] * 5
    p2 = [8] * 4
    trials = trials_of([0, 100, 200], [p0, p1, p2])
    assert sum(p0) <= 100 and sum(p1) <= 100
    assert cl.effective_periods(trials, switches, 300, shortest) == [
        (0, True), (1, False), (0, False)]
    # 5 of 18 steps is 1.5 x 12: on the limit, effective
    trials = trials_of([0, 100, 200], [p0, [18] * 5, p2])
    assert cl.effective_periods(trials, switches, 300, shortest)[1] == (1, True)


def test_effective_needs_every_last_trial_to_reach_the_goal():
    switches = [(0, 0)]
    lengths = [[8, 8, 8, 8, 8]]
    ok = cl.effective_periods(trials_of([0], lengths), switches, 100, [8])
    failed = cl.effective_periods(
        trials_of([0], lengths, successes=[[True, True, False, True, True]]),
        switches, 100, [8])
    assert ok == [(0, True)] and failed == [(0, False)]


def test_a_trial_under_way_at_the_switch_is_not_counted():
    # maze 0 to step 100, then maze 1. A 30-step trial ends at step 110: it began under
    # maze 0 and belongs to neither period. Maze 1's own trials: four of 6 steps and a 7
    # (median 6 <= 1.5 x 6): effective with the last 5; with the last 6, only if the
    # straddling trial were (wrongly) counted.
    shortest = [8, 6]
    switches = [(0, 0), (100, 1)]
    trials = [(80, 80, False, 0), (110, 30, True, 1)]
    t = 110
    for n in (6, 6, 6, 6, 7):
        t += n
        trials.append((t, n, True, 1))
    assert cl.effective_periods(trials, switches, 200, shortest) == [(0, False), (1, True)]
    # six trials asked for: maze 1 has only five of its own
    assert cl.effective_periods(trials, switches, 200, shortest, last=6) == [
        (0, False), (1, False)]
    # a trial of maze 1 that ends on the last step of its period counts
    trials.append((200, 200 - t, True, 1))
    assert cl.effective_periods(trials, switches, 200, shortest, last=6)[1] == (1, True)


def test_effective_runs_reads_real_runs():
    from model import run
    data = cl.effective_runs(2, nc=500, steps=2000, workers=1, progress=False)
    assert data["mazes"] == ["a", "b", "c", "d", "e", "f"]
    assert data["shortest"] == [8, 12, 8, 8, 6, 6]
    for learner in ("q", "ppc", "rp"):
        for seed in range(2):
            r = run(learner, 500, seed, 2000)
            expected = {name: [] for name in data["mazes"]}
            periods = cl.effective_periods(r.trials, r.switches, 2000, data["shortest"])
            for m, ok in periods:
                expected[data["mazes"][m]].append(ok)
            assert data["learners"][learner][seed] == expected
            assert len(periods) == len(cl.maze_periods(r.switches, 2000)) >= 2


# --- the memory ratio -------------------------------------------------------------------------

@pytest.mark.parametrize("params, rps", [(Params(), 2), (Params(rows=4, cols=4,
                                                                 mmrl_modules=3), 1)])
def test_memory_ratio_from_the_parameter_sizes(params, rps):
    n, a = params.n_states, 4
    rp_words = n * a + rps * n                      # Q-table and the RPs used
    predictors = params.mmrl_modules * n * a * n    # P_i(s'|s,a)
    mmrl_q = params.mmrl_modules * n * a
    mmrl_bits = 64 * (predictors + mmrl_q + params.mmrl_modules) + 31 + params.state_bits + 2
    rows = cl.memory_claim(params, rps)
    assert [(r["rp"], r["mmrl"]) for r in rows[:2]] == [(rp_words, predictors),
                                                       (rp_words, predictors + mmrl_q)]
    assert rows[2]["mmrl"] == mmrl_bits
    assert rows[0]["ratio"] == cl.Fraction(rp_words, predictors)
    if params == Params():
        assert rows[0]["ratio"] == cl.Fraction(1, 100)      # the paper's 150 / 15,000


def test_memory_claim_refuted_when_mmrl_is_small():
    # one MMRL module on a 2x2 grid: 2 x 2 x 4 x 4 = 64 predictor entries against the RP
    # system's 16 + 4: far more than 1/100
    p = Params(rows=2, cols=2, mmrl_modules=1)
    s = summary_of({k: [[1, 2, 3]] for k in ("rp-ppc", "rp-q", "ppc-q")}, [[1, 1, 1]])
    runs = [{"a": [True], "b": [False]}] * 3
    out = cl.evaluate(s, effective_of({"rp": runs, "q": runs, "ppc": runs}),
                      cl.memory_claim(p, 1), 1)
    assert out[-1]["verdict"] == REFUTED
    assert out[-1]["parts"][0]["measured"] == "20 / 64 = 1/3"
