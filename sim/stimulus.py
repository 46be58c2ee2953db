"""Environments the cosimulation can put the core in besides the maze world: a random
observation source with rewards and trial ends that no maze would give.

An environment has the :class:`model.world.World` interface the checker uses:
:meth:`observe`, :meth:`step`, ``maze`` (the trace's maze field) and ``total_reward``.
"""

import random

from model.params import ParamError

__all__ = ["RandomObservations"]


class RandomObservations:
    """Observations drawn at random, whatever the action.

    Each step's state is the grid move of the action (walls nowhere) or, with probability
    ``p_jump``, any state; its reward is 1 with probability ``p_reward`` and its end 1 with
    probability ``p_end``, drawn apart, so that rewards come without trial ends and trial
    ends without rewards.

    Parameters
    ----------
    params : Params
    seed : int
    p_reward, p_end, p_jump : float
        Probabilities in [0, 1].
    """

    maze = 0

    def __init__(self, params, seed, p_reward=0.2, p_end=0.1, p_jump=0.2):
        for name, value in (("p_reward", p_reward), ("p_end", p_end), ("p_jump", p_jump)):
            if not isinstance(value, (int, float)) or not 0 <= value <= 1:
                raise ParamError(f"random observations {name}={value!r}: must be in [0, 1]")
        self.rows, self.cols = params.rows, params.cols
        self.n = params.n_states
        self.rng = random.Random(seed)
        self.p_reward, self.p_end, self.p_jump = p_reward, p_end, p_jump
        self.state = self.rng.randrange(self.n)
        self.total_reward = 0

    def observe(self):
        return self.state, 0, False

    def step(self, action):
        rng = self.rng
        if rng.random() < self.p_jump:
            s = rng.randrange(self.n)
        else:
            r, c = divmod(self.state, self.cols)
            dr, dc = ((-1, 0), (1, 0), (0, -1), (0, 1))[action]
            r, c = min(max(r + dr, 0), self.rows - 1), min(max(c + dc, 0), self.cols - 1)
            s = r * self.cols + c
        reward = int(rng.random() < self.p_reward)
        end = rng.random() < self.p_end
        self.total_reward += reward
        self.state = s
        return s, reward, end
