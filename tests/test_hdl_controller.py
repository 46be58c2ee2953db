"""hdl.controller.Controller against the model's trial-end logic (Learner._trial_end), over
long random sequences of trial outcomes."""

import copy
import random

import pytest
from amaranth.sim import Simulator

from hdl.controller import LEARNER_CODES, Controller
from model.learner import Learner
from model.params import Params
from model.trace import Event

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
def test_matches_model(kind, params):
    rng = random.Random(f"{kind}{params.rp_slots}")
    model = ScriptedLearner(params, kind, "fixed", 0, rng=rng)
    dut = Controller(params)
    seen = set()

    async def bench(ctx):
        ctx.set(dut.learner, LEARNER_CODES[kind])
        p_success = 0.5
        for _ in range(3000):
            if rng.random() < 0.02:
                p_success = rng.choice((0.1, 0.5, 0.95))
            success = rng.random() < p_success
            ahead = copy.deepcopy(model.rate)
            below = ahead.record(success)
            ctx.set(dut.success, success)
            ctx.set(dut.below, below)
            ctx.set(dut.trial_end, 1)
            hw = {name: ctx.get(getattr(dut, name))
                  for name in ("load", "ppc", "correlate", "events", "mode_next")}
            await ctx.tick()
            ctx.set(dut.trial_end, 0)
            ev = model._trial_end(success)
            seen.add(ev)
            assert hw["events"] == ev & ~DECIDED
            assert hw["load"] == bool(ev & Event.LOAD)
            assert hw["ppc"] == bool(ev & Event.PPC)
            assert hw["correlate"] == bool(ev & DECIDED)
            assert hw["mode_next"] == model.mode
            if ev & Event.ADD:
                ctx.set(dut.added, 1)
                await ctx.tick()
                ctx.set(dut.added, 0)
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
