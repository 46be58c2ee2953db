"""The split TD step (:mod:`hdl.multi.td_split`): TdConstant then TdFinish, against
:meth:`model.arith.FixedArith.update` on random and extreme inputs."""

import random

import pytest
from amaranth.hdl import Module
from amaranth.sim import Simulator

from hdl.multi.td_split import TdConstant, TdFinish
from model.arith import FixedArith
from model.params import Params


@pytest.mark.parametrize("params", [Params(), Params(rounding="floor", q_width=20, q_frac=18),
                                    Params(alpha=0.5, gamma=0.9921875)],
                         ids=["default", "floor16", "a05g099"])
def test_split_td_is_the_models_update(params, tier):
    arith = FixedArith(params)
    w = params.q_width
    lo, hi = -(1 << (w - 1)), (1 << (w - 1)) - 1
    rng = random.Random(5)
    edges = [lo, lo + 1, -1, 0, 1, hi - 1, hi]
    cases = [(q, r, m_, e) for q in edges for m_ in edges for r in (0, 1) for e in (0, 1)]
    cases += [(rng.randint(lo, hi), rng.randint(0, 1), rng.randint(lo, hi), rng.randint(0, 1))
              for _ in range(tier.pick(quick=300, long=20000))]
    m = Module()
    m.submodules.c = c = TdConstant(params)
    m.submodules.f = f = TdFinish(params)
    m.d.comb += [f.const.eq(c.const), f.end.eq(c.end)]
    got = []

    async def bench(ctx):
        for q, r, mx, e in cases:
            ctx.set(c.q, q)
            ctx.set(c.reward, r)
            ctx.set(c.end, e)
            ctx.set(f.max_next, mx)
            got.append(ctx.get(f.q_new))

    sim = Simulator(m)
    sim.add_testbench(bench)
    sim.run()
    want = [arith.update(q, r, mx, bool(e)) for q, r, mx, e in cases]
    assert got == want
