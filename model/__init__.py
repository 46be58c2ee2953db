"""Golden model of the module-based learning system of Ono, Sasaki and Iwata."""

from .params import Params, ParamError, LEARNERS
from .maze import Maze, MazeError, default_mazes, load_mazes
from .world import World
from .learner import Learner
from .run import run

__all__ = ["Params", "ParamError", "LEARNERS", "Maze", "MazeError", "default_mazes",
           "load_mazes", "World", "Learner", "run"]
