"""Detection, RP selection, acceptance, addition, elimination and PPC, driven through small
scripted observation sequences."""

import pytest

from model.learner import HOLD, LEARN, TRY, Learner, ObservationError, select_action
from model.params import Params
from model.trace import Event

START = 20


def make(kind="rp", **changes):
    lr = Learner(Params(**changes), kind, "fixed", seed=1)
    lr.step(START, 0, False)        # the first observation updates nothing
    return lr


def walk(lr, states):
    for s in states:
        lr.step(s, 0, False)


def end(lr, success):
    lr.step(START, int(success), True)
    return lr.records[-1] if lr.tracing else None


def events(lr, success):
    before = list(lr.event_counts)
    end(lr, success)
    return {name for i, name in enumerate(Event.NAMES) if lr.event_counts[i] > before[i]}


def store(lr, *policies):
    for i, pi in enumerate(policies):
        lr.rp[i] = list(pi)
    lr.n_rps = len(policies)
    lr.write_slot = len(policies) % lr.params.rp_slots
    lr.cursor = len(policies) - 1
    lr.mode = HOLD


def loaded(lr, pi):
    one = lr.arith.load
    return all(lr.q[4 * s + a] == (one if a == pi[s] else 0)
               for s in range(25) for a in range(4))


def test_first_observation_updates_nothing():
    lr = Learner(Params(), "rp", "fixed", seed=0, trace=True)
    lr.step(3, 1, True)
    assert lr.records[0][10] == 0          # q_write
    assert all(v == 0 for v in lr.q) and lr.rate.filled == 0


def test_detection_needs_k_trials_and_fewer_than_rg_successes():
    lr = make("ppc")
    assert events(lr, False) == set()
    assert events(lr, True) == set()
    assert events(lr, False) == {"detect", "ppc"}     # 1 of 3 < 0.5
    lr = make("ppc")
    for outcome in (True, True, False, True, True, False):   # never fewer than 2 of 3
        assert events(lr, outcome) == set()


def test_q_learner_never_detects():
    lr = make("q")
    for _ in range(20):
        assert events(lr, False) == set()


def test_rps_are_tried_newest_next_with_wrap_then_learning():
    lr = make()
    rps = [[0] * 25, [1] * 25, [2] * 25]
    store(lr, *rps)                        # cursor on slot 2, the newest
    end(lr, False)
    end(lr, False)
    assert events(lr, False) == {"detect", "load"}
    assert lr.cursor == 0 and lr.mode == TRY and loaded(lr, rps[0])
    assert lr.rate.filled == 0             # R cleared on load
    assert events(lr, False) == {"reject", "load"}
    assert lr.cursor == 1 and loaded(lr, rps[1])
    assert events(lr, False) == {"reject", "load"}
    assert lr.cursor == 2 and loaded(lr, rps[2])
    assert events(lr, False) == {"reject"}
    assert lr.mode == LEARN and lr.cursor == 2
    # learning from the last loaded RP; PPC waits for R (cleared at the last load, the
    # rejected trial its first outcome) to fall below Rg again
    assert events(lr, False) == set()
    assert events(lr, False) == {"ppc"}
    assert events(lr, False) == set()      # at most once per detection episode


def test_success_under_a_loaded_rp_accepts_it():
    lr = make()
    store(lr, [1] * 25, [3] * 25)
    for _ in range(2):
        end(lr, False)
    assert "load" in events(lr, False)
    assert lr.cursor == 0
    assert events(lr, True) == {"accept"}
    assert lr.mode == HOLD
    # no addition after an accepted RP, however long it succeeds
    for _ in range(15):
        assert events(lr, True) == set()
    assert lr.n_rps == 2


def set_policy(lr, pi):
    lr.q = [0] * 100
    for s, a in enumerate(pi):
        lr.q[4 * s + a] = lr.arith.load


def learn_to_success_run(lr, pi):
    """S successful trials in learn mode with the Q-table's greedy policy ``pi``."""
    out = set()
    for _ in range(lr.params.success_run):
        set_policy(lr, pi)
        out |= events(lr, True)
    return out


PI = [s % 4 for s in range(25)]


def test_learned_policy_is_added_to_an_empty_memory():
    lr = make()
    assert lr.mode == LEARN and lr.n_rps == 0
    for _ in range(9):
        set_policy(lr, PI)
        assert events(lr, True) == set()
    set_policy(lr, PI)
    assert events(lr, True) == {"add"}
    assert lr.rp[0] == PI and lr.n_rps == 1 and lr.cursor == 0 and lr.mode == HOLD


@pytest.mark.parametrize("matches, outcome", [(14, "add"), (15, "eliminate"),
                                              (25, "eliminate")])
def test_correlation_threshold_decides(matches, outcome):
    lr = make()
    other = [(a + 1) % 4 if s >= matches else a for s, a in enumerate(PI)]
    store(lr, other)
    lr.mode = LEARN
    assert learn_to_success_run(lr, PI) == {outcome}
    assert lr.n_rps == (2 if outcome == "add" else 1)
    assert lr.cursor == (1 if outcome == "add" else 0)
    assert lr.mode == HOLD


def test_full_memory_replaces_the_oldest():
    lr = make(rp_slots=2)
    a, b = [0] * 25, [1] * 25
    store(lr, a, b)
    lr.mode = LEARN
    assert learn_to_success_run(lr, [2] * 25) == {"add"}
    assert lr.rp == [[2] * 25, b] and lr.n_rps == 2 and lr.cursor == 0
    # the next newer after slot 0 is slot 1 (b), then slot 0 again
    end(lr, False)
    assert events(lr, False) == {"detect", "load"}   # window T T F, then T F F
    assert lr.cursor == 1 and loaded(lr, b)
    assert events(lr, False) == {"reject", "load"}
    assert lr.cursor == 0 and loaded(lr, [2] * 25)


def test_ppc_zeroes_the_greedy_action_of_states_visited_v_times():
    lr = make("ppc")
    lr.q[4 * 7 + 2] = 1000
    lr.q[4 * 7 + 3] = 500
    lr.q[4 * 8 + 1] = 1000
    end(lr, False)
    end(lr, False)
    walk(lr, [7, 8, 7, 8, 7])              # 7 three times, 8 twice
    for i, v in [(4 * 7 + 2, 1000), (4 * 8 + 1, 1000)]:
        lr.q[i] = v                        # whatever the TD writes did to them
    assert events(lr, False) == {"detect", "ppc"}
    assert lr.q[4 * 7 + 2] == 0 and lr.q[4 * 7 + 3] == 500
    assert lr.q[4 * 8 + 1] == 1000
    assert lr.visits[START] == 1 and sum(lr.visits) == 1   # cleared, then the new trial


def test_detection_episode_ends_after_s_successes():
    lr = make("ppc", success_run=3)
    end(lr, False)
    end(lr, False)
    assert events(lr, False) == {"detect", "ppc"}
    for _ in range(3):
        end(lr, True)
    assert not lr.in_episode
    assert events(lr, False) == set()
    assert events(lr, False) == {"detect", "ppc"}    # a new episode: PPC may fire again


def test_td_write_uses_the_observed_row_and_targets_reward_alone_on_trial_end():
    lr = Learner(Params(epsilon=0.0), "q", "float", seed=0, trace=True)
    lr.step(5, 0, False)
    a0 = lr.records[-1][5]
    lr.q[4 * 6:4 * 6 + 4] = [0.0, 0.5, 0.25, 0.0]
    lr.step(6, 0, False)
    rec = lr.records[-1]
    assert (rec[10], rec[11], rec[12]) == (1, 5, a0)
    assert rec[13] == 0.125 * 0.875 * 0.5
    assert rec[5] == 1                     # greedy from the observed row
    lr.q[4 * START:4 * START + 4] = [0.75] * 4
    lr.step(START, 1, True)
    assert lr.records[-1][13] == 0.5 + 0.125 * (1 - 0.5)  # no bootstrap from START


def test_select_action_rotates_the_tie_offset_and_explores_below_epsilon():
    row = [3, 7, 7, 1]
    assert [select_action(row, (1 << 4) | (o << 2), 1) for o in range(4)] == [1, 1, 2, 1]
    assert select_action(row, 0b0000_00_10, 1) == 2      # u=0 < 1: random action 2
    assert select_action([0, 0, 0, 0], (3 << 4) | (3 << 2), 1) == 3


@pytest.mark.parametrize("obs,message", [
    ((25, 0, False), r"state=25: outside the grid \(25 states, 0 to 24\)"),
    ((31, 1, True), r"state=31: outside the grid"),
    ((-1, 0, False), r"state=-1: outside the grid"),
    ((2.0, 0, False), r"state=2.0: must be an integer"),
    ((True, 0, False), r"state=True: must be an integer"),
    ((4, 2, False), r"reward=2: must be 0 or 1"),
    ((4, 0, 3), r"end=3: must be 0 or 1"),
])
def test_an_observation_outside_the_contract_is_refused_and_changes_nothing(obs, message):
    lr = Learner(Params(), "rp", "fixed", seed=1, trace=True)
    for t in range(40):
        lr.step(t % 25, int(t % 7 == 6), t % 7 == 6)
    before = lr.snapshot()
    with pytest.raises(ObservationError, match=message):
        lr.step(*obs)
    assert lr.snapshot() == before and lr.steps == 40 and len(lr.records) == 40
