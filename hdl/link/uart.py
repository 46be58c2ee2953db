"""A UART (8 data bits, no parity, 1 stop bit, LSB first) and its bit-level reference.

:class:`UartRx` and :class:`UartTx` move bytes between a line and a byte stream, one bit
every ``divisor`` clocks (a board's clock over its baud rate; the simulated board uses a
few clocks per bit). :func:`line_levels` is the reference transmitter (the line's level on
every clock for a byte string) and :func:`decode_levels` the reference receiver (bytes and
framing errors from sampled levels); ``tests/test_uart.py`` holds the gateware to them.
"""

from amaranth.hdl import Module, Signal
from amaranth.lib import stream, wiring
from amaranth.lib.cdc import FFSynchronizer
from amaranth.lib.wiring import In, Out

from model.params import ParamError

__all__ = ["MIN_DIVISOR", "check_divisor", "divisor_for", "line_levels", "decode_levels",
           "UartRx", "UartTx"]

#: The fewest clocks per bit the receiver samples reliably (it samples mid-bit).
MIN_DIVISOR = 4


def check_divisor(divisor):
    if not isinstance(divisor, int) or isinstance(divisor, bool) or divisor < MIN_DIVISOR:
        raise ParamError(f"UART divisor {divisor!r}: must be an integer of at least "
                         f"{MIN_DIVISOR} clocks per bit")
    return divisor


def divisor_for(clock_hz, baud, tolerance=0.02):
    """Clocks per bit for ``baud`` at ``clock_hz``; refuses a rate the divisor misses by
    more than ``tolerance`` (a UART tolerates a few percent over a byte)."""
    if not isinstance(baud, int) or baud < 1:
        raise ParamError(f"baud {baud!r}: must be a positive integer")
    divisor = round(clock_hz / baud)
    if divisor < MIN_DIVISOR:
        raise ParamError(f"baud {baud}: too fast for a {clock_hz / 1e6:g} MHz clock (at "
                         f"least {MIN_DIVISOR} clocks per bit, at most "
                         f"{int(clock_hz // MIN_DIVISOR)} baud)")
    error = abs(clock_hz / divisor - baud) / baud
    if error > tolerance:
        raise ParamError(f"baud {baud}: a {clock_hz / 1e6:g} MHz clock gives "
                         f"{clock_hz / divisor:.0f} baud ({error:.1%} off, more than "
                         f"{tolerance:.0%})")
    return divisor


def line_levels(data, divisor, gap=0, bad_stop=()):
    """The line's level on each clock while ``data`` is sent: per byte a start bit (0),
    the 8 bits LSB first and a stop bit (1), each ``divisor`` clocks, then ``gap`` idle
    clocks. Bytes whose index is in ``bad_stop`` get a stop bit of 0 (a framing error)."""
    out = []
    for i, b in enumerate(data):
        bits = [0] + [(b >> k) & 1 for k in range(8)] + [0 if i in bad_stop else 1]
        for bit in bits:
            out += [bit] * divisor
        out += [1] * gap
    return out


def decode_levels(levels, divisor):
    """The reference receiver: from a level per clock, ``[(byte, ok)]``, ``ok`` False for a
    framing error (stop bit 0). A start is a falling edge confirmed low half a bit later;
    each bit is sampled a whole number of bits after that."""
    out = []
    i, n = 1, len(levels)
    half = divisor // 2
    while i < n:
        if levels[i - 1] == 1 and levels[i] == 0:
            mid = i + half
            if mid >= n:
                break
            if levels[mid] != 0:
                i += 1
                continue
            samples = [mid + divisor * k for k in range(1, 10)]
            if samples[-1] >= n:
                break
            bits = [levels[s] for s in samples]
            byte = sum(b << k for k, b in enumerate(bits[:8]))
            out.append((byte, bits[8] == 1))
            i = samples[-1] + 1 if bits[8] == 1 else samples[-1] + 1
            # after a bad stop bit, wait for the line to rise before the next start
            if bits[8] == 0:
                while i < n and levels[i] == 0:
                    i += 1
        else:
            i += 1
    return out


class UartRx(wiring.Component):
    """UART receiver.

    Parameters
    ----------
    divisor : int
        Clocks per bit (at least :data:`MIN_DIVISOR`).

    Attributes
    ----------
    rx : In(1)
        The line (idle high); synchronised here by two flip-flops.
    data : Out(stream.Signature(8))
        Received bytes. A byte that arrives while the last is still pending is lost and
        raises ``overrun`` (the consumer of this project is always ready).
    framing_error : Out(1)
        High for one clock when a byte ended with a stop bit of 0; no byte is given.
    overrun : Out(1)
        High for one clock when a byte was lost.
    """

    def __init__(self, divisor):
        try:
            self.divisor = check_divisor(divisor)
        except ParamError:
            self._MustUse__silence = True   # refused: not an unused design
            raise
        super().__init__({"rx": In(1, init=1), "data": Out(stream.Signature(8)),
                          "framing_error": Out(1), "overrun": Out(1)})

    def elaborate(self, platform):
        m = Module()
        d = self.divisor
        line = Signal(init=1)
        m.submodules.sync = FFSynchronizer(self.rx, line, init=1)
        last = Signal(init=1)
        m.d.sync += last.eq(line)
        count = Signal(range(d))
        bit = Signal(range(10))
        shift = Signal(8)
        busy = Signal()
        with m.If(self.data.valid & self.data.ready):
            m.d.sync += self.data.valid.eq(0)
        with m.If(~busy):
            with m.If(last & ~line):           # a falling edge: perhaps a start bit
                m.d.sync += [busy.eq(1), bit.eq(0), count.eq(d // 2 - 1)]
        with m.Else():
            with m.If(count != 0):
                m.d.sync += count.eq(count - 1)
            with m.Else():
                m.d.sync += count.eq(d - 1)
                with m.If(bit == 0):
                    with m.If(line):           # not low mid-bit: a glitch, not a start
                        m.d.sync += busy.eq(0)
                    with m.Else():
                        m.d.sync += bit.eq(1)
                with m.Elif(bit < 9):
                    m.d.sync += [shift.eq((line << 7) | (shift >> 1)), bit.eq(bit + 1)]
                with m.Else():                 # the stop bit
                    m.d.sync += busy.eq(0)
                    with m.If(~line):
                        m.d.comb += self.framing_error.eq(1)
                    with m.Elif(self.data.valid & ~self.data.ready):
                        m.d.comb += self.overrun.eq(1)
                    with m.Else():
                        m.d.sync += [self.data.payload.eq(shift), self.data.valid.eq(1)]
        # after a bad stop bit the line may still be low: wait for it to rise (``last``
        # and ``line`` both low make no falling edge, so this holds by itself)
        return m


class UartTx(wiring.Component):
    """UART transmitter.

    Parameters
    ----------
    divisor : int
        Clocks per bit (at least :data:`MIN_DIVISOR`).

    Attributes
    ----------
    data : In(stream.Signature(8))
        Bytes to send; ``ready`` is high while the transmitter is idle.
    tx : Out(1)
        The line (idle high), from a register.
    """

    def __init__(self, divisor):
        try:
            self.divisor = check_divisor(divisor)
        except ParamError:
            self._MustUse__silence = True   # refused: not an unused design
            raise
        super().__init__({"data": In(stream.Signature(8)), "tx": Out(1, init=1)})

    def elaborate(self, platform):
        m = Module()
        d = self.divisor
        count = Signal(range(d))
        bits = Signal(9)                       # the 8 data bits then the stop bit
        left = Signal(range(11))               # bits still to finish, the current one too
        m.d.comb += self.data.ready.eq(left == 0)
        with m.If(self.data.valid & self.data.ready):
            m.d.sync += [self.tx.eq(0), bits.eq((1 << 8) | self.data.payload), left.eq(10),
                         count.eq(d - 1)]
        with m.Elif(left != 0):
            with m.If(count != 0):
                m.d.sync += count.eq(count - 1)
            with m.Else():
                m.d.sync += [left.eq(left - 1), count.eq(d - 1)]
                with m.If(left > 1):
                    m.d.sync += [self.tx.eq(bits[0]), bits.eq(bits >> 1)]
        return m
