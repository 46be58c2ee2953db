"""The interface's logic helpers against Python's arithmetic."""

import pytest
from amaranth.hdl import Module, Signal
from amaranth.sim import Simulator

from hdl.core.interface import outside_grid


@pytest.mark.parametrize("width", [1, 3, 5, 6])
def test_outside_grid_is_at_least_n(width):
    """Every state of ``width`` bits against every grid size from 0 to past the range."""
    sizes = range(0, (1 << width) + 2)
    state = Signal(width)
    flags = [Signal(name=f"outside{n}") for n in sizes]
    m = Module()
    m.d.comb += [f.eq(outside_grid(state, n)) for f, n in zip(flags, sizes)]
    seen = []

    async def bench(ctx):
        for v in range(1 << width):
            ctx.set(state, v)
            for f, n in zip(flags, sizes):
                got = ctx.get(f)
                assert got == (v >= n), f"state {v} of {width} bits, n={n}: {got}"
                seen.append(got)

    sim = Simulator(m)
    sim.add_testbench(bench)
    sim.run()
    assert 0 in seen and 1 in seen
