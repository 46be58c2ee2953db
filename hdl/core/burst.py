"""The learner core's bursts: the states of :class:`hdl.core.learner_core.LearnerCore`'s
state machine that a trial end's RP load, policy correction or correlation runs through, one
state of the grid per clock, and the re-read of the observed row after them."""

from amaranth.hdl import Const, Mux, Signal, signed

from model.trace import Event

__all__ = ["burst_states"]


def burst_states(m, params, *, scan, scan_addr, qt, rpm, corr, ctl, greedy, over, cursor,
                 n_rps, t_events, s_state, take_refill=None):
    """Add the burst states to the state machine being described in ``m``.

    To be called inside the core's ``m.FSM()``, after its ``CLEAR`` and ``RUN`` states (the
    order of the states is their encoding). It adds no submodule and no register: only the
    combinational ``last`` and, in each state, drives of the Q-table's and the RP memory's
    ports, ``scan_addr``, the correlator's inputs, ``ctl.added``, ``scan``, ``t_events``
    and the next state. The states, in this order:

    ``LOAD``
        Each state's Q row becomes 0 but for the action the RP at ``cursor`` holds there,
        which gets :meth:`~model.params.Params.fixed_q_load`.
    ``PPC``
        Each state whose visit count is over (``over``) has its greedy action's entry
        cleared to 0.
    ``CORRELATE``
        Each state's greedy action and RP lanes go to the correlator; on the pass's last
        clock ``scan`` returns to 0 and the state machine goes to ``ADD`` if every stored
        RP's count is below the match threshold (``corr.all_below``), else to ``RESUME``
        with ``Event.ELIMINATE`` added to ``t_events``.
    ``ADD``
        Each state's greedy action is written into the RP slot ``ctl.write_slot``; at the
        end ``ctl.added`` is raised and ``Event.ADD`` added to ``t_events``.
    ``RESUME``
        The observed state's row (``s_state``) is read again, as the burst left it; the
        state machine goes to ``RUN``, or with ``take_refill`` to ``REFILL``.
    ``REFILL``
        Only with ``take_refill``: those statements (the look-ahead's figure registers
        taken from the re-read row) are added to the sync domain; then ``RUN``.

    The scans read state ``scan`` on clock ``scan`` and use its data on the next clock,
    for state ``scan - 1`` (``last``); ``scan`` counts up by one a clock, from 0 (the core
    clears it when it starts a burst, ``CORRELATE`` before ``ADD``).

    Parameters
    ----------
    m : amaranth.hdl.Module
        The core's module, inside its ``m.FSM()``.
    params : model.params.Params
    scan : Signal(range(n_states + 2))
        The scan counter (a register of the core).
    scan_addr : Signal(range(n_states))
        The Q-table's read address when no observation is accepted; driven here in the
        states that read the Q-table.
    qt : hdl.core.qtable.QTable
    rpm : hdl.core.rp_memory.RpMemory
    corr : hdl.core.correlator.Correlator
    ctl : hdl.core.controller.Controller
        Gives ``write_slot``; takes ``added``.
    greedy : Value
        The greedy action of the row as read (:class:`hdl.core.argmax.Argmax`'s).
    over : Value
        One bit per state: its visit count is over (:class:`hdl.core.visits.VisitCounters`).
    cursor, n_rps : Value
        The controller's RP cursor and the count of RPs stored.
    t_events : Signal(Event.WIDTH)
        The events the step's trace record reports.
    s_state : Signal(range(n_states))
        The observed state, stage 2's.
    take_refill : list of Assign, optional
        With look-ahead: the assignments of the ``REFILL`` state.
    """
    p = params
    n = p.n_states
    last = Signal(range(n + 1))
    m.d.comb += last.eq(scan - 1)
    with m.State("LOAD"):
        m.d.comb += [rpm.rd_addr.eq(scan), rpm.rd_en.eq(scan < n)]
        with m.If(scan != 0):
            m.d.comb += [qt.wr_addr.eq(last), qt.wr_en.eq(0b1111)]
            lane = rpm.rd_data[cursor]
            load_value = Const(p.fixed_q_load(), signed(p.q_width))
            m.d.comb += [qt.wr_data[a].eq(Mux(lane == a, load_value, 0))
                         for a in range(p.n_actions)]
        m.d.sync += scan.eq(scan + 1)
        with m.If(scan == n):
            m.next = "RESUME"

    with m.State("PPC"):
        m.d.comb += [scan_addr.eq(scan), qt.rd_en.eq(scan < n)]
        with m.If((scan != 0) & over.bit_select(last, 1)):
            m.d.comb += [qt.wr_addr.eq(last), qt.wr_en.eq(Const(1, 4) << greedy)]
            m.d.comb += [qt.wr_data[a].eq(0) for a in range(p.n_actions)]
        m.d.sync += scan.eq(scan + 1)
        with m.If(scan == n):
            m.next = "RESUME"

    with m.State("CORRELATE"):
        m.d.comb += [scan_addr.eq(scan), qt.rd_en.eq(scan < n), rpm.rd_addr.eq(scan),
                     rpm.rd_en.eq(scan < n), corr.n_rps.eq(n_rps), corr.pi.eq(greedy),
                     corr.rps.eq(rpm.rd_data),
                     corr.valid.eq((scan != 0) & (scan <= n)),
                     corr.start.eq(scan == 1)]
        m.d.sync += scan.eq(scan + 1)
        with m.If(scan == n + 1):
            m.d.sync += scan.eq(0)
            with m.If(corr.all_below):
                m.next = "ADD"
            with m.Else():
                m.d.sync += t_events.eq(t_events | Event.ELIMINATE)
                m.next = "RESUME"

    with m.State("ADD"):
        m.d.comb += [scan_addr.eq(scan), qt.rd_en.eq(scan < n)]
        with m.If(scan != 0):
            m.d.comb += [rpm.wr_addr.eq(last), rpm.wr_slot.eq(ctl.write_slot),
                         rpm.wr_action.eq(greedy), rpm.wr_en.eq(1)]
        m.d.sync += scan.eq(scan + 1)
        with m.If(scan == n):
            m.d.comb += ctl.added.eq(1)
            m.d.sync += t_events.eq(t_events | Event.ADD)
            m.next = "RESUME"

    with m.State("RESUME"):
        # Read the observed state's row again, as the burst left it.
        m.d.comb += [scan_addr.eq(s_state), qt.rd_en.eq(1)]
        m.next = "RUN" if take_refill is None else "REFILL"

    if take_refill is not None:
        with m.State("REFILL"):
            m.d.sync += take_refill
            m.next = "RUN"
