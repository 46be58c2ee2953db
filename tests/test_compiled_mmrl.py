"""MMRL on the compiled engine (model.engine.compiled_mmrl) against model.mmrl: the same
records, trials, Q-tables and responsibilities, bit for bit; and faults it must catch."""

import math
import random

import numpy as np
import pytest

from model import Params, run
from model import mmrl
from model.engine import compiled
from model.engine import compiled_mmrl
from sim.regress_draw import random_maze


def mmrl_difference(nc, seed, steps, params=None, mazes=None):
    """The first way the compiled MMRL run differs from :func:`model.run.run`'s, or None:
    records, totals, trials, switches, the modules' Q-tables, predictors and
    responsibilities, and the LFSR."""
    ref = run("mmrl", nc, seed, steps, "float", params, mazes, trace=True)
    got = compiled.run("mmrl", nc, seed, steps, "float", params, mazes, trace=True)
    for k, (a, b) in enumerate(zip(ref.records, got.records)):
        if a != b:
            return f"record {k}: {b} != {a}"
    for name in ("total_reward", "trials", "switches", "events", "rps_built"):
        if getattr(ref, name) != getattr(got, name):
            return name
    lock, batch = got.final.lockstep, ref.final.batch
    for name in ("qs", "pred", "lam", "log_lam", "lfsr"):
        if not np.array_equal(getattr(lock, name), getattr(batch, name)):
            return f"final {name}"
    return None if ref.final.q == got.final.q else "combined Q-table"


def test_mmrl_record_by_record():
    for nc, seed in ((100, 0), (1000, 7), (1, 3)):
        assert mmrl_difference(nc, seed, 2500) is None, (nc, seed)


def test_mmrl_random_configurations():
    """Random modules, constants, grids and mazes; run_batch's outcomes too."""
    rng = random.Random(4)
    for _ in range(6):
        rows, cols = rng.randint(2, 8), rng.randint(2, 8)
        params = Params(rows=rows, cols=cols, mmrl_modules=rng.randint(1, 8),
                        mmrl_rho=rng.choice((0.0, rng.random(), 1.0)),
                        mmrl_eta=rng.choice((rng.uniform(0.01, 1), 1.0)),
                        mmrl_floor=rng.uniform(1e-9, 0.9) / (rows * cols),
                        mmrl_init_noise=rng.choice((0.0, rng.random(), 1.0)),
                        epsilon=rng.choice((0, 0.0625, 0.5)),
                        trial_limit=rng.randint(1, 200))
        mazes = [random_maze(rng, f"m{i}", rows, cols, rng.random() * 0.4)
                 for i in range(rng.randint(1, 6))]
        nc = rng.choice((1, rng.randint(2, 50), rng.randint(50, 2000)))
        assert mmrl_difference(nc, rng.randint(0, 1 << 31), 1500, params, mazes) is None
        tasks = [(rng.choice((1, 37, 500)), s) for s in range(4)]
        assert compiled_mmrl.run_batch(tasks, 1000, params, mazes) == \
            mmrl.run_batch(tasks, 1000, params, mazes)


def test_run_batch_without_trials_keeps_the_rewards():
    tasks = [(250, s) for s in range(3)]
    got = compiled_mmrl.run_batch(tasks, 2000, keep_trials=False)
    assert [o.total_reward for o in got] == [o.total_reward
                                             for o in mmrl.run_batch(tasks, 2000)]
    assert all(o.trials == [] for o in got)


def _libm_exp(x, out):
    """The C library's exp, which compiled code would call (numpy's differs now and then
    in the last bit)."""
    out[...] = [[math.exp(v) for v in row] for row in x]
    return out


@pytest.mark.parametrize("fault", ["libm exp", "eta one ulp off"])
def test_an_injected_fault_is_caught(fault, monkeypatch):
    assert mmrl_difference(100, 1, 1500) is None
    if fault == "libm exp":
        monkeypatch.setattr(compiled_mmrl, "_exp", _libm_exp)
    else:
        real = compiled_mmrl._Lockstep.__init__

        def init(self, *args):
            real(self, *args)
            self.fcfg[2] = np.nextafter(self.fcfg[2], 1.0)
        monkeypatch.setattr(compiled_mmrl._Lockstep, "__init__", init)
    assert mmrl_difference(100, 1, 1500) is not None
