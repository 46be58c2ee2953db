"""The hardware maze world in Python, register by register: :class:`WorldReference`, and
the maze draws of :class:`hdl.world.maze_world.MazeWorld`'s LFSR (:class:`LfsrMazeDraw`).

A draw advances a 31-bit LFSR (:mod:`model.lfsr`, the core's kind, with a seed of its own,
:func:`world_seed_state`) by :data:`DRAW_BITS` bits, ``u``, and picks maze
``(u * n_mazes) >> DRAW_BITS`` (:func:`scale_draw`). With its draws replaced by
:class:`model.world.World`'s (``draw=``), :class:`WorldReference` behaves as that world
does: moves, goal, step limit, switching and relocation (``tests/test_hdl_world.py``).
Plain Python, no Amaranth.
"""

from model.lfsr import Lfsr as RefLfsr
from model.lfsr import seed_state
from model.params import ParamError
from model.world import check_mazes

__all__ = ["DRAW_BITS", "WORLD_SALT", "world_seed_state", "scale_draw", "LfsrMazeDraw",
           "WorldReference"]

#: LFSR bits per maze draw.
DRAW_BITS = 16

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
