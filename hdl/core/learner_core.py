"""The learner core: Q-learning, PPC or the RP system, chosen at run time, one step per clock.

The core implements ``docs/hardware-contract.md`` bit for bit; the golden model is
:class:`model.learner.Learner` in fixed-point mode.

Pipeline. An observation accepted on clock A starts the read of its state's Q row. On
clock B the row is there: the TD update of the previous decision's entry is computed from
it, the row is forwarded (if the write hits it) and the epsilon-greedy decision is made, and
the action and the trace record are offered. When the environment answers in the same cycle,
the next observation is accepted on clock B too, so the core takes one step per clock. A
trial end that loads an RP, corrects the policy (PPC) or correlates the learned policy with
the RP memory does the TD write and the register updates on clock B, then runs a burst over
the states and offers the action afterwards.
"""

from types import SimpleNamespace

from amaranth.hdl import Const, Module, Mux, ResetSignal, Signal, signed, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from model.lfsr import WIDTH as LFSR_WIDTH
from model.params import READINGS, ParamError
from model.trace import Event

from .argmax import Argmax
from .controller import LEARNER_CODES, Controller
from .correlator import Correlator
from .decision import Decision
from .interface import (TRACE_DEPTH, ErrorCode, burst_cycles, obs_layout, outside_grid,
                        step_burst_cycles, trace_layout)
from .lfsr import Lfsr
from .lookahead import rows_ahead
from .qtable import QTable, row_layout
from .rate_counter import RateCounter
from .readback import ReadBack
from .row_stats import figures_layout
from .rp_memory import RpMemory
from .state_machine import state_machine
from .step import StepDatapath
from .trace_buffer import trace_buffer
from .visits import VisitCounters

__all__ = ["LearnerCore", "check_params", "ErrorCode", "obs_layout", "trace_layout",
           "LEARNER_CODES", "burst_cycles", "step_burst_cycles", "TRACE_DEPTH"]

def check_params(params):
    """Refuse, with a :class:`~model.params.ParamError` that says why, parameters the core
    cannot be built for (beyond :class:`~model.params.Params`'s own checks)."""
    params.check_fixed()
    for name, value in params.readings().items():
        raise ParamError(f"{name}={value!r}: the core implements the specification's reading, "
                         f"{READINGS[name][0]!r}; the others are the model's, for the study of "
                         f"the paper's open choices (python -m model study)")
    if params.rp_slots < 1:
        raise ParamError(f"rp_slots={params.rp_slots!r}: the core needs at least one RP slot "
                         f"(the ppc learner is chosen at run time instead)")


class LearnerCore(wiring.Component):
    """The learner core.

    Parameters
    ----------
    params : model.params.Params
        The shared parameter object; it must hold in fixed point and have ``rp_slots >= 1``.
    lookahead : bool
        Read ahead (see "Look-ahead" below and ``preview``).
    trace : bool
        Build the trace stream; without it the core has no ``trace`` port and no record
        buffer.

    Attributes
    ----------
    obs : In(stream.Signature(obs_layout))
        Observations. The first after reset starts the run and updates nothing. One whose
        state is outside the grid is not taken (``ready`` stays low) and raises ``error``.
    action : Out(stream.Signature(2))
        One action per observation; its transfer commits the step.
    trace : Out(stream.Signature(trace_layout))
        One trace record per step, from a :data:`TRACE_DEPTH`-record buffer that the step's
        commit writes: the record follows its action by one clock or more. A step commits
        only when the buffer has room, so a trace receiver that lags stalls the actions and
        changes no record.
    learner : In(2)
        :data:`LEARNER_CODES`; sampled while the Q-table is cleared after reset.
    seed : In(31)
        LFSR seed (nonzero), sampled likewise.
    error, error_code : Out(1), Out(ErrorCode)
        Sticky until reset: the core met an input outside its contract and takes no more
        observations (a pending action and the buffered records still go out).
    idle : Out(1)
        Running and waiting for an observation (no step in flight, no burst).
    q_rb_addr, q_rb_data, rp_rb_addr, rp_rb_data : In, Out
        Read-back of the Q-table and the RP memory (one clock of latency, the words as they
        were before the edge; :class:`hdl.core.readback.ReadBack`): addresses past the grid
        and the lanes of slots that held no RP read 0.
    cursor, n_rps, mode : Out
        The learner's RP cursor, RPs stored and mode.
    preview, preview_end : In(ArrayLayout(unsigned(state_bits), 4)), In(4)
        With ``lookahead`` only: on the clock an action is transferred, ``preview[b]`` and
        bit ``b`` of ``preview_end`` are the state and the trial end the next observation
        holds if the action is ``b``.

    Streams. No ``valid`` depends on a ``ready``; once raised, it stays up with its payload
    until the transfer. ``obs.ready`` depends on ``action.ready`` (the next observation is
    taken on the clock the action goes) and on ``obs.payload.state``. While the reset is
    high no ``valid`` and no ``ready`` is raised.

    After :meth:`elaborate`, :attr:`internals` holds the registers a formal harness checks
    (the controller's state, the counters, the pipeline registers).

    Look-ahead. Without it, the row of an observation is read after the observation
    arrives, so in a closed loop the path runs decision -> environment -> row read in one
    clock. With it, while the core decides on clock B, it reads the four rows ``preview``
    names and takes their figures (:class:`hdl.core.row_stats.RowStats`, with the TD write of
    clock B forwarded in) into registers; the next decision
    (:class:`hdl.core.decision.Decision`) starts from the set of the action taken. The
    environment's answer is then only registered. An observation accepted without a
    commit on the same clock (the first one, or one that comes late) and the end of a burst
    take one clock to read the row and one to take its figures.
    """

    def __init__(self, params, lookahead=False, trace=True):
        try:
            check_params(params)
        except ParamError:
            self._MustUse__silence = True   # refused: not an unused design
            raise
        self.params = params
        self.lookahead = lookahead
        self.has_trace = trace
        self.internals = None
        n = params.n_states
        extra = {}
        if lookahead:
            extra = {"preview": In(data.ArrayLayout(unsigned(params.state_bits), 4)),
                     "preview_end": In(4)}
        if trace:
            extra["trace"] = Out(stream.Signature(trace_layout(params)))
        super().__init__({
            "obs": In(stream.Signature(obs_layout(params))),
            "action": Out(stream.Signature(2)),
            **extra,
            "learner": In(2),
            "seed": In(LFSR_WIDTH),
            "error": Out(1),
            "error_code": Out(ErrorCode),
            "idle": Out(1),
            "q_rb_addr": In(range(n)),
            "q_rb_data": Out(row_layout(params)),
            "rp_rb_addr": In(range(n)),
            "rp_rb_data": Out(data.ArrayLayout(unsigned(2), params.rp_slots)),
            "cursor": Out(params.rp_index_bits),
            "n_rps": Out(range(params.rp_slots + 1)),
            "mode": Out(2),
        })

    def elaborate(self, platform):
        m = Module()
        net = SimpleNamespace(p=self.params, n=self.params.n_states)
        self._parts(m, net)
        self._registers(net)
        self._stage2(m, net)
        if self.lookahead:
            rows_ahead(m, self, net)
        self._trial_end(m, net)
        self._handshake(m, net)
        trace_buffer(m, self, net)
        self._errors(m, net)
        self._td_write(m, net)
        self._commit(m, net)
        state_machine(m, self, net)
        self._read_back(m, net)
        # 0 while stage 2 holds no observation (what it is picked from is unknown until the
        # first one after a reset); gated by a register, as the stream proof needs
        m.d.comb += self.action.payload.eq(Mux(net.full, net.action, 0))
        self._internals(m, net)
        return m

    def _parts(self, m, net):
        """The components, the read-back ports and the controller's outputs."""
        p = net.p
        # look-ahead: a read per action, and the previous state's row
        m.submodules.qtable = net.qt = qt = QTable(p, ahead=5 if self.lookahead else 0)
        m.submodules.rp_memory = net.rpm = rpm = RpMemory(p)
        m.submodules.lfsr = net.lfsr = Lfsr(p)
        # max and greedy of the row as read
        m.submodules.row_stats = net.row_stats = Argmax(p)
        m.submodules.rate = net.rate = RateCounter(p)
        m.submodules.correlator = net.corr = Correlator(p)
        m.submodules.visits = net.visits = VisitCounters(p)
        m.submodules.controller = net.ctl = ctl = Controller(p)

        net.kind = Signal(2)
        net.step = Signal(32)
        net.mode, net.cursor, net.n_rps = ctl.mode, ctl.cursor, ctl.n_rps
        m.d.comb += [qt.rb_addr.eq(self.q_rb_addr), rpm.rb_addr.eq(self.rp_rb_addr)]
        m.d.comb += ctl.learner.eq(net.kind)
        m.d.comb += [self.cursor.eq(net.cursor), self.n_rps.eq(net.n_rps),
                     self.mode.eq(net.mode)]

    @staticmethod
    def _registers(net):
        """The pipeline's registers: the previous decision, stage 2's observation, what a
        step that went through a burst reports, the scan counter."""
        p, n = net.p, net.n
        # The previous decision, whose entry the next observation updates.
        net.started = Signal()
        net.prev_state = Signal(range(n))
        net.prev_action = Signal(2)
        net.prev_q = Signal(signed(p.q_width))

        # Stage 2: the observation whose row has been read.
        net.full = Signal()
        net.s_state = Signal(range(n))
        net.s_reward = Signal()
        net.s_end = Signal()
        net.s_first = Signal()
        net.s_done = Signal()       # its TD write and trial end were done before a burst
        net.s_bad = Signal()        # its state is outside the grid: it was refused

        # What a step that went through a burst reports in its trace record.
        net.t_write = Signal()
        net.t_qstate = Signal(range(n))
        net.t_qaction = Signal(2)
        net.t_qvalue = Signal(signed(p.q_width))
        net.t_events = Signal(Event.WIDTH)

        net.scan = Signal(range(n + 2))
        net.row = net.qt.rd_data

    def _stage2(self, m, net):
        """Stage 2, combinational: whether the step writes a TD update, and the TD update
        and the decision on the row as that update leaves it (:class:`Decision` on the
        figures taken a clock ahead with look-ahead, else :class:`StepDatapath`)."""
        p = net.p
        net.td = td = Signal()                  # this step writes a TD update
        net.trial_end = Signal()
        net.running = Signal()      # in RUN: the observed row and its figures are there
        m.d.comb += [
            td.eq(net.running & net.full & ~net.s_first & ~net.s_done & ~net.s_bad),
            net.trial_end.eq(td & net.s_end),
            net.row_stats.row.eq(net.row),
        ]
        net.hit = hit = Signal()
        m.d.comb += hit.eq(td & (net.prev_state == net.s_state))
        if self.lookahead:
            m.submodules.decision = net.stepper = stepper = Decision(p)
            # The figures of the rows each action led to, taken the clock before; the
            # action taken (prev_action) picks the observed row's. All four are registered,
            # so that no synthesis tool shares the four reads as one behind the action.
            net.figures = [Signal(figures_layout(p), name=f"ahead{b}_figures")
                           for b in range(p.n_actions)]
            # and each row's maximum as the TD step takes it: 0 where its observation ends
            # a trial (the world tells that a step ahead too)
            net.bootstraps = [Signal(signed(p.q_width), name=f"ahead{b}_bootstrap")
                              for b in range(p.n_actions)]
            m.d.comb += [stepper.sets[b].eq(f) for b, f in enumerate(net.figures)]
            m.d.comb += [stepper.bootstraps[b].eq(x) for b, x in enumerate(net.bootstraps)]
        else:
            m.submodules.step = net.stepper = stepper = StepDatapath(p)
            m.d.comb += stepper.row.eq(net.row)
        m.d.comb += [
            stepper.draw.eq(net.lfsr.value), stepper.hit.eq(hit),
            stepper.prev_action.eq(net.prev_action), stepper.prev_q.eq(net.prev_q),
            stepper.reward.eq(net.s_reward),
        ]
        if not self.lookahead:
            m.d.comb += stepper.end.eq(net.s_end)
        net.q_new, net.action, net.chosen_q = stepper.q_new, stepper.action, stepper.chosen_q

    @staticmethod
    def _trial_end(m, net):
        """Trial end: the controller decides (the contract's step 2) and the bursts it
        starts."""
        rate, ctl = net.rate, net.ctl
        net.mode_n, net.cursor_n, net.events = ctl.mode_next, ctl.cursor_next, ctl.events
        net.burst_load = Signal()
        net.burst_ppc = Signal()
        net.burst_corr = Signal()
        m.d.comb += [
            rate.success.eq(net.s_reward),
            ctl.success.eq(net.s_reward), ctl.below.eq(rate.below_next),
            net.burst_load.eq(net.trial_end & ctl.load),
            net.burst_ppc.eq(net.trial_end & ctl.ppc),
            net.burst_corr.eq(net.trial_end & ctl.correlate),
        ]
        net.burst = net.burst_load | net.burst_ppc | net.burst_corr

    def _handshake(self, m, net):
        """The step's handshake. The action's transfer commits the step and writes its
        trace record into the buffer; the step is offered only when the buffer has room (a
        register), so no valid waits for a ready."""
        net.in_reset = ResetSignal(allow_reset_less=True)
        net.offer = Signal()
        net.commit = Signal()
        net.apply = Signal()      # the TD write and trial-end updates happen
        net.accept = Signal()
        net.room = Signal()
        m.d.comb += [
            self.action.valid.eq(net.offer & net.room & ~net.in_reset),
            net.commit.eq(self.action.valid & self.action.ready),
            net.apply.eq(net.td & (net.commit | net.burst)),
        ]

    def _errors(self, m, net):
        """Inputs outside the contract: the observation is refused and the core stops taking
        observations until reset (the learner and seed checks are ``CLEAR``'s)."""
        net.error_code = error_code = Signal(ErrorCode)
        net.bad_state = Signal()
        m.d.comb += [self.error.eq(error_code != ErrorCode.NONE),
                     self.error_code.eq(error_code),
                     net.bad_state.eq(self.obs.valid
                                      & outside_grid(self.obs.payload.state, net.n))]
        with m.If(~self.error & net.bad_state):
            m.d.sync += error_code.eq(ErrorCode.STATE)

    @staticmethod
    def _td_write(m, net):
        """The TD write and the trial-end register updates; before a burst, what the step's
        record will report."""
        qt, prev_state, prev_action, q_new = net.qt, net.prev_state, net.prev_action, net.q_new
        with m.If(net.apply):
            m.d.comb += [qt.wr_addr.eq(prev_state), qt.wr_en.eq(Const(1, 4) << prev_action)]
            m.d.comb += [qt.wr_data[a].eq(q_new) for a in range(net.p.n_actions)]
            with m.If(net.trial_end):
                m.d.comb += [net.rate.record.eq(1), net.rate.clear.eq(net.burst_load),
                             net.ctl.trial_end.eq(1)]
            with m.If(net.burst):
                m.d.sync += [net.s_done.eq(1), net.t_write.eq(1), net.t_qstate.eq(prev_state),
                             net.t_qaction.eq(prev_action), net.t_qvalue.eq(q_new),
                             net.t_events.eq(net.events), net.scan.eq(0)]

    def _commit(self, m, net):
        """The commit: the decision is taken, and becomes the previous decision."""
        with m.If(net.commit):
            m.d.comb += [net.lfsr.draw.eq(1), net.visits.inc.eq(1),
                         net.visits.state.eq(net.s_state),
                         net.visits.restart.eq(net.s_end & ~net.s_first)]
            m.d.sync += [net.started.eq(1), net.prev_state.eq(net.s_state),
                         net.prev_action.eq(net.action), net.prev_q.eq(net.chosen_q),
                         net.step.eq(net.step + 1), net.s_done.eq(0)]
            if self.lookahead:
                m.d.sync += net.take_ahead

    def _read_back(self, m, net):
        """The read-back words, 0 where the memories hold nothing defined
        (:class:`ReadBack`)."""
        m.submodules.read_back = rb = ReadBack(net.p)
        m.d.comb += [rb.q_addr.eq(self.q_rb_addr), rb.rp_addr.eq(self.rp_rb_addr),
                     rb.q_word.eq(net.qt.rb_data), rb.rp_word.eq(net.rpm.rb_data),
                     rb.n_rps.eq(net.n_rps), rb.clearing.eq(net.fsm.ongoing("CLEAR")),
                     rb.scan.eq(net.scan),
                     self.q_rb_data.eq(rb.q_data), self.rp_rb_data.eq(rb.rp_data)]

    def _internals(self, m, net):
        """:attr:`internals`: the registers a formal harness checks."""
        ahead_regs = {}
        if self.lookahead:
            ahead_regs = {f"ahead{b}_{what}": sig for what, sigs in
                          (("figures", net.figures), ("bootstrap", net.bootstraps))
                          for b, sig in enumerate(sigs)}
        self.internals = SimpleNamespace(
            fsm_state=net.fsm.state, fsm_encoding=dict(net.fsm.encoding), scan=net.scan,
            full=net.full, started=net.started, step=net.step, kind=net.kind,
            controller=net.ctl, rate=net.rate, visits=net.visits,
            trace_buffer=m.submodules.trace_buffer if self.has_trace else None,
            prev_q=net.prev_q, prev_state=net.prev_state, prev_action=net.prev_action,
            s_state=net.s_state, s_reward=net.s_reward, s_end=net.s_end,
            s_first=net.s_first, s_done=net.s_done, s_bad=net.s_bad,
            t_events=net.t_events, **ahead_regs)
