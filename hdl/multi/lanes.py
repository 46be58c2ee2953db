"""Lanes of multi-learner loops side by side: L barrels (:class:`hdl.multi.loop.MultiLoop`)
of P learners each, one configuration port, one start, a trace stream per lane, so that
L learners step on every clock. Learner ``lane * P + slot`` is slot ``slot`` of lane
``lane``; the lanes share nothing but the configuration's write and the start.
"""

from amaranth.hdl import Module
from amaranth.lib import stream, wiring
from amaranth.lib.wiring import In, Out

from model.params import ParamError

from .context import config_layout
from .loop import DEPTH, MultiLoop, multi_trace_layout

__all__ = ["MultiLanes"]


class MultiLanes(wiring.Component):
    """L lanes of P interleaved closed loops.

    Parameters
    ----------
    params : model.params.Params
    learners : int
        P, the learners of a lane (at least :data:`hdl.multi.loop.DEPTH`).
    lanes : int
        L, at least 1.
    mazes : sequence of Maze, optional

    Attributes
    ----------
    cfg_we, cfg_addr, cfg : In(1), In(range(L * P)), In(config_layout)
        Write learner ``cfg_addr``'s configuration (lane ``cfg_addr // P``, slot
        ``cfg_addr % P``), before ``start``.
    start : In(1)
    running : Out(1)
        Every lane runs (they start on the same clock).
    errors : Out(L * P)
        Bit ``lane * P + slot``: that learner's configuration was refused.
    trace : Out(stream.Signature(multi_trace_layout(params, P), always_ready=True)).array(L)
        Lane ``i``'s records (``learner`` is the slot in the lane).
    """

    def __init__(self, params, learners=DEPTH, lanes=2, mazes=None):
        try:
            if isinstance(lanes, bool) or not isinstance(lanes, int) or not 1 <= lanes <= 64:
                raise ParamError(f"lanes={lanes!r}: must be an integer from 1 to 64")
            self.loops = [MultiLoop(params, learners, mazes) for _ in range(lanes)]
        except ParamError:
            self._MustUse__silence = True   # refused: not an unused design
            raise
        self.params = params
        self.learners = learners
        self.lanes = lanes
        total = learners * lanes
        super().__init__({
            "cfg_we": In(1), "cfg_addr": In(range(total)), "cfg": In(config_layout()),
            "start": In(1), "running": Out(1), "errors": Out(total),
            "trace": Out(stream.Signature(multi_trace_layout(params, learners),
                                          always_ready=True)).array(lanes),
        })

    def elaborate(self, platform):
        m = Module()
        P = self.learners
        for i, loop in enumerate(self.loops):
            m.submodules[f"lane{i}"] = loop
            mine = (self.cfg_addr >= i * P) & (self.cfg_addr < (i + 1) * P)
            m.d.comb += [
                loop.cfg_we.eq(self.cfg_we & mine), loop.cfg_addr.eq(self.cfg_addr - i * P),
                loop.cfg.eq(self.cfg), loop.start.eq(self.start),
                self.errors[i * P:(i + 1) * P].eq(loop.errors),
                self.trace[i].valid.eq(loop.trace.valid),
                self.trace[i].payload.eq(loop.trace.payload),
            ]
        m.d.comb += self.running.eq(self.loops[0].running)
        return m
