"""The worlds of several runs in lockstep (:class:`WorldBatch`) over numpy arrays: each
run's is the :class:`model.world.World` of its Nc and seed."""

import random

import numpy as np

from model.world import check_mazes

__all__ = ["WorldBatch"]


class WorldBatch:
    """The worlds of several runs (:class:`model.world.World`), stepped together.

    Parameters
    ----------
    ncs, seeds : sequence of int
        One run per pair: its maze period and its seed. A run's maze draws are those of
        ``World(nc, seed, ...)``, from ``random.Random(seed)``.
    steps : int
        Steps the runs will take (the maze schedule is drawn for them up front).
    trial_limit : int
    mazes : sequence of Maze, optional
        Default: the six mazes.
    keep_trials : bool
        Keep each run's trials in :attr:`trial_log`.

    Attributes
    ----------
    maze, state : ndarray
        Active maze and robot cell of each run.
    total_reward, trials : ndarray
        Rewards (goals reached) and trials ended so far, per run.
    trial_log : list of list, or None
        With ``keep_trials``: per run, its trials as :attr:`model.world.World.trials`
        keeps them, ``(step at which it ended, length, success, maze)``.
    """

    def __init__(self, ncs, seeds, steps, trial_limit=100, mazes=None, keep_trials=False):
        self.mazes = check_mazes(mazes)
        n_mazes = len(self.mazes)
        self.ncs = np.array(ncs, dtype=np.int64)
        if len(self.ncs) != len(seeds):
            raise ValueError("one seed per nc is needed")
        self.trial_limit = trial_limit
        # next cell of (maze, cell, action) at 4 * (maze * n_states + cell) + action
        self.next = np.array([m.transitions() for m in self.mazes], dtype=np.int64).ravel()
        self._maze_base = 4 * self.mazes[0].n_states
        self.goal = np.array([m.goal for m in self.mazes], dtype=np.int64)
        self.start = np.array([m.start for m in self.mazes], dtype=np.int64)
        self.blocked = np.zeros((n_mazes, self.mazes[0].n_states), dtype=bool)
        for i, m in enumerate(self.mazes):
            self.blocked[i, sorted(m.walls)] = True
            self.blocked[i, m.goal] = True
        # the first maze, then one draw every nc steps (the last on step `steps`)
        draws = 1 + steps // int(self.ncs.min())
        self.schedule = np.zeros((len(seeds), draws), dtype=np.int64)
        for r, (nc, seed) in enumerate(zip(ncs, seeds)):
            rng = random.Random(seed)
            self.schedule[r, :1 + steps // nc] = [rng.randrange(n_mazes)
                                                  for _ in range(1 + steps // nc)]
        self._runs = np.arange(len(seeds))
        self.total_steps = steps
        self.maze = self.schedule[:, 0].copy()
        self.state = self.start[self.maze]
        self.steps = 0
        self.trial_steps = np.zeros(len(seeds), dtype=np.int64)
        self.total_reward = np.zeros(len(seeds), dtype=np.int64)
        self.trials = np.zeros(len(seeds), dtype=np.int64)
        self.trial_log = [[] for _ in seeds] if keep_trials else None

    def switches(self, run):
        """Run ``run``'s maze draws as :attr:`model.world.World.switches` lists them after
        the run's steps: ``(step from which the maze is active, maze)``, the first at step
        0, the last on the run's last step if Nc divides it."""
        nc = int(self.ncs[run])
        return [(k * nc, int(self.schedule[run, k])) for k in range(1 + self.total_steps // nc)]

    def observe(self):
        """The observations before the first action: ``(states, rewards, ends)``."""
        n = len(self.state)
        return self.state.copy(), np.zeros(n, dtype=np.int64), np.zeros(n, dtype=bool)

    def step(self, actions):
        """Take one action per run and return the next observations (as arrays)."""
        maze = self.maze
        s = self.next[(maze * self._maze_base + self.state * 4) + actions]
        self.steps += 1
        self.trial_steps += 1
        goal = s == self.goal[maze]
        end = goal | (self.trial_steps >= self.trial_limit)
        reward = goal.astype(np.int64)
        self.total_reward += reward
        self.trials += end
        if self.trial_log is not None:
            for r in np.flatnonzero(end).tolist():
                self.trial_log[r].append((self.steps, int(self.trial_steps[r]),
                                          int(reward[r]), int(maze[r])))
        self.trial_steps[end] = 0
        switch = self.steps % self.ncs == 0
        if switch.any():
            sw = np.flatnonzero(switch)
            maze = self.maze = maze.copy()
            maze[sw] = self.schedule[sw, self.steps // self.ncs[sw]]
            moved = switch & self.blocked[maze, s]
            s = np.where(moved, self.start[maze], s)
        ended = np.flatnonzero(end)
        s[ended] = self.start[maze[ended]]
        self.state = s
        return s, reward, end
