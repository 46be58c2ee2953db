"""The host link's many-learner build: batches of runs, one per learner slot, on
:class:`hdl.multi.lanes.MultiLanes` behind the same UART, framing and refusals as
:class:`hdl.link.host_link.HostLink` (``docs/board.md``, "Many learners").

A batch: ``RESET`` (the lanes stopped, every slot forgotten), ``SLOT_CONFIG`` for each slot
that runs (its learner, seeds, Nc and steps), ``START`` (every lane from the configurations
together; optionally one slot's records streamed as ``TRACE`` frames), ``SWEEP_STATUS``
until every configured slot is done, ``SLOT_READ`` of each. Slots not configured run
whatever their lane holds and count nothing. While one slot's records stream, the lanes
stop whenever the record buffer is nearly full (they are stopped whole, so the runs stay
the same), and go on as the UART empties it.
"""

from types import SimpleNamespace

from amaranth.hdl import Cat, Const, EnableInserter, Module, ResetInserter, Signal
from amaranth.lib import fifo, wiring
from amaranth.lib.wiring import In, Out

from hdl.multi.lanes import MultiLanes
from hdl.multi.loop import DEPTH
from model.params import ParamError

from . import framing as lf
from .brain import check_link
from .host_link import HostLink
from .uart import check_divisor
from .slot_totals import SlotTotals

__all__ = ["SweepLink", "TRACE_BUFFER"]

#: Records the streamed slot's buffer holds (the lanes stop 3 short of full).
TRACE_BUFFER = 8


class SweepLink(HostLink):
    """Many learners behind a UART: the chip's side of the many-learner build.

    Parameters
    ----------
    params : model.params.Params
    divisor : int
        Clocks per UART bit.
    learners, lanes : int
        P learners in each of L lanes (:class:`hdl.multi.lanes.MultiLanes`): ``P x L``
        slots.
    timeout : int, optional
    mazes : sequence of Maze, optional

    Attributes
    ----------
    rx : In(1), tx : Out(1)
    busy, refused : Out(1)
        As :class:`HostLink`'s.
    running : Out(1)
        A batch runs.
    finished : Out(1)
        Every configured slot's run is done (and at least one was).
    tracing : Out(1)
        A slot's records stream.
    """

    def __init__(self, params, divisor, learners=16, lanes=1, timeout=None, mazes=None):
        try:
            self.mazes = check_link(params, True, mazes)
            self.divisor = check_divisor(divisor)
            if isinstance(learners, bool) or not isinstance(learners, int) \
                    or not DEPTH <= learners <= 1024:
                raise ParamError(f"learners={learners!r}: must be an integer from {DEPTH} "
                                 f"to 1024")
            if isinstance(lanes, bool) or not isinstance(lanes, int) or not 1 <= lanes <= 64:
                raise ParamError(f"lanes={lanes!r}: must be an integer from 1 to 64")
            if learners * lanes > 0xFFFF:
                raise ParamError(f"{learners * lanes} slots: the link's slot field holds "
                                 f"at most 65,535")
        except ParamError:
            self._MustUse__silence = True
            raise
        self.params, self.world_on_chip = params, True
        self.timeout = 40 * divisor if timeout is None else timeout
        self.learners, self.lanes = learners, lanes
        self.slots = learners * lanes
        # HostLink's engine parts are shared; its ports are not (no single learner's LEDs)
        wiring.Component.__init__(self, {
            "rx": In(1, init=1), "tx": Out(1, init=1), "busy": Out(1), "refused": Out(1),
            "running": Out(1), "finished": Out(1), "tracing": Out(1)})

    def elaborate(self, platform):
        m = Module()
        net = SimpleNamespace(p=self.params, chip=True)
        self._receiver(m, net)
        self._lanes(m, net)
        self._sweep_responses(m, net)
        self._sender(m, net)
        self._sweep_engine(m, net)
        m.d.comb += self.busy.eq(net.frames.event.valid)
        return m

    def _lanes(self, m, net):
        """The lanes (reset by ``RESET``, stopped while the trace buffer fills), the slots'
        totals, the streamed slot's record buffer."""
        net.lanes_rst = Signal()
        net.advance = advance = Signal(init=1)
        lanes = MultiLanes(self.params, self.learners, self.lanes, self.mazes)
        m.submodules.lanes = ResetInserter(net.lanes_rst)(EnableInserter(advance)(lanes))
        net.lanes = lanes
        m.submodules.totals = net.totals = totals = SlotTotals(self.params, self.learners,
                                                               self.lanes)
        net.records = records = fifo.SyncFIFO(width=len(totals.tap.payload.as_value()),
                                              depth=TRACE_BUFFER)
        m.submodules.records = ResetInserter(net.lanes_rst)(records)
        for i in range(self.lanes):
            m.d.comb += [totals.trace[i].valid.eq(lanes.trace[i].valid),
                         totals.trace[i].payload.eq(lanes.trace[i].payload)]
        net.trace_on = Signal()
        net.trace_slot = Signal(range(self.slots))
        m.d.comb += [totals.advance.eq(advance), totals.tap_slot.eq(net.trace_slot),
                     records.w_en.eq(totals.tap.valid & net.trace_on),
                     records.w_data.eq(totals.tap.payload.as_value())]
        # registered, so that the stop's fan-out starts at a flip-flop
        m.d.sync += advance.eq(records.level < TRACE_BUFFER - 3)
        # the batch's clocks: from START until its last run's last step is counted
        net.clocks = Signal(32)
        with m.If(lanes.running & ~self.finished & (net.clocks != 0xFFFFFFFF)):
            m.d.sync += net.clocks.eq(net.clocks + 1)
        m.d.comb += [self.running.eq(lanes.running), self.tracing.eq(net.trace_on),
                     self.finished.eq((totals.configured != 0)
                                      & (totals.done == totals.configured))]

    def _sweep_responses(self, m, net):
        """The response payloads: a NAK's reason, a streamed record, a slot's totals, the
        batch's status, the information."""
        p, totals = net.p, net.totals
        net.kinds = ["none", "nak", "trace", "slot", "sweep", "info"]
        net.kind = Signal(range(len(net.kinds)))
        net.code, net.length = Signal(8), Signal(8)
        net.nak_reason, net.nak_cmd = Signal(8), Signal(8)
        net.frames_ok, net.frames_bad = Signal(16), Signal(16)
        net.tb = tb = lf.trace_bytes(p, True)
        info = Cat(Const(lf.VERSION, 8), Const(1, 8), Const(p.state_bits, 8),
                   Const(p.q_width, 8), Const(p.rp_slots, 8), Const(len(self.mazes), 8),
                   Const(tb, 8), Const(lf.trace_bits(p, True), 8), Const(self.slots, 16))
        net.slot = slot = Signal(8 * lf.SLOT_READ_LEN)      # the totals, held for the answer
        e = totals.rd_data
        net.slot_value = Cat(e.steps, e.reward, e.trials, e.rps_built, e.mode,
                             Const(0, 6), e.n_rps, Const(0, 8 - len(e.n_rps)),
                             totals.rd_configured,
                             totals.rd_configured & (e.steps == e.target), Const(0, 6))
        sweep = Cat(self.running, Const(0, 7), totals.configured,
                    Const(0, 16 - len(totals.configured)), totals.done,
                    Const(0, 16 - len(totals.done)), net.frames_ok, net.frames_bad,
                    net.clocks, net.trace_on, Const(0, 15))     # tracing u8, 0 u8
        record = net.records.r_data
        sources = {"nak": Cat(net.nak_reason, net.nak_cmd),
                   "trace": Cat(record, Const(0, 8 * tb - len(record))), "slot": slot,
                   "sweep": sweep, "info": info}
        self._payload_mux(m, net, sources)

    def _sweep_engine(self, m, net):
        """The command engine: a checked frame's command run, its response sent; between
        frames, the streamed slot's records."""
        ev, C = net.frames.event.payload, lf.Cmd
        net.ev = ev
        with m.FSM():
            with m.State("IDLE"):
                with m.If(net.frames.event.valid):
                    m.next = "RESPOND"
                    with m.If(ev.nak):
                        self._refuse(m, net, ev.reason, ev.cmd)
                    with m.Else():
                        self._command(m, net, ev)
                with m.Elif(net.records.r_rdy):
                    self._respond(m, net, "trace", lf.TRACE, net.tb)
                    m.next = "TRACE"
            with m.State("RESPOND"):
                with m.If(net.done):
                    m.d.comb += net.frames.event.ready.eq(1)
                    m.next = "IDLE"
            with m.State("TRACE"):
                with m.If(net.done):
                    m.d.comb += net.records.r_en.eq(1)
                    m.next = "IDLE"
            with m.State("STARTING"):
                # MultiLoop samples its start at the end of a round: held until it runs
                m.d.comb += net.lanes.start.eq(1)
                with m.If(net.lanes.running):
                    self._ack(m, net, C.START)
                    m.next = "RESPOND"
            with m.State("READ"):
                # the totals' read port answers a clock after its address
                m.d.sync += net.slot.eq(net.slot_value)
                self._ack(m, net, C.SLOT_READ, "slot")
                m.next = "RESPOND"

    def _command(self, m, net, ev):
        """A checked frame's command (``IDLE``)."""
        C, totals = lf.Cmd, net.totals
        arg16 = Cat(ev.payload[0], ev.payload[1])
        with m.Switch(ev.cmd):
            with m.Case(C.RESET):
                m.d.comb += [net.lanes_rst.eq(1), totals.clear.eq(1)]
                m.d.sync += [net.trace_on.eq(0), net.clocks.eq(0)]
                self._ack(m, net, C.RESET)
            with m.Case(C.SLOT_CONFIG):
                self._slot_config(m, net, ev, arg16)
            with m.Case(C.START):
                flags, traced = ev.payload[0], Cat(ev.payload[1], ev.payload[2])
                m.d.comb += totals.ask_slot.eq(traced)
                with m.If(self.running):
                    self._refuse(m, net, lf.Nak.RUNNING, C.START)
                with m.Elif((flags >> 1 != 0) | (traced >= self.slots)
                            | (totals.configured == 0)
                            | (flags[0] & ~totals.ask_configured)):
                    self._refuse(m, net, lf.Nak.VALUE, C.START)
                with m.Else():
                    m.d.sync += [net.trace_on.eq(flags[0]), net.trace_slot.eq(traced),
                                 net.clocks.eq(0)]
                    m.next = "STARTING"
            with m.Case(C.SLOT_READ):
                with m.If(arg16 >= self.slots):
                    self._refuse(m, net, lf.Nak.VALUE, C.SLOT_READ)
                with m.Else():
                    m.d.comb += totals.rd_slot.eq(arg16)
                    m.next = "READ"
            with m.Case(C.SWEEP_STATUS):
                self._ack(m, net, C.SWEEP_STATUS, "sweep")
            with m.Case(C.INFO):
                self._ack(m, net, C.INFO, "info")
            with m.Default():       # the single builds' commands
                self._refuse(m, net, lf.Nak.UNSUPPORTED, ev.cmd)

    def _slot_config(self, m, net, ev, slot):
        """``SLOT_CONFIG``: a slot's run checked, written to its lane and its totals."""
        lanes, totals = net.lanes, net.totals
        learner, seed, wseed, nc, outside = self._run_config(ev, 2)
        steps = Cat(*(ev.payload[i] for i in range(15, 19)))
        bad = (slot >= self.slots) | outside | (steps == 0)
        with m.If(self.running):
            self._refuse(m, net, lf.Nak.RUNNING, lf.Cmd.SLOT_CONFIG)
        with m.Elif(bad):
            self._refuse(m, net, lf.Nak.VALUE, lf.Cmd.SLOT_CONFIG)
        with m.Else():
            m.d.comb += [lanes.cfg_we.eq(1), lanes.cfg_addr.eq(slot),
                         lanes.cfg.learner.eq(learner), lanes.cfg.seed.eq(seed),
                         lanes.cfg.world_seed.eq(wseed), lanes.cfg.nc.eq(nc),
                         totals.cfg_we.eq(1), totals.cfg_slot.eq(slot),
                         totals.cfg_steps.eq(steps)]
            self._ack(m, net, lf.Cmd.SLOT_CONFIG)
