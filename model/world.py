"""The six-maze world of SPEC section 1: trials, the step limit and maze switching.

The world is the robot's environment, outside the learner: it takes an action and gives
the next observation ``(state, reward, end)``. Maze draws come from its own
:class:`random.Random`, seeded with the run's seed, so every learner of one seed meets the
same sequence of mazes.
"""

import random

from .maze import default_mazes
from .params import ParamError

__all__ = ["World"]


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
        Defaults to the project's six mazes.

    On a switch the robot stays in its cell and the trial goes on; if the cell is a wall or
    the goal of the new maze, the robot is put back at the new maze's start. A trial that
    ends on the switching step restarts at the new maze's start.
    """

    def __init__(self, nc, seed=0, trial_limit=100, mazes=None, first_maze=None):
        if not isinstance(nc, int) or nc < 1:
            raise ParamError(f"nc={nc!r}: must be a positive integer")
        self.mazes = tuple(default_mazes() if mazes is None else mazes)
        if not self.mazes:
            raise ParamError("mazes: at least one maze is needed")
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
