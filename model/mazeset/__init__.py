"""Seeded sets of six mazes consistent with the paper's text, for the study across maze
reconstructions: their structure as named factors (:mod:`.factors`), the paths and walls
that make them (:mod:`.paths`), a whole set (:mod:`.generator`), its measured features
(:mod:`.features`) and its maze file (:mod:`.files`)."""

from .factors import FACTORS, draw_factors
from .features import FEATURES, features
from .files import set_text, write_set
from .generator import MazeSet, generate

__all__ = ["FACTORS", "draw_factors", "FEATURES", "features", "set_text", "write_set",
           "MazeSet", "generate"]
