"""The world of spec section 1: trials, the step limit and maze switching.

The world is the robot's environment, outside the learner: it takes an action and gives
the next observation ``(state, reward, end)``. Maze draws come from its own
:class:`random.Random`, seeded with the run's seed, so every learner of one seed meets the
same sequence of mazes.
"""

import random
from typing import NamedTuple

from .maze import Maze, MazeError, default_mazes, parse_mazes, read_text
from .params import Params, ParamError

__all__ = ["World", "WorldSettings", "check_mazes", "grid_overrides", "world_params",
           "world_settings"]


def grid_overrides(overrides, mazes, source):
    """The parameter overrides of a command line (``--set``) with the grid of a maze file:
    ``rows`` and ``cols`` of ``mazes`` (read from ``source``, named in the errors). A
    ``rows`` or ``cols`` among ``overrides`` that disagrees is refused (:class:`ParamError`),
    and so is a grid the learner cannot take (:class:`~model.maze.MazeError`)."""
    rows, cols = mazes[0].rows, mazes[0].cols
    for name, v in (("rows", rows), ("cols", cols)):
        if name in overrides and overrides[name] != v:
            raise ParamError(f"--set {name}={overrides[name]} disagrees with {source}, whose "
                             f"mazes are {rows}x{cols} (the grid comes from the maze file; "
                             f"leave rows and cols out)")
    try:
        Params(rows=rows, cols=cols)
    except ParamError:
        raise MazeError(f"{source}: the mazes are {rows}x{cols}; the learner takes grids of "
                        f"2x2 to 16x16") from None
    return {**overrides, "rows": rows, "cols": cols}


class WorldSettings(NamedTuple):
    """A command line's world (:func:`world_settings`).

    Attributes
    ----------
    overrides : dict
        The ``--set`` overrides, with the maze file's ``rows`` and ``cols``.
    params : Params
        ``Params()`` with ``overrides``.
    mazes : tuple of Maze or None
        The maze file's mazes; None for the six.
    maze_text : str or None
        The maze file's text; None without a file.
    """

    overrides: dict
    params: Params
    mazes: tuple
    maze_text: str


def world_settings(assignments=(), maze_file=None, world=True):
    """The parameters and mazes of a command line: its ``--set NAME=VALUE``
    ``assignments`` and, with ``maze_file`` (``--mazes``), that file's mazes, whose grid the
    parameters take (:func:`grid_overrides`). With ``world`` (the command builds a world),
    the mazes are checked against the parameters' grid (:func:`check_mazes`; without a file
    they are the six 5x5 mazes). Returns a :class:`WorldSettings`; raises
    :class:`ParamError` or :class:`~model.maze.MazeError` naming the problem."""
    sets = dict(Params.parse_assignment(a) for a in assignments)
    mazes = text = None
    if maze_file:
        text = read_text(maze_file)
        mazes = parse_mazes(text, source=str(maze_file))
        sets = grid_overrides(sets, mazes, maze_file)
    params = Params().replace(**sets)
    if world:
        check_mazes(mazes, params)
    return WorldSettings(sets, params, mazes, text)


def world_params(assignments=(), maze_file=None, world=True):
    """:func:`world_settings`' ``(params, mazes)``, ``mazes`` None for the six."""
    s = world_settings(assignments, maze_file, world)
    return s.params, s.mazes


def check_mazes(mazes, params=None):
    """The mazes as a tuple (by default the project's six), checked: at least one, each a
    :class:`~model.maze.Maze`, all of one size and, with ``params``, of its grid (a learner
    of ``params.n_states`` states in mazes of another size would run without error and
    mean nothing). Raises :class:`ParamError` naming what is wrong."""
    default = mazes is None
    if isinstance(mazes, Maze):
        raise ParamError(f"mazes: one Maze ({mazes.name!r}), not a sequence of them; give "
                         f"[maze]")
    try:
        mazes = tuple(default_mazes() if default else mazes)
    except TypeError:           # a number, say
        raise ParamError(f"mazes: {mazes!r} is not a sequence of Maze (model.maze.load_mazes "
                         f"reads a maze file)") from None
    if not mazes:
        raise ParamError("mazes: at least one maze is needed")
    for m in mazes:
        if not isinstance(m, Maze):
            raise ParamError(f"mazes: {m!r} is not a Maze (model.maze.load_mazes reads a "
                             f"maze file)")
    sizes = sorted({(m.rows, m.cols) for m in mazes})
    if len(sizes) != 1:
        raise ParamError(f"mazes: all must have the same size, got "
                         f"{', '.join(f'{r}x{c}' for r, c in sizes)}")
    if params is not None and sizes[0] != (params.rows, params.cols):
        (r, c), = sizes
        raise ParamError(f"rows={params.rows}, cols={params.cols}: the "
                         f"{'default ' if default else ''}mazes are {r}x{c}; give mazes of "
                         f"{params.rows}x{params.cols} (a maze file: --mazes FILE)")
    return mazes


class World:
    """Mazes that change every ``nc`` steps.

    Parameters
    ----------
    nc : int
        Steps between maze draws [Nc]. Each draw picks one of the mazes uniformly (it may be
        the same one).
    seed : int
        Seed of the maze draws; the first maze is drawn too, unless ``first_maze`` is given.
    trial_limit : int
        Steps after which a trial that has not reached the goal fails.
    mazes : sequence of Maze
        Defaults to the project's six mazes; any number from one, all of one size
        (:func:`check_mazes`).

    On a switch the robot stays in its cell and the trial goes on; if the cell is a wall or
    the goal of the new maze, the robot is put back at the new maze's start. A trial that
    ends on the switching step restarts at the new maze's start.
    """

    def __init__(self, nc, seed=0, trial_limit=100, mazes=None, first_maze=None):
        if not isinstance(nc, int) or isinstance(nc, bool) or nc < 1:
            raise ParamError(f"nc={nc!r}: must be a positive integer")
        if not isinstance(trial_limit, int) or isinstance(trial_limit, bool) \
                or trial_limit < 1:
            raise ParamError(f"trial_limit={trial_limit!r}: must be a positive integer")
        self.mazes = check_mazes(mazes)
        self.nc = nc
        self.trial_limit = trial_limit
        self.rng = random.Random(seed)
        self._next = [m.transitions() for m in self.mazes]
        if first_maze is None:
            self.maze = self.rng.randrange(len(self.mazes))
        else:
            names = [m.name for m in self.mazes]
            if first_maze not in names:
                raise ParamError(f"first_maze={first_maze!r}: no such maze ({', '.join(names)})")
            self.maze = names.index(first_maze)
        self.state = self.mazes[self.maze].start
        self.steps = 0
        self.trial_steps = 0
        self.total_reward = 0
        self.trials = []       # (step at which it ended, length, success, maze)
        self.switches = [(0, self.maze)]  # (step from which the maze is active, maze)

    def observe(self):
        """The observation before the first action."""
        return self.state, 0, False

    def step(self, action):
        """Take one action and return the next observation ``(state, reward, end)``."""
        m = self.mazes[self.maze]
        s = self._next[self.maze][self.state * 4 + action]
        self.steps += 1
        self.trial_steps += 1
        reward = 0
        end = False
        if s == m.goal:
            reward = 1
            end = True
        elif self.trial_steps >= self.trial_limit:
            end = True
        if end:
            self.trials.append((self.steps, self.trial_steps, reward, self.maze))
            self.total_reward += reward
            self.trial_steps = 0
        if self.steps % self.nc == 0:
            self.maze = self.rng.randrange(len(self.mazes))
            self.switches.append((self.steps, self.maze))
            m = self.mazes[self.maze]
            if s in m.walls or s == m.goal:
                s = m.start
        if end:
            s = self.mazes[self.maze].start
        self.state = s
        return s, reward, end
