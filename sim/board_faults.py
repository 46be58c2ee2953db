"""The faults :mod:`sim.board_sim` puts on the simulated board's line: bad frames (each
refused with its NAK), and line faults (a noise byte before a frame's CRC, which draws two
NAKs; stray SYNC bytes; a frame split by a pause longer than the receiver's timeout), each
followed by the check that nothing changed and that the next request's answer is its own;
and a second host opening the port during a RUN.
"""

from hdl.core.controller import LEARNER_CODES
from hdl.link import framing as lf
from host.codec import ReferenceReceiver, config_payload, encode, run_payload
from host.link import NAK_QUIET_S, Link, LinkError, open_port

__all__ = ["PAUSE", "bad_frames", "line_faults", "expected_naks", "inject",
           "reopen_during_run"]

#: A pause on the line longer than the receiver's timeout (40 bit times): the host waits
#: for the chip to refuse what came before it (its NAK), so that the pause is one in the
#: simulated board's time, however slowly the simulation runs.
PAUSE = "pause"


def bad_frames(world_on_chip, n_states):
    """The bad frames a run injects: ``(name, bytes, the NAK reason expected)``; each is
    followed by quiet on the line."""
    good = bytearray(encode(lf.Cmd.CONFIG, config_payload(LEARNER_CODES["q"], 12345, 678, 5)))
    payload = bytearray(good)
    payload[6] ^= 0x04
    crc = bytearray(good)
    crc[-2] ^= 0x80
    unsupported = (encode(lf.Cmd.STEP, bytes([0, 0])) if world_on_chip
                   else encode(lf.Cmd.RUN, bytes(5)))
    return [
        ("payload corrupted", bytes(payload), lf.Nak.CRC),
        ("crc corrupted", bytes(crc), lf.Nak.CRC),
        ("unknown command", encode(0x33, b"\x01\x02"), lf.Nak.UNKNOWN),
        ("wrong length", encode(lf.Cmd.READ_Q, b"\x01\x02"), lf.Nak.LENGTH),
        ("length above the buffer",
         bytes([lf.SYNC, lf.Cmd.CONFIG, 200]) + bytes(20), lf.Nak.LENGTH),
        ("truncated", bytes(good[:8]), lf.Nak.TRUNCATED),
        ("noise", bytes([0x00, 0xFF, 0x13, 0x37, 0x5A]), lf.Nak.NOISE),
        ("learner 3", encode(lf.Cmd.CONFIG, config_payload(3, 5, 6, 7)), lf.Nak.VALUE),
        ("seed 0", encode(lf.Cmd.CONFIG, config_payload(1, 0, 6, 7)), lf.Nak.VALUE),
        ("world seed 0", encode(lf.Cmd.CONFIG, config_payload(1, 5, 0, 7)), lf.Nak.VALUE),
        ("world seed past 31 bits",
         encode(lf.Cmd.CONFIG, config_payload(1, 5, 0xFFFFFFFF, 7)), lf.Nak.VALUE),
        ("Nc 0", encode(lf.Cmd.CONFIG, config_payload(1, 5, 6, 0)), lf.Nak.VALUE),
        ("state outside the grid", encode(lf.Cmd.READ_Q, bytes([n_states])), lf.Nak.VALUE),
        ("not this build's", unsupported, lf.Nak.UNSUPPORTED),
        ("the many-learner build's", encode(lf.Cmd.SLOT_READ, bytes(2)), lf.Nak.UNSUPPORTED),
    ] + ([("RUN flags beyond bit 0", encode(lf.Cmd.RUN, bytes([1, 0, 0, 0, 2])),
           lf.Nak.VALUE)] if world_on_chip else [])


def line_faults():
    """The line faults a run injects: ``(name, items)``, each item bytes or :data:`PAUSE`
    (quiet on the line); what the chip must answer is the reference receiver's
    (:func:`expected_naks`)."""
    status = encode(lf.Cmd.STATUS)
    config = encode(lf.Cmd.CONFIG, config_payload(LEARNER_CODES["q"], 12345, 678, 5))
    return [
        ("a noise byte before the CRC (two NAKs)", [config[:-2] + b"\x5a" + config[-2:]]),
        ("a stray SYNC", [bytes([lf.SYNC])]),
        ("a stray SYNC before a frame", [bytes([lf.SYNC]) + status]),
        ("a frame split by a pause", [status[:3], PAUSE, status[3:]]),
        ("a pause inside a frame's payload", [config[:9], PAUSE, config[9:]]),
    ]


def expected_naks(items):
    """The reasons of the NAKs the reference receiver gives for ``items`` (each pause and
    the end are quiet on the line); None if it would execute a frame."""
    ref = ReferenceReceiver()
    out = []
    for item in items:
        if item is PAUSE:
            out += ref.quiet()
        else:
            for b in item:
                out += ref.byte(b)
    out += ref.quiet()
    if any(kind != "nak" for kind, *_ in out):
        return None
    return [reason for _, reason, _ in out]


def inject(link, items, reasons, counts, status, moving=()):
    """Put ``items`` (bytes, or :data:`PAUSE`) on the line; count them refused if the chip
    answers with the NAKs of ``reasons`` (the first exactly; a later one may be ``BUSY``
    instead: bytes that came while the chip sent the NAK before), then nothing else: its
    figures from ``status`` unchanged but the frame counters and ``moving``, and the next
    request's answer its own."""
    before = status()
    counts["injected"] += 1
    got = []
    try:
        for item in items:
            if item is PAUSE:
                got.append(link.read_frame())
            else:
                link.send_raw(item)
        while len(got) < len(reasons):
            got.append(link.read_frame())
        # one more would be the chip's fault
        got.append(link.read_frame(timeout=5 * NAK_QUIET_S))
    except LinkError:
        pass
    after = status()
    same = all(before[k] == after[k] for k in before
               if k not in ("frames_ok", "frames_bad", "clocks", *moving))
    codes = [code for code, _ in got]
    why = [payload[0] for _, payload in got]
    ok = (codes == [lf.NAK] * len(reasons) and len(why) == len(reasons) and why[0] == reasons[0]
          and all(w in (r, lf.Nak.BUSY) for w, r in zip(why[1:], reasons[1:])) and same
          and after["frames_bad"] == before["frames_bad"] + len(reasons))
    counts["rejected"] += ok
    counts["naks"] = counts.get("naks", 0) + codes.count(lf.NAK)
    return ok


def reopen_during_run(link, port, params, steps):
    """A RUN streaming its records when a second host opens ``port``: told so in one
    error, it stops the run (``Link.stop``: a RESET during the RUN); then a RUN that would
    take 2**32 - 1 steps, untraced, stopped the same way; then ``steps`` steps run again
    from the configured run's first. Returns ``(the link now open, the records, problems
    found)``."""
    problems = []
    link.send_raw(encode(lf.Cmd.RUN, run_payload(5000, trace=True)))
    link.read_frame()
    link.close()
    link = Link(open_port(port), params, timeout=20)
    try:
        link.check()
        problems.append("a host opening the port during a RUN was not told of it")
    except LinkError as e:
        if "in a RUN started before this host" not in str(e):
            problems.append(f"a host opening the port during a RUN: {e}")
    link.stop()
    link.check()
    link.send_raw(encode(lf.Cmd.RUN, run_payload(0xFFFFFFFF, trace=False)))
    link.stop()
    if link.status()["steps"] != 0:
        problems.append("RESET during a RUN: the steps did not start again from 0")
    got, _, _ = link.run(steps)
    return link, got, problems
