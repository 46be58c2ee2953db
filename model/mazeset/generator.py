"""A seeded set of six mazes, a to f, built from its factors (:mod:`.factors`).

Each family has a path of its own (:func:`.paths.induced_path`, ending on a goal no other
family has); each of its mazes has that path as a shortest path, and walls of its own
around it (:func:`.paths.maze_on_path`), so that one policy serves the whole family. With
``odd``, maze b walks the first family's path backwards. Maze a is always of the first
family; the rest follow family by family. The set is written as a maze file and read back
with :func:`model.maze.parse_mazes`, so it is checked as every maze file is.
"""

import random
from dataclasses import dataclass

from model.maze import parse_mazes

from .factors import FACTORS, LENGTHS, WALL_DENSITY, draw_factors
from .paths import induced_path, maze_on_path

__all__ = ["SIZE", "MIN_STEPS", "MAZES_PER_SET", "MazeSet", "generate"]

#: The grid of the paper's mazes.
SIZE = (5, 5)
#: The shortest path of every maze is at least this long (the specification's 6 to 14).
MIN_STEPS = 6
#: Mazes in a set, named a to f.
MAZES_PER_SET = 6
_NAMES = "abcdef"


@dataclass(frozen=True)
class MazeSet:
    """A generated set.

    Parameters
    ----------
    seed : int
        The seed it was made from (:func:`generate`).
    factors : dict
        Its level of each factor, ``{name: level}``.
    mazes : tuple of Maze
        The six mazes a to f, as read back from their maze file.
    family : tuple of str
        Each maze's family, ``"1"`` to ``"3"``, or ``"odd"``.
    """

    seed: int
    factors: dict
    mazes: tuple
    family: tuple


def _family_sizes(families, mazes):
    """Mazes per family, as equal as can be, the larger first."""
    base, extra = divmod(mazes, families)
    return [base + (i < extra) for i in range(families)]


def _paths(rng, factors):
    """One induced path per family, each ending on a goal of its own."""
    rows, cols = SIZE
    low, high = LENGTHS[factors["lengths"]]
    paths = []
    while len(paths) < int(factors["families"]):
        path = induced_path(rng, rows, cols, rng.randint(low, high))
        if path and all(path[-1] != p[-1] for p in paths):
            paths.append(path)
    return paths


def generate(seed, factors=None):
    """The maze set of ``seed``: its factors drawn from it (or ``factors`` as given), then
    its paths and walls.

    Raises
    ------
    ValueError
        ``factors`` with a name or level that :data:`~.factors.FACTORS` does not have.
    """
    rng = random.Random(seed)
    drawn = draw_factors(rng)
    factors = drawn if factors is None else {**drawn, **factors}
    for name, level in factors.items():
        if level not in FACTORS.get(name, ()):
            raise ValueError(f"factor {name}={level!r}: not one of "
                             f"{', '.join(FACTORS.get(name, ())) or 'the factors'}")
    rows, cols = SIZE
    density = WALL_DENSITY[factors["walls"]]
    paths = _paths(rng, factors)
    odd = factors["odd"] == "yes"
    sizes = _family_sizes(len(paths), MAZES_PER_SET - odd)
    planned = []                                    # (family, path) in name order
    for f, (path, size) in enumerate(zip(paths, sizes)):
        for member in range(size):
            start = 0
            if factors["starts"] == "along" and member:
                start = rng.randint(1, len(path) - 1 - MIN_STEPS) \
                    if len(path) - 1 > MIN_STEPS else 0
            planned.append((str(f + 1), path[start:]))
    if odd:
        planned.insert(1, ("odd", paths[0][::-1]))
    mazes, seen = [], set()
    for (family, path), name in zip(planned, _NAMES):
        while True:                                 # six different mazes
            maze = maze_on_path(rng, name, rows, cols, path, density)
            key = (maze.walls, maze.start, maze.goal)
            if key not in seen:
                seen.add(key)
                mazes.append(maze)
                break
    from .files import set_text
    text = set_text(mazes, [f"generated maze set {seed}"])
    checked = parse_mazes(text, source=f"maze set {seed}", rows=rows, cols=cols)
    return MazeSet(seed, dict(factors), checked, tuple(f for f, _ in planned))
