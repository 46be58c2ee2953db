"""Mazes: parsing maze files, validation, moves, shortest paths.

A maze is a grid of ``rows x cols`` cells, each free or blocked, with one start ``S`` and one
goal ``G``. States are numbered ``s = cols*row + col``, row 0 at the top. Actions are
0 up, 1 down, 2 left, 3 right.
"""

import functools
from collections import deque
from dataclasses import dataclass
from importlib import resources

__all__ = ["MazeError", "Maze", "ACTIONS", "ACTION_NAMES", "parse_mazes", "read_text",
           "load_mazes", "default_mazes"]

ACTIONS = ((-1, 0), (1, 0), (0, -1), (0, 1))
ACTION_NAMES = ("up", "down", "left", "right")

_CELL_CHARS = {".": "free", "#": "wall", "S": "start", "G": "goal"}


class MazeError(ValueError):
    """A maze file or maze definition that cannot be used; the message names the problem."""


@dataclass(frozen=True)
class Maze:
    """One maze.

    Parameters
    ----------
    name : str
        The maze's name (``a`` to ``f`` in the paper).
    rows, cols : int
        Grid size.
    walls : frozenset of int
        Blocked states.
    start, goal : int
        Start and goal states.
    """

    name: str
    rows: int
    cols: int
    walls: frozenset
    start: int
    goal: int

    def __post_init__(self):
        for what in ("rows", "cols"):
            v = getattr(self, what)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise MazeError(f"maze {self.name!r}: {what}={v!r}: must be a positive integer")
        n = self.rows * self.cols
        outside = sorted(w for w in self.walls
                         if not isinstance(w, int) or isinstance(w, bool) or not 0 <= w < n)
        if outside:
            raise MazeError(f"maze {self.name!r}: walls {outside!r} are not among the {n} "
                            f"cells")
        for what, s in (("start", self.start), ("goal", self.goal)):
            if not isinstance(s, int) or isinstance(s, bool) or not 0 <= s < n:
                raise MazeError(f"maze {self.name!r}: {what} {s} is outside the {n} cells")
            if s in self.walls:
                raise MazeError(f"maze {self.name!r}: {what} {s} is a wall")
        if self.start == self.goal:
            raise MazeError(f"maze {self.name!r}: start and goal are the same cell {self.start}")
        if self.distances()[self.start] is None:
            raise MazeError(f"maze {self.name!r}: the goal cannot be reached from the start")

    @property
    def n_states(self):
        return self.rows * self.cols

    def move(self, state, action):
        """The state after taking ``action`` in ``state``: a move off the grid or into a wall
        leaves the robot where it is."""
        r, c = divmod(state, self.cols)
        dr, dc = ACTIONS[action]
        r2, c2 = r + dr, c + dc
        if not (0 <= r2 < self.rows and 0 <= c2 < self.cols):
            return state
        s2 = r2 * self.cols + c2
        return state if s2 in self.walls else s2

    def transitions(self):
        """``next[s*4 + a]`` for every state and action (walls included, as self-loops)."""
        return tuple(self.move(s, a) for s in range(self.n_states) for a in range(4))

    def distances(self):
        """Steps from every state to the goal (``None`` where it cannot be reached)."""
        dist = [None] * self.n_states
        dist[self.goal] = 0
        queue = deque([self.goal])
        while queue:
            s = queue.popleft()
            for s0 in range(self.n_states):
                if s0 in self.walls or dist[s0] is not None:
                    continue
                if any(self.move(s0, a) == s for a in range(4)):
                    dist[s0] = dist[s] + 1
                    queue.append(s0)
        return dist

    def shortest_path_length(self):
        return self.distances()[self.start]

    def optimal_actions(self, state):
        """The actions that lead from ``state`` one step closer to the goal."""
        dist = self.distances()
        d = dist[state]
        if d is None or d == 0:
            return ()
        return tuple(a for a in range(4) if dist[self.move(state, a)] == d - 1)

    def render(self):
        lines = []
        for r in range(self.rows):
            row = []
            for c in range(self.cols):
                s = r * self.cols + c
                row.append("S" if s == self.start else "G" if s == self.goal
                           else "#" if s in self.walls else ".")
            lines.append(" ".join(row))
        return "\n".join(lines)


def parse_mazes(text, source="<string>", rows=None, cols=None):
    """Parse maze definitions.

    The format: a line starting with ``;`` is a comment; a line ``maze NAME`` opens a maze,
    followed by its grid rows, one line each, cells written ``.`` free, ``#`` wall, ``S``
    start, ``G`` goal, optionally separated by blanks.

    Parameters
    ----------
    text : str
    source : str
        Named in every error, with the line (``source:line: ...``).
    rows, cols : int, optional
        The grid size the mazes must have. By default it is the first maze's; every maze of
        one text must have the same size either way.

    Returns
    -------
    tuple of Maze

    Raises
    ------
    MazeError
        Naming the source, the line and the problem.
    """
    mazes = []
    current = None  # (name, line number, list of (line number, cells))
    size = None     # (rows, cols) of the first maze, once known

    def where(lineno):
        return f"{source}:{lineno}"

    def same_size(name):
        if size is None:
            return ""
        return (f" (maze {name!r} must be {size[0]}x{size[1]}, the size of the first maze, "
                f"{mazes[0].name!r})")

    def finish():
        nonlocal size
        name, lineno, grid = current
        if not grid:
            raise MazeError(f"{where(lineno)}: maze {name!r} has no grid rows")
        want = size[0] if size is not None else rows
        if want is not None and len(grid) != want:
            raise MazeError(f"{where(lineno)}: maze {name!r} has {len(grid)} rows, expected "
                            f"{want}{same_size(name)}")
        shape = (len(grid), len(grid[0][1]))
        if size is None:
            size = shape
        n_cols = shape[1]
        walls, starts, goals = set(), [], []
        for r, (_, line) in enumerate(grid):
            for c, ch in enumerate(line):
                s = r * n_cols + c
                if ch == "#":
                    walls.add(s)
                elif ch == "S":
                    starts.append(s)
                elif ch == "G":
                    goals.append(s)
        for what, found in (("start S", starts), ("goal G", goals)):
            if len(found) != 1:
                raise MazeError(f"{where(lineno)}: maze {name!r} has {len(found)} "
                                f"{what} cells, expected exactly one")
        try:
            mazes.append(Maze(name, shape[0], n_cols, frozenset(walls), starts[0], goals[0]))
        except MazeError as e:
            raise MazeError(f"{where(lineno)}: {e}") from None

    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith(";"):
            continue
        parts = line.split()
        if parts[0] == "maze":
            if len(parts) != 2:
                raise MazeError(f"{where(lineno)}: expected 'maze NAME', got {line!r}")
            if current is not None:
                finish()
            if any(m.name == parts[1] for m in mazes):
                raise MazeError(f"{where(lineno)}: maze {parts[1]!r} is defined twice")
            current = (parts[1], lineno, [])
            continue
        if current is None:
            raise MazeError(f"{where(lineno)}: grid row before any 'maze NAME' line")
        cells = "".join(parts)
        bad = sorted(set(cells) - set(_CELL_CHARS))
        if bad:
            raise MazeError(f"{where(lineno)}: unknown cell character(s) {''.join(bad)!r}; "
                            f"use . # S G")
        grid = current[2]
        # every row as wide as the first maze's, else as the cols asked for, else as the
        # maze's first row
        if size is not None:
            want = size[1]
        elif cols is not None:
            want = cols
        else:
            want = len(grid[0][1]) if grid else None
        if want is not None and len(cells) != want:
            raise MazeError(f"{where(lineno)}: row has {len(cells)} cells, expected "
                            f"{want}{same_size(current[0])}")
        limit = size[0] if size is not None else rows
        if limit is not None and len(grid) == limit:
            raise MazeError(f"{where(lineno)}: maze {current[0]!r} has more than {limit} "
                            f"rows{same_size(current[0])}")
        grid.append((lineno, cells))
    if current is not None:
        finish()
    if not mazes:
        raise MazeError(f"{source}: no mazes defined")
    return tuple(mazes)


def read_text(path, what="maze file"):
    """The text of a file, or a :class:`MazeError` that names the file and why it cannot be
    read (missing, a folder, not UTF-8 text)."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise MazeError(f"cannot read {what} {path}: {e.strerror}") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise MazeError(f"{path}: not a text file (byte {e.start} is not UTF-8)") from None
    if "\0" in text:
        raise MazeError(f"{path}: not a text file (it holds NUL bytes)")
    return text


def load_mazes(path, rows=None, cols=None):
    """Read mazes from a file (see :func:`parse_mazes` for the format and the arguments)."""
    return parse_mazes(read_text(path), source=str(path), rows=rows, cols=cols)


def default_mazes():
    """The project's six mazes a to f, from ``model/mazes.txt`` (read and checked once a
    process: a maze is immutable; the list is new each call)."""
    return list(_default_mazes())


@functools.lru_cache(maxsize=1)
def _default_mazes():
    text = resources.files(__package__).joinpath("mazes.txt").read_text(encoding="utf-8")
    return tuple(parse_mazes(text, source="model/mazes.txt"))
