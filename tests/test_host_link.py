"""The host link's frame receiver (hdl/link/host_link.py) against the host's reference
(host.codec.ReferenceReceiver) on every kind of frame, good and bad; the codec's round
trip and the CRC's check value; the link's build checks."""

import random
import time

import pytest
from amaranth.sim import Simulator

from hdl.link import framing as lf
from hdl.link.host_link import FrameReceiver, HostLink
from host.codec import Decoder, FrameError, ReferenceReceiver, encode
from host.link import Link, LinkError, Refused
from model.params import Params, ParamError

TIMEOUT = 24
C, N = lf.Cmd, lf.Nak


def good(rng, cmd=None):
    cmd = rng.choice(list(lf.REQUEST_LEN)) if cmd is None else cmd
    return encode(cmd, bytes(rng.randrange(256) for _ in range(lf.REQUEST_LEN[cmd])))


def bad_frames(rng):
    """(name, line items): a line item is a byte, "ferr" (a bad stop bit) or "quiet"."""
    f = bytearray(good(rng, C.CONFIG))
    crc = bytearray(f)
    crc[5] ^= 0x10
    wrong_crc = bytearray(f)
    wrong_crc[-1] ^= 1
    unknown = encode(0x42, b"\x01")
    length = encode(C.STEP, b"\x01\x02\x03")
    oversize = bytes([lf.SYNC, C.RUN, lf.MAX_PAYLOAD + 1]) + bytes(lf.MAX_PAYLOAD + 3)
    return [
        ("payload corrupted", list(crc) + ["quiet"]),
        ("crc corrupted", list(wrong_crc) + ["quiet"]),
        ("unknown command", list(unknown) + ["quiet"]),
        ("wrong length", list(length) + ["quiet"]),
        ("length above the buffer", list(oversize) + ["quiet"]),
        ("truncated", list(f[:7]) + ["quiet"]),
        ("truncated in the crc", list(f[:-1]) + ["quiet"]),
        ("noise", [0x00, 0x13, 0xFF] + ["quiet"]),
        ("noise then a frame glued on", [0x55] + list(good(rng)) + ["quiet"]),
        ("framing error", list(f[:4]) + ["ferr"] + list(f[4:]) + ["quiet"]),
        ("empty sync", [lf.SYNC, "quiet"]),
    ]


def simulate(items, spacing=3):
    """Run the receiver on ``items``; returns its events as the reference's tuples."""
    dut = FrameReceiver(TIMEOUT)
    got = []
    waited = [False]

    async def bench(ctx):
        async def idle(n):
            for _ in range(n):
                await tick()

        async def tick():
            if ctx.get(dut.event.valid) and waited[0]:  # taken a clock after it came
                ev = dut.event.payload
                if ctx.get(ev.nak):
                    got.append(("nak", ctx.get(ev.reason), ctx.get(ev.cmd)))
                else:
                    n = ctx.get(ev.length)
                    got.append(("frame", ctx.get(ev.cmd),
                                bytes(ctx.get(ev.payload[i]) for i in range(n))))
                ctx.set(dut.event.ready, 1)
            waited[0] = ctx.get(dut.event.valid)
            await ctx.tick()
            if ctx.get(dut.event.ready):
                waited[0] = False
            ctx.set(dut.event.ready, 0)
            ctx.set(dut.data.valid, 0)
            ctx.set(dut.framing_error, 0)

        for item in items:
            if item == "quiet":
                await idle(TIMEOUT + 4)
                continue
            if item == "ferr":
                ctx.set(dut.framing_error, 1)
            else:
                ctx.set(dut.data.valid, 1)
                ctx.set(dut.data.payload, item)
            await tick()
            await idle(spacing - 1)
        await idle(TIMEOUT + 4)

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
    return got


def reference(items):
    ref = ReferenceReceiver()
    out = []
    for item in items:
        out += ref.quiet() if item == "quiet" else ref.framing_error() if item == "ferr" \
            else ref.byte(item)
    return out + ref.quiet()


def test_crc_check_value():
    assert lf.crc16(b"123456789") == 0x29B1
    assert lf.crc16(b"") == lf.CRC_INIT


def test_codec_round_trip_and_bad_crc():
    rng = random.Random(1)
    frames = [(c, bytes(rng.randrange(256) for _ in range(n))) for c, n in
              [(0x81, 0), (0x85, 12), (lf.NAK, 2), (lf.TRACE, 12)]]
    stream = b"\x00\x11" + b"".join(encode(c, p) for c, p in frames)
    dec = Decoder()
    got = []
    for i in range(0, len(stream), 5):          # in pieces, as a serial port gives them
        got += dec.feed(stream[i:i + 5])
    assert got == frames and dec.skipped == 2
    bad = bytearray(encode(0x87, b"abc"))
    bad[4] ^= 1
    with pytest.raises(FrameError, match="bad CRC"):
        Decoder().feed(bytes(bad))


def test_reference_refuses_each_bad_frame():
    rng = random.Random(2)
    want = {"payload corrupted": N.CRC, "crc corrupted": N.CRC, "unknown command": N.UNKNOWN,
            "wrong length": N.LENGTH, "length above the buffer": N.LENGTH,
            "truncated": N.TRUNCATED, "truncated in the crc": N.TRUNCATED,
            "noise": N.NOISE, "noise then a frame glued on": N.NOISE,
            "framing error": N.FRAMING, "empty sync": N.TRUNCATED}
    for name, items in bad_frames(rng):
        out = reference(items)
        assert [o[:2] for o in out] == [("nak", want[name])], name


def test_receiver_matches_reference_on_every_bad_frame():
    rng = random.Random(3)
    items = []
    for name, bad in bad_frames(rng):
        items += list(good(rng)) + ["quiet"] + bad
    items += list(good(rng))
    want = reference(items)
    assert sum(o[0] == "nak" for o in want) == len(bad_frames(rng))
    assert simulate(items) == want


def test_receiver_matches_reference_random_streams():
    rng = random.Random(4)
    for trial in range(3):
        items = []
        for _ in range(12):
            r = rng.random()
            if r < 0.5:
                items += list(good(rng)) + (["quiet"] if rng.random() < 0.3 else [])
            else:
                f = list(good(rng))
                i = rng.randrange(len(f))
                f[i] = f[i] ^ (1 << rng.randrange(8)) if rng.random() < 0.7 else "ferr"
                items += f[:rng.randrange(1, len(f) + 1)] + ["quiet"]
        # (bytes come no faster than one per 3 clocks: the event is taken before the next)
        assert simulate(items, spacing=rng.choice([3, 4, 7])) == reference(items)


def test_receiver_busy_discards():
    """Bytes while an event waits (the engine busy) are refused once, as BUSY."""
    dut = FrameReceiver(TIMEOUT)
    got = []
    frame = encode(C.STATUS)

    async def bench(ctx):
        for b in frame + frame:             # the second arrives while the first waits
            ctx.set(dut.data.valid, 1)
            ctx.set(dut.data.payload, b)
            await ctx.tick()
            ctx.set(dut.data.valid, 0)
            await ctx.tick()
        for _ in range(TIMEOUT + 4):
            await ctx.tick()
        for _ in range(2):                  # take the first, then the refusal
            ctx.set(dut.event.ready, 1)
            got.append((ctx.get(dut.event.valid), ctx.get(dut.event.payload.nak),
                        ctx.get(dut.event.payload.reason)))
            await ctx.tick()
            ctx.set(dut.event.ready, 0)
            for _ in range(TIMEOUT + 4):
                await ctx.tick()

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
    assert got == [(1, 0, 0), (1, 1, N.BUSY)]


def test_link_checks():
    with pytest.raises(ParamError, match="timeout"):
        FrameReceiver(1)
    with pytest.raises(ParamError, match="divisor"):
        HostLink(Params(), False, 2)


class _LateNakChip:
    """A serial port whose chip answers READ_Q with the state's row (``state * 4 + action``)
    and refuses a frame corrupted on the line twice, as the board does when a noise byte
    lands before the CRC: NAK (CRC) at once, then NAK (busy) for the trailing bytes a few
    milliseconds later (and in any case before the answer to the next frame)."""

    def __init__(self):
        self.out, self.late, self.corrupt_next = bytearray(), [], False

    def _due(self):
        now = time.monotonic()
        for t, data in [x for x in self.late if x[0] <= now]:
            self.out += data
            self.late.remove((t, data))

    @property
    def in_waiting(self):
        self._due()
        return len(self.out)

    def write(self, data):
        # the chip has sent the second NAK before it answers anything after it
        self.out += b"".join(d for _, d in self.late)
        self.late.clear()
        decoded = Decoder().feed(bytes(data))
        for cmd, payload in decoded:
            if self.corrupt_next:
                self.corrupt_next = False
                self.out += encode(lf.NAK, bytes([N.CRC, cmd]))
                self.late.append((time.monotonic() + 0.005,
                                  encode(lf.NAK, bytes([N.BUSY, cmd]))))
                continue
            row = 0
            for a in range(4):
                row |= (payload[0] * 4 + a) << (a * 16)
            self.out += encode(lf.ack_code(cmd), row.to_bytes(8, "little"))

    def flush(self):
        pass

    def read(self, n=1):
        self._due()
        if not self.out:
            time.sleep(0.001)
            self._due()
        data, self.out[:] = bytes(self.out[:n]), self.out[n:]
        return data

    def close(self):
        pass


def test_answers_stay_paired_with_their_requests_after_a_double_nak():
    """A frame refused twice (the second NAK late) must not shift the answers: the next
    requests get their own rows, not the ones before."""
    chip = _LateNakChip()
    link = Link(chip, Params(q_width=16, q_frac=14), timeout=2)
    assert link.read_q(3) == [12, 13, 14, 15]
    chip.corrupt_next = True
    with pytest.raises(Refused, match="bad CRC"):
        link.read_q(5)
    assert link.read_q(17) == [68, 69, 70, 71]
    assert link.read_q(3) == [12, 13, 14, 15]


class _StreamingChip(_LateNakChip):
    """A chip in the middle of a RUN that streams trace records: whatever the host sends,
    what comes back is records."""

    def write(self, data):
        self.out += encode(lf.TRACE, bytes(12)) * 3


def test_a_host_that_opens_the_port_during_a_run_is_told_so():
    link = Link(_StreamingChip(), Params(), timeout=2)
    with pytest.raises(LinkError, match="in a RUN started before this host"):
        link.info()


class _RunningChip(_LateNakChip):
    """A chip in a RUN when the host's RESET comes: a record, the NAK of an INFO another
    host sent during the run, the RUN's answer, then the RESET's."""

    def write(self, data):
        assert data == encode(lf.Cmd.RESET)
        self.out += (encode(lf.TRACE, bytes(12)) + encode(lf.NAK, bytes([lf.Nak.BUSY,
                                                                         lf.Cmd.INFO]))
                     + encode(lf.ack_code(lf.Cmd.RUN), bytes(8))
                     + encode(lf.ack_code(lf.Cmd.RESET)))


def test_stop_drops_what_came_before_the_resets_answer():
    link = Link(_RunningChip(), Params(), timeout=2)
    assert link.stop() == 3


def test_a_port_that_fails_is_one_link_error():
    # a board unplugged, or the simulated board ended: the pty's other end closed, and the
    # port's reads fail with EIO (make board-sim met it as a traceback from drain)
    import os
    from host.link import open_port
    master, slave = os.openpty()
    port = open_port(os.ttyname(slave))
    os.close(slave)
    link = Link(port, Params(), timeout=1)
    os.close(master)
    try:
        for call in (link.reset, link.info, lambda: link.send_raw(b"\xa5" * 4096)):
            with pytest.raises(LinkError, match="the serial port failed"):
                call()
    finally:
        link.close()


class _LostResetChip(_LateNakChip):
    """A chip in a traced RUN that loses the host's first RESET on the line: records keep
    coming, and only the second RESET is answered (a host that waited for the first's
    answer while records came hung: make test did, under load)."""

    def __init__(self):
        super().__init__()
        self.resets, self.next_record = 0, time.monotonic()

    def _due(self):
        super()._due()
        if self.resets < 2 and time.monotonic() >= self.next_record:    # a record a 2 ms
            self.out += encode(lf.TRACE, bytes(12))
            self.next_record = time.monotonic() + 0.002

    def write(self, data):
        assert data == encode(lf.Cmd.RESET)
        self.resets += 1
        if self.resets == 2:
            self.out += encode(lf.ack_code(lf.Cmd.RESET))


def test_a_reset_lost_on_the_line_is_sent_again():
    chip = _LostResetChip()
    link = Link(chip, Params(), timeout=0.3)
    assert link.stop() > 0 and chip.resets == 2
    chip = _LostResetChip()
    chip.resets = -5           # it answers none of three: one clear error, no hang
    with pytest.raises(LinkError, match="no answer to 3 RESETs"):
        Link(chip, Params(), timeout=0.3).stop()


class _QuietLostResetChip(_LostResetChip):
    """An idle chip (no records) that loses the host's first RESET on the line."""

    def _due(self):
        _LateNakChip._due(self)


def test_a_reset_lost_on_a_quiet_line_is_sent_again_within_the_timeouts():
    chip = _QuietLostResetChip()
    assert Link(chip, Params(), timeout=0.2).stop() == 0 and chip.resets == 2
    chip = _QuietLostResetChip()
    chip.resets = -5           # it answers none: each RESET waits its timeout once
    start = time.monotonic()
    with pytest.raises(LinkError, match="no answer to 3 RESETs in 0.2 s each"):
        Link(chip, Params(), timeout=0.2).stop()
    assert chip.resets == -2 and time.monotonic() - start < 3 * 0.2 + 0.3


def test_stop_on_a_failed_port_is_one_link_error():
    import os
    from host.link import open_port
    master, slave = os.openpty()
    port = open_port(os.ttyname(slave))
    os.close(slave)
    os.close(master)
    link = Link(port, Params(), timeout=1)
    try:
        with pytest.raises(LinkError, match="the serial port failed"):
            link.stop()
    finally:
        link.close()
