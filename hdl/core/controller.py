"""The controller: the learner's mode, detection episode, RP cursor and count, and what a
trial end sets off (spec 2.2 and 2.3; the contract's step 2)."""

from amaranth.hdl import Cat, Const, Module, Mux, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from model.learner import HOLD, LEARN, TRY
from model.params import LEARNERS
from model.trace import Event

__all__ = ["Controller", "LEARNER_CODES"]

#: Value of the ``learner`` input for each learner.
LEARNER_CODES = {name: i for i, name in enumerate(LEARNERS)}


class Controller(wiring.Component):
    """The learner's control state and its trial-end decision.

    Reference: ``Learner._trial_end`` in :mod:`model.learner`, whose addition or
    elimination this component asks for (``correlate``) and is told the outcome of
    (``added``), since it takes a burst over the states.

    Attributes
    ----------
    learner : In(2)
        :data:`LEARNER_CODES`: ``q`` never detects, ``ppc`` has no RPs.
    trial_end : In(1)
        Apply a trial end on this clock: the registers take their ``*_next`` values.
    success : In(1)
        The trial's outcome (combinational outputs depend on it).
    below : In(1)
        R is below Rg once this outcome is counted.
    added : In(1)
        The learned policy has just been written to slot ``write_slot``: it becomes the
        cursor, the count grows up to ``rp_slots`` and the write slot moves on.
    mode, cursor, n_rps, write_slot : Out
        The registers.
    mode_next, cursor_next : Out
        What ``mode`` and ``cursor`` become if ``trial_end`` is applied.
    load, ppc, correlate : Out(1)
        The trial end sets off loading the RP at ``cursor_next``, partial policy correction,
        or the correlation of the learned policy with the RP memory.
    events : Out(Event.WIDTH)
        The trial end's :class:`model.trace.Event` bits (addition and elimination are the
        correlation's, reported by whoever runs it).
    """

    def __init__(self, params):
        self.params = params
        slots = params.rp_slots
        super().__init__({
            "learner": In(2),
            "trial_end": In(1),
            "success": In(1),
            "below": In(1),
            "added": In(1),
            "mode": Out(2, init=LEARN),
            # at least one bit, so that a one-slot memory has no zero-width ports
            "cursor": Out(params.rp_index_bits),
            "n_rps": Out(range(slots + 1)),
            "write_slot": Out(params.rp_index_bits),
            "mode_next": Out(2),
            "cursor_next": Out(params.rp_index_bits),
            "load": Out(1),
            "ppc": Out(1),
            "correlate": Out(1),
            "events": Out(Event.WIDTH),
        })
        # Registers of the detection episode and the success run (internal; named here so
        # that a formal harness can check them).
        self.in_episode = Signal()
        self.tries = Signal(range(slots + 1))
        self.ppc_done = Signal()
        self.consec = Signal(range(params.success_run + 1))

    def elaborate(self, platform):
        p = self.params
        s_max = p.success_run
        slots = p.rp_slots
        m = Module()

        in_episode, tries, ppc_done, consec = (self.in_episode, self.tries, self.ppc_done,
                                               self.consec)
        mode, cursor, n_rps = self.mode, self.cursor, self.n_rps
        success = self.success
        detect = self.learner != LEARNER_CODES["q"]
        use_rp = self.learner == LEARNER_CODES["rp"]

        consec_n = Signal.like(consec)
        mode_a = Signal.like(mode)          # after detection and selection
        in_episode_a = Signal()
        tries_e = Signal.like(tries)        # tries and ppc_done once a new episode begins
        ppc_done_e = Signal()
        tries_n = Signal.like(tries)
        ppc_done_n = Signal()
        ev_detect, ev_accept, ev_reject = Signal(), Signal(), Signal()
        m.d.comb += [
            consec_n.eq(Mux(success, Mux(consec == s_max, consec, consec + 1), 0)),
            mode_a.eq(mode), in_episode_a.eq(in_episode), tries_e.eq(tries),
            ppc_done_e.eq(ppc_done), tries_n.eq(tries), ppc_done_n.eq(ppc_done),
            self.cursor_next.eq(cursor),
        ]

        def load_next():
            m.d.comb += [self.load.eq(1), mode_a.eq(TRY), tries_n.eq(tries_e + 1),
                         self.cursor_next.eq(Mux(cursor + 1 == n_rps, 0, cursor + 1))]

        with m.If(detect):
            with m.If(mode == TRY):
                with m.If(success):
                    m.d.comb += [mode_a.eq(HOLD), ev_accept.eq(1)]
                with m.Else():
                    m.d.comb += ev_reject.eq(1)
                    with m.If(tries < n_rps):
                        load_next()
                    with m.Else():
                        m.d.comb += mode_a.eq(LEARN)
            with m.Elif(self.below):
                with m.If(~in_episode):
                    m.d.comb += [in_episode_a.eq(1), tries_e.eq(0), ppc_done_e.eq(0),
                                 tries_n.eq(0), ppc_done_n.eq(0), ev_detect.eq(1)]
                with m.If(tries_e < n_rps):
                    load_next()
                with m.Else():
                    m.d.comb += mode_a.eq(LEARN)
                    with m.If(~success & ~ppc_done_e):
                        m.d.comb += [self.ppc.eq(1), ppc_done_n.eq(1)]
            m.d.comb += self.correlate.eq(use_rp & (mode_a == LEARN) & (consec_n == s_max))

        assert [1 << i for i in (0, 1, 2, 3, 6)] == [
            Event.DETECT, Event.LOAD, Event.ACCEPT, Event.REJECT, Event.PPC]
        m.d.comb += [
            self.mode_next.eq(Mux(self.correlate, HOLD, mode_a)),
            self.events.eq(Cat(ev_detect, self.load, ev_accept, ev_reject, Const(0, 2),
                               self.ppc)),
        ]

        with m.If(self.trial_end):
            m.d.sync += [consec.eq(consec_n), mode.eq(self.mode_next),
                         in_episode.eq(in_episode_a & (consec_n != s_max)),
                         tries.eq(tries_n), ppc_done.eq(ppc_done_n),
                         cursor.eq(self.cursor_next)]
        with m.If(self.added):
            m.d.sync += [cursor.eq(self.write_slot),
                         self.write_slot.eq(Mux(self.write_slot == slots - 1, 0,
                                                self.write_slot + 1))]
            with m.If(n_rps != slots):
                m.d.sync += n_rps.eq(n_rps + 1)
        return m
