"""hdl.core.update.UpdateDatapath against model.arith.FixedArith.update."""

import itertools
import random

import pytest
from amaranth.back import verilog
from amaranth.sim import Simulator

from hdl.core.update import UpdateDatapath
from model.arith import FixedArith
from model.params import Params
from step_reference import Inputs

PARAMS = {
    "default": Params(),
    "q16": Params(q_width=16, q_frac=14, alpha=0.25, gamma=0.75),
    "gamma0": Params(gamma=0),
    "cf12": Params(q_width=32, q_frac=30, coef_frac=12, alpha=2 ** -12, gamma=1 - 2 ** -12),
    # the widest: intermediate values span more than 2**63 (found by the regression: a
    # signal's range was too long for Python to build)
    "cf16": Params(q_width=32, q_frac=30, coef_frac=16, alpha=0.4232025146484375,
                   gamma=0.875),
}
TINY = Params(q_width=4, q_frac=2, coef_frac=2, alpha=0.75, gamma=0.5)


def operand(rng, params):
    lo, hi = -(1 << (params.q_width - 1)), (1 << (params.q_width - 1)) - 1
    one = 1 << params.q_frac
    if rng.random() < 0.4:
        return rng.choice((lo, lo + 1, lo + 2, -one, -1, 0, 1, one, one - 1, hi - 2, hi - 1, hi))
    return rng.randint(lo, hi)


def run(params, cases):
    dut = UpdateDatapath(params)
    model = FixedArith(params)
    results = []

    async def bench(ctx):
        inputs = Inputs(ctx, q=dut.q, reward=dut.reward, max_next=dut.max_next, end=dut.end)
        for q, reward, max_next, end in cases:
            inputs.set(q=q, reward=reward, max_next=max_next, end=end)
            expected = model.update(q, reward, max_next, end)
            assert ctx.get(dut.q_new) == expected, (q, reward, max_next, end)
            results.append(expected)

    sim = Simulator(dut)
    sim.add_testbench(bench)
    sim.run()
    return results


@pytest.mark.parametrize("rounding", ["nearest", "floor"])
@pytest.mark.parametrize("name", PARAMS)
def test_matches_model(name, rounding, tier):
    params = PARAMS[name].replace(rounding=rounding)
    rng = random.Random(f"{name}-{rounding}")
    cases = [(operand(rng, params), rng.randrange(2), operand(rng, params), rng.randrange(2))
             for _ in range(2000)]
    if not tier.long:
        # the first 300 of the long tier's cases, and those of the rest that clamp at the
        # top (10 to 22 of the 2000)
        top = (1 << (params.q_width - 1)) - 1
        model = FixedArith(params)
        cases = cases[:300] + [c for c in cases[300:] if model.update(*c) == top]
    results = run(params, cases)
    if params.gamma > 0:
        assert (1 << (params.q_width - 1)) - 1 in results  # the upper clamp was exercised


@pytest.mark.parametrize("rounding", ["nearest", "floor"])
def test_every_operand_of_a_tiny_format(rounding):
    params = TINY.replace(rounding=rounding)
    values = range(-(1 << (params.q_width - 1)), 1 << (params.q_width - 1))
    run(params, list(itertools.product(values, (0, 1), values, (0, 1))))


def test_converts_to_verilog():
    for params in (Params(), PARAMS["q16"].replace(rounding="floor"), PARAMS["gamma0"]):
        assert "module" in verilog.convert(UpdateDatapath(params), name="update")
