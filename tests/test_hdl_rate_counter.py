"""hdl.core.rate_counter.RateCounter against model.rate.RateCounter."""

import copy
import random

import pytest
from amaranth.back import verilog
from amaranth.sim import Simulator

from hdl.core.rate_counter import RateCounter
from model import rate
from model.params import Params
from step_reference import Inputs

PARAMS = {
    "default": Params(),
    "k1": Params(rate_window=1),
    "k5_all": Params(rate_window=5, rate_threshold=1.0),
    "k32": Params(rate_window=32, rate_threshold=0.6),
}


def run(dut, bench):
    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()


def check(ctx, dut, model):
    assert ctx.get(dut.window) == model.window
    assert ctx.get(dut.count) == model.count
    assert ctx.get(dut.filled) == model.filled
    assert ctx.get(dut.below) == model.below


@pytest.mark.parametrize("name", PARAMS)
def test_matches_model(name, tier):
    params = PARAMS[name]
    dut = RateCounter(params)
    model = rate.RateCounter(params.rate_window, params.rate_count_threshold)
    rng = random.Random(name)
    seen_below = set()

    async def bench(ctx):
        inputs = Inputs(ctx, clear=dut.clear, record=dut.record, success=dut.success)
        check(ctx, dut, model)
        # the quick tier's first 500 of the long tier's 2000 clocks: a few clears, and the
        # 32-trial window full and below from clock 121
        for _ in range(tier.pick(quick=500, long=2000)):
            # Long clear-free stretches so that a 32-trial window fills.
            clear = rng.random() < 0.01
            record = rng.random() < 0.7
            success = rng.random() < rng.choice((0.2, 0.5, 0.9))
            inputs.set(clear=clear, record=record, success=success)
            ahead = copy.deepcopy(model)
            ahead.record(success)
            assert ctx.get(dut.count_next) == ahead.count
            assert ctx.get(dut.below_next) == ahead.below
            await ctx.tick()
            if clear:
                model.clear()
            elif record:
                assert ctx.get(dut.below) == model.record(success)
            check(ctx, dut, model)
            seen_below.add(model.below)

    run(dut, bench)
    assert seen_below == {False, True}


def test_clear_has_priority_over_record():
    params = Params()
    dut = RateCounter(params)

    async def bench(ctx):
        ctx.set(dut.record, 1)
        ctx.set(dut.success, 1)
        await ctx.tick().repeat(2)
        assert ctx.get(dut.filled) == 2
        ctx.set(dut.clear, 1)
        await ctx.tick()
        assert (ctx.get(dut.window), ctx.get(dut.count), ctx.get(dut.filled)) == (0, 0, 0)

    run(dut, bench)


def test_converts_to_verilog():
    assert "module" in verilog.convert(RateCounter(Params()), name="rate_counter")
