"""Golden model of the module-based learning system of Ono, Sasaki and Iwata.

The model itself is in this package's modules; many runs at once in :mod:`model.engine`,
the experiments and analyses of it in :mod:`model.studies`, the command line in
:mod:`model.cli` (``python -m model``)."""

from .params import Params, ParamError, LEARNERS
from .maze import Maze, MazeError, default_mazes, load_mazes
from .world import World
from .learner import Learner
from .mmrl import MMRL
from .run import ALL_LEARNERS, run

__all__ = ["Params", "ParamError", "LEARNERS", "ALL_LEARNERS", "Maze", "MazeError",
           "default_mazes", "load_mazes", "World", "Learner", "MMRL", "run"]
