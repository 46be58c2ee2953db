"""Frames of the host link (``docs/board.md``): the encoder, the host's decoder of the
chip's responses, and the reference receiver, a Python model of what the gateware's frame
receiver (:class:`hdl.link.host_link.FrameReceiver`) makes of a byte stream.

The framing itself (codes, lengths, the CRC) is :mod:`hdl.link.framing`'s.
"""

import struct

from hdl.link.framing import CRC_INIT, MAX_PAYLOAD, REQUEST_LEN, SYNC, Nak, crc16, crc16_update

__all__ = ["FrameError", "encode", "Decoder", "ReferenceReceiver", "u32", "u16",
           "config_payload", "run_payload", "step_payload", "slot_config_payload",
           "start_payload"]


class FrameError(ValueError):
    """A response from the chip that is not a good frame; the message says why."""


def encode(code, payload=b""):
    """The frame ``SYNC CODE LEN PAYLOAD CRC`` of ``code`` and ``payload``."""
    payload = bytes(payload)
    if not 0 <= code <= 0xFF:
        raise ValueError(f"code {code!r}: must be a byte")
    if len(payload) > 0xFF:
        raise ValueError(f"payload of {len(payload)} bytes: at most 255")
    body = bytes([code, len(payload)]) + payload
    crc = crc16(body)
    return bytes([SYNC]) + body + bytes([crc >> 8, crc & 0xFF])


def u32(value):
    return struct.pack("<I", value)


def u16(value):
    return struct.pack("<H", value)


def config_payload(learner, seed_state, world_seed_state=1, nc=1000):
    """``CONFIG``'s payload: the learner's code and the two LFSR registers, Nc."""
    return bytes([learner]) + u32(seed_state) + u32(world_seed_state) + u32(nc)


def run_payload(steps, trace=True):
    return u32(steps) + bytes([1 if trace else 0])


def step_payload(state, reward, end):
    return bytes([state, (1 if reward else 0) | (2 if end else 0)])


def slot_config_payload(slot, learner, seed_state, world_seed_state, nc, steps):
    """``SLOT_CONFIG``'s payload: the slot, then as ``CONFIG``'s, then the run's steps."""
    return u16(slot) + config_payload(learner, seed_state, world_seed_state, nc) + u32(steps)


def start_payload(trace_slot=None):
    """``START``'s payload: stream ``trace_slot``'s records, or none (``None``)."""
    return bytes([0 if trace_slot is None else 1]) + u16(trace_slot or 0)


class Decoder:
    """The host's decoder of the chip's frames: :meth:`feed` bytes, get ``(code, payload)``
    for each good frame. Bytes before a SYNC are skipped (and counted in
    :attr:`skipped`); a frame whose CRC does not match raises :class:`FrameError`."""

    def __init__(self):
        self.buffer = bytearray()
        self.skipped = 0

    def feed(self, data):
        self.buffer += data
        out = []
        while True:
            try:
                start = self.buffer.index(SYNC)
            except ValueError:
                self.skipped += len(self.buffer)
                self.buffer.clear()
                return out
            self.skipped += start
            del self.buffer[:start]
            if len(self.buffer) < 3:
                return out
            n = self.buffer[2]
            if len(self.buffer) < 5 + n:
                return out
            frame = bytes(self.buffer[:5 + n])
            del self.buffer[:5 + n]
            crc = crc16(frame[1:3 + n])
            if crc != (frame[3 + n] << 8 | frame[4 + n]):
                raise FrameError(f"a response with a bad CRC (code 0x{frame[1]:02x}, "
                                 f"{n} bytes)")
            out.append((frame[1], frame[3:3 + n]))


class ReferenceReceiver:
    """What the gateware's receiver does with a line: the reference its test compares with.

    Feed it :meth:`byte`, :meth:`framing_error` (a byte with a bad stop bit) and
    :meth:`quiet` (the line was idle for the inter-byte timeout); each returns the list of
    outcomes, ``("frame", cmd, payload)`` for a frame the chip executes and ``("nak",
    reason, cmd)`` for one it refuses (``cmd`` 0 when no command byte was met).

    States: hunting for SYNC, then CMD, LEN, the payload and the two CRC bytes. A complete
    frame is checked in this order: CRC, a known command, its payload length. A byte
    outside a frame, a framing error or a length above :data:`MAX_PAYLOAD` makes it
    discard every byte until the line is quiet, then refuse once (``NOISE``, ``FRAMING``,
    ``LENGTH``); a frame cut short is refused when the line goes quiet (``TRUNCATED``).
    """

    HUNT, CMD, LEN, PAYLOAD, CRC_HI, CRC_LO, DISCARD = range(7)

    def __init__(self):
        self.state = self.HUNT
        self.cmd = 0
        self.length = 0
        self.payload = bytearray()
        self.crc = CRC_INIT
        self.rx_crc = 0
        self.reason = 0

    def _discard(self, reason):
        self.state = self.DISCARD
        self.reason = reason
        return []

    def byte(self, b):
        s = self.state
        if s == self.DISCARD:
            return []
        if s == self.HUNT:
            if b == SYNC:
                self.state, self.cmd, self.crc = self.CMD, 0, CRC_INIT
                self.payload = bytearray()
                return []
            return self._discard(Nak.NOISE)
        if s == self.CMD:
            self.cmd, self.crc, self.state = b, crc16_update(self.crc, b), self.LEN
            return []
        if s == self.LEN:
            if b > MAX_PAYLOAD:
                return self._discard(Nak.LENGTH)
            self.length, self.crc = b, crc16_update(self.crc, b)
            self.state = self.PAYLOAD if b else self.CRC_HI
            return []
        if s == self.PAYLOAD:
            self.payload.append(b)
            self.crc = crc16_update(self.crc, b)
            if len(self.payload) == self.length:
                self.state = self.CRC_HI
            return []
        if s == self.CRC_HI:
            self.rx_crc, self.state = b << 8, self.CRC_LO
            return []
        # CRC_LO: the frame is complete
        self.state = self.HUNT
        if (self.rx_crc | b) != self.crc:
            return [("nak", Nak.CRC, self.cmd)]
        if self.cmd not in REQUEST_LEN:
            return [("nak", Nak.UNKNOWN, self.cmd)]
        if self.length != REQUEST_LEN[self.cmd]:
            return [("nak", Nak.LENGTH, self.cmd)]
        return [("frame", self.cmd, bytes(self.payload))]

    def framing_error(self):
        if self.state == self.DISCARD:
            return []
        return self._discard(Nak.FRAMING)

    def quiet(self):
        s = self.state
        self.state = self.HUNT
        if s == self.DISCARD:
            return [("nak", self.reason, self.cmd if self.reason == Nak.LENGTH else 0)]
        if s == self.HUNT:
            return []
        return [("nak", Nak.TRUNCATED, self.cmd)]
