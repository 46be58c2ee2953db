"""Each learner slot's totals, counted from the many-learner loop's records: what the host
link's many-learner build (:mod:`hdl.link.sweep_link`) answers ``SLOT_READ`` with.

A slot is configured with the steps its run takes; from ``START`` on, each of its records
up to that many is counted (steps, reward, trial ends, RPs added, the last mode and RP
count), later ones are not. A slot not configured since the last reset counts nothing.
"""

from amaranth.hdl import Cat, Const, Module, Signal
from amaranth.lib import data, memory, stream, wiring
from amaranth.lib.wiring import In, Out

from hdl.multi.loop import multi_trace_layout
from hdl.world.closed_loop import loop_trace_layout
from model.trace import Event

__all__ = ["totals_layout", "SlotTotals"]


def totals_layout(params):
    """One slot's entry: its run's length (``target``) and what its records added up to."""
    return data.StructLayout({"target": 32, "steps": 32, "reward": 32, "trials": 32,
                              "rps_built": 16, "mode": 2, "n_rps": params.rp_count_bits})


class SlotTotals(wiring.Component):
    """The totals of ``lanes x learners`` slots (slot ``lane * learners + i`` is learner
    ``i`` of lane ``lane``), one memory per lane.

    Parameters
    ----------
    params : model.params.Params
    learners, lanes : int
        P and L of :class:`hdl.multi.lanes.MultiLanes`.

    Attributes
    ----------
    trace : In(stream.Signature(multi_trace_layout, always_ready=True)).array(L)
        The lanes' records.
    advance : In(1)
        The lanes advance this clock (a record held while they are stopped counts once).
    clear : In(1)
        Forget every slot's configuration (the counts to zero).
    cfg_we, cfg_slot, cfg_steps : In(1), In(range(slots)), In(32)
        Configure slot ``cfg_slot`` for a run of ``cfg_steps`` steps, its totals zeroed.
    rd_slot : In(range(slots))
    rd_data : Out(totals_layout), rd_configured : Out(1)
        Slot ``rd_slot``'s entry, the clock after (zero when it is not configured).
    configured, done : Out(range(slots + 1))
        Slots configured, and of them those whose run has counted all its steps.
    ask_slot : In(range(slots)), ask_configured : Out(1)
        Whether slot ``ask_slot`` is configured (the same clock).
    tap_slot : In(range(slots)), tap : Out(stream.Signature(loop_trace_layout, always_ready=True))
        The records slot ``tap_slot`` counts, as they are counted.
    """

    def __init__(self, params, learners, lanes):
        self.params, self.learners, self.lanes = params, learners, lanes
        self.slots = slots = learners * lanes
        rec = multi_trace_layout(params, learners)
        super().__init__({
            "trace": In(stream.Signature(rec, always_ready=True)).array(lanes),
            "advance": In(1), "clear": In(1),
            "cfg_we": In(1), "cfg_slot": In(range(slots)), "cfg_steps": In(32),
            "rd_slot": In(range(slots)), "rd_data": Out(totals_layout(params)),
            "rd_configured": Out(1),
            "configured": Out(range(slots + 1)), "done": Out(range(slots + 1)),
            "ask_slot": In(range(slots)), "ask_configured": Out(1),
            "tap_slot": In(range(slots)),
            "tap": Out(stream.Signature(loop_trace_layout(params), always_ready=True)),
        })

    def elaborate(self, platform):
        m = Module()
        P, L, layout = self.learners, self.lanes, totals_layout(self.params)
        configured = Signal(self.slots)        # a bit per slot
        finished = []                          # per lane: a slot's run ended this clock
        rd_entries = []
        cfg_lane, cfg_index = self.cfg_slot // P, self.cfg_slot % P
        rd_lane = Signal(range(L))
        for lane in range(L):
            mem = memory.Memory(shape=layout, depth=P, init=[])
            m.submodules[f"totals{lane}"] = mem
            wr, rmw, host = mem.write_port(), mem.read_port(), mem.read_port()
            trace = self.trace[lane]
            # the record, a clock later beside its slot's entry
            valid = Signal(name=f"valid{lane}")
            rec = Signal.like(trace.payload, name=f"rec{lane}")
            m.d.sync += [valid.eq(trace.valid & self.advance), rec.eq(trace.payload)]
            m.d.comb += [rmw.addr.eq(trace.payload.learner), host.addr.eq(self.rd_slot % P)]
            rd_entries.append(host.data)
            old, r = rmw.data, rec.record
            slot = lane * P + rec.learner
            counts = Signal(name=f"counts{lane}")
            m.d.comb += counts.eq(valid & configured.bit_select(slot, 1)
                                  & (old.steps != old.target))
            ended = Signal(name=f"ended{lane}")
            m.d.comb += ended.eq(counts & (old.steps + 1 == old.target))
            finished.append(ended)
            with m.If(self.cfg_we & (cfg_lane == lane)):
                m.d.comb += [wr.en.eq(1), wr.addr.eq(cfg_index),
                             wr.data.eq(Cat(self.cfg_steps))]      # the rest zero
            with m.Elif(counts):
                m.d.comb += [wr.en.eq(1), wr.addr.eq(rec.learner),
                             wr.data.target.eq(old.target), wr.data.steps.eq(old.steps + 1),
                             wr.data.reward.eq(old.reward + r.reward),
                             wr.data.trials.eq(old.trials + r.end),
                             wr.data.rps_built.eq(old.rps_built
                                                  + ((r.events & Event.ADD) != 0)),
                             wr.data.mode.eq(r.mode), wr.data.n_rps.eq(r.n_rps)]
            with m.If(counts & (slot == self.tap_slot)):
                m.d.comb += [self.tap.valid.eq(1), self.tap.payload.eq(r)]
        m.d.sync += rd_lane.eq(self.rd_slot // P)
        rd_on = Signal()
        m.d.sync += rd_on.eq(configured.bit_select(self.rd_slot, 1))
        with m.If(rd_on):
            m.d.comb += self.rd_data.eq(Cat(*rd_entries).word_select(rd_lane, layout.size))
        m.d.comb += [self.rd_configured.eq(rd_on),
                     self.ask_configured.eq(configured.bit_select(self.ask_slot, 1))]
        m.d.sync += self.done.eq(self.done + sum(finished))
        with m.If(self.clear):
            m.d.sync += [configured.eq(0), self.configured.eq(0), self.done.eq(0)]
        with m.Elif(self.cfg_we & ~configured.bit_select(self.cfg_slot, 1)):
            m.d.sync += [configured.eq(configured | (Const(1, self.slots) << self.cfg_slot)),
                         self.configured.eq(self.configured + 1)]
        return m
