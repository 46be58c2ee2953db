"""The six-maze world in hardware, and its Python reference.

:class:`MazeWorld` is the world of ``docs/hardware-contract.md`` ("The world") as a
component beside the core: it takes an action and answers with the next observation in the
same cycle, from registers that hold the outcome of each action. It differs from
:class:`model.world.World` in one respect only, the maze draws, which come from an LFSR of
its own instead of Python's :class:`random.Random`:

- **Draw rule**: a draw advances a 31-bit LFSR (:mod:`model.lfsr`, the core's kind, with a
  seed of its own, :func:`world_seed_state`) by ``DRAW_BITS`` = 16 bits, ``u``, and picks
  maze ``(u * n_mazes) >> 16`` (multiply-shift: one clock, no rejection; each maze is
  picked by ``floor`` or ``ceil`` of ``65536 / n_mazes`` of the 65536 draws, so its
  probability is within 2**-16 of ``1 / n_mazes``).
- The first maze is drawn at start, then the maze after the next switch is drawn ahead
  (``next_maze``), so a switch only moves a register; the sequence of mazes is the same as
  drawing at the switch.

:class:`WorldReference` is that world in Python, register by register. With its draws
replaced by :class:`model.world.World`'s (``draw=``), it behaves as that world does:
moves, goal, step limit, switching and relocation (``tests/test_hdl_world.py``).
"""

import types

from amaranth.hdl import Array, Cat, Const, Module, Mux, Signal
from amaranth.lib import data, memory, stream, wiring
from amaranth.lib.wiring import In, Out

from hdl.core.learner_core import obs_layout
from hdl.core.lfsr import Lfsr
from model.lfsr import Lfsr as RefLfsr
from model.lfsr import WIDTH as LFSR_WIDTH
from model.lfsr import seed_state
from model.params import ParamError
from model.world import check_mazes

__all__ = ["DRAW_BITS", "NC_BITS", "WORLD_SALT", "world_seed_state", "scale_draw",
           "LfsrMazeDraw", "WorldReference", "MazeWorld"]

#: LFSR bits per maze draw.
DRAW_BITS = 16

#: Width of the ``nc`` input of a world built with ``nc=None`` (Nc chosen at run time).
NC_BITS = 32

#: Mixed into the run's seed so that the world's LFSR does not replay the learner's.
WORLD_SALT = 0x5EED_3A2E


def world_seed_state(seed):
    """The world's LFSR register for a run's integer ``seed`` (nonzero, 31 bits)."""
    return seed_state(seed ^ WORLD_SALT)


def scale_draw(u, n, bits=DRAW_BITS):
    """The maze a draw ``u`` of ``bits`` bits picks among ``n``: ``(u * n) >> bits``."""
    return (u * n) >> bits


class LfsrMazeDraw:
    """The hardware's maze draws: each call advances the LFSR by ``bits`` and scales.

    Parameters
    ----------
    state : int
        The LFSR register to start from (:func:`world_seed_state`).
    n : int
        Mazes to choose from.
    bits : int
    """

    def __init__(self, state, n, bits=DRAW_BITS):
        self.lfsr = RefLfsr(state)
        self.n = n
        self.bits = bits

    def __call__(self):
        return scale_draw(self.lfsr.draw(self.bits), self.n, self.bits)


class WorldReference:
    """The hardware world in Python, one attribute per register of :class:`MazeWorld`.

    Parameters
    ----------
    nc : int
        Steps between maze draws [Nc].
    seed : int
        The run's seed; the draws come from :class:`LfsrMazeDraw` of
        :func:`world_seed_state` of it, unless ``draw`` is given.
    trial_limit : int
    mazes : sequence of Maze
        Defaults to the project's six.
    draw : callable, optional
        Returns the next maze index; replaces the LFSR draws (for comparison with
        :class:`model.world.World`).

    Attributes
    ----------
    maze, next_maze, state, trial_steps, phase
        The registers: the active maze, the maze after the next switch, the robot's cell,
        the steps of the current trial (0 to ``trial_limit - 1``), the steps since the last
        switch (0 to ``nc - 1``).
    steps, total_reward, trials, switches
        Bookkeeping as in :class:`model.world.World`.
    """

    def __init__(self, nc, seed=0, trial_limit=100, mazes=None, draw=None):
        if not isinstance(nc, int) or nc < 1:
            raise ParamError(f"nc={nc!r}: must be a positive integer")
        self.mazes = check_mazes(mazes)
        self.nc = nc
        self.trial_limit = trial_limit
        self.draw = draw or LfsrMazeDraw(world_seed_state(seed), len(self.mazes))
        self._next = [m.transitions() for m in self.mazes]
        self.maze = self.draw()
        self.next_maze = self.draw()
        self.state = self.mazes[self.maze].start
        self.trial_steps = 0
        self.phase = 0
        self.steps = 0
        self.total_reward = 0
        self.trials = []
        self.switches = [(0, self.maze)]

    def observe(self):
        """The observation before the first action."""
        return self.state, 0, False

    def step(self, action):
        """Take one action and return the next observation ``(state, reward, end)``."""
        cur = self.mazes[self.maze]
        s1 = self._next[self.maze][self.state * 4 + action]
        goal = s1 == cur.goal
        end = goal or self.trial_steps == self.trial_limit - 1
        switch = self.phase == self.nc - 1
        new = self.mazes[self.next_maze]
        if switch and (end or s1 in new.walls or s1 == new.goal):
            s = new.start
        elif end:
            s = cur.start
        else:
            s = s1
        self.steps += 1
        if end:
            self.trials.append((self.steps, self.trial_steps + 1, int(goal), self.maze))
            self.total_reward += int(goal)
        self.trial_steps = 0 if end else self.trial_steps + 1
        self.phase = 0 if switch else self.phase + 1
        if switch:
            self.maze, self.next_maze = self.next_maze, self.draw()
            self.switches.append((self.steps, self.maze))
        self.state = s
        return s, int(goal), end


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
        p = self.params
        n_mazes = len(self.mazes)
        sb = p.state_bits
        m = Module()

        # The moves of every maze: at (maze, state), the cell each action leads to and
        # whether it is the goal, for the four actions in one word.
        field = sb + 1
        table = [0] * (n_mazes << sb)
        for i, mz in enumerate(self.mazes):
            moves_i = mz.transitions()
            for s in range(mz.n_states):
                table[(i << sb) | s] = sum(
                    (moves_i[s * 4 + a] | (moves_i[s * 4 + a] == mz.goal) << sb) << (a * field)
                    for a in range(4))
        m.submodules.moves = moves = memory.Memory(shape=4 * field, depth=len(table),
                                                   init=table)
        starts = Array(Const(mz.start, sb) for mz in self.mazes)
        # cells a switch to the maze relocates the robot from: its walls and its goal
        bads = Array(Const(sum(1 << w for w in mz.walls) | 1 << mz.goal, p.n_states)
                     for mz in self.mazes)

        m.submodules.lfsr = lfsr = Lfsr(types.SimpleNamespace(random_bits=DRAW_BITS))
        drawn = Signal(range(n_mazes))
        # u * n_mazes as shifts and adds (a constant multiplier would take a DSP block)
        product = sum(lfsr.value << i for i in range(n_mazes.bit_length()) if n_mazes >> i & 1)
        m.d.comb += drawn.eq(product >> DRAW_BITS)

        # the last step of a maze's period: phase == Nc - 1 (a constant, or the input)
        nc_last = self.nc - 1

        def outcomes(name, state, trial_steps, phase, maze, next_maze):
            """The next observation ``(state, goal, end)`` of each action, from a world
            state (the model's step, with ``bads`` for the relocation test)."""
            port = moves.read_port(domain="comb")
            m.d.comb += port.addr.eq(Cat(state, maze))
            switch = phase == nc_last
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
                    s_next.eq(Mux(switch & (end | bads[next_maze].bit_select(s1, 1)),
                                  starts[next_maze], Mux(end, starts[maze], s1))),
                ]
                result.append((s_next, goal, end))
            return result

        # Registers.
        init = Signal(range(4))           # 0 load seed, 1 draw maze, 2 draw next, 3 run
        maze = Signal(range(n_mazes))
        next_maze = Signal(range(n_mazes))
        state = Signal(sb)
        trial_steps = Signal(range(p.trial_limit))
        phase = Signal(range(self.nc) if isinstance(self.nc, int) else NC_BITS)
        held = Signal()                   # an observation waits for its consumer
        held_reward = Signal()
        held_end = Signal()
        # The outcome of each action, in registers: after a step, the outcomes of the four
        # actions after it. Each action's outcomes are computed from the registers (four
        # move-table reads), and the action taken picks one set as an AND-OR: behind a
        # multiplexer on the action, Yosys's share pass may merge the four reads into one
        # and put the action in front of the read (as it does the core's row reads).
        preview = [(Signal(sb, name=f"preview{a}_state"), Signal(name=f"preview{a}_goal"),
                    Signal(name=f"preview{a}_end")) for a in range(4)]
        m.d.comb += self.maze.eq(maze)
        m.d.comb += [self.preview[a].eq(preview[a][0]) for a in range(4)]
        m.d.comb += [self.preview_end[a].eq(preview[a][2]) for a in range(4)]

        # The registers after a step, for each action: the outcomes of the step after.
        switch = Signal()
        m.d.comb += switch.eq(phase == nc_last)
        phase_after = Mux(switch, 0, phase + 1)
        maze_after = Mux(switch, next_maze, maze)
        next_after = Mux(switch, drawn, next_maze)
        after = [outcomes(f"after{a}", preview[a][0], Mux(preview[a][2], 0, trial_steps + 1),
                          phase_after, maze_after, next_after) for a in range(4)]
        first = outcomes("first", state, trial_steps, phase, maze, drawn)

        action = self.action.payload
        taken = Array(Cat(*preview[a]) for a in range(4))[action]
        s_next, goal, end = taken[:sb], taken[sb], taken[sb + 1]

        running = init == 3
        take = Signal()
        m.d.comb += [
            self.action.ready.eq(running & ~held),
            take.eq(self.action.valid & self.action.ready),
            self.obs.valid.eq(running & (held | self.action.valid)),
            # the held observation, or the action's pick (the action, the late input,
            # picks last)
            self.obs.payload.eq(Array(Mux(held, Cat(state, held_reward, held_end),
                                          Cat(*preview[a])) for a in range(4))[action]),
        ]

        def load(words):
            """The preview registers from one ``Cat(state, goal, end)`` word per action."""
            return [Cat(*reg).eq(word) for reg, word in zip(preview, words)]

        def picked(sets, action):
            """The words of ``sets[action]``, as an AND-OR over the four sets."""
            width = sb + 2
            result = []
            for a in range(4):
                word = 0
                for x in range(4):
                    word = word | (Cat(*sets[x][a]) & (action == x).replicate(width))
                result.append(word)
            return result

        with m.Switch(init):
            with m.Case(0):
                m.d.comb += [lfsr.load.eq(1), lfsr.seed.eq(self.seed)]
                m.d.sync += init.eq(1)
            with m.Case(1):
                m.d.comb += lfsr.draw.eq(1)
                m.d.sync += [maze.eq(drawn), state.eq(starts[drawn]), init.eq(2)]
            with m.Case(2):
                m.d.comb += lfsr.draw.eq(1)
                # the first observation (start, 0, 0) is held until it is taken
                m.d.sync += [next_maze.eq(drawn), init.eq(3), held.eq(1)]
                m.d.sync += load(Cat(*out) for out in first)

        with m.If(take):
            m.d.sync += [
                state.eq(s_next),
                trial_steps.eq(Mux(end, 0, trial_steps + 1)),
                phase.eq(phase_after),
                held.eq(~self.obs.ready), held_reward.eq(goal), held_end.eq(end),
            ]
            m.d.sync += load(picked(after, action))
            with m.If(switch):
                m.d.comb += lfsr.draw.eq(1)
                m.d.sync += [maze.eq(next_maze), next_maze.eq(drawn)]
        with m.Elif(held & self.obs.ready):
            m.d.sync += held.eq(0)
        return m
