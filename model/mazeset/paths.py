"""The paths and walls of a generated maze: an induced path on the grid (no two of its
cells side by side unless consecutive, so that only cells off it can make a shortcut), and
walls that leave it a shortest path."""

from collections import deque

from model.maze import ACTIONS, Maze

__all__ = ["neighbours", "induced_path", "maze_on_path"]


def neighbours(cell, rows, cols):
    """The cells beside ``cell`` (up, down, left, right; those on the grid)."""
    r, c = divmod(cell, cols)
    return [(r + dr) * cols + c + dc for dr, dc in ACTIONS
            if 0 <= r + dr < rows and 0 <= c + dc < cols]


def induced_path(rng, rows, cols, steps, budget=4000):
    """A random induced path of ``steps`` steps (``steps + 1`` cells) from a random cell,
    by depth-first search with random choices; None if ``budget`` extensions found none."""
    path = [rng.randrange(rows * cols)]
    on = set(path)
    choices = [None]
    tries = 0
    while path and tries < budget:
        if len(path) == steps + 1:
            return path
        if choices[-1] is None:
            last = path[-1]
            options = [n for n in neighbours(last, rows, cols) if n not in on and all(
                m == last or m not in on for m in neighbours(n, rows, cols))]
            rng.shuffle(options)
            choices[-1] = options
        if choices[-1]:
            cell = choices[-1].pop()
            path.append(cell)
            on.add(cell)
            choices.append(None)
            tries += 1
        else:                               # a dead end: back up one cell
            choices.pop()
            on.discard(path.pop())
    return None


def _shortest(free, rows, cols, start, goal):
    """A shortest path from ``start`` to ``goal`` over the ``free`` cells, as a list of
    cells (None if there is none)."""
    parent = {start: None}
    queue = deque([start])
    while queue:
        s = queue.popleft()
        if s == goal:
            path = [s]
            while parent[path[-1]] is not None:
                path.append(parent[path[-1]])
            return path[::-1]
        for n in neighbours(s, rows, cols):
            if n in free and n not in parent:
                parent[n] = s
                queue.append(n)
    return None


def maze_on_path(rng, name, rows, cols, path, density):
    """A maze whose start is ``path[0]``, goal ``path[-1]``, and for which ``path`` (an
    induced path) is a shortest path: each cell off it a wall with probability
    ``density``, then a random cell off it walled on each shorter way until none is
    left."""
    on = set(path)
    walls = {s for s in range(rows * cols) if s not in on and rng.random() < density}
    while True:
        free = set(range(rows * cols)) - walls
        way = _shortest(free, rows, cols, path[0], path[-1])
        if len(way) == len(path):
            return Maze(name, rows, cols, frozenset(walls), path[0], path[-1])
        walls.add(rng.choice([s for s in way if s not in on]))
