"""The measured features of a set of mazes (of any set: generated or read from a file).

Over every pair of mazes, on the cells that are free, not a goal and from which the goal
can be reached in both: ``agreement`` is the fraction where the two share an optimal
action (one policy can serve both there), ``opposition`` the fraction where they share
none and an optimal action of one is the reverse of one of the other's (the conflict of
the paper's maze b); each is averaged over the pairs.
"""

import itertools
import statistics

__all__ = ["FEATURES", "features"]

#: The features, in the order :func:`features` gives them, and what each is.
FEATURES = {
    "path_mean": "mean shortest path (steps)",
    "path_min": "shortest of the shortest paths",
    "path_max": "longest of the shortest paths",
    "starts": "distinct start cells",
    "goals": "distinct goal cells",
    "walls": "mean fraction of cells that are walls",
    "agreement": "mean fraction of shared cells with a shared optimal action",
    "opposition": "mean fraction of shared cells with opposed optimal actions",
}


def _optimal(maze):
    """Each cell's optimal actions, by cell (None: a wall, the goal or cut off)."""
    dist = maze.distances()
    return [None if s in maze.walls or not dist[s] else set(maze.optimal_actions(s))
            for s in range(maze.n_states)]


def _pair(a, b):
    """(agreement, opposition) of two mazes' optimal actions."""
    cells = [(x, y) for x, y in zip(a, b) if x is not None and y is not None]
    if not cells:
        return 0.0, 0.0
    agree = sum(bool(x & y) for x, y in cells)
    oppose = sum(not x & y and any(u ^ 1 in y for u in x) for x, y in cells)
    return agree / len(cells), oppose / len(cells)


def features(mazes):
    """The features of ``mazes`` (:data:`FEATURES`), ``{name: number}``."""
    lengths = [m.shortest_path_length() for m in mazes]
    optimal = [_optimal(m) for m in mazes]
    pairs = [_pair(a, b) for a, b in itertools.combinations(optimal, 2)] or [(0.0, 0.0)]
    return {"path_mean": statistics.mean(lengths), "path_min": min(lengths),
            "path_max": max(lengths), "starts": len({m.start for m in mazes}),
            "goals": len({m.goal for m in mazes}),
            "walls": statistics.mean(len(m.walls) / m.n_states for m in mazes),
            "agreement": statistics.mean(p[0] for p in pairs),
            "opposition": statistics.mean(p[1] for p in pairs)}
