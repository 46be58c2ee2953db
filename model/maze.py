"""The 5x5 mazes: parsing the data file, validation, shortest paths.

A maze is a grid of ``rows x cols`` cells, each free or blocked, with one start ``S`` and one
goal ``G``. States are numbered ``s = cols*row + col``, row 0 at the top. Actions are
0 up, 1 down, 2 left, 3 right.
"""

from collections import deque
from dataclasses import dataclass
from importlib import resources

__all__ = ["MazeError", "Maze", "ACTIONS", "ACTION_NAMES", "load_mazes", "default_mazes"]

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
        n = self.rows * self.cols
        for what, s in (("start", self.start), ("goal", self.goal)):
            if not 0 <= s < n:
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


def parse_mazes(text, source="<string>", rows=5, cols=5):
    """Parse maze definitions.

    The format: a line starting with ``;`` is a comment; a line ``maze NAME`` opens a maze,
    followed by ``rows``
    lines of ``cols`` cells each, cells written ``.`` free, ``#`` wall, ``S`` start, ``G``
    goal, optionally separated by spaces.
    """
    mazes = []
    current = None  # (name, line number, list of rows)

    def finish():
        name, lineno, grid = current
        if len(grid) != rows:
            raise MazeError(f"{source}:{lineno}: maze {name!r} has {len(grid)} rows, "
                            f"expected {rows}")
        walls, starts, goals = set(), [], []
        for r, line in enumerate(grid):
            for c, ch in enumerate(line):
                s = r * cols + c
                if ch == "#":
                    walls.add(s)
                elif ch == "S":
                    starts.append(s)
                elif ch == "G":
                    goals.append(s)
        for what, found in (("start S", starts), ("goal G", goals)):
            if len(found) != 1:
                raise MazeError(f"{source}:{lineno}: maze {name!r} has {len(found)} "
                                f"{what} cells, expected exactly one")
        mazes.append(Maze(name, rows, cols, frozenset(walls), starts[0], goals[0]))

    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith(";"):
            continue
        if line.startswith("maze"):
            parts = line.split()
            if len(parts) != 2:
                raise MazeError(f"{source}:{lineno}: expected 'maze NAME', got {line!r}")
            if current is not None:
                finish()
            if any(m.name == parts[1] for m in mazes):
                raise MazeError(f"{source}:{lineno}: maze {parts[1]!r} is defined twice")
            current = (parts[1], lineno, [])
            continue
        if current is None:
            raise MazeError(f"{source}:{lineno}: grid row before any 'maze NAME' line")
        cells = line.replace(" ", "")
        bad = sorted(set(cells) - set(_CELL_CHARS))
        if bad:
            raise MazeError(f"{source}:{lineno}: unknown cell character(s) {''.join(bad)!r}; "
                            f"use . # S G")
        if len(cells) != cols:
            raise MazeError(f"{source}:{lineno}: row has {len(cells)} cells, expected {cols}")
        if len(current[2]) == rows:
            raise MazeError(f"{source}:{lineno}: maze {current[0]!r} has more than {rows} rows")
        current[2].append(cells)
    if current is not None:
        finish()
    if not mazes:
        raise MazeError(f"{source}: no mazes defined")
    return tuple(mazes)


def load_mazes(path, rows=5, cols=5):
    """Read mazes from a file (see :func:`parse_mazes` for the format)."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise MazeError(f"cannot read maze file {path}: {e.strerror}") from None
    return parse_mazes(text, source=str(path), rows=rows, cols=cols)


def default_mazes():
    """The project's six mazes a to f, from ``model/mazes.txt``."""
    text = resources.files(__package__).joinpath("mazes.txt").read_text(encoding="utf-8")
    return parse_mazes(text, source="model/mazes.txt")
