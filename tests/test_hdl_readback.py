"""hdl.core.readback.ReadBack against the read-back contract (docs/hardware-contract.md,
"Read-back"): the word of an address one clock later, 0 past the grid, the RP lanes masked
by n_rps as it was on the read's edge, Q rows the clear has not reached 0."""

import random

from amaranth.hdl import ClockDomain, Module
from amaranth.sim import Simulator

from hdl.core.readback import ReadBack
from model.params import Params


def expected(params, q_addr, rp_addr, q_word, rp_word, n_rps, clearing, scan):
    """What the ports give one clock after these inputs (the words as the memories give
    them then, which is the words of those addresses from before the edge)."""
    n = params.n_states
    q = [0] * params.n_actions if q_addr >= n or (clearing and q_addr >= scan) else q_word
    rp = [a if rp_addr < n and i < n_rps else 0 for i, a in enumerate(rp_word)]
    return q, rp


def test_the_read_back_words_follow_the_contract_on_every_clock(tier):
    params = Params(rows=3, cols=3, rp_slots=3, q_width=8, q_frac=6, coef_frac=3)
    dut = ReadBack(params)
    rng = random.Random(5)
    clocks = tier.pick(quick=2000, long=20000)
    span = 1 << params.state_bits
    seen = {"past the grid": 0, "uncleared": 0, "masked lane": 0}

    async def bench(ctx):
        before = None
        for _ in range(clocks):
            inputs = (rng.randrange(span), rng.randrange(span),
                      [rng.randrange(-128, 128) for _ in range(params.n_actions)],
                      [rng.randrange(4) for _ in range(params.rp_slots)],
                      rng.randrange(params.rp_slots + 1), rng.random() < 0.3,
                      rng.randrange(params.n_states + 2))
            q_addr, rp_addr, q_word, rp_word, n_rps, clearing, scan = inputs
            if before is not None:
                # the words the memories give now are those the last clock's addresses read
                ctx.set(dut.q_word, q_word)
                ctx.set(dut.rp_word, rp_word)
                want_q, want_rp = expected(params, *before[:2], q_word, rp_word, *before[4:])
                assert list(ctx.get(dut.q_data)) == want_q, before
                assert list(ctx.get(dut.rp_data)) == want_rp, before
                seen["past the grid"] += before[0] >= params.n_states
                seen["uncleared"] += before[5] and params.n_states > before[0] >= before[6]
                seen["masked lane"] += before[4] < params.rp_slots
            for port, value in zip((dut.q_addr, dut.rp_addr, dut.n_rps, dut.clearing,
                                    dut.scan), (q_addr, rp_addr, n_rps, clearing, scan)):
                ctx.set(port, value)
            await ctx.tick()
            before = inputs

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
    assert all(seen.values()), seen


def test_on_the_clock_after_a_reset_no_lane_and_no_q_row_reads_through():
    # the memories' words are the old run's (or undefined at power-up): masked until the
    # clear and n_rps say otherwise
    params = Params()
    m = Module()
    m.domains.sync = domain = ClockDomain()
    m.submodules.dut = dut = ReadBack(params)
    ones = [1] * params.rp_slots

    async def bench(ctx):
        ctx.set(dut.n_rps, params.rp_slots)
        ctx.set(dut.q_addr, 3)
        ctx.set(dut.rp_addr, 3)
        ctx.set(dut.q_word, [7, 7, 7, 7])
        ctx.set(dut.rp_word, ones)
        await ctx.tick()
        assert (list(ctx.get(dut.q_data)), list(ctx.get(dut.rp_data))) == ([7] * 4, ones)
        ctx.set(domain.rst, 1)
        await ctx.tick()
        ctx.set(domain.rst, 0)
        assert (list(ctx.get(dut.q_data)), list(ctx.get(dut.rp_data))) == \
            ([0] * 4, [0] * params.rp_slots)
        await ctx.tick()                # n_rps and the clear (not clearing) hold again
        assert (list(ctx.get(dut.q_data)), list(ctx.get(dut.rp_data))) == ([7] * 4, ones)

    sim = Simulator(m)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
