"""What the command lines' tests share: a maze file of another grid size (:data:`FOUR`, the
:func:`four` fixture) and the check of a refusal (:func:`refused`)."""

from pathlib import Path

import pytest

__all__ = ["ROOT", "FOUR", "four", "refused"]

ROOT = Path(__file__).resolve().parent.parent

# Two 4x4 mazes; the goal of x is 6 steps from its start, y's is 6 from its.
FOUR = """; two 4x4 mazes
maze x
S . . .
. # . .
. . . .
. . . G

maze y
. . . S
. # . .
. . # .
G . . .
"""


@pytest.fixture
def four(tmp_path):
    path = tmp_path / "four.txt"
    path.write_text(FOUR)
    return path


def refused(capsys, code, *parts):
    """The command gave exit code 2 and one ``error:`` line holding every part."""
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    for part in parts:
        assert part in lines[0], (part, lines[0])
    return lines[0]
