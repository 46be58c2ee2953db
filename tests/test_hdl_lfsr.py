"""hdl.core.lfsr.Lfsr against model.lfsr.Lfsr."""

import random

import pytest
from amaranth.back import verilog
from amaranth.sim import Simulator

from hdl.core.lfsr import Lfsr
from model import lfsr as ref
from model.params import Params

SEEDS = [1, ref.MASK, 1 << 30, ref.seed_state(0), ref.seed_state(12345)]


def run(dut, bench):
    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()


async def load(ctx, dut, seed):
    ctx.set(dut.seed, seed)
    ctx.set(dut.load, 1)
    await ctx.tick()
    ctx.set(dut.load, 0)
    assert ctx.get(dut.state) == seed


@pytest.mark.parametrize("eps_bits", [4, 1, 2, 16])
def test_draw_sequence(eps_bits, tier):
    params = Params(eps_bits=eps_bits, epsilon=0.5)
    k = params.random_bits
    dut = Lfsr(params)
    rng = random.Random(eps_bits)

    async def bench(ctx):
        assert ctx.get(dut.state) == 1
        for seed in SEEDS:
            await load(ctx, dut, seed)
            model = ref.Lfsr(seed)
            # the quick tier's 200 draws from each seed (of the long tier's 1000)
            for _ in range(tier.pick(quick=200, long=1000)):
                draw = rng.random() < 0.8
                ctx.set(dut.draw, draw)
                expected_value = ref.Lfsr(model.state).draw(k)
                assert ctx.get(dut.value) == expected_value
                if draw:
                    assert model.draw(k) == expected_value
                await ctx.tick()
                assert ctx.get(dut.state) == model.state
            ctx.set(dut.draw, 0)

    run(dut, bench)


def test_load_has_priority_over_draw():
    dut = Lfsr(Params())

    async def bench(ctx):
        await load(ctx, dut, 0x1234567)
        ctx.set(dut.draw, 1)
        ctx.set(dut.seed, 0x7654321)
        ctx.set(dut.load, 1)
        await ctx.tick()
        assert ctx.get(dut.state) == 0x7654321

    run(dut, bench)


def test_converts_to_verilog():
    assert "module" in verilog.convert(Lfsr(Params()), name="lfsr")
