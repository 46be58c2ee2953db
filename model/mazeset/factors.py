"""The named factors of a maze set's structure, each drawn uniformly and independently per
set (so that their effects on the claims can be told apart).

- ``families``: how many families of mazes share one optimal path (1 to 3): the paper's
  premise that one policy serves several mazes;
- ``odd``: whether maze b walks the first family's path backwards, so that its optimal
  action opposes theirs on every cell of it (the paper's maze b, which "conflicts");
- ``lengths``: the families' shortest paths, ``short`` (6 to 9 steps) or ``long`` (10 to
  14); the specification asks for 6 to 14, well within the 100-step trial limit;
- ``starts``: where the starts sit: ``shared`` (a family's mazes start on the same cell)
  or ``along`` (a family's later mazes start part of the way along its path, as maze f of
  ``model/mazes.txt`` does);
- ``walls``: how many cells off the paths are walls, ``sparse`` or ``dense`` (then more
  are added where a maze would have a shortcut).
"""

__all__ = ["FACTORS", "LENGTHS", "WALL_DENSITY", "draw_factors"]

#: Each factor's levels, the first the reference level of the effects.
FACTORS = {
    "families": ("1", "2", "3"),
    "odd": ("no", "yes"),
    "lengths": ("short", "long"),
    "starts": ("shared", "along"),
    "walls": ("sparse", "dense"),
}

#: Path lengths (steps) of each ``lengths`` level, inclusive.
LENGTHS = {"short": (6, 9), "long": (10, 14)}

#: Fraction of the cells off the paths made walls at first, per ``walls`` level.
WALL_DENSITY = {"sparse": 0.15, "dense": 0.45}


def draw_factors(rng):
    """One level of each factor, ``{name: level}``, drawn uniformly with ``rng`` (a
    :class:`random.Random`)."""
    return {name: rng.choice(levels) for name, levels in FACTORS.items()}
