"""The maze world in hardware.

:class:`MazeWorld` is the world of ``docs/hardware-contract.md`` ("The world") as a
component beside the core: it takes an action and answers with the next observation in the
same cycle, from registers that hold the outcome of each action. It differs from
:class:`model.world.World` in one respect only, the maze draws, which come from an LFSR of
its own instead of Python's :class:`random.Random`:

- **Draw rule**: a draw advances a 31-bit LFSR (:mod:`model.lfsr`, the core's kind, with a
  seed of its own, :func:`hdl.world.reference.world_seed_state`) by ``DRAW_BITS`` = 16 bits,
  ``u``, and picks maze ``(u * n_mazes) >> 16`` (multiply-shift: one clock, no rejection;
  each maze is picked by ``floor`` or ``ceil`` of ``65536 / n_mazes`` of the 65536 draws, so
  its probability is within 2**-16 of ``1 / n_mazes``).
- The first maze is drawn at start, then the maze after the next switch is drawn ahead
  (``next_maze``), so a switch only moves a register; the sequence of mazes is the same as
  drawing at the switch.

:class:`hdl.world.reference.WorldReference` is that world in Python, register by register.
"""

import types

from amaranth.hdl import Array, Cat, Const, Module, Mux, Signal
from amaranth.lib import data, memory, stream, wiring
from amaranth.lib.wiring import In, Out

from hdl.core.learner_core import obs_layout
from hdl.core.lfsr import Lfsr
from model.lfsr import WIDTH as LFSR_WIDTH
from model.params import ParamError
from model.world import check_mazes

from .reference import DRAW_BITS

__all__ = ["NC_BITS", "MazeWorld"]

#: Width of the ``nc`` input of a world built with ``nc=None`` (Nc chosen at run time).
NC_BITS = 32

class MazeWorld(wiring.Component):
    """The maze world: an action in, the next observation out in the same cycle.

    After reset it takes 3 clocks (load the seed, draw the first maze, draw the next), then
    offers the first observation ``(start, 0, 0)``. From then on, an action transferred on a
    clock is answered on that clock: ``obs.valid`` follows ``action.valid`` and the payload
    is the action's pick of registers that hold the outcome of each action (``preview``). A
    step computes the outcomes of the step after it, for each action, from those registers,
    so no path runs from the action through the maze logic. An observation the consumer
    does not take on that clock is held (and no action is taken) until it is.

    Parameters
    ----------
    params : model.params.Params
        Gives the grid (``state_bits``) and ``trial_limit``.
    nc : int or None
        Steps between maze draws [Nc], a constant of the netlist; ``None`` makes it the
        ``nc`` input instead (one netlist for every Nc, as the Verilator fast path builds
        it; the same records as the constant for the same value).
    mazes : sequence of Maze, optional
        Defaults to the project's six (``model/mazes.txt``); one or more, of
        the grid of ``params`` (:func:`model.world.check_mazes`).

    Attributes
    ----------
    action : In(stream.Signature(2))
        Actions; ``ready`` is a register (low while an observation is held).
    obs : Out(stream.Signature(obs_layout))
        Observations ``(state, reward, end)``.
    seed : In(31)
        The LFSR's seed (nonzero), sampled on the first clock after reset.
    nc : In(NC_BITS)
        Only with ``nc=None``: Nc, 1 to ``2**NC_BITS - 1``, held for the whole run (0 never
        switches the maze; the model refuses it).
    maze : Out(range(n_mazes))
        The active maze (before the step of this clock).
    preview, preview_end : Out(ArrayLayout(unsigned(state_bits), 4)), Out(4)
        The state each action leads to and whether it ends the trial, from the registers
        alone: when an action ``b`` is taken, ``obs.payload`` holds ``preview[b]`` and bit
        ``b`` of ``preview_end`` (for a look-ahead core).
    """

    def __init__(self, params, nc, mazes=None):
        if nc is not None and (not isinstance(nc, int) or nc < 1):
            self._MustUse__silence = True   # refused: not an unused design
            raise ParamError(f"nc={nc!r}: must be a positive integer or None")
        self.params = params
        try:
            self.mazes = check_mazes(mazes, params)
        except ParamError:
            self._MustUse__silence = True
            raise
        members = {
            "action": In(stream.Signature(2)),
            "obs": Out(stream.Signature(obs_layout(params))),
            "seed": In(LFSR_WIDTH),
            "maze": Out(range(len(self.mazes))),
            "preview": Out(data.ArrayLayout(params.state_bits, 4)),
            "preview_end": Out(4),
        }
        if nc is None:
            members["nc"] = In(NC_BITS)
        super().__init__(members)
        if nc is not None:
            self.nc = nc        # the constant (with nc=None, self.nc is the input)

    def elaborate(self, platform):
        m = Module()
        net = types.SimpleNamespace(p=self.params, n_mazes=len(self.mazes),
                                    sb=self.params.state_bits)
        self._move_table(m, net)
        self._maze_draw(m, net)
        # the last step of a maze's period: phase == Nc - 1 (a constant, or the input)
        net.nc_last = self.nc - 1
        self._registers(m, net)
        self._outcomes_ahead(m, net)
        self._streams(m, net)
        self._start(m, net)
        self._step(m, net)
        return m

    def _move_table(self, m, net):
        """The moves of every maze: at (maze, state), the cell each action leads to and
        whether it is the goal, for the four actions in one word; each maze's start, and
        the cells a switch to it relocates the robot from."""
        p, sb = net.p, net.sb
        net.field = field = sb + 1
        table = [0] * (net.n_mazes << sb)
        for i, mz in enumerate(self.mazes):
            moves_i = mz.transitions()
            for s in range(mz.n_states):
                table[(i << sb) | s] = sum(
                    (moves_i[s * 4 + a] | (moves_i[s * 4 + a] == mz.goal) << sb) << (a * field)
                    for a in range(4))
        m.submodules.moves = net.moves = memory.Memory(shape=4 * field, depth=len(table),
                                                       init=table)
        net.starts = Array(Const(mz.start, sb) for mz in self.mazes)
        # cells a switch to the maze relocates the robot from: its walls and its goal
        net.bads = Array(Const(sum(1 << w for w in mz.walls) | 1 << mz.goal, p.n_states)
                         for mz in self.mazes)

    @staticmethod
    def _maze_draw(m, net):
        """The LFSR and the maze a draw picks from it."""
        n_mazes = net.n_mazes
        m.submodules.lfsr = net.lfsr = lfsr = Lfsr(types.SimpleNamespace(random_bits=DRAW_BITS))
        net.drawn = drawn = Signal(range(n_mazes))
        # u * n_mazes as shifts and adds (a constant multiplier would take a DSP block)
        product = sum(lfsr.value << i for i in range(n_mazes.bit_length()) if n_mazes >> i & 1)
        m.d.comb += drawn.eq(product >> DRAW_BITS)

    @staticmethod
    def _outcomes(m, net, name, state, trial_steps, phase, maze, next_maze):
        """The next observation ``(state, goal, end)`` of each action, from a world state
        (the model's step, with ``bads`` for the relocation test)."""
        p, sb, field = net.p, net.sb, net.field
        port = net.moves.read_port(domain="comb")
        m.d.comb += port.addr.eq(Cat(state, maze))
        switch = phase == net.nc_last
        at_limit = trial_steps == p.trial_limit - 1
        result = []
        for a in range(4):
            s1 = port.data[a * field:a * field + sb]
            goal = Signal(name=f"{name}_goal{a}")
            end = Signal(name=f"{name}_end{a}")
            s_next = Signal(sb, name=f"{name}_state{a}")
            m.d.comb += [
                goal.eq(port.data[a * field + sb]),
                end.eq(goal | at_limit),
                s_next.eq(Mux(switch & (end | net.bads[next_maze].bit_select(s1, 1)),
                              net.starts[next_maze], Mux(end, net.starts[maze], s1))),
            ]
            result.append((s_next, goal, end))
        return result

    def _registers(self, m, net):
        """The world's registers, and the preview registers: after a step, the outcome of
        each of the four actions after it."""
        p, sb, n_mazes = net.p, net.sb, net.n_mazes
        net.init = Signal(range(4))       # 0 load seed, 1 draw maze, 2 draw next, 3 run
        net.maze = Signal(range(n_mazes))
        net.next_maze = Signal(range(n_mazes))
        net.state = Signal(sb)
        net.trial_steps = Signal(range(p.trial_limit))
        net.phase = Signal(range(self.nc) if isinstance(self.nc, int) else NC_BITS)
        net.held = Signal()               # an observation waits for its consumer
        net.held_reward = Signal()
        net.held_end = Signal()
        # Each action's outcomes are computed from the registers (four move-table reads),
        # and the action taken picks one set as an AND-OR: behind a multiplexer on the
        # action, Yosys's share pass may merge the four reads into one and put the action
        # in front of the read (as it does the core's row reads).
        net.preview = preview = [(Signal(sb, name=f"preview{a}_state"),
                                  Signal(name=f"preview{a}_goal"),
                                  Signal(name=f"preview{a}_end")) for a in range(4)]
        m.d.comb += self.maze.eq(net.maze)
        m.d.comb += [self.preview[a].eq(preview[a][0]) for a in range(4)]
        m.d.comb += [self.preview_end[a].eq(preview[a][2]) for a in range(4)]

    def _outcomes_ahead(self, m, net):
        """For each action, the registers after a step and the outcomes of the step after
        (``after``); the outcomes of the first step (``first``)."""
        preview, trial_steps, phase = net.preview, net.trial_steps, net.phase
        net.switch = switch = Signal()
        m.d.comb += switch.eq(phase == net.nc_last)
        net.phase_after = Mux(switch, 0, phase + 1)
        maze_after = Mux(switch, net.next_maze, net.maze)
        next_after = Mux(switch, net.drawn, net.next_maze)
        net.after = [self._outcomes(m, net, f"after{a}", preview[a][0],
                                    Mux(preview[a][2], 0, trial_steps + 1),
                                    net.phase_after, maze_after, next_after)
                     for a in range(4)]
        net.first = self._outcomes(m, net, "first", net.state, trial_steps, phase, net.maze,
                                   net.drawn)

    def _streams(self, m, net):
        """The action taken, and the observation offered: the held one, or the action's
        pick of the preview registers."""
        sb, preview = net.sb, net.preview
        action = self.action.payload
        taken = Array(Cat(*preview[a]) for a in range(4))[action]
        net.s_next, net.goal, net.end = taken[:sb], taken[sb], taken[sb + 1]
        running = net.init == 3
        net.take = take = Signal()
        m.d.comb += [
            self.action.ready.eq(running & ~net.held),
            take.eq(self.action.valid & self.action.ready),
            self.obs.valid.eq(running & (net.held | self.action.valid)),
            # the held observation, or the action's pick (the action, the late input,
            # picks last)
            self.obs.payload.eq(Array(Mux(net.held, Cat(net.state, net.held_reward,
                                                         net.held_end),
                                          Cat(*preview[a])) for a in range(4))[action]),
        ]

    @staticmethod
    def _load(net, words):
        """The preview registers from one ``Cat(state, goal, end)`` word per action."""
        return [Cat(*reg).eq(word) for reg, word in zip(net.preview, words)]

    @staticmethod
    def _picked(net, sets, action):
        """The words of ``sets[action]``, as an AND-OR over the four sets."""
        width = net.sb + 2
        result = []
        for a in range(4):
            word = 0
            for x in range(4):
                word = word | (Cat(*sets[x][a]) & (action == x).replicate(width))
            result.append(word)
        return result

    def _start(self, m, net):
        """After reset: the seed loaded, the first maze and the next drawn, the first
        observation ``(start, 0, 0)`` held until it is taken."""
        lfsr, drawn, init = net.lfsr, net.drawn, net.init
        with m.Switch(init):
            with m.Case(0):
                m.d.comb += [lfsr.load.eq(1), lfsr.seed.eq(self.seed)]
                m.d.sync += init.eq(1)
            with m.Case(1):
                m.d.comb += lfsr.draw.eq(1)
                m.d.sync += [net.maze.eq(drawn), net.state.eq(net.starts[drawn]), init.eq(2)]
            with m.Case(2):
                m.d.comb += lfsr.draw.eq(1)
                m.d.sync += [net.next_maze.eq(drawn), init.eq(3), net.held.eq(1)]
                m.d.sync += self._load(net, (Cat(*out) for out in net.first))

    def _step(self, m, net):
        """A step: the action taken moves the robot, and the preview registers take the
        outcomes of the step after it; a maze switch draws the next maze."""
        trial_steps, held = net.trial_steps, net.held
        with m.If(net.take):
            m.d.sync += [
                net.state.eq(net.s_next),
                trial_steps.eq(Mux(net.end, 0, trial_steps + 1)),
                net.phase.eq(net.phase_after),
                held.eq(~self.obs.ready), net.held_reward.eq(net.goal),
                net.held_end.eq(net.end),
            ]
            m.d.sync += self._load(net, self._picked(net, net.after, self.action.payload))
            with m.If(net.switch):
                m.d.comb += net.lfsr.draw.eq(1)
                m.d.sync += [net.maze.eq(net.next_maze), net.next_maze.eq(net.drawn)]
        with m.Elif(held & self.obs.ready):
            m.d.sync += held.eq(0)
