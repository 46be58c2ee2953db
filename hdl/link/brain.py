"""What the host link drives: the learner core with the hardware maze world on the chip
(the closed loop, look-ahead core) or without it (the world on the host); and
:func:`check_link`, the parameters the link can carry.
"""

from amaranth.hdl import Cat, Module, Signal
from amaranth.lib import fifo, stream, wiring
from amaranth.lib.wiring import In, Out

from hdl.core.learner_core import LearnerCore, check_params
from hdl.world.closed_loop import loop_mazes
from hdl.world.maze_world import NC_BITS, MazeWorld
from model.lfsr import WIDTH as LFSR_WIDTH
from model.params import ParamError
from model.trace import MAZE_BITS

from . import framing as lf

__all__ = ["check_link", "Brain"]


def check_link(params, world_on_chip, mazes=None):
    """Refuse, with a :class:`ParamError` naming it, what the link cannot carry: a state
    wider than a byte, a response longer than a frame's length byte; and the core's and
    the world's own checks."""
    check_params(params)
    if params.state_bits > lf.MAX_STATE_BITS:
        raise ParamError(f"state_bits={params.state_bits}: the link's state byte holds at "
                         f"most {lf.MAX_STATE_BITS} bits (a 16x16 grid)")
    for cmd in lf.REQUEST_LEN:
        if lf.response_len(cmd, params, world_on_chip) > 0xFF:
            raise ParamError(f"{lf.Cmd.NAMES[cmd]}: its answer would be longer than a "
                             f"frame's 255 bytes")
    if world_on_chip:
        mazes = loop_mazes(mazes, params)
    return mazes


class Brain(wiring.Component):
    """The learner the link drives.

    Parameters
    ----------
    params : model.params.Params
    world_on_chip : bool
        True: the look-ahead core and :class:`hdl.world.maze_world.MazeWorld` (Nc an input), the
        closed loop of :class:`hdl.world.closed_loop.ClosedLoop`, whose actions go to the world
        only while ``allow`` is high. False: the plain core; observations come from
        ``obs``.
    mazes : sequence of Maze, optional
        The world's (default: the project's six).

    Attributes
    ----------
    obs : In(stream.Signature(obs_layout))
        World on the host only: observations.
    action : Out(stream.Signature(2))
        World on the host only: actions.
    allow : In(1)
        World on the chip only: the world takes actions (steps run) while it is high.
    stepped : Out(1)
        World on the chip only: the world took an action (a step committed) this clock.
    trace : Out(stream.Signature(record))
        One record per step, the ``maze`` field only with the world on the chip
        (:func:`hdl.link.framing.trace_fields`); it may wait (the core then stalls).
    learner, seed, world_seed, nc : In
        The run's configuration, held from the reset on.
    mode, cursor, n_rps, error, error_code, q_rb_addr, q_rb_data, rp_rb_addr, rp_rb_data
        The core's.
    """

    def __init__(self, params, world_on_chip, mazes=None):
        try:
            self.mazes = check_link(params, world_on_chip, mazes)
        except ParamError:
            self._MustUse__silence = True
            raise
        self.params = params
        self.world_on_chip = world_on_chip
        sb = params.state_bits
        bits = lf.trace_bits(params, world_on_chip)
        members = {
            "trace": Out(stream.Signature(bits)),
            "learner": In(2), "seed": In(LFSR_WIDTH),
            "mode": Out(2), "cursor": Out(params.rp_index_bits),
            "n_rps": Out(params.rp_count_bits), "error": Out(1), "error_code": Out(2),
            "q_rb_addr": In(sb), "q_rb_data": Out(4 * params.q_width),
            "rp_rb_addr": In(sb), "rp_rb_data": Out(2 * params.rp_slots),
        }
        if world_on_chip:
            members.update({"allow": In(1), "stepped": Out(1), "world_seed": In(LFSR_WIDTH),
                            "nc": In(NC_BITS)})
        else:
            members.update({"obs": In(stream.Signature(sb + 2)),
                            "action": Out(stream.Signature(2))})
        super().__init__(members)

    def elaborate(self, platform):
        m = Module()
        p = self.params
        m.submodules.core = core = LearnerCore(p, lookahead=self.world_on_chip)
        m.d.comb += [
            core.learner.eq(self.learner), core.seed.eq(self.seed),
            core.q_rb_addr.eq(self.q_rb_addr), core.rp_rb_addr.eq(self.rp_rb_addr),
            self.q_rb_data.eq(core.q_rb_data.as_value()),
            self.rp_rb_data.eq(core.rp_rb_data.as_value()),
            self.mode.eq(core.mode), self.cursor.eq(core.cursor), self.n_rps.eq(core.n_rps),
            self.error.eq(core.error), self.error_code.eq(core.error_code),
            self.trace.valid.eq(core.trace.valid), core.trace.ready.eq(self.trace.ready),
        ]
        record = core.trace.payload.as_value()
        if not self.world_on_chip:
            m.d.comb += [
                core.obs.valid.eq(self.obs.valid), core.obs.payload.eq(self.obs.payload),
                self.obs.ready.eq(core.obs.ready),
                self.action.valid.eq(core.action.valid),
                self.action.payload.eq(core.action.payload),
                core.action.ready.eq(self.action.ready),
                self.trace.payload.eq(record),
            ]
            return m
        m.submodules.world = world = MazeWorld(p, None, self.mazes)
        # the maze of each step, beside the core's record buffer (as deep): pushed when the
        # step commits, taken with its record
        m.submodules.mazes = mazes = fifo.SyncFIFO(width=MAZE_BITS, depth=2)
        go = Signal()
        m.d.comb += [
            world.seed.eq(self.world_seed), world.nc.eq(self.nc),
            core.preview.eq(world.preview), core.preview_end.eq(world.preview_end),
            world.action.valid.eq(core.action.valid & self.allow),
            world.action.payload.eq(core.action.payload),
            core.action.ready.eq(world.action.ready & self.allow),
            go.eq(core.action.valid & core.action.ready),
            core.obs.valid.eq(world.obs.valid), self.stepped.eq(go),
            core.obs.payload.eq(world.obs.payload), world.obs.ready.eq(core.obs.ready),
            mazes.w_en.eq(go), mazes.w_data.eq(world.maze),
            mazes.r_en.eq(core.trace.valid & self.trace.ready),
            self.trace.payload.eq(Cat(record[:32], mazes.r_data[:MAZE_BITS], record[32:])),
        ]
        return m
