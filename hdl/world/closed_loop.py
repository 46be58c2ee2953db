"""The closed loop: the learner core and the hardware maze world, one step per clock.

The core's action stream feeds :class:`hdl.world.maze_world.MazeWorld`, whose observation
stream feeds the core back in the same cycle (the world answers combinationally, the core
accepts the next observation on the clock it commits an action). The core reads ahead
(``lookahead=True``): the world's ``preview``, the state each action leads to, names the
rows it reads while it decides, so the decision does not wait for the world's answer and the
world's answer does not wait for a row read. The trace stream is always ready. The
golden-model equivalent is :class:`model.learner.Learner` (fixed point) stepping
:class:`hdl.world.reference.WorldReference` (``tests/test_hdl_closed_loop.py``).
"""

from amaranth.hdl import Module, Signal, signed, unsigned
from amaranth.lib import data, stream, wiring
from amaranth.lib.wiring import In, Out

from hdl.core.learner_core import LearnerCore, step_burst_cycles
from model.lfsr import WIDTH as LFSR_WIDTH
from model.params import ParamError
from model.trace import FIELDS, MAX_MAZES
from model.world import check_mazes

from .maze_world import NC_BITS, MazeWorld

__all__ = ["ClosedLoop", "loop_trace_layout", "loop_mazes", "START_CYCLES", "loop_cycles"]

#: Clocks from reset to the first step's record, but for the Q-table's clear (one row per
#: clock; the world starts meanwhile): the core reads the first observation's row and takes
#: its figures, decides, and the record leaves the trace buffer on the next clock.
START_CYCLES = 4


def loop_mazes(mazes, params):
    """The mazes a hardware world of ``params``'s grid takes (default the six), checked
    (:func:`model.world.check_mazes`) and at most :data:`model.trace.MAX_MAZES`, as many as
    the trace's maze field names; a :class:`~model.params.ParamError` says why not."""
    mazes = check_mazes(mazes, params)
    if len(mazes) > MAX_MAZES:
        raise ParamError(f"mazes: {len(mazes)} mazes, but the trace's maze field names at "
                         f"most {MAX_MAZES}")
    return mazes


def loop_cycles(params, events):
    """Clocks the closed loop takes for steps whose trace records hold ``events``, from
    reset: ``n_states + START_CYCLES``, one per step, and each burst's
    (``tests/test_hdl_closed_loop.py`` holds it to the simulated count)."""
    return (params.n_states + START_CYCLES + len(events)
            + sum(step_burst_cycles(params, e, lookahead=True) for e in events))


def loop_trace_layout(params):
    """The whole trace record of :data:`model.trace.FIELDS`, the world's ``maze`` included."""
    return data.StructLayout({
        name: (signed if is_signed else unsigned)(width(params))
        for name, width, is_signed, _, _ in FIELDS})


class ClosedLoop(wiring.Component):
    """The core in the world.

    Parameters
    ----------
    params : model.params.Params
    nc : int or None
        Steps between maze draws [Nc]; ``None`` makes it the ``nc`` input (one netlist
        serves every Nc: the Verilator fast path, :mod:`sim.fastpath`).
    mazes : sequence of Maze, optional
        Defaults to the project's six; at most :data:`model.trace.MAX_MAZES`, as many as the
        trace's ``maze`` field can name.

    Attributes
    ----------
    learner : In(2)
        :data:`hdl.core.learner_core.LEARNER_CODES`, sampled after reset.
    seed : In(31)
        The core's LFSR seed (:func:`model.lfsr.seed_state` of the run's seed).
    world_seed : In(31)
        The world's LFSR seed (:func:`hdl.world.reference.world_seed_state` of the run's seed).
    nc : In(hdl.world.maze_world.NC_BITS)
        Only with ``nc=None``: Nc, held for the whole run.
    trace : Out(stream.Signature(loop_trace_layout, always_ready=True))
        One record per step, the maze active at the step included.
    """

    def __init__(self, params, nc, mazes=None):
        self.params = params
        try:
            self.mazes = loop_mazes(mazes, params)
        except ParamError:
            self._MustUse__silence = True   # refused: not an unused design
            raise
        members = {
            "learner": In(2),
            "seed": In(LFSR_WIDTH),
            "world_seed": In(LFSR_WIDTH),
            "trace": Out(stream.Signature(loop_trace_layout(params), always_ready=True)),
        }
        if nc is None:
            members["nc"] = In(NC_BITS)
        super().__init__(members)
        if nc is not None:
            self.nc = nc        # the constant (with nc=None, self.nc is the input)
        self.runtime_nc = nc is None

    def elaborate(self, platform):
        m = Module()
        m.submodules.core = core = LearnerCore(self.params, lookahead=True)
        m.submodules.world = world = MazeWorld(self.params, None if self.runtime_nc else self.nc,
                                               self.mazes)
        if self.runtime_nc:
            m.d.comb += world.nc.eq(self.nc)
        wiring.connect(m, core.action, world.action)
        wiring.connect(m, world.obs, core.obs)
        # The record leaves the core's buffer the clock after its step (the trace is
        # always taken, so it holds no more than one): the step's maze is kept as long.
        maze = Signal.like(world.maze)
        with m.If(core.action.valid & core.action.ready):
            m.d.sync += maze.eq(world.maze)
        m.d.comb += [
            core.learner.eq(self.learner), core.seed.eq(self.seed),
            world.seed.eq(self.world_seed), core.preview.eq(world.preview),
            core.preview_end.eq(world.preview_end),
            core.trace.ready.eq(1),
            self.trace.valid.eq(core.trace.valid),
            self.trace.payload.maze.eq(maze),
        ]
        for name in core.trace.payload.shape().members:
            m.d.comb += getattr(self.trace.payload, name).eq(getattr(core.trace.payload, name))
        return m
