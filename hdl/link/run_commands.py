"""The commands by which the one-learner link (:class:`hdl.link.host_link.HostLink`) drives
its learner: ``RUN`` (the world on the chip) and ``STEP`` (the world on the host), their
checks and the engine's states while they run. A mixin of ``HostLink``:
it uses the link's response sender (``_respond``, ``_ack``, ``_refuse``) and its ``net``.
"""

from amaranth.hdl import Cat, Mux, Signal

from . import framing as lf

__all__ = ["RunCommands"]


class RunCommands:
    """``RUN`` and ``STEP`` for :class:`~hdl.link.host_link.HostLink`."""

    def _run(self, m, net):
        """``RUN`` (the world on the chip only): that many steps, their records streamed
        or only counted."""
        if not net.chip:
            self._refuse(m, net, lf.Nak.UNSUPPORTED, lf.Cmd.RUN)
            return
        with m.If((net.arg32 == 0) | (net.ev.payload[4] >> 1 != 0)):    # flags: bit 0 only
            self._refuse(m, net, lf.Nak.VALUE, lf.Cmd.RUN)
        with m.Elif(net.brain.error):
            self._refuse(m, net, lf.Nak.CORE_ERROR, lf.Cmd.RUN)
        with m.Else():
            m.d.sync += [net.remaining.eq(net.arg32), net.records.eq(net.arg32),
                         net.stream_trace.eq(net.ev.payload[4][0])]
            # the RUN's frame is taken now, so that the receiver hears a RESET during it
            m.d.comb += net.frames.event.ready.eq(1)
            m.next = "RUN"

    def _step(self, m, net):
        """``STEP`` (the world on the host only): one observation in, its action and
        record out."""
        if net.chip:
            self._refuse(m, net, lf.Nak.UNSUPPORTED, lf.Cmd.STEP)
            return
        with m.If((net.arg8 >= net.p.n_states) | (net.ev.payload[1] >> 2 != 0)):
            self._refuse(m, net, lf.Nak.VALUE, lf.Cmd.STEP)
        with m.Elif(net.brain.error):
            self._refuse(m, net, lf.Nak.CORE_ERROR, lf.Cmd.STEP)
        with m.Else():
            m.next = "STEP_OBS"

    def _run_states(self, m, net):
        """``RUN`` to ``RUN_END``: the steps let through, each record sent (or only
        counted) until the last or a RESET; then the RUN's acknowledgement."""
        brain, ev = net.brain, net.ev
        # a RESET during the run stops it: the record under way sent, the run answered
        # (its steps so far), then the RESET done from IDLE; any other frame is refused
        # (busy, or the receiver's own reason), its NAK between two records. A frame
        # that comes while a record or a NAK is sent is taken at once and its refusal
        # held (``nak_due``), so that the receiver is free for a RESET behind it.
        stop = net.frames.event.valid & ~ev.nak & (ev.cmd == lf.Cmd.RESET)
        nak_due = Signal()
        held_reason, held_cmd = Signal(8), Signal(8)
        why = Mux(ev.nak, ev.reason, lf.Nak.BUSY)

        def hold_refusal():
            with m.If(net.frames.event.valid & ~stop & ~nak_due):
                m.d.comb += net.frames.event.ready.eq(1)
                m.d.sync += [nak_due.eq(1), held_reason.eq(why), held_cmd.eq(ev.cmd)]

        with m.State("RUN"):
            m.d.comb += [brain.allow.eq((net.remaining != 0) & ~stop), net.running.eq(1)]
            with m.If(nak_due):
                self._refuse(m, net, held_reason, held_cmd)
                m.d.sync += nak_due.eq(0)
                m.next = "RUN_NAK"
            with m.Elif((net.records == 0) | stop):
                self._ack(m, net, lf.Cmd.RUN, "run")
                m.next = "RUN_END"
            with m.Elif(net.frames.event.valid):
                self._refuse(m, net, why, ev.cmd)
                m.d.comb += net.frames.event.ready.eq(1)
                m.next = "RUN_NAK"
            with m.Elif(brain.trace.valid):
                with m.If(net.stream_trace):
                    self._respond(m, net, "trace", lf.TRACE, net.tb)
                    m.next = "RUN_SEND"
                with m.Else():
                    m.d.comb += brain.trace.ready.eq(1)
                    m.d.sync += net.records.eq(net.records - 1)
        with m.State("RUN_SEND"):
            m.d.comb += [brain.allow.eq((net.remaining != 0) & ~stop), net.running.eq(1)]
            hold_refusal()
            with m.If(net.done):
                m.d.comb += brain.trace.ready.eq(1)
                m.d.sync += net.records.eq(net.records - 1)
                m.next = "RUN"
        with m.State("RUN_NAK"):
            m.d.comb += [brain.allow.eq((net.remaining != 0) & ~stop), net.running.eq(1)]
            hold_refusal()
            with m.If(net.done):
                m.next = "RUN"
        with m.State("RUN_END"):
            # the RUN's frame was taken when it started: a frame waiting now is the next
            m.d.comb += net.running.eq(1)
            with m.If(net.done):
                m.next = "IDLE"

    def _step_states(self, m, net):
        """``STEP_OBS`` to ``STEP_SEND``: the observation given, the action taken, the
        record sent with it."""
        brain, ev = net.brain, net.ev
        with m.State("STEP_OBS"):
            m.d.comb += [brain.obs.valid.eq(1),
                         brain.obs.payload.eq(Cat(net.arg8[:net.p.state_bits],
                                                  ev.payload[1][:2]))]
            with m.If(brain.obs.ready):
                m.next = "STEP_ACT"
        with m.State("STEP_ACT"):
            m.d.comb += brain.action.ready.eq(1)
            with m.If(brain.action.valid):
                m.d.sync += net.action.eq(brain.action.payload)
                m.next = "STEP_REC"
        with m.State("STEP_REC"):
            with m.If(brain.trace.valid):
                self._ack(m, net, lf.Cmd.STEP, "step")
                m.next = "STEP_SEND"
        with m.State("STEP_SEND"):
            with m.If(net.done):
                m.d.comb += [brain.trace.ready.eq(1), net.frames.event.ready.eq(1)]
                m.next = "IDLE"
