import random

import pytest

from model.arith import FixedArith, FloatArith
from model.params import Params

P = Params()
ONE = 1 << P.q_frac


def test_float_update_by_hand():
    a = FloatArith(P)
    # Q=0.5, next max 0.25: 0.5 + 1/8 * (0 + 7/8 * 0.25 - 0.5) = 0.46484375
    assert a.update(0.5, 0, 0.25, False) == 0.46484375
    # trial end: target is the reward alone
    assert a.update(0.5, 1, 0.9, True) == 0.5625
    assert a.update(0.5, 0, 0.9, True) == 0.4375


def test_fixed_update_by_hand():
    a = FixedArith(P)
    assert a.update(ONE // 2, 0, ONE // 4, False) == int(0.46484375 * ONE)
    assert a.update(ONE // 2, 1, ONE, True) == int(0.5625 * ONE)
    # 3 LSB, self-loop: 3 + (7/8*3 - 3)/8 = 3 - 3/64: rounds to 3 (nearest), 2 (floor)
    assert a.update(3, 0, 3, False) == 3
    assert FixedArith(Params(rounding="floor")).update(3, 0, 3, False) == 2
    # an exact half LSB rounds up with "nearest": q=0, max=x with 7x/64 = 1/2 LSB
    small = FixedArith(Params(q_width=10, q_frac=8, coef_frac=3, alpha=0.5, gamma=0.5))
    assert small.update(0, 0, 2, False) == 1    # 0.5 * (0.5*2 - 0) = 0.5 -> 1
    assert small.update(0, 0, 1, False) == 0    # 0.25 -> 0


def test_fixed_saturates_at_both_ends():
    p = Params(q_width=4, q_frac=2, alpha=0.5, gamma=0.5, coef_frac=1)
    a = FixedArith(p)
    assert (a.lo, a.hi) == (-8, 7)
    assert a.update(7, 1, 7, False) == 7        # 7 + (4 + 3.5 - 7)/2 -> 7.25 -> 7 (max)
    assert a.update(6, 1, 7, True) == 5
    assert a.update(-8, 0, -8, False) == -6
    p2 = Params(q_width=3, q_frac=1, alpha=0.5, gamma=0.5, coef_frac=1)
    assert FixedArith(p2).update(3, 1, 3, False) == 3   # 3 + (2 + 1.5 - 3)/2 = 3.25 -> 3


def test_fixed_tracks_float_within_one_lsb_per_step():
    rng = random.Random(1)
    fx, fl = FixedArith(P), FloatArith(P)
    for _ in range(2000):
        q, m = rng.randrange(ONE + 1), rng.randrange(ONE + 1)
        r, end = rng.randrange(2), rng.random() < 0.3
        exact = fl.update(q / ONE, r, m / ONE, end) * ONE
        assert abs(fx.update(q, r, m, end) - exact) <= 0.5


@pytest.mark.parametrize("mode", ["float", "fixed"])
def test_values_converge_to_the_discounted_reward(mode):
    a = FloatArith(P) if mode == "float" else FixedArith(P)
    q1 = q2 = a.zero
    for _ in range(400):
        q1 = a.update(q1, 1, 0, True)           # the goal step
        q2 = a.update(q2, 0, q1, False)         # one step before it
    assert a.to_float(q1) == pytest.approx(1.0, abs=1e-5)
    assert a.to_float(q2) == pytest.approx(0.875, abs=1e-5)
