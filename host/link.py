"""The host's driver of the board link over a serial port (pyserial): one request, one
answer (``docs/board.md``). :class:`Link` sends commands and decodes the chip's responses
with :mod:`host.codec`; a NAK raises :class:`Refused` with its reason. Before each request
the link drops whatever the chip sent that no request waits for (a refused frame's second
NAK), so that answers stay paired with their requests.
"""

import struct
import time
from contextlib import contextmanager

from hdl.link import framing as lf
from model.trace import FIELD_NAMES

from .codec import (Decoder, FrameError, config_payload, encode, run_payload,
                    slot_config_payload, start_payload, step_payload)

__all__ = ["LinkError", "NoAnswer", "PortFailed", "Refused", "Link", "open_port",
           "record_decoder"]


class LinkError(RuntimeError):
    """The link failed: no answer in time, or an answer that is not the one expected."""


class NoAnswer(LinkError):
    """Nothing came from the chip in time."""


class PortFailed(LinkError):
    """The serial port itself failed (:data:`PORT_FAILED`)."""


class Refused(LinkError):
    """The chip refused a frame (a NAK): ``reason`` (:class:`hdl.link.framing.Nak`) and the
    command code it met."""

    def __init__(self, reason, cmd):
        self.reason, self.cmd = reason, cmd
        what = lf.Cmd.NAMES.get(cmd, f"0x{cmd:02x}")
        super().__init__(f"the chip refused the frame ({lf.Nak.NAMES.get(reason, reason)}; "
                         f"command {what})")


def open_port(port, baud=115200):
    """A pyserial port: a device path (``/dev/ttyUSB1``) or a pyserial URL. Raises
    :class:`LinkError` naming the port when it cannot be opened."""
    try:
        import serial
    except ImportError:
        raise LinkError("pyserial is not installed: pip install pyserial (the project's "
                        "'host' extra)") from None
    try:
        return serial.serial_for_url(port, baudrate=baud, timeout=0.05)
    except (serial.SerialException, OSError, ValueError) as e:
        raise LinkError(f"cannot open the serial port {port}: "
                        f"{getattr(e, 'strerror', None) or e}") from None


def record_decoder(params, world_on_chip):
    """A function from a record's bytes to a tuple in :data:`model.trace.FIELD_NAMES`'
    order (``maze`` None with the world on the host), as the golden model's records."""
    fields = lf.trace_fields(params, world_on_chip)

    def decode(raw):
        x = int.from_bytes(raw, "little")
        values = {}
        for name, offset, width, signed in fields:
            v = (x >> offset) & ((1 << width) - 1)
            if signed and v >> (width - 1):
                v -= 1 << width
            values[name] = v
        return tuple(values.get(name) for name in FIELD_NAMES)
    return decode


#: How long the line must be quiet after a NAK before the next request: a refused frame's
#: trailing bytes can draw a second NAK (noise, or busy) a few milliseconds after the first.
NAK_QUIET_S = 0.02


#: What a host is told when the port itself fails (an OSError: pyserial's SerialException
#: is one; a pty whose other end closed reads as EIO).
PORT_FAILED = ("the serial port failed ({error}): the board was unplugged or reset, or "
               "(make board-sim) the simulated board has ended")


@contextmanager
def _port_errors():
    try:
        yield
    except OSError as e:
        raise PortFailed(PORT_FAILED.format(error=getattr(e, "strerror", None) or e)) from None


#: What a host that opens the port during another host's RUN is told.
RUN_STREAMING = ("the chip is in a RUN started before this host (its trace records, if "
                 "streamed, come before any answer): wait for the run to end, or stop it "
                 "(python -m host --port PORT reset)")


class Link:
    """The chip behind a serial port.

    Parameters
    ----------
    port : serial.Serial-like
        Has ``write``, ``read`` (with a timeout) and ``close``; see :func:`open_port`.
    params : model.params.Params
        What the chip was built for (checked against ``INFO`` by :meth:`check`).
    timeout : float
        Seconds to wait for an answer.
    """

    def __init__(self, port, params, timeout=5.0):
        self.port = port
        self.params = params
        self.timeout = timeout
        self.decoder = Decoder()
        self.frames = []
        self.world_on_chip = None
        self.slots = None
        self._decode = None

    def close(self):
        self.port.close()

    # -- frames ---------------------------------------------------------------------------

    def send_raw(self, data):
        """Write bytes as they are (a test's bad frames)."""
        with _port_errors():
            self.port.write(bytes(data))
            self.port.flush()

    def read_frame(self, timeout=None):
        """The next response ``(code, payload)``; :class:`LinkError` after ``timeout``."""
        wait = self.timeout if timeout is None else timeout
        deadline = time.monotonic() + wait
        while not self.frames:
            if time.monotonic() > deadline:
                raise NoAnswer(f"no answer from the chip in {wait:g} s")
            # what is there, else wait (up to the port's timeout) for one byte
            with _port_errors():
                data = self.port.read(max(1, getattr(self.port, "in_waiting", 0)))
            if data:
                try:
                    self.frames += self.decoder.feed(data)
                except FrameError as e:
                    raise LinkError(str(e)) from None
        return self.frames.pop(0)

    def drain(self, quiet=0.0):
        """Drop what the chip sent that no request waits for: the frames decoded, the bytes
        waiting, and with ``quiet`` (seconds) whatever comes until the line has been quiet
        that long. Each request drains first, and a NAK drains for :data:`NAK_QUIET_S`, so
        that an answer is never taken for the next request's."""
        self.frames.clear()
        with _port_errors():
            if not hasattr(self.port, "in_waiting"):     # (a property: it reads the port)
                return
        end = time.monotonic() + quiet
        while True:
            with _port_errors():
                n = self.port.in_waiting
                if n:
                    self.port.read(n)
            if n:
                end = time.monotonic() + quiet
            elif time.monotonic() >= end:
                break
            else:
                time.sleep(0.001)
        self.decoder = Decoder()

    def _refused(self, payload):
        self.drain(NAK_QUIET_S)
        return Refused(payload[0], payload[1])

    def _answer(self, cmd, timeout=None):
        code, payload = self.read_frame(timeout)
        if code == lf.NAK:
            raise self._refused(payload)
        if code == lf.TRACE:
            raise LinkError(RUN_STREAMING)
        if code != lf.ack_code(cmd):
            raise LinkError(f"expected the answer to {lf.Cmd.NAMES[cmd]}, got code "
                            f"0x{code:02x}")
        return payload

    def request(self, cmd, payload=b"", timeout=None):
        """Send a command; return its answer's payload (:class:`Refused` on a NAK)."""
        self.drain()
        self.send_raw(encode(cmd, payload))
        return self._answer(cmd, timeout)

    # -- commands ---------------------------------------------------------------------------

    def info(self):
        v = self.request(lf.Cmd.INFO)
        keys = ("version", "world_on_chip", "state_bits", "q_width", "rp_slots", "n_mazes",
                "trace_bytes", "trace_bits")
        info = dict(zip(keys, v))
        info["slots"] = int.from_bytes(v[8:10], "little") if len(v) >= 10 else None
        return info

    def check(self):
        """Read ``INFO`` and refuse a chip built for other sizes than :attr:`params`."""
        try:
            info = self.info()
        except Refused as e:
            if e.reason != lf.Nak.BUSY:
                raise
            raise LinkError(RUN_STREAMING) from None
        p = self.params
        want = {"version": lf.VERSION, "state_bits": p.state_bits, "q_width": p.q_width,
                "rp_slots": p.rp_slots}
        for k, v in want.items():
            if info[k] != v:
                raise LinkError(f"the chip was built with {k} = {info[k]}, the host "
                                f"expects {v}")
        self.world_on_chip = bool(info["world_on_chip"])
        self.slots = info["slots"]
        self._decode = record_decoder(p, self.world_on_chip)
        if lf.trace_bits(p, self.world_on_chip) != info["trace_bits"]:
            raise LinkError(f"the chip's trace records have {info['trace_bits']} bits, "
                            f"the host expects {lf.trace_bits(p, self.world_on_chip)}")
        return info

    def config(self, learner, seed_state, world_seed_state=1, nc=1000):
        self.request(lf.Cmd.CONFIG, config_payload(learner, seed_state, world_seed_state, nc))

    def reset(self):
        self.request(lf.Cmd.RESET)

    def stop(self, timeout=None, tries=3):
        """``RESET`` whatever the chip is doing (a ``RUN`` streaming its records, a batch):
        the frames before its answer (records, the run's answer, the NAK of a request sent
        during the run, a frame cut by the port's opening) are dropped. A RESET with no
        answer in ``timeout`` seconds (records still coming: it was lost on the line) is
        sent again (whether records still come or the line is quiet), ``tries`` times in all,
        so at most about ``tries * timeout`` seconds, then :class:`NoAnswer`. Returns how
        many frames were dropped."""
        wait = self.timeout if timeout is None else timeout
        self.drain()
        dropped = 0
        for sent in range(1, tries + 1):
            self.send_raw(encode(lf.Cmd.RESET))
            deadline = time.monotonic() + wait
            while (left := deadline - time.monotonic()) > 0:
                try:
                    code, payload = self.read_frame(left)
                except NoAnswer:
                    break           # a quiet line: this RESET was lost, send it again
                except PortFailed:
                    raise
                except LinkError:
                    self.decoder = Decoder()     # a frame cut short: find the next
                    dropped += 1
                    continue
                if code == lf.ack_code(lf.Cmd.RESET):
                    if sent > 1:     # an earlier RESET's answer may still come: not ours
                        self.drain(NAK_QUIET_S)
                    return dropped
                if code == lf.NAK and payload[1] == lf.Cmd.RESET:
                    raise self._refused(payload)
                dropped += 1        # a record, the run's answer, another request's NAK
        raise NoAnswer(f"the chip sent {dropped} frames but no answer to {tries} RESETs in "
                       f"{wait:g} s each")

    def run(self, steps, trace=True, on_record=None, timeout=None):
        """Run ``steps`` steps on the chip's world; with ``trace``, returns the records
        (each also given to ``on_record``). Returns ``(records, steps, reward)``, the last
        two since the reset."""
        self.drain()
        self.send_raw(encode(lf.Cmd.RUN, run_payload(steps, trace)))
        records = []
        while True:
            code, payload = self.read_frame(timeout)
            if code == lf.TRACE:
                rec = self._decode(payload)
                records.append(rec)
                if on_record:
                    on_record(rec)
                continue
            if code == lf.NAK:
                raise self._refused(payload)
            if code != lf.ack_code(lf.Cmd.RUN):
                raise LinkError(f"expected the answer to run, got code 0x{code:02x}")
            total, reward = struct.unpack("<II", payload)
            return records, total, reward

    def step(self, state, reward, end):
        """One observation in, ``(action, record)`` out (the world on the host)."""
        v = self.request(lf.Cmd.STEP, step_payload(state, reward, end))
        return v[0], self._decode(v[1:])

    def read_q(self, state):
        """The Q row of ``state``: four signed integers (the core's fixed point)."""
        x = int.from_bytes(self.request(lf.Cmd.READ_Q, bytes([state])), "little")
        w = self.params.q_width
        row = []
        for a in range(4):
            v = (x >> (a * w)) & ((1 << w) - 1)
            row.append(v - (1 << w) if v >> (w - 1) else v)
        return row

    def read_rp(self, state):
        """Each RP slot's action in ``state`` (slots above the RPs stored read 0)."""
        x = int.from_bytes(self.request(lf.Cmd.READ_RP, bytes([state])), "little")
        return [(x >> (2 * i)) & 3 for i in range(self.params.rp_slots)]

    def status(self):
        v = self.request(lf.Cmd.STATUS)
        steps, reward, ok, bad = struct.unpack("<IIHH", v[:12])
        return {"steps": steps, "reward": reward, "frames_ok": ok, "frames_bad": bad,
                "mode": v[12], "cursor": v[13], "n_rps": v[14], "error_code": v[15]}

    # -- the many-learner build ----------------------------------------------------------

    def slot_config(self, slot, learner, seed_state, world_seed_state, nc, steps):
        """Configure slot ``slot``'s run of the next batch."""
        self.request(lf.Cmd.SLOT_CONFIG, slot_config_payload(slot, learner, seed_state,
                                                             world_seed_state, nc, steps))

    def start(self, trace_slot=None):
        """Start the batch; with ``trace_slot`` that slot's records stream as ``TRACE``
        frames (:meth:`records`)."""
        self.request(lf.Cmd.START, start_payload(trace_slot))

    def records(self, n, timeout=None):
        """The next ``n`` streamed records (after :meth:`start` with a slot)."""
        out = []
        while len(out) < n:
            code, payload = self.read_frame(timeout)
            if code != lf.TRACE:
                raise LinkError(f"expected a trace record, got code 0x{code:02x}")
            out.append(self._decode(payload))
        return out

    def slot_read(self, slot):
        """Slot ``slot``'s totals: ``steps``, ``reward``, ``trials``, ``rps_built``,
        ``mode``, ``n_rps``, ``configured``, ``done``."""
        v = self.request(lf.Cmd.SLOT_READ, struct.pack("<H", slot))
        steps, reward, trials, built = struct.unpack("<IIIH", v[:14])
        return {"steps": steps, "reward": reward, "trials": trials, "rps_built": built,
                "mode": v[14], "n_rps": v[15], "configured": bool(v[16] & 1),
                "done": bool(v[16] & 2)}

    def sweep_status(self):
        """The batch's progress: ``running``, ``configured``, ``done``, the frame counters,
        ``clocks`` since ``START``, ``tracing``."""
        v = self.request(lf.Cmd.SWEEP_STATUS)
        configured, done, ok, bad, clocks = struct.unpack("<HHHHI", v[1:13])
        return {"running": bool(v[0]), "configured": configured, "done": done,
                "frames_ok": ok, "frames_bad": bad, "clocks": clocks, "tracing": bool(v[13])}

    def dump(self):
        """The whole Q-table (a list of rows) and RP memory (per state, each slot's)."""
        n = self.params.n_states
        return [self.read_q(s) for s in range(n)], [self.read_rp(s) for s in range(n)]
