"""The host link's framing, defined once: read by the gateware (:mod:`hdl.link.host_link`) and by
the host (:mod:`host.codec`). Pure Python data and arithmetic (no Amaranth), so that the
host needs nothing of the hardware's tool chain. ``docs/board.md`` documents it.

It lives in :mod:`hdl` (not :mod:`model`) because it is the hardware's contract: the
generator reads it, and the import rule (model <- hdl <- sim, host) lets :mod:`host` read
it too, never the other way round.

A frame, either way (host to chip: a command; chip to host: a response)::

    SYNC  CODE  LEN  PAYLOAD[LEN]  CRC_HI  CRC_LO

``SYNC`` is :data:`SYNC`; ``LEN`` the payload's length in bytes (0 to :data:`MAX_PAYLOAD`);
the CRC is CRC-16/CCITT-FALSE (:data:`CRC_POLY`, :data:`CRC_INIT`, no reflection, no final
XOR) over ``CODE``, ``LEN`` and the payload, sent high byte first. Multi-byte integers in
payloads are little-endian. A response's code is the command's with bit 7 set
(:func:`ack_code`), or :data:`NAK` (payload: a :class:`Nak` reason and the command code
met, 0 when none), or :data:`TRACE` (one trace record, streamed during ``RUN``).
"""

__all__ = ["SYNC", "CRC_POLY", "CRC_INIT", "MAX_PAYLOAD", "NAK", "TRACE", "Cmd", "Nak",
           "REQUEST_LEN", "crc16_update", "crc16", "ack_code", "VERSION", "STATUS_LEN",
           "INFO_LEN", "RUN_DONE_LEN", "SLOT_READ_LEN", "SWEEP_STATUS_LEN", "SWEEP_COMMANDS",
           "trace_fields", "trace_bits", "trace_bytes",
           "q_row_bytes", "rp_word_bytes", "response_len", "MAX_STATE_BITS"]

#: The byte that starts every frame.
SYNC = 0xA5

#: CRC-16/CCITT-FALSE: x^16 + x^12 + x^5 + 1, register starting at 0xFFFF, MSB first.
CRC_POLY = 0x1021
CRC_INIT = 0xFFFF

#: The longest payload a command may carry (the gateware's frame buffer).
MAX_PAYLOAD = 19

#: The framing's version (``INFO`` reports it). 2: the many-learner build's commands
#: (``SLOT_CONFIG`` to ``SWEEP_STATUS``), ``INFO``'s slot count, ``MAX_PAYLOAD`` 19.
VERSION = 2

#: The widest state a frame's state byte holds (a 16x16 grid).
MAX_STATE_BITS = 8


class Cmd:
    """Command codes (host to chip) and what each payload holds."""
    CONFIG = 0x01   # learner u8, seed u32, world_seed u32, nc u32: kept, used at RESET
    RESET = 0x02    # (none): a new run with the configuration
    RUN = 0x03      # steps u32, flags u8 (bit 0: stream trace records): world on the chip
    STEP = 0x04     # state u8, flags u8 (bit 0 reward, bit 1 end): world on the host
    READ_Q = 0x05   # state u8: that state's Q row
    READ_RP = 0x06  # state u8: every RP slot's action in that state
    STATUS = 0x07   # (none): counters and the learner's state
    INFO = 0x08     # (none): what the chip was built for
    # the many-learner build's (``INFO``'s slots above 1): a batch of runs, one per slot
    SLOT_CONFIG = 0x09  # slot u16, learner u8, seed u32, world_seed u32, nc u32, steps u32
    START = 0x0A        # flags u8 (bit 0: stream slot trace_slot's records), trace_slot u16
    SLOT_READ = 0x0B    # slot u16: that slot's totals
    SWEEP_STATUS = 0x0C  # (none): the batch's progress and the link's counters

    NAMES = {0x01: "config", 0x02: "reset", 0x03: "run", 0x04: "step", 0x05: "read_q",
             0x06: "read_rp", 0x07: "status", 0x08: "info", 0x09: "slot_config",
             0x0A: "start", 0x0B: "slot_read", 0x0C: "sweep_status"}


#: The many-learner build's own commands (the single builds refuse them as UNSUPPORTED).
SWEEP_COMMANDS = (Cmd.SLOT_CONFIG, Cmd.START, Cmd.SLOT_READ, Cmd.SWEEP_STATUS)

#: Each command's payload length; any other length is refused.
REQUEST_LEN = {Cmd.CONFIG: 13, Cmd.RESET: 0, Cmd.RUN: 5, Cmd.STEP: 2, Cmd.READ_Q: 1,
               Cmd.READ_RP: 1, Cmd.STATUS: 0, Cmd.INFO: 0, Cmd.SLOT_CONFIG: 19,
               Cmd.START: 3, Cmd.SLOT_READ: 2, Cmd.SWEEP_STATUS: 0}

#: Response codes besides the acknowledgements.
NAK = 0xFF
TRACE = 0xF0


class Nak:
    """Why a frame was refused (the first payload byte of a :data:`NAK`). A refused frame
    changes nothing on the chip."""
    CRC = 1           # the CRC does not match
    UNKNOWN = 2       # no such command
    LENGTH = 3        # the payload's length is not the command's (or above MAX_PAYLOAD)
    TRUNCATED = 4     # the line went quiet inside a frame (the inter-byte timeout)
    NOISE = 5         # bytes outside any frame (before a SYNC), then quiet
    VALUE = 6         # a field outside the contract (learner 3, seed 0, a state outside
                      # the grid, 0 steps)
    UNSUPPORTED = 7   # a command this build does not do (RUN with the world on the host,
                      # STEP with the world on the chip)
    FRAMING = 8       # a byte with a bad stop bit (line noise)
    CORE_ERROR = 9    # the core's sticky error is up (RESET first)
    BUSY = 10         # bytes that came while a command ran (one at a time: wait for its
                      # answer)
    RUNNING = 11      # a batch runs (many-learner build: SLOT_CONFIG, START wait for RESET)

    NAMES = {1: "bad CRC", 2: "unknown command", 3: "bad length", 4: "truncated frame",
             5: "noise", 6: "value outside the contract", 7: "not supported by this build",
             8: "UART framing error", 9: "core error (reset it)",
             10: "bytes while busy", 11: "a batch is running (reset it)"}


#: Payload lengths of the fixed responses.
STATUS_LEN = 16     # steps u32, reward u32, frames_ok u16, frames_bad u16,
                    # mode u8, cursor u8, n_rps u8, error_code u8
INFO_LEN = 10       # version u8, world_on_chip u8, state_bits u8, q_width u8, rp_slots u8,
                    # n_mazes u8, trace_bytes u8, trace bits u8 (the record's width),
                    # slots u16 (learners on the chip: 1 but in the many-learner build)
RUN_DONE_LEN = 8    # steps u32 (since reset), reward u32 (since reset)
SLOT_READ_LEN = 17  # steps u32, reward u32, trials u32, rps_built u16, mode u8, n_rps u8,
                    # flags u8 (bit 0 configured, bit 1 done)
SWEEP_STATUS_LEN = 15  # running u8, configured u16, done u16, frames_ok u16,
                       # frames_bad u16, clocks u32 (from START until every configured
                       # slot is done; saturating), tracing u8,
                       # 0 u8


def crc16_update(crc, byte):
    """One byte into the CRC register (the gateware's one-clock update, bit by bit)."""
    crc ^= (byte & 0xFF) << 8
    for _ in range(8):
        crc = ((crc << 1) ^ CRC_POLY) if crc & 0x8000 else crc << 1
        crc &= 0xFFFF
    return crc


def crc16(data, crc=CRC_INIT):
    """CRC-16/CCITT-FALSE of ``data`` (``crc16(b"123456789") == 0x29B1``)."""
    for b in data:
        crc = crc16_update(crc, b)
    return crc


def ack_code(cmd):
    """A command's acknowledgement code."""
    return cmd | 0x80


def trace_fields(params, world_on_chip):
    """``[(name, offset, width, signed)]`` of a trace record on the wire: the fields of
    :data:`model.trace.FIELDS` (the ``maze`` field only with the world on the chip), in
    order, from bit 0 (as :func:`hdl.core.learner_core.trace_layout` and
    :func:`hdl.world.closed_loop.loop_trace_layout` lay them out)."""
    from model.trace import FIELDS
    out, offset = [], 0
    for name, width, is_signed, core, _ in FIELDS:
        if core or world_on_chip:
            w = width(params)
            out.append((name, offset, w, is_signed))
            offset += w
    return out


def trace_bits(params, world_on_chip):
    name, offset, width, _ = trace_fields(params, world_on_chip)[-1]
    return offset + width


def trace_bytes(params, world_on_chip):
    """Bytes of a record on the wire (little-endian, the last byte zero-padded)."""
    return (trace_bits(params, world_on_chip) + 7) // 8


def q_row_bytes(params):
    """Bytes of a ``READ_Q`` answer: the row as the core's ``q_rb_data`` (action ``a``'s
    value at bits ``a * q_width``), little-endian."""
    return (4 * params.q_width + 7) // 8


def rp_word_bytes(params):
    """Bytes of a ``READ_RP`` answer: slot ``i``'s action at bits ``2i``, little-endian."""
    return (2 * params.rp_slots + 7) // 8


def response_len(cmd, params, world_on_chip):
    """The payload length of ``cmd``'s acknowledgement."""
    return {Cmd.CONFIG: 0, Cmd.RESET: 0, Cmd.RUN: RUN_DONE_LEN,
            Cmd.STEP: 1 + trace_bytes(params, world_on_chip),
            Cmd.READ_Q: q_row_bytes(params), Cmd.READ_RP: rp_word_bytes(params),
            Cmd.STATUS: STATUS_LEN, Cmd.INFO: INFO_LEN, Cmd.SLOT_CONFIG: 0, Cmd.START: 0,
            Cmd.SLOT_READ: SLOT_READ_LEN, Cmd.SWEEP_STATUS: SWEEP_STATUS_LEN}[cmd]
