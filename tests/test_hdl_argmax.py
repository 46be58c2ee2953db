"""hdl.core.argmax.Argmax against model.learner.select_action and greedy_lowest."""

import random

import pytest
from amaranth.back import verilog
from amaranth.sim import Simulator

from hdl.core.argmax import Argmax
from model.learner import greedy_lowest, select_action
from model.params import Params
from step_reference import Inputs

PARAMS = {
    "default": Params(),
    "eps_bits2": Params(eps_bits=2, epsilon=0.25),
    "no_exploration": Params(epsilon=0),
    "q16": Params(q_width=16, q_frac=14, eps_bits=8, epsilon=0.0078125),
}


def random_row(rng, params):
    lo, hi = -(1 << (params.q_width - 1)), (1 << (params.q_width - 1)) - 1
    style = rng.random()
    if style < 0.5:
        return [rng.choice((-1, 0, 1, 2)) for _ in range(4)]
    if style < 0.7:
        return [rng.choice((lo, lo + 1, -1, 0, hi - 1, hi)) for _ in range(4)]
    return [rng.randint(lo, hi) for _ in range(4)]


@pytest.mark.parametrize("name", PARAMS)
def test_matches_model(name, tier):
    params = PARAMS[name]
    dut = Argmax(params)
    rng = random.Random(name)
    k = params.random_bits
    # the quick tier's cases are the first 400 of the long tier's 2000 (each row style,
    # explore and greedy draws; the tie patterns are all in the test below)
    cases = [(random_row(rng, params), rng.getrandbits(k))
             for _ in range(tier.pick(quick=400, long=2000))]

    async def bench(ctx):
        inputs = Inputs(ctx, row=dut.row, draw=dut.draw)
        for row, draw in cases:
            inputs.set(row=row, draw=draw)
            assert ctx.get(dut.max) == max(row), (row, draw)
            assert ctx.get(dut.greedy) == greedy_lowest(row), (row, draw)
            assert ctx.get(dut.explore) == ((draw >> 4) < params.epsilon_count), (row, draw)
            assert ctx.get(dut.action) == select_action(row, draw, params.epsilon_count), \
                (row, draw)

    sim = Simulator(dut)
    sim.add_testbench(bench)
    sim.run()


def test_every_tie_pattern_and_offset():
    params = Params()
    dut = Argmax(params)

    async def bench(ctx):
        inputs = Inputs(ctx, row=dut.row, draw=dut.draw)
        for pattern in range(16):
            row = [1 if pattern >> i & 1 else 0 for i in range(4)]
            for draw in range(1 << params.random_bits):
                inputs.set(row=row, draw=draw)
                assert ctx.get(dut.action) == select_action(row, draw, params.epsilon_count)
                assert ctx.get(dut.greedy) == greedy_lowest(row)

    sim = Simulator(dut)
    sim.add_testbench(bench)
    sim.run()


def test_converts_to_verilog():
    assert "module" in verilog.convert(Argmax(Params()), name="argmax")
