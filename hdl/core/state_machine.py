"""The learner core's state machine: ``CLEAR`` after reset, ``RUN``, where the steps are
taken, and the bursts of :mod:`hdl.core.burst`; and the Q-table's read address it sets.

Built into :class:`hdl.core.learner_core.LearnerCore`'s module by its :meth:`elaborate`:
``core`` is the core (its ports and options), ``net`` the namespace of the nets its
pipeline shares (the components, the pipeline registers, the handshake's signals).
"""

from amaranth.hdl import Mux, Signal

from .burst import burst_states
from .controller import LEARNER_CODES
from .interface import ErrorCode

__all__ = ["state_machine"]


def state_machine(m, core, net):
    """The state machine: ``CLEAR`` after reset, ``RUN`` (accepting the next
    observation), the bursts (:func:`hdl.core.burst.burst_states`); and the Q-table's
    read address."""
    # The read address: the observation's state when one is accepted, a burst's own
    # otherwise; one mux, so the late observation passes one level.
    net.scan_addr = Signal(range(net.n))
    with m.FSM(init="CLEAR") as fsm:
        with m.State("CLEAR"):
            _clear_state(m, core, net)
        with m.State("RUN"):
            _run_state(m, core, net)
        # The bursts' states, and the re-read of the observed row after them.
        burst_states(m, net.p, scan=net.scan, scan_addr=net.scan_addr, qt=net.qt,
                     rpm=net.rpm, corr=net.corr, ctl=net.ctl, greedy=net.row_stats.greedy,
                     over=net.visits.over, cursor=net.cursor, n_rps=net.n_rps,
                     t_events=net.t_events, s_state=net.s_state,
                     take_refill=net.take_refill if core.lookahead else None)
    net.fsm = fsm
    if core.lookahead:
        m.d.comb += net.qt.rd_addr.eq(net.scan_addr)
    else:
        m.d.comb += net.qt.rd_addr.eq(Mux(fsm.ongoing("RUN") & core.obs.valid & net.accept,
                                          core.obs.payload.state, net.scan_addr))

def _clear_state(m, core, net):
    """``CLEAR``: the Q-table is cleared by logic, one row per clock; the configuration
    and the seed are sampled meanwhile, and checked at the end."""
    qt, scan, lfsr = net.qt, net.scan, net.lfsr
    m.d.comb += [qt.wr_addr.eq(scan), qt.wr_en.eq(0b1111), lfsr.load.eq(1),
                 lfsr.seed.eq(core.seed)]
    m.d.comb += [qt.wr_data[a].eq(0) for a in range(net.p.n_actions)]
    m.d.sync += [net.kind.eq(core.learner), scan.eq(scan + 1)]
    with m.If(scan == net.n - 1):
        m.d.sync += scan.eq(0)
        m.next = "RUN"
        with m.If(~core.error):
            with m.If(core.learner >= len(LEARNER_CODES)):
                m.d.sync += net.error_code.eq(ErrorCode.LEARNER)
            with m.Elif(core.seed == 0):
                m.d.sync += net.error_code.eq(ErrorCode.SEED)

def _run_state(m, core, net):
    """``RUN``: the step is offered, the next observation accepted into stage 2, and a
    trial end's burst started."""
    # A bad observation is never transferred (ready stays low), but it is taken into
    # stage 2 as marked, so that no register's enable waits for the state's compare;
    # marked, it takes no step.
    commit, accept, full, td = net.commit, net.accept, net.full, net.td
    m.d.comb += [net.running.eq(1), net.offer.eq(full & ~net.s_bad & ~(td & net.burst)),
                 accept.eq((~full | commit) & ~core.error & ~net.in_reset),
                 core.obs.ready.eq(accept & ~net.bad_state),
                 core.idle.eq(~full & ~core.error)]
    with m.If(core.obs.valid & accept):
        if core.lookahead:
            with m.If(~commit):
                m.next = "RESUME"       # no figures for it: read its row
        else:
            m.d.comb += net.qt.rd_en.eq(1)
        m.d.sync += [full.eq(1), net.s_state.eq(core.obs.payload.state),
                     net.s_reward.eq(core.obs.payload.reward),
                     net.s_end.eq(core.obs.payload.end),
                     net.s_first.eq(~net.started & ~commit),
                     net.s_done.eq(0), net.s_bad.eq(net.bad_state)]
    with m.Elif(commit):
        m.d.sync += full.eq(0)
    with m.If(td & net.burst):
        with m.If(net.burst_load):
            m.next = "LOAD"
        with m.Elif(net.burst_ppc):
            m.next = "PPC"
        with m.Else():
            m.next = "CORRELATE"
