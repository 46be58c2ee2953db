"""The host link's gateware: frames in over a UART, commands run on the learner, responses
out. The framing is :mod:`hdl.link.framing`'s; ``docs/board.md`` documents it.

:class:`HostLink` holds the UART, the frame receiver (:mod:`hdl.link.frame_receiver`), the
command engine and the response sender around a :class:`~hdl.link.brain.Brain` (the learner
the link drives); its ports are a UART's two pins and the LEDs' status, so the board tops
(:mod:`flow.board`) and the simulated board (:mod:`sim.board_sim`) are thin.

A refused frame changes nothing: the engine acts on a frame only once it is whole and its
CRC, code, length and values have passed; a refusal only sends a NAK and counts it.
"""

from amaranth.hdl import Cat, Const, Module, Mux, ResetInserter, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.core.controller import LEARNER_CODES
from hdl.world.maze_world import world_seed_state
from model.lfsr import WIDTH as LFSR_WIDTH
from model.lfsr import seed_state
from model.params import ParamError

from . import framing as lf
from .brain import Brain, check_link
from .frame_receiver import FrameReceiver, crc_step, event_layout
from .uart import UartRx, UartTx, check_divisor

# FrameReceiver, Brain, event_layout and check_link live in their own modules; they are
# re-exported here, where the board tops, the simulated board and the tests import them.
__all__ = ["event_layout", "FrameReceiver", "Brain", "HostLink", "DEFAULT_CONFIG",
           "check_link"]

#: The configuration after power-up: the RP system, the run seed 0, Nc = 1000.
DEFAULT_CONFIG = {"learner": LEARNER_CODES["rp"], "seed": seed_state(0),
                  "world_seed": world_seed_state(0), "nc": 1000}


class HostLink(wiring.Component):
    """The learner behind a UART: the chip's side of the host link.

    Parameters
    ----------
    params : model.params.Params
    world_on_chip : bool
        See :class:`Brain`.
    divisor : int
        Clocks per UART bit.
    timeout : int, optional
        The receiver's quiet-line timeout in clocks (default: 40 bit times).
    mazes : sequence of Maze, optional

    Attributes
    ----------
    rx : In(1), tx : Out(1)
        The UART's pins (idle high).
    mode, n_rps, error : Out
        The learner's mode and RP count and the core's error, for LEDs.
    busy : Out(1)
        A command is running (a RUN's steps, say).
    refused : Out(1)
        High for one clock on each refused frame.
    """

    def __init__(self, params, world_on_chip, divisor, timeout=None, mazes=None):
        try:
            self.mazes = check_link(params, world_on_chip, mazes)
            self.divisor = check_divisor(divisor)
        except ParamError:
            self._MustUse__silence = True
            raise
        self.params = params
        self.world_on_chip = world_on_chip
        self.timeout = 40 * divisor if timeout is None else timeout
        super().__init__({"rx": In(1, init=1), "tx": Out(1, init=1), "mode": Out(2),
                          "n_rps": Out(params.rp_count_bits), "error": Out(1),
                          "busy": Out(1), "refused": Out(1)})

    def elaborate(self, platform):
        m = Module()
        p = self.params
        chip = self.world_on_chip
        m.submodules.rx = rx = UartRx(self.divisor)
        m.submodules.tx = tx = UartTx(self.divisor)
        m.submodules.frames = frames = FrameReceiver(self.timeout)
        m.d.comb += rx.rx.eq(self.rx), self.tx.eq(tx.tx)
        wiring.connect(m, rx.data, frames.data)
        m.d.comb += frames.framing_error.eq(rx.framing_error)

        # the run's configuration: CONFIG writes cfg_*, RESET copies it into run_*
        cfg = {k: Signal(32 if k in ("seed", "world_seed", "nc") else 2, init=v,
                         name=f"cfg_{k}") for k, v in DEFAULT_CONFIG.items()}
        run = {k: Signal.like(v, name=f"run_{k}") for k, v in cfg.items()}
        brain_rst = Signal()
        brain = Brain(p, chip, self.mazes)
        m.submodules.brain = ResetInserter(brain_rst)(brain)
        m.d.comb += [brain.learner.eq(run["learner"]), brain.seed.eq(run["seed"])]
        if chip:
            m.d.comb += [brain.world_seed.eq(run["world_seed"]), brain.nc.eq(run["nc"])]
        m.d.comb += [self.mode.eq(brain.mode), self.n_rps.eq(brain.n_rps),
                     self.error.eq(brain.error)]

        ev = frames.event.payload
        arg8 = ev.payload[0]
        arg32 = Cat(*(ev.payload[i] for i in range(4)))
        m.d.comb += [brain.q_rb_addr.eq(arg8), brain.rp_rb_addr.eq(arg8)]

        # counters
        steps = Signal(32)
        reward = Signal(32)
        frames_ok = Signal(16)
        frames_bad = Signal(16)
        fields = {name: (off, w) for name, off, w, _ in lf.trace_fields(p, chip)}
        record = brain.trace.payload
        off, _ = fields["reward"]
        with m.If(brain.trace.valid & brain.trace.ready):
            m.d.sync += [steps.eq(steps + 1), reward.eq(reward + record[off])]

        # the response sender: SYNC CODE LEN PAYLOAD CRC from the selected source
        kinds = ["none", "nak", "run", "step", "trace", "q", "rp", "status", "info"]
        kind = Signal(range(len(kinds)))
        code = Signal(8)
        length = Signal(8)
        nak_reason = Signal(8)
        nak_cmd = Signal(8)
        action = Signal(2)
        tb = lf.trace_bytes(p, chip)
        info = Cat(Const(lf.VERSION, 8), Const(int(chip), 8), Const(p.state_bits, 8),
                   Const(p.q_width, 8), Const(p.rp_slots, 8),
                   Const(len(self.mazes) if chip else 0, 8), Const(tb, 8),
                   Const(lf.trace_bits(p, chip), 8))
        status = Cat(steps, reward, frames_ok, frames_bad, brain.mode,
                     Const(0, 6), brain.cursor, Const(0, 8 - p.rp_index_bits),
                     brain.n_rps, Const(0, 8 - p.rp_count_bits), brain.error_code,
                     Const(0, 6))
        rec_bytes = Cat(record, Const(0, 8 * tb - len(record)))
        sources = {"nak": Cat(nak_reason, nak_cmd), "run": Cat(steps, reward),
                   "step": Cat(action, Const(0, 6), rec_bytes), "trace": rec_bytes,
                   "q": brain.q_rb_data, "rp": brain.rp_rb_data, "status": status,
                   "info": info}
        width = 8 * max(len(v) // 8 + (len(v) % 8 > 0) for v in sources.values())
        resp = Signal(width)
        with m.Switch(kind):
            for i, k in enumerate(kinds):
                if k in sources:
                    with m.Case(i):
                        m.d.comb += resp.eq(sources[k])
        start = Signal()
        done = Signal()
        sending = Signal()
        phase = Signal(range(6))        # 0 SYNC, 1 CODE, 2 LEN, 3 payload, 4 CRC hi, 5 lo
        index = Signal(8)
        crc = Signal(16)
        out = Signal(8)
        with m.Switch(phase):
            with m.Case(0):
                m.d.comb += out.eq(lf.SYNC)
            with m.Case(1):
                m.d.comb += out.eq(code)
            with m.Case(2):
                m.d.comb += out.eq(length)
            with m.Case(3):
                m.d.comb += out.eq(resp.word_select(index, 8))
            with m.Case(4):
                m.d.comb += out.eq(crc[8:])
            with m.Case(5):
                m.d.comb += out.eq(crc[:8])
        crc_in = crc_step(m, crc, out, "tx_crc")
        m.d.comb += [tx.data.valid.eq(sending), tx.data.payload.eq(out)]
        with m.If(start):
            m.d.sync += [sending.eq(1), phase.eq(0), index.eq(0), crc.eq(lf.CRC_INIT)]
        with m.Elif(tx.data.valid & tx.data.ready):
            with m.Switch(phase):
                with m.Case(0):
                    m.d.sync += phase.eq(1)
                with m.Case(1):
                    m.d.sync += [phase.eq(2), crc.eq(crc_in)]
                with m.Case(2):
                    m.d.sync += [phase.eq(Mux(length == 0, 4, 3)), crc.eq(crc_in)]
                with m.Case(3):
                    m.d.sync += [index.eq(index + 1), crc.eq(crc_in)]
                    with m.If(index + 1 == length):
                        m.d.sync += phase.eq(4)
                with m.Case(4):
                    m.d.sync += phase.eq(5)
                with m.Case(5):
                    m.d.sync += sending.eq(0)
                    m.d.comb += done.eq(1)

        def respond(what, resp_code, n):
            m.d.comb += start.eq(1)
            m.d.sync += [kind.eq(kinds.index(what)), code.eq(resp_code), length.eq(n)]

        def refuse(why, what_cmd):
            m.d.sync += [nak_reason.eq(why), nak_cmd.eq(what_cmd),
                         frames_bad.eq(frames_bad + 1)]
            respond("nak", lf.NAK, 2)
            m.d.comb += self.refused.eq(1)

        def ack(cmd, what="none"):
            m.d.sync += frames_ok.eq(frames_ok + 1)
            respond(what, lf.ack_code(cmd), lf.response_len(cmd, p, chip))

        remaining = Signal(32)          # steps the world may still take (RUN)
        records = Signal(32)            # records still to come (RUN)
        stream_trace = Signal()
        wait = Signal(range(p.n_states + 16))
        C = lf.Cmd
        n_states = p.n_states
        with m.FSM():
            with m.State("IDLE"):
                with m.If(frames.event.valid):
                    with m.If(ev.nak):
                        refuse(ev.reason, ev.cmd)
                        m.next = "RESPOND"
                    with m.Else():
                        m.next = "RESPOND"
                        with m.Switch(ev.cmd):
                            with m.Case(C.CONFIG):
                                learner = ev.payload[0]
                                seed = Cat(*(ev.payload[i] for i in range(1, 5)))
                                wseed = Cat(*(ev.payload[i] for i in range(5, 9)))
                                nc = Cat(*(ev.payload[i] for i in range(9, 13)))
                                bad = (learner > 2) | (seed == 0) | (seed >> LFSR_WIDTH != 0)
                                if chip:
                                    bad = bad | (wseed == 0) | (wseed >> LFSR_WIDTH != 0) \
                                        | (nc == 0)
                                with m.If(bad):
                                    refuse(lf.Nak.VALUE, C.CONFIG)
                                with m.Else():
                                    m.d.sync += [cfg["learner"].eq(learner),
                                                 cfg["seed"].eq(seed),
                                                 cfg["world_seed"].eq(wseed), cfg["nc"].eq(nc)]
                                    ack(C.CONFIG)
                            with m.Case(C.RESET):
                                m.d.comb += brain_rst.eq(1)
                                m.d.sync += [run[k].eq(cfg[k]) for k in cfg]
                                m.d.sync += [steps.eq(0), reward.eq(0), wait.eq(0)]
                                m.next = "RESET"
                            with m.Case(C.RUN):
                                if chip:
                                    with m.If(arg32 == 0):
                                        refuse(lf.Nak.VALUE, C.RUN)
                                    with m.Elif(brain.error):
                                        refuse(lf.Nak.CORE_ERROR, C.RUN)
                                    with m.Else():
                                        m.d.sync += [remaining.eq(arg32), records.eq(arg32),
                                                     stream_trace.eq(ev.payload[4][0])]
                                        m.next = "RUN"
                                else:
                                    refuse(lf.Nak.UNSUPPORTED, C.RUN)
                            with m.Case(C.STEP):
                                if chip:
                                    refuse(lf.Nak.UNSUPPORTED, C.STEP)
                                else:
                                    with m.If((arg8 >= n_states) | (ev.payload[1] >> 2 != 0)):
                                        refuse(lf.Nak.VALUE, C.STEP)
                                    with m.Elif(brain.error):
                                        refuse(lf.Nak.CORE_ERROR, C.STEP)
                                    with m.Else():
                                        m.next = "STEP_OBS"
                            with m.Case(C.READ_Q, C.READ_RP):
                                with m.If(arg8 >= n_states):
                                    refuse(lf.Nak.VALUE, ev.cmd)
                                with m.Elif(ev.cmd == C.READ_Q):
                                    ack(C.READ_Q, "q")
                                with m.Else():
                                    ack(C.READ_RP, "rp")
                            with m.Case(C.STATUS):
                                ack(C.STATUS, "status")
                            with m.Case(C.INFO):
                                ack(C.INFO, "info")
            with m.State("RESPOND"):
                with m.If(done):
                    m.d.comb += frames.event.ready.eq(1)
                    m.next = "IDLE"
            with m.State("RESET"):
                # the core clears its Q-table (n_states clocks); answer once it is done
                m.d.sync += wait.eq(wait + 1)
                with m.If(wait == n_states + 8):
                    ack(C.RESET)
                    m.next = "RESPOND"
            if chip:
                with m.State("RUN"):
                    m.d.comb += brain.allow.eq(remaining != 0)
                    with m.If(records == 0):
                        ack(C.RUN, "run")
                        m.next = "RESPOND"
                    with m.Elif(brain.trace.valid):
                        with m.If(stream_trace):
                            respond("trace", lf.TRACE, tb)
                            m.next = "RUN_SEND"
                        with m.Else():
                            m.d.comb += brain.trace.ready.eq(1)
                            m.d.sync += records.eq(records - 1)
                with m.State("RUN_SEND"):
                    m.d.comb += brain.allow.eq(remaining != 0)
                    with m.If(done):
                        m.d.comb += brain.trace.ready.eq(1)
                        m.d.sync += records.eq(records - 1)
                        m.next = "RUN"
            else:
                with m.State("STEP_OBS"):
                    m.d.comb += [brain.obs.valid.eq(1),
                                 brain.obs.payload.eq(Cat(arg8[:p.state_bits],
                                                          ev.payload[1][:2]))]
                    with m.If(brain.obs.ready):
                        m.next = "STEP_ACT"
                with m.State("STEP_ACT"):
                    m.d.comb += brain.action.ready.eq(1)
                    with m.If(brain.action.valid):
                        m.d.sync += action.eq(brain.action.payload)
                        m.next = "STEP_REC"
                with m.State("STEP_REC"):
                    with m.If(brain.trace.valid):
                        ack(C.STEP, "step")
                        m.next = "STEP_SEND"
                with m.State("STEP_SEND"):
                    with m.If(done):
                        m.d.comb += [brain.trace.ready.eq(1), frames.event.ready.eq(1)]
                        m.next = "IDLE"
        if chip:
            with m.If(brain.stepped):           # a step ran: count it off
                m.d.sync += remaining.eq(remaining - 1)
        m.d.comb += self.busy.eq(frames.event.valid)
        return m
