"""The trace buffer of the learner core: each step's record, the values after the step,
written at the step's commit into a :data:`~hdl.core.interface.TRACE_DEPTH`-record FIFO
that the trace stream reads.

Built into :class:`hdl.core.learner_core.LearnerCore`'s module by its :meth:`elaborate`:
``core`` is the core, ``net`` the namespace of the nets its pipeline shares.
"""

from amaranth.hdl import Cat, Mux, Signal
from amaranth.lib import fifo

from model.trace import CORE_FIELDS

from .interface import TRACE_DEPTH, trace_layout

__all__ = ["trace_buffer"]


def trace_buffer(m, core, net):
    """The trace record into the buffer at the commit, and the buffer onto the trace
    stream; without a trace (``core.has_trace`` false), room always and no buffer."""
    p, s_done, trial_end, td = net.p, net.s_done, net.trial_end, net.td
    rate = net.rate
    # It is assigned whole (one expression), so that simulators see it driven from the
    # first clock.
    after = {
        "step": net.step, "state": net.s_state, "reward": net.s_reward, "end": net.s_end,
        "action": net.action, "n_rps": net.n_rps,
        "r_count": Mux(s_done, rate.count, Mux(trial_end, rate.count_next, rate.count)),
        "mode": Mux(s_done, net.mode, Mux(trial_end, net.mode_n, net.mode)),
        "cursor": Mux(s_done, net.cursor, Mux(trial_end, net.cursor_n, net.cursor)),
        "q_write": Mux(s_done, net.t_write, td),
        "q_state": Mux(s_done, net.t_qstate, net.prev_state),
        "q_action": Mux(s_done, net.t_qaction, net.prev_action),
        "q_value": Mux(s_done, net.t_qvalue, Mux(td, net.q_new, 0)),
        "events": Mux(s_done, net.t_events, Mux(trial_end, net.events, 0)),
    }
    if not core.has_trace:
        m.d.comb += net.room.eq(1)
        return
    layout = trace_layout(p)
    assert set(layout.members) == set(CORE_FIELDS)
    m.submodules.trace_buffer = buf = fifo.SyncFIFO(width=layout.size, depth=TRACE_DEPTH)
    parts = []
    for name, f in sorted(layout, key=lambda item: item[1].offset):
        parts.append(Signal(f.shape, name=f"trace_{name}"))
        m.d.comb += parts[-1].eq(after[name])
    m.d.comb += [
        net.room.eq(buf.w_rdy), buf.w_en.eq(net.commit), buf.w_data.eq(Cat(parts)),
        core.trace.valid.eq(buf.r_rdy & ~net.in_reset),
        # 0 while no record is offered: the buffer's words are undefined until written
        core.trace.payload.as_value().eq(Mux(buf.r_rdy, buf.r_data, 0)),
        buf.r_en.eq(core.trace.ready & ~net.in_reset),
    ]
