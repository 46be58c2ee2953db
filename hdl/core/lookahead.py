"""The look-ahead of the learner core: the figures of the rows the next observation may
name, taken while the core decides, so that the next decision starts from registers.

Built into :class:`hdl.core.learner_core.LearnerCore`'s module by its :meth:`elaborate`
when it is made with ``lookahead``: ``core`` is the core, ``net`` the namespace of the nets
its pipeline shares.
"""

from amaranth.hdl import Mux

from .row_stats import RowStats

__all__ = ["rows_ahead"]


def rows_ahead(m, core, net):
    """Look-ahead: the figures of the four rows ``preview`` names, with this clock's TD
    write forwarded (``take_ahead``, taken at the commit), and of the observed row
    after a re-read (``take_refill``, taken in ``REFILL``)."""
    p, qt, stepper = net.p, net.qt, net.stepper
    # The rows the next observation may name, with this clock's TD write forwarded:
    # a row it lands in is the previous state's, read once more for the comparisons.
    m.d.comb += [qt.ahead_addr[p.n_actions].eq(net.prev_state),
                 stepper.target_row.eq(qt.ahead_data[p.n_actions])]
    ahead = []
    for b in range(p.n_actions):
        m.submodules[f"ahead{b}"] = st = RowStats(p)
        m.d.comb += [
            qt.ahead_addr[b].eq(core.preview[b]),
            st.row.eq(qt.ahead_data[b]),
            st.patch.eq(net.td & (core.preview[b] == net.prev_state)),
            st.patch_entry.eq(net.prev_action), st.patch_value.eq(net.q_new),
            st.v_ge.eq(stepper.v_ge), st.ge_v.eq(stepper.ge_v),
            st.excl.eq(b),
        ]
        ahead.append(st)
    # The observed row's, after a re-read.
    m.submodules.refill = refill = RowStats(p)
    m.d.comb += [refill.row.eq(net.row), refill.patch.eq(0),
                 refill.excl.eq(net.prev_action)]

    # the figures of every candidate row, and of a re-read row (in every set)
    net.take_ahead = [f.eq(st.figures) for st, f in zip(ahead, net.figures)]
    net.take_ahead += [x.eq(Mux(core.preview_end[b], 0, st.figures.row_max))
                       for b, (st, x) in enumerate(zip(ahead, net.bootstraps))]
    net.take_refill = [f.eq(refill.figures) for f in net.figures]
    net.take_refill += [x.eq(Mux(net.s_end, 0, refill.figures.row_max))
                        for x in net.bootstraps]
