"""The UART (hdl/link/uart.py) at the bit level, against its Python reference: the receiver on
the reference's line (random bytes, gaps, framing errors, a clock a few percent off), the
transmitter's line decoded by the reference receiver, and the divisor checks."""

import random

import pytest
from amaranth.sim import Simulator

from hdl.link.uart import UartRx, UartTx, check_divisor, decode_levels, divisor_for, line_levels
from model.params import ParamError


def run_rx(divisor, levels):
    dut = UartRx(divisor)
    got = []

    async def bench(ctx):
        ctx.set(dut.data.ready, 1)
        for level in levels + [1] * (3 * divisor):
            ctx.set(dut.rx, level)
            await ctx.tick()
            if ctx.get(dut.data.valid) and ctx.get(dut.data.ready):
                got.append((ctx.get(dut.data.payload), True))
            if ctx.get(dut.framing_error):
                got.append((None, False))

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
    return got


def stretch(levels, factor):
    """The line as a receiver whose clock is ``factor`` times the sender's samples it."""
    n = int(len(levels) / factor)
    return [levels[min(len(levels) - 1, int(i * factor))] for i in range(n)]


@pytest.mark.parametrize("divisor", [4, 5, 9])
def test_receiver_matches_reference(divisor):
    rng = random.Random(divisor)
    data = bytes(rng.randrange(256) for _ in range(24)) + b"\x00\xff\x55\xaa"
    bad = {3, 11}
    levels = [1] * divisor
    for i, b in enumerate(data):
        levels += line_levels([b], divisor, gap=rng.choice([0, 0, 1, 7]),
                              bad_stop={0} if i in bad else ())
        if i in bad:                       # a bad stop bit: the line rises before the next
            levels += [1] * divisor
    ref = decode_levels(levels, divisor)
    assert [b for b, ok in ref if ok] == [b for i, b in enumerate(data) if i not in bad]
    got = run_rx(divisor, levels)
    assert [(b if ok else None, ok) for b, ok in ref] == got


@pytest.mark.parametrize("factor", [0.97, 1.03])
def test_receiver_tolerates_clock_error(factor):
    data = bytes(range(0, 256, 7))
    levels = stretch([1] * 16 + line_levels(data, 16, gap=0), factor)
    got = run_rx(16, levels)
    assert [b for b, ok in got] == list(data)


def test_receiver_ignores_glitch():
    levels = [1] * 10 + [0] + [1] * 10 + line_levels(b"\x42", 8)
    assert run_rx(8, levels) == [(0x42, True)]


@pytest.mark.parametrize("divisor", [4, 7])
def test_transmitter_line_decodes(divisor):
    rng = random.Random(divisor)
    data = [rng.randrange(256) for _ in range(20)]
    dut = UartTx(divisor)
    levels = []

    async def bench(ctx):
        i = 0
        for _ in range(12 * divisor * (len(data) + 2)):
            if i < len(data):
                ctx.set(dut.data.valid, 1)
                ctx.set(dut.data.payload, data[i])
            else:
                ctx.set(dut.data.valid, 0)
            levels.append(ctx.get(dut.tx))
            taken = ctx.get(dut.data.valid) and ctx.get(dut.data.ready)
            await ctx.tick()
            i += taken

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
    assert levels[0] == 1
    assert decode_levels(levels, divisor) == [(b, True) for b in data]
    # each bit lasts `divisor` clocks: the first byte is the reference's waveform
    first = levels.index(0)
    assert levels[first:first + 9 * divisor] == line_levels([data[0]], divisor)[:9 * divisor]


def test_divisors():
    assert divisor_for(12e6, 115200) == 104
    assert divisor_for(25e6, 115200) == 217
    assert divisor_for(12e6, 1_000_000) == 12
    with pytest.raises(ParamError, match="too fast"):
        divisor_for(12e6, 6_000_000)
    with pytest.raises(ParamError, match="off"):
        divisor_for(25e6, 3_000_000)
    with pytest.raises(ParamError, match="at least 4"):
        check_divisor(3)
    with pytest.raises(ParamError):
        UartRx(2.5)
