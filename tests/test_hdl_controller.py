"""hdl.core.controller.Controller against the model's trial-end logic (Learner._trial_end), over
long random sequences of trial outcomes."""

import copy
import random

import pytest
from amaranth.sim import Simulator

from hdl.core.controller import LEARNER_CODES, Controller
from model.learner import Learner
from model.params import Params
from model.trace import Event
from step_reference import Inputs

DECIDED = Event.ADD | Event.ELIMINATE


class ScriptedLearner(Learner):
    """The model's learner with the outcome of each addition-or-elimination drawn at random
    (the controller only asks for the correlation; the core's burst decides)."""

    def __init__(self, *args, rng, **kwargs):
        super().__init__(*args, **kwargs)
        self.rng = rng

    def _add_or_eliminate(self):
        if self.rng.random() < 0.5:
            return Event.ELIMINATE
        slot = self.write_slot
        self.n_rps = min(self.n_rps + 1, self.params.rp_slots)
        self.write_slot = (slot + 1) % self.params.rp_slots
        self.cursor = slot
        return Event.ADD


@pytest.mark.parametrize("kind", ["q", "ppc", "rp"])
@pytest.mark.parametrize("params", [Params(), Params(rate_window=2, success_run=2,
                                                     rp_slots=3)], ids=["default", "small"])
def test_matches_model(kind, params, tier):
    rng = random.Random(f"{kind}{params.rp_slots}")
    model = ScriptedLearner(params, kind, "fixed", 0, rng=rng)
    dut = Controller(params)
    seen = set()
    # the quick tier's trial ends are the first of the long tier's 3000; the rp learner's
    # with the default parameters has had every event after 1035 (the others after 45)
    trials = tier.pick(quick=1100 if kind == "rp" and params == Params() else 300,
                       long=3000)

    async def bench(ctx):
        ctx.set(dut.learner, LEARNER_CODES[kind])
        inputs = Inputs(ctx, success=dut.success, below=dut.below, trial_end=dut.trial_end,
                        added=dut.added)
        p_success = 0.5
        for _ in range(trials):
            if rng.random() < 0.02:
                p_success = rng.choice((0.1, 0.5, 0.95))
            success = rng.random() < p_success
            ahead = copy.deepcopy(model.rate)
            below = ahead.record(success)
            inputs.set(success=success, below=below, trial_end=1)
            hw = {name: ctx.get(getattr(dut, name))
                  for name in ("load", "ppc", "correlate", "events", "mode_next")}
            await ctx.tick()
            ev = model._trial_end(success)
            seen.add(ev)
            assert hw["events"] == ev & ~DECIDED
            assert hw["load"] == bool(ev & Event.LOAD)
            assert hw["ppc"] == bool(ev & Event.PPC)
            assert hw["correlate"] == bool(ev & DECIDED)
            assert hw["mode_next"] == model.mode
            if ev & Event.ADD:
                inputs.set(trial_end=0, added=1)
                await ctx.tick()
                inputs.set(added=0)
            else:
                inputs.set(trial_end=0)
            assert ctx.get(dut.mode) == model.mode
            assert ctx.get(dut.cursor) == model.cursor
            assert ctx.get(dut.n_rps) == model.n_rps
            assert ctx.get(dut.write_slot) == model.write_slot

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
    union = 0
    for ev in seen:
        union |= ev
    expect = {"q": 0,
              "ppc": Event.DETECT | Event.PPC,
              "rp": (1 << Event.WIDTH) - 1}[kind]
    assert union == expect, [n for i, n in enumerate(Event.NAMES) if (union ^ expect) >> i & 1]
