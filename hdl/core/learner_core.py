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

from amaranth.hdl import Cat, Const, Module, Mux, ResetSignal, Signal, signed, unsigned
from amaranth.lib import data, fifo, stream, wiring
from amaranth.lib.wiring import In, Out

from model.lfsr import WIDTH as LFSR_WIDTH
from model.params import READINGS, ParamError
from model.trace import CORE_FIELDS, Event

from .argmax import Argmax
from .burst import burst_states
from .controller import LEARNER_CODES, Controller
from .correlator import Correlator
from .decision import Decision
from .interface import (TRACE_DEPTH, ErrorCode, burst_cycles, obs_layout, outside_grid,
                        step_burst_cycles, trace_layout)
from .lfsr import Lfsr
from .qtable import QTable, row_layout
from .rate_counter import RateCounter
from .row_stats import RowStats, figures_layout
from .rp_memory import RpMemory
from .step import StepDatapath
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
        Read-back of the Q-table and the RP memory (one clock of latency); the lanes of
        slots that hold no RP (``n_rps`` and above) read 0.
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
        p = self.params
        n = p.n_states
        m = Module()

        # look-ahead: a read per action, and the previous state's row
        m.submodules.qtable = qt = QTable(p, ahead=5 if self.lookahead else 0)
        m.submodules.rp_memory = rpm = RpMemory(p)
        m.submodules.lfsr = lfsr = Lfsr(p)
        m.submodules.row_stats = row_stats = Argmax(p)  # max and greedy of the row as read
        m.submodules.rate = rate = RateCounter(p)
        m.submodules.correlator = corr = Correlator(p)
        m.submodules.visits = visits = VisitCounters(p)
        m.submodules.controller = ctl = Controller(p)

        kind = Signal(2)
        step = Signal(32)
        mode, cursor, n_rps = ctl.mode, ctl.cursor, ctl.n_rps
        # A slot that holds no RP (none written since reset) reads back 0, so that no
        # output is undefined (a memory's words are, until written).
        m.d.comb += [qt.rb_addr.eq(self.q_rb_addr), self.q_rb_data.eq(qt.rb_data),
                     rpm.rb_addr.eq(self.rp_rb_addr)]
        m.d.comb += [self.rp_rb_data[i].eq(Mux(n_rps > i, rpm.rb_data[i], 0))
                     for i in range(p.rp_slots)]
        m.d.comb += ctl.learner.eq(kind)
        m.d.comb += [self.cursor.eq(cursor), self.n_rps.eq(n_rps), self.mode.eq(mode)]

        # The previous decision, whose entry the next observation updates.
        started = Signal()
        prev_state = Signal(range(n))
        prev_action = Signal(2)
        prev_q = Signal(signed(p.q_width))

        # Stage 2: the observation whose row has been read.
        full = Signal()
        s_state = Signal(range(n))
        s_reward = Signal()
        s_end = Signal()
        s_first = Signal()
        s_done = Signal()           # its TD write and trial end were done before a burst
        s_bad = Signal()            # its state is outside the grid: it was refused

        # What a step that went through a burst reports in its trace record.
        t_write = Signal()
        t_qstate = Signal(range(n))
        t_qaction = Signal(2)
        t_qvalue = Signal(signed(p.q_width))
        t_events = Signal(Event.WIDTH)

        scan = Signal(range(n + 2))
        row = qt.rd_data

        # -- stage 2, combinational ---------------------------------------------------------
        td = Signal()               # this step writes a TD update
        trial_end = Signal()
        running = Signal()          # in RUN: the observed row and its figures are there
        m.d.comb += [
            td.eq(running & full & ~s_first & ~s_done & ~s_bad),
            trial_end.eq(td & s_end),
            row_stats.row.eq(row),
        ]
        # The TD update and the decision on the row as that update leaves it.
        hit = Signal()
        m.d.comb += hit.eq(td & (prev_state == s_state))
        if self.lookahead:
            m.submodules.decision = stepper = Decision(p)
            # The figures of the rows each action led to, taken the clock before; the
            # action taken (prev_action) picks the observed row's. All four are registered,
            # so that no synthesis tool shares the four reads as one behind the action.
            figures = [Signal(figures_layout(p), name=f"ahead{b}_figures")
                       for b in range(p.n_actions)]
            # and each row's maximum as the TD step takes it: 0 where its observation ends
            # a trial (the world tells that a step ahead too)
            bootstraps = [Signal(signed(p.q_width), name=f"ahead{b}_bootstrap")
                          for b in range(p.n_actions)]
            m.d.comb += [stepper.sets[b].eq(f) for b, f in enumerate(figures)]
            m.d.comb += [stepper.bootstraps[b].eq(x) for b, x in enumerate(bootstraps)]
        else:
            m.submodules.step = stepper = StepDatapath(p)
            m.d.comb += stepper.row.eq(row)
        m.d.comb += [
            stepper.draw.eq(lfsr.value), stepper.hit.eq(hit),
            stepper.prev_action.eq(prev_action), stepper.prev_q.eq(prev_q),
            stepper.reward.eq(s_reward),
        ]
        if not self.lookahead:
            m.d.comb += stepper.end.eq(s_end)
        q_new, action, chosen_q = stepper.q_new, stepper.action, stepper.chosen_q

        if self.lookahead:
            # The rows the next observation may name, with this clock's TD write forwarded:
            # a row it lands in is the previous state's, read once more for the comparisons.
            m.d.comb += [qt.ahead_addr[p.n_actions].eq(prev_state),
                         stepper.target_row.eq(qt.ahead_data[p.n_actions])]
            ahead = []
            for b in range(p.n_actions):
                m.submodules[f"ahead{b}"] = st = RowStats(p)
                m.d.comb += [
                    qt.ahead_addr[b].eq(self.preview[b]),
                    st.row.eq(qt.ahead_data[b]),
                    st.patch.eq(td & (self.preview[b] == prev_state)),
                    st.patch_entry.eq(prev_action), st.patch_value.eq(q_new),
                    st.v_ge.eq(stepper.v_ge), st.ge_v.eq(stepper.ge_v),
                    st.excl.eq(b),
                ]
                ahead.append(st)
            # The observed row's, after a re-read.
            m.submodules.refill = refill = RowStats(p)
            m.d.comb += [refill.row.eq(row), refill.patch.eq(0), refill.excl.eq(prev_action)]

            # the figures of every candidate row, and of a re-read row (in every set)
            take_ahead = [f.eq(st.figures) for st, f in zip(ahead, figures)]
            take_ahead += [x.eq(Mux(self.preview_end[b], 0, st.figures.row_max))
                           for b, (st, x) in enumerate(zip(ahead, bootstraps))]
            take_refill = [f.eq(refill.figures) for f in figures]
            take_refill += [x.eq(Mux(s_end, 0, refill.figures.row_max)) for x in bootstraps]

        # Trial end: the controller decides (the contract's step 2).
        mode_n, cursor_n, events = ctl.mode_next, ctl.cursor_next, ctl.events
        burst_load = Signal()
        burst_ppc = Signal()
        burst_corr = Signal()
        m.d.comb += [
            rate.success.eq(s_reward),
            ctl.success.eq(s_reward), ctl.below.eq(rate.below_next),
            burst_load.eq(trial_end & ctl.load), burst_ppc.eq(trial_end & ctl.ppc),
            burst_corr.eq(trial_end & ctl.correlate),
        ]
        burst = burst_load | burst_ppc | burst_corr

        # The step's handshake. The action's transfer commits the step and writes its trace
        # record into the buffer; the step is offered only when the buffer has room (a
        # register), so no valid waits for a ready.
        in_reset = ResetSignal(allow_reset_less=True)
        offer = Signal()
        commit = Signal()
        apply = Signal()          # the TD write and trial-end updates happen
        accept = Signal()
        room = Signal()
        m.d.comb += [
            self.action.payload.eq(action),
            self.action.valid.eq(offer & room & ~in_reset),
            commit.eq(self.action.valid & self.action.ready),
            apply.eq(td & (commit | burst)),
        ]

        # The trace record: values after the step. It is assigned whole (one expression),
        # so that simulators see it driven from the first clock.
        after = {
            "step": step, "state": s_state, "reward": s_reward, "end": s_end,
            "action": action, "n_rps": n_rps,
            "r_count": Mux(s_done, rate.count, Mux(trial_end, rate.count_next, rate.count)),
            "mode": Mux(s_done, mode, Mux(trial_end, mode_n, mode)),
            "cursor": Mux(s_done, cursor, Mux(trial_end, cursor_n, cursor)),
            "q_write": Mux(s_done, t_write, td),
            "q_state": Mux(s_done, t_qstate, prev_state),
            "q_action": Mux(s_done, t_qaction, prev_action),
            "q_value": Mux(s_done, t_qvalue, Mux(td, q_new, 0)),
            "events": Mux(s_done, t_events, Mux(trial_end, events, 0)),
        }
        if self.has_trace:
            layout = trace_layout(p)
            assert set(layout.members) == set(CORE_FIELDS)
            m.submodules.trace_buffer = buf = fifo.SyncFIFO(width=layout.size,
                                                            depth=TRACE_DEPTH)
            parts = []
            for name, f in sorted(layout, key=lambda item: item[1].offset):
                parts.append(Signal(f.shape, name=f"trace_{name}"))
                m.d.comb += parts[-1].eq(after[name])
            m.d.comb += [
                room.eq(buf.w_rdy), buf.w_en.eq(commit), buf.w_data.eq(Cat(parts)),
                self.trace.valid.eq(buf.r_rdy & ~in_reset),
                # 0 while no record is offered: the buffer's words are undefined until
                # written
                self.trace.payload.as_value().eq(Mux(buf.r_rdy, buf.r_data, 0)),
                buf.r_en.eq(self.trace.ready & ~in_reset),
            ]
        else:
            m.d.comb += room.eq(1)

        # Inputs outside the contract: the observation is refused and the core stops taking
        # observations until reset.
        error_code = Signal(ErrorCode)
        bad_state = Signal()
        m.d.comb += [self.error.eq(error_code != ErrorCode.NONE),
                     self.error_code.eq(error_code),
                     bad_state.eq(self.obs.valid & outside_grid(self.obs.payload.state, n))]
        with m.If(~self.error & bad_state):
            m.d.sync += error_code.eq(ErrorCode.STATE)

        # -- the TD write and the trial-end register updates ---------------------------------
        with m.If(apply):
            m.d.comb += [qt.wr_addr.eq(prev_state), qt.wr_en.eq(Const(1, 4) << prev_action)]
            m.d.comb += [qt.wr_data[a].eq(q_new) for a in range(p.n_actions)]
            with m.If(trial_end):
                m.d.comb += [rate.record.eq(1), rate.clear.eq(burst_load), ctl.trial_end.eq(1)]
            with m.If(burst):
                m.d.sync += [s_done.eq(1), t_write.eq(1), t_qstate.eq(prev_state),
                             t_qaction.eq(prev_action), t_qvalue.eq(q_new),
                             t_events.eq(events), scan.eq(0)]

        # -- commit: the decision is taken ---------------------------------------------------
        with m.If(commit):
            m.d.comb += [lfsr.draw.eq(1), visits.inc.eq(1), visits.state.eq(s_state),
                         visits.restart.eq(s_end & ~s_first)]
            m.d.sync += [started.eq(1), prev_state.eq(s_state),
                         prev_action.eq(action), prev_q.eq(chosen_q),
                         step.eq(step + 1), s_done.eq(0)]
            if self.lookahead:
                m.d.sync += take_ahead

        # -- accepting the next observation -------------------------------------------------
        # The read address: the observation's state when one is accepted, a burst's own
        # otherwise; one mux, so the late observation passes one level.
        scan_addr = Signal(range(n))
        with m.FSM(init="CLEAR") as fsm:
            with m.State("CLEAR"):
                # The Q-table is cleared by logic, one row per clock; the configuration
                # and the seed are sampled meanwhile.
                m.d.comb += [qt.wr_addr.eq(scan), qt.wr_en.eq(0b1111), lfsr.load.eq(1),
                             lfsr.seed.eq(self.seed)]
                m.d.comb += [qt.wr_data[a].eq(0) for a in range(p.n_actions)]
                m.d.sync += [kind.eq(self.learner), scan.eq(scan + 1)]
                with m.If(scan == n - 1):
                    m.d.sync += scan.eq(0)
                    m.next = "RUN"
                    with m.If(~self.error):
                        with m.If(self.learner >= len(LEARNER_CODES)):
                            m.d.sync += error_code.eq(ErrorCode.LEARNER)
                        with m.Elif(self.seed == 0):
                            m.d.sync += error_code.eq(ErrorCode.SEED)

            with m.State("RUN"):
                # A bad observation is never transferred (ready stays low), but it is taken
                # into stage 2 as marked, so that no register's enable waits for the state's
                # compare; marked, it takes no step.
                m.d.comb += [running.eq(1), offer.eq(full & ~s_bad & ~(td & burst)),
                             accept.eq((~full | commit) & ~self.error & ~in_reset),
                             self.obs.ready.eq(accept & ~bad_state),
                             self.idle.eq(~full & ~self.error)]
                with m.If(self.obs.valid & accept):
                    if self.lookahead:
                        with m.If(~commit):
                            m.next = "RESUME"       # no figures for it: read its row
                    else:
                        m.d.comb += qt.rd_en.eq(1)
                    m.d.sync += [full.eq(1), s_state.eq(self.obs.payload.state),
                                 s_reward.eq(self.obs.payload.reward),
                                 s_end.eq(self.obs.payload.end),
                                 s_first.eq(~started & ~commit),
                                 s_done.eq(0), s_bad.eq(bad_state)]
                with m.Elif(commit):
                    m.d.sync += full.eq(0)
                with m.If(td & burst):
                    with m.If(burst_load):
                        m.next = "LOAD"
                    with m.Elif(burst_ppc):
                        m.next = "PPC"
                    with m.Else():
                        m.next = "CORRELATE"

            # The bursts' states, and the re-read of the observed row after them.
            burst_states(m, p, scan=scan, scan_addr=scan_addr, qt=qt, rpm=rpm, corr=corr,
                         ctl=ctl, greedy=row_stats.greedy, over=visits.over, cursor=cursor,
                         n_rps=n_rps, t_events=t_events, s_state=s_state,
                         take_refill=take_refill if self.lookahead else None)

        if self.lookahead:
            m.d.comb += qt.rd_addr.eq(scan_addr)
        else:
            m.d.comb += qt.rd_addr.eq(Mux(fsm.ongoing("RUN") & self.obs.valid & accept,
                                          self.obs.payload.state, scan_addr))
        ahead_regs = {}
        if self.lookahead:
            ahead_regs = {f"ahead{b}_{what}": sig for what, sigs in
                          (("figures", figures), ("bootstrap", bootstraps))
                          for b, sig in enumerate(sigs)}
        self.internals = SimpleNamespace(
            fsm_state=fsm.state, fsm_encoding=dict(fsm.encoding), scan=scan, full=full,
            started=started, step=step, kind=kind, controller=ctl, rate=rate,
            visits=visits, trace_buffer=m.submodules.trace_buffer if self.has_trace else None,
            prev_q=prev_q, prev_state=prev_state, prev_action=prev_action, s_state=s_state,
            s_reward=s_reward, s_end=s_end, s_first=s_first, s_done=s_done, s_bad=s_bad,
            t_events=t_events, **ahead_regs)
        return m
