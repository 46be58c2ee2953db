"""The host link's gateware: frames in over a UART, commands run on the learner, responses
out. The framing is :mod:`hdl.link.framing`'s; ``docs/board.md`` documents it.

:class:`HostLink` holds the UART, the frame receiver (:mod:`hdl.link.frame_receiver`), the
command engine (its ``RUN`` and ``STEP`` states in :mod:`hdl.link.run_commands`) and the
response sender around a :class:`~hdl.link.brain.Brain` (the learner the link drives); its
ports are a UART's two pins and the LEDs' status, so the board tops
(:mod:`hdl.link.board_top`) and the simulated board (:mod:`sim.board_sim`) are thin.

A refused frame changes nothing: the engine acts on a frame only once it is whole and its
CRC, code, length and values have passed; a refusal only sends a NAK and counts it.
"""

from types import SimpleNamespace

from amaranth.hdl import Cat, Const, Module, Mux, ResetInserter, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.core.controller import LEARNER_CODES
from hdl.world.reference import world_seed_state
from model.lfsr import WIDTH as LFSR_WIDTH
from model.lfsr import seed_state
from model.params import ParamError

from . import framing as lf
from .brain import Brain, check_link
from .frame_receiver import FrameReceiver, crc_step, event_layout
from .run_commands import RunCommands
from .uart import UartRx, UartTx, check_divisor

# FrameReceiver, Brain, event_layout and check_link live in their own modules; they are
# re-exported here, where the board tops, the simulated board and the tests import them.
__all__ = ["event_layout", "FrameReceiver", "Brain", "HostLink", "DEFAULT_CONFIG",
           "check_link"]

#: The configuration after power-up: the RP system, the run seed 0, Nc = 1000.
DEFAULT_CONFIG = {"learner": LEARNER_CODES["rp"], "seed": seed_state(0),
                  "world_seed": world_seed_state(0), "nc": 1000}


class HostLink(RunCommands, wiring.Component):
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
        net = SimpleNamespace(p=self.params, chip=self.world_on_chip)
        self._receiver(m, net)
        self._brain(m, net)
        self._counters(m, net)
        self._responses(m, net)
        self._sender(m, net)
        self._engine(m, net)
        if net.chip:
            with m.If(net.brain.stepped):           # a step ran: count it off
                m.d.sync += net.remaining.eq(net.remaining - 1)
        m.d.comb += self.busy.eq(net.frames.event.valid | net.running)
        return m

    def _receiver(self, m, net):
        """The UART and the frame receiver behind it."""
        m.submodules.rx = rx = UartRx(self.divisor)
        m.submodules.tx = net.tx = tx = UartTx(self.divisor)
        m.submodules.frames = net.frames = frames = FrameReceiver(self.timeout)
        m.d.comb += rx.rx.eq(self.rx), self.tx.eq(tx.tx)
        wiring.connect(m, rx.data, frames.data)
        m.d.comb += frames.framing_error.eq(rx.framing_error)

    def _brain(self, m, net):
        """The learner the link drives, reset by ``RESET``, and the run's configuration:
        ``CONFIG`` writes ``cfg_*``, ``RESET`` copies it into ``run_*``."""
        net.cfg = cfg = {k: Signal(32 if k in ("seed", "world_seed", "nc") else 2, init=v,
                                   name=f"cfg_{k}") for k, v in DEFAULT_CONFIG.items()}
        net.run = run = {k: Signal.like(v, name=f"run_{k}") for k, v in cfg.items()}
        net.brain_rst = brain_rst = Signal()
        net.brain = brain = Brain(net.p, net.chip, self.mazes)
        m.submodules.brain = ResetInserter(brain_rst)(brain)
        m.d.comb += [brain.learner.eq(run["learner"]), brain.seed.eq(run["seed"])]
        if net.chip:
            m.d.comb += [brain.world_seed.eq(run["world_seed"]), brain.nc.eq(run["nc"])]
        m.d.comb += [self.mode.eq(brain.mode), self.n_rps.eq(brain.n_rps),
                     self.error.eq(brain.error)]

        net.ev = ev = net.frames.event.payload
        net.arg8 = ev.payload[0]
        net.arg32 = Cat(*(ev.payload[i] for i in range(4)))
        m.d.comb += [brain.q_rb_addr.eq(net.arg8), brain.rp_rb_addr.eq(net.arg8)]

    @staticmethod
    def _counters(m, net):
        """The steps and the reward since ``RESET`` (from the trace records), and the
        frames answered and refused."""
        net.steps = steps = Signal(32)
        net.reward = reward = Signal(32)
        net.frames_ok = Signal(16)
        net.frames_bad = Signal(16)
        fields = {name: (off, w) for name, off, w, _ in lf.trace_fields(net.p, net.chip)}
        net.record = record = net.brain.trace.payload
        off, _ = fields["reward"]
        with m.If(net.brain.trace.valid & net.brain.trace.ready):
            m.d.sync += [steps.eq(steps + 1), reward.eq(reward + record[off])]

    def _responses(self, m, net):
        """What a response's payload is taken from: ``resp``, the source ``kind`` selects
        (a NAK's reason, a RUN's figures, a record, a Q or RP row, the status, the
        information)."""
        p, chip, brain = net.p, net.chip, net.brain
        net.kinds = kinds = ["none", "nak", "run", "step", "trace", "q", "rp", "status",
                             "info"]
        net.kind = Signal(range(len(kinds)))
        net.code = Signal(8)
        net.length = Signal(8)
        net.nak_reason = Signal(8)
        net.nak_cmd = Signal(8)
        net.action = Signal(2)
        net.tb = tb = lf.trace_bytes(p, chip)
        info = Cat(Const(lf.VERSION, 8), Const(int(chip), 8), Const(p.state_bits, 8),
                   Const(p.q_width, 8), Const(p.rp_slots, 8),
                   Const(len(self.mazes) if chip else 0, 8), Const(tb, 8),
                   Const(lf.trace_bits(p, chip), 8), Const(1, 16))
        status = Cat(net.steps, net.reward, net.frames_ok, net.frames_bad, brain.mode,
                     Const(0, 6), brain.cursor, Const(0, 8 - p.rp_index_bits),
                     brain.n_rps, Const(0, 8 - p.rp_count_bits), brain.error_code,
                     Const(0, 6))
        rec_bytes = Cat(net.record, Const(0, 8 * tb - len(net.record)))
        sources = {"nak": Cat(net.nak_reason, net.nak_cmd), "run": Cat(net.steps, net.reward),
                   "step": Cat(net.action, Const(0, 6), rec_bytes), "trace": rec_bytes,
                   "q": brain.q_rb_data, "rp": brain.rp_rb_data, "status": status,
                   "info": info}
        self._payload_mux(m, net, sources)

    @staticmethod
    def _payload_mux(m, net, sources):
        """``net.resp``, the response's payload: the one of ``sources`` (a name of
        ``net.kinds``: a value) that ``net.kind`` selects, as wide as the widest in bytes."""
        width = 8 * max((len(v) + 7) // 8 for v in sources.values())
        net.resp = resp = Signal(width)
        with m.Switch(net.kind):
            for i, k in enumerate(net.kinds):
                if k in sources:
                    with m.Case(i):
                        m.d.comb += resp.eq(sources[k])

    @staticmethod
    def _sender(m, net):
        """The response sender: SYNC CODE LEN PAYLOAD CRC, from ``start`` to ``done``."""
        net.start = start = Signal()
        net.done = done = Signal()
        sending = Signal()
        phase = Signal(range(6))        # 0 SYNC, 1 CODE, 2 LEN, 3 payload, 4 CRC hi, 5 lo
        index = Signal(8)
        crc = Signal(16)
        out = Signal(8)
        tx, length = net.tx, net.length
        with m.Switch(phase):
            with m.Case(0):
                m.d.comb += out.eq(lf.SYNC)
            with m.Case(1):
                m.d.comb += out.eq(net.code)
            with m.Case(2):
                m.d.comb += out.eq(length)
            with m.Case(3):
                m.d.comb += out.eq(net.resp.word_select(index, 8))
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

    # -- the command engine ----------------------------------------------------------------

    @staticmethod
    def _respond(m, net, what, resp_code, n):
        """Start a response: its payload from source ``what``, ``n`` bytes of it."""
        m.d.comb += net.start.eq(1)
        m.d.sync += [net.kind.eq(net.kinds.index(what)), net.code.eq(resp_code),
                     net.length.eq(n)]

    def _refuse(self, m, net, why, what_cmd):
        """Refuse a frame: a NAK with reason ``why``, counted and shown on ``refused``."""
        m.d.sync += [net.nak_reason.eq(why), net.nak_cmd.eq(what_cmd),
                     net.frames_bad.eq(net.frames_bad + 1)]
        self._respond(m, net, "nak", lf.NAK, 2)
        m.d.comb += self.refused.eq(1)

    def _ack(self, m, net, cmd, what="none"):
        """Acknowledge command ``cmd`` with the payload of source ``what``."""
        m.d.sync += net.frames_ok.eq(net.frames_ok + 1)
        self._respond(m, net, what, lf.ack_code(cmd), lf.response_len(cmd, net.p, net.chip))

    def _engine(self, m, net):
        """The command engine: a checked frame's command run, its response sent."""
        net.remaining = Signal(32)      # steps the world may still take (RUN)
        net.records = Signal(32)        # records still to come (RUN)
        net.stream_trace = Signal()
        net.wait = wait = Signal(range(net.p.n_states + 16))
        net.running = Signal()          # a RUN's states (its frame already taken)
        with m.FSM():
            with m.State("IDLE"):
                self._idle(m, net)
            with m.State("RESPOND"):
                with m.If(net.done):
                    m.d.comb += net.frames.event.ready.eq(1)
                    m.next = "IDLE"
            with m.State("RESET"):
                # the core clears its Q-table (n_states clocks); answer once it is done
                m.d.sync += wait.eq(wait + 1)
                with m.If(wait == net.p.n_states + 8):
                    self._ack(m, net, lf.Cmd.RESET)
                    m.next = "RESPOND"
            if net.chip:
                self._run_states(m, net)
            else:
                self._step_states(m, net)

    def _idle(self, m, net):
        """``IDLE``: a refusal answered, or the command of a checked frame started."""
        ev, C = net.ev, lf.Cmd
        with m.If(net.frames.event.valid):
            with m.If(ev.nak):
                self._refuse(m, net, ev.reason, ev.cmd)
                m.next = "RESPOND"
            with m.Else():
                m.next = "RESPOND"
                with m.Switch(ev.cmd):
                    with m.Case(C.CONFIG):
                        self._config(m, net)
                    with m.Case(C.RESET):
                        m.d.comb += net.brain_rst.eq(1)
                        m.d.sync += [net.run[k].eq(net.cfg[k]) for k in net.cfg]
                        m.d.sync += [net.steps.eq(0), net.reward.eq(0), net.wait.eq(0)]
                        m.next = "RESET"
                    with m.Case(C.RUN):
                        self._run(m, net)
                    with m.Case(C.STEP):
                        self._step(m, net)
                    with m.Case(C.READ_Q, C.READ_RP):
                        with m.If(net.arg8 >= net.p.n_states):
                            self._refuse(m, net, lf.Nak.VALUE, ev.cmd)
                        with m.Elif(ev.cmd == C.READ_Q):
                            self._ack(m, net, C.READ_Q, "q")
                        with m.Else():
                            self._ack(m, net, C.READ_RP, "rp")
                    with m.Case(C.STATUS):
                        self._ack(m, net, C.STATUS, "status")
                    with m.Case(C.INFO):
                        self._ack(m, net, C.INFO, "info")
                    with m.Case(*lf.SWEEP_COMMANDS):
                        self._refuse(m, net, lf.Nak.UNSUPPORTED, ev.cmd)

    @staticmethod
    def _run_config(ev, at):
        """A run's configuration as ``CONFIG`` lays it out (``SLOT_CONFIG`` too, after its
        slot), from payload byte ``at``: ``(learner, seed, world seed, Nc, outside)``, the
        last true for a value outside the contract."""
        learner = ev.payload[at]
        seed, wseed, nc = (Cat(*(ev.payload[i] for i in range(k, k + 4)))
                           for k in (at + 1, at + 5, at + 9))
        outside = ((learner > 2) | (seed == 0) | (seed >> LFSR_WIDTH != 0) | (wseed == 0)
                   | (wseed >> LFSR_WIDTH != 0) | (nc == 0))
        return learner, seed, wseed, nc, outside

    def _config(self, m, net):
        """``CONFIG``: the learner, the seeds and Nc checked and written to ``cfg_*``."""
        cfg = net.cfg
        # the world's seed and Nc are checked in both builds (the host's world does not use
        # them, but a value outside the contract is refused wherever it comes)
        learner, seed, wseed, nc, bad = self._run_config(net.ev, 0)
        with m.If(bad):
            self._refuse(m, net, lf.Nak.VALUE, lf.Cmd.CONFIG)
        with m.Else():
            m.d.sync += [cfg["learner"].eq(learner), cfg["seed"].eq(seed),
                         cfg["world_seed"].eq(wseed), cfg["nc"].eq(nc)]
            self._ack(m, net, lf.Cmd.CONFIG)
