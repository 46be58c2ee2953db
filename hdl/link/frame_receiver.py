"""The host link's frame receiver: bytes from the UART to checked frames or refusals
(framing, length, CRC, code; a NAK's reason), the gateware of
:class:`host.codec.ReferenceReceiver` (``tests/test_host_link.py`` holds the two equal on
every kind of bad frame). The framing is :mod:`hdl.link.framing`'s.
"""

from amaranth.hdl import Cat, Module, Mux, Signal
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from model.params import ParamError

from . import framing as lf

__all__ = ["event_layout", "crc_step", "FrameReceiver"]


def event_layout():
    """What the receiver hands the engine: a frame to run (``nak`` 0) or a refusal
    (``nak`` 1, with its :class:`~hdl.link.framing.Nak` reason), the command code met, the
    payload's length and bytes."""
    return data.StructLayout({"nak": 1, "reason": 8, "cmd": 8, "length": 8,
                              "payload": data.ArrayLayout(8, lf.MAX_PAYLOAD)})


def crc_step(m, crc, byte, name):
    """The CRC register after ``byte`` (:func:`hdl.link.framing.crc16_update`): eight steps
    of the bit-serial update, each a signal of its own (so the expression stays small)."""
    value = Signal(16, name=f"{name}_in")
    m.d.comb += value.eq(crc ^ (byte << 8))
    for i in range(8):
        nxt = Signal(16, name=f"{name}_{i}")
        m.d.comb += nxt.eq((value << 1)[:16] ^ (value[15].replicate(16) & lf.CRC_POLY))
        value = nxt
    return value


class FrameReceiver(wiring.Component):
    """Bytes to checked frames (see :class:`host.codec.ReferenceReceiver`, its reference).

    Parameters
    ----------
    timeout : int
        Clocks of quiet line after which a frame under way is refused as truncated, and
        discarded bytes are refused once (a few byte times; on a board, milliseconds).

    Attributes
    ----------
    data : In(stream.Signature(8))
        Received bytes (always ready).
    framing_error : In(1)
        A byte with a bad stop bit was met (one clock).
    event : Out(stream.Signature(event_layout()))
        One per frame: run it, or refuse it. While an event waits for the engine, bytes
        that arrive are discarded and refused (``BUSY``) once it is taken and the line is
        quiet.
    """

    def __init__(self, timeout):
        if not isinstance(timeout, int) or timeout < 2:
            self._MustUse__silence = True
            raise ParamError(f"timeout={timeout!r}: must be an integer of at least 2 clocks")
        self.timeout = timeout
        super().__init__({"data": In(stream.Signature(8)), "framing_error": In(1),
                          "event": Out(stream.Signature(event_layout()))})

    def elaborate(self, platform):
        m = Module()
        ev = self.event.payload
        quiet = Signal(range(self.timeout + 1))
        got = Signal()
        byte = self.data.payload
        m.d.comb += [self.data.ready.eq(1), got.eq(self.data.valid)]
        activity = got | self.framing_error
        with m.If(activity):
            m.d.sync += quiet.eq(0)
        with m.Elif(quiet != self.timeout):
            m.d.sync += quiet.eq(quiet + 1)
        idle = (quiet == self.timeout) & ~activity

        crc = Signal(16)
        rx_crc = Signal(8)
        count = Signal(range(lf.MAX_PAYLOAD + 1))
        reason = Signal(8)
        cmd = Signal(8)
        length = Signal(8)
        payload = Signal(data.ArrayLayout(8, lf.MAX_PAYLOAD))

        # one byte into the CRC register: eight steps of the bit-serial update, unrolled
        crc_in = crc_step(m, crc, byte, "rx_crc")

        def emit(nak, why, code):
            m.d.sync += [self.event.valid.eq(1), ev.nak.eq(nak), ev.reason.eq(why),
                         ev.cmd.eq(code), ev.length.eq(length), ev.payload.eq(payload)]

        with m.If(self.event.valid & self.event.ready):
            m.d.sync += self.event.valid.eq(0)
        pending = self.event.valid

        with m.FSM():
            with m.State("HUNT"):
                with m.If(self.framing_error):
                    m.d.sync += reason.eq(lf.Nak.FRAMING)
                    m.next = "DISCARD"
                with m.Elif(got & pending):
                    m.d.sync += reason.eq(lf.Nak.BUSY)
                    m.next = "DISCARD"
                with m.Elif(got & (byte == lf.SYNC)):
                    m.d.sync += [crc.eq(lf.CRC_INIT), count.eq(0), cmd.eq(0), length.eq(0)]
                    m.next = "CMD"
                with m.Elif(got):
                    m.d.sync += reason.eq(lf.Nak.NOISE)
                    m.next = "DISCARD"
            with m.State("DISCARD"):
                with m.If(idle & ~pending):
                    emit(1, reason, Mux(reason == lf.Nak.LENGTH, cmd, 0))
                    m.next = "HUNT"
            for name in ("CMD", "LEN", "PAYLOAD", "CRC_HI", "CRC_LO"):
                with m.State(name):
                    with m.If(self.framing_error):
                        m.d.sync += reason.eq(lf.Nak.FRAMING)
                        m.next = "DISCARD"
                    with m.Elif(got):
                        if name == "CMD":
                            m.d.sync += [cmd.eq(byte), crc.eq(crc_in)]
                            m.next = "LEN"
                        elif name == "LEN":
                            with m.If(byte > lf.MAX_PAYLOAD):
                                m.d.sync += reason.eq(lf.Nak.LENGTH)
                                m.next = "DISCARD"
                            with m.Else():
                                m.d.sync += [length.eq(byte), crc.eq(crc_in)]
                                with m.If(byte == 0):
                                    m.next = "CRC_HI"
                                with m.Else():
                                    m.next = "PAYLOAD"
                        elif name == "PAYLOAD":
                            with m.Switch(count):
                                for i in range(lf.MAX_PAYLOAD):
                                    with m.Case(i):
                                        m.d.sync += payload[i].eq(byte)
                            m.d.sync += [crc.eq(crc_in), count.eq(count + 1)]
                            with m.If(count + 1 == length):
                                m.next = "CRC_HI"
                        elif name == "CRC_HI":
                            m.d.sync += rx_crc.eq(byte)
                            m.next = "CRC_LO"
                        else:
                            known = Signal()
                            good_len = Signal()
                            with m.Switch(cmd):
                                for code, n in lf.REQUEST_LEN.items():
                                    with m.Case(code):
                                        m.d.comb += [known.eq(1), good_len.eq(length == n)]
                            with m.If(Cat(byte, rx_crc) != crc):
                                emit(1, lf.Nak.CRC, cmd)
                            with m.Elif(~known):
                                emit(1, lf.Nak.UNKNOWN, cmd)
                            with m.Elif(~good_len):
                                emit(1, lf.Nak.LENGTH, cmd)
                            with m.Else():
                                emit(0, 0, cmd)
                            m.next = "HUNT"
                    with m.Elif(idle):
                        emit(1, lf.Nak.TRUNCATED, cmd)
                        m.next = "HUNT"
        return m
