"""A Gymnasium environment around :class:`~model.world.World`, for plugging in other agents.

Optional: needs ``gymnasium`` (``pip install .[gym]``); ``import model`` does not load it.

The world is continuing, not episodic. A trial ends when the robot enters the goal
(``terminated``, reward 1) or after ``trial_limit`` steps (``truncated``), and in both cases
the world has already moved on: the observation returned with the end is the start cell of
the next trial, and the maze keeps switching every ``nc`` steps across trials. An agent may
keep calling :meth:`SixMazeEnv.step` without :meth:`SixMazeEnv.reset`, which is how the
project's own learner meets the world; :meth:`~SixMazeEnv.reset` starts a new run (a fresh
world, step 0). The cell the ending trial reached is in ``info["final_obs"]`` for agents that
bootstrap from it.

Example::

    from model.gym_env import SixMazeEnv
    env = SixMazeEnv(nc=1000)
    obs, info = env.reset(seed=1)
    for _ in range(10_000):
        obs, reward, terminated, truncated, info = env.step(agent(obs))
"""

import operator
import os

import gymnasium
import numpy as np
from gymnasium import spaces

from .maze import ACTION_NAMES, load_mazes
from .params import ParamError
from .world import World

__all__ = ["ENV_ID", "SixMazeEnv", "register"]

#: The id :func:`register` gives the environment.
ENV_ID = "SixMaze-v0"


class SixMazeEnv(gymnasium.Env):
    """The six-maze world as a Gymnasium environment.

    Observation: ``Discrete(n_states)``, the robot's cell ``cols*row + col``. Action:
    ``Discrete(4)``, 0 up, 1 down, 2 left, 3 right.

    Parameters
    ----------
    nc : int
        Steps between maze draws [Nc], 1 or more (a NumPy integer will do); a draw may pick
        the same maze.
    trial_limit : int
        Steps after which a trial that has not reached the goal is truncated, 1 or more.
    mazes : sequence of Maze, or str or path-like
        Defaults to the project's six mazes; any number from one, all of one size. A path
        is read as a maze file (:func:`model.maze.load_mazes`); maze text itself goes
        through :func:`model.maze.parse_mazes` first.
    first_maze : str
        Name of the maze to start each run in; by default it is drawn from the seed.
    render_mode : None or "ansi"
        ``"ansi"``: :meth:`render` returns the maze grid as text with the robot as ``R``.

    A bad argument raises a :class:`ValueError` that names it (a
    :class:`~model.params.ParamError`, or a :class:`~model.maze.MazeError` for a maze file).

    ``info`` from :meth:`reset` and :meth:`step` has ``maze`` (the name of the maze now
    active) and ``step`` (steps since the reset). :meth:`step` adds ``switched`` (the active
    maze changed on this step; a draw of the same maze is not a change), ``trial_steps``
    (steps of the current trial including this one; on a step that ends a trial, that
    trial's length) and, on a step that ends a trial, ``final_obs`` (the cell the trial
    reached: the goal when terminated).
    """

    # render_fps only informs viewers; check_env warns if it is missing.
    metadata = {"render_modes": ["ansi"], "render_fps": 4}

    def __init__(self, nc=1000, trial_limit=100, mazes=None, first_maze=None,
                 render_mode=None):
        nc = _count("nc", nc)
        trial_limit = _count("trial_limit", trial_limit)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r}: must be None or one of "
                             f"{', '.join(self.metadata['render_modes'])}")
        if first_maze is not None and not isinstance(first_maze, str):
            raise ParamError(f"first_maze={first_maze!r}: must be a maze's name (a str) or "
                             f"None")
        if isinstance(mazes, str) and "\n" in mazes:
            raise ParamError("mazes: a str is a maze file's path, and this one holds line "
                             "breaks; parse maze text with model.maze.parse_mazes")
        if isinstance(mazes, (str, bytes, os.PathLike)):
            mazes = load_mazes(os.fsdecode(mazes))
        # Build one world now so that bad arguments fail here, not at the first reset.
        mazes = World(nc, trial_limit=trial_limit, mazes=mazes, first_maze=first_maze).mazes
        self.nc = nc
        self.trial_limit = trial_limit
        self.mazes = mazes
        self.first_maze = first_maze
        self.render_mode = render_mode
        self.observation_space = spaces.Discrete(mazes[0].n_states)
        self.action_space = spaces.Discrete(len(ACTION_NAMES))
        self.world = None  # made by reset()

    def reset(self, *, seed=None, options=None):
        """Start a new run: a fresh world, seeded with ``seed`` if given, else with a seed
        drawn from ``self.np_random``."""
        super().reset(seed=seed)
        if options:
            raise ValueError(f"options {sorted(options)!r}: SixMazeEnv takes no reset options")
        if seed is None:
            seed = int(self.np_random.integers(2**63))
        self.world = World(self.nc, seed=seed, trial_limit=self.trial_limit,
                           mazes=self.mazes, first_maze=self.first_maze)
        state, _, _ = self.world.observe()
        return int(state), self._info()

    def step(self, action):
        w = self._world()
        a = _check_action(action)
        maze = w.maze
        reached = w.mazes[maze].move(w.state, a)  # before any restart at a start cell
        state, reward, end = w.step(a)
        info = self._info()
        info["switched"] = w.maze != maze
        info["trial_steps"] = w.trials[-1][1] if end else w.trial_steps
        terminated = bool(end and reward)
        truncated = bool(end and not reward)
        if end:
            info["final_obs"] = int(reached)
        return int(state), float(reward), terminated, truncated, info

    def render(self):
        """The grid as text (``S`` start, ``G`` goal, ``#`` wall, ``R`` robot) under a line
        naming the maze and step, for ``render_mode="ansi"``; ``None`` otherwise."""
        if self.render_mode != "ansi":
            return None
        w = self._world()
        m = w.mazes[w.maze]
        rows = [row.split() for row in m.render().splitlines()]
        r, c = divmod(w.state, m.cols)
        rows[r][c] = "R"
        grid = "\n".join(" ".join(row) for row in rows)
        return f"maze {m.name} step {w.steps}\n{grid}\n"

    def _world(self):
        if self.world is None:
            raise gymnasium.error.ResetNeeded("call reset() before step() or render()")
        return self.world

    def _info(self):
        return {"maze": self.world.mazes[self.world.maze].name, "step": self.world.steps}


def _count(name, value):
    """A count argument (``nc``, ``trial_limit``) as an int of 1 or more: any integer type
    (a NumPy integer, say), not a bool, float or str; else a ParamError naming it."""
    try:
        if isinstance(value, (bool, np.bool_)):
            raise TypeError
        count = operator.index(value)
    except TypeError:
        count = 0
    if count < 1:
        raise ParamError(f"{name}={value!r}: must be a positive integer")
    return count


def _check_action(action):
    """The action as an int in 0..3, or a ValueError naming it."""
    try:
        if isinstance(action, (bool, np.bool_)):
            raise TypeError
        a = operator.index(action)
    except TypeError:
        a = None
    if a is None or not 0 <= a < len(ACTION_NAMES):
        raise ValueError(f"action {action!r} is not valid: expected an integer 0 to 3 "
                         f"({', '.join(f'{i} {n}' for i, n in enumerate(ACTION_NAMES))})")
    return a


def register(id=ENV_ID):
    """Register the environment with Gymnasium as ``id`` (once), so that
    ``gymnasium.make(id, nc=...)`` works. No episode step limit is set: the world is
    continuing. Returns the id."""
    if id not in gymnasium.registry:
        gymnasium.register(id=id, entry_point=f"{__name__}:SixMazeEnv")
    return id
