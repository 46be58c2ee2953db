import pytest

from model.maze import MazeError, default_mazes, load_mazes, parse_mazes

MAZES = {m.name: m for m in default_mazes()}
OPEN = """maze o
S . . . .
. # . . .
. . . . .
. . . . .
. . . . G
"""


def greedy_policy(maze):
    return [(maze.optimal_actions(s) or (0,))[0] for s in range(maze.n_states)]


def steps_to_goal(policy, maze, limit=100):
    s = maze.start
    for t in range(1, limit + 1):
        s = maze.move(s, policy[s])
        if s == maze.goal:
            return t
    return None


def test_moves_walls_and_edges():
    (m,) = parse_mazes(OPEN)
    assert m.start == 0 and m.goal == 24 and m.walls == {6}
    assert m.move(0, 0) == 0      # up off the grid
    assert m.move(0, 2) == 0      # left off the grid
    assert m.move(0, 3) == 1
    assert m.move(0, 1) == 5
    assert m.move(5, 3) == 5      # into the wall at 6
    assert m.move(1, 1) == 1      # down into the wall
    assert m.move(24, 1) == 24 and m.move(24, 3) == 24
    assert m.shortest_path_length() == 8


def test_six_mazes_meet_the_spec():
    assert sorted(MAZES) == list("abcdef")
    for m in MAZES.values():
        assert 6 <= m.shortest_path_length() <= 14, m.name
        # no free cell from which the goal cannot be reached
        dist = m.distances()
        assert all(dist[s] is not None for s in range(25) if s not in m.walls), m.name


def test_some_mazes_share_a_policy_and_b_conflicts_with_all():
    works = {(i, j): steps_to_goal(greedy_policy(MAZES[i]), MAZES[j]) is not None
             for i in MAZES for j in MAZES}
    # one policy serves several mazes
    assert works[("a", "c")] and works[("a", "f")] and works[("d", "e")]
    for other in "acdef":
        assert not works[("b", other)] and not works[(other, "b")], other


@pytest.mark.parametrize("text, message", [
    ("maze x\nS . . . .\n", "has 1 rows"),
    ("maze x\nS . . .\n", "row has 4 cells"),
    ("maze x\nS . . . Q\n", "unknown cell character"),
    ("S . . . G\n", "before any 'maze NAME'"),
    ("maze x\n" + ". . . . .\n" * 4 + ". . . . G\n", "0 start S"),
    ("maze x\n" + "S . . . .\n" + ". . . . .\n" * 4, "0 goal G"),
    ("maze x\nS . . . .\n" + ". . . . .\n" * 3 + ". . . G G\n", "2 goal G"),
    ("maze x\nS . . . .\n" + ". . . . .\n" * 2 + "# # # # #\n. . . . G\n",
     "cannot be reached"),
    (OPEN + OPEN, "defined twice"),
    ("; nothing\n", "no mazes"),
])
def test_malformed_maze_text_is_refused_by_name(text, message):
    with pytest.raises(MazeError, match=message):
        parse_mazes(text)


def test_maze_file_errors_name_the_file_and_line(tmp_path):
    path = tmp_path / "m.txt"
    path.write_text("maze x\nS . . . .\n. . . . G G\n")
    with pytest.raises(MazeError, match=r"m\.txt:3: row has 6 cells"):
        load_mazes(path)
    with pytest.raises(MazeError, match="cannot read maze file"):
        load_mazes(tmp_path / "missing.txt")
