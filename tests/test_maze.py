import pytest

from model.maze import Maze, MazeError, default_mazes, load_mazes, parse_mazes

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
        parse_mazes(text, rows=5, cols=5)


@pytest.mark.parametrize("text, message", [
    ("maze x\nS .\n. . .\n", ":3: row has 3 cells, expected 2"),
    ("maze x\nmaze y\n", ":1: maze 'x' has no grid rows"),
    ("maze x\nS .\n. G\nmaze y\nS . .\n", ":5: row has 3 cells, expected 2 \\(maze 'y' must "
     "be 2x2, the size of the first maze, 'x'\\)"),
    ("maze x\nS .\n. G\nmaze y\nS .\n. .\n. G\n", ":7: maze 'y' has more than 2 rows"),
    ("maze x\nS .\n. G\nmaze y\nS .\n", ":4: maze 'y' has 1 rows, expected 2"),
    ("maze x\nS #\n# G\n", ":1: maze 'x': the goal cannot be reached"),
    ("maze x y\nS G\n", ":1: expected 'maze NAME'"),
])
def test_the_first_maze_gives_the_size_and_errors_name_line_and_maze(text, message):
    with pytest.raises(MazeError, match="^f.txt" + message):
        parse_mazes(text, "f.txt")


def test_size_is_taken_from_the_file_and_checked_against_one_given():
    text = "maze x\nS . .\n. # G\nmaze y\nG\t.\t.\n. # S\n"
    x, y = parse_mazes(text)
    assert (x.rows, x.cols, x.start, x.goal, x.walls) == (2, 3, 0, 5, {4})
    assert (y.rows, y.cols, y.start, y.goal) == (2, 3, 5, 0)
    assert parse_mazes(text, rows=2, cols=3) == (x, y)
    with pytest.raises(MazeError, match=r":2: row has 3 cells, expected 5"):
        parse_mazes(text, rows=2, cols=5)
    with pytest.raises(MazeError, match=r":1: maze 'x' has 2 rows, expected 3"):
        parse_mazes(text, rows=3, cols=3)
    with pytest.raises(MazeError, match=r":3: maze 'x' has more than 1 rows"):
        parse_mazes(text, rows=1)


def test_maze_file_errors_name_the_file_and_line(tmp_path):
    path = tmp_path / "m.txt"
    path.write_text("maze x\nS . . . .\n. . . . G G\n")
    with pytest.raises(MazeError, match=r"m\.txt:3: row has 6 cells"):
        load_mazes(path)
    with pytest.raises(MazeError, match="cannot read maze file"):
        load_mazes(tmp_path / "missing.txt")
    with pytest.raises(MazeError, match="cannot read maze file .*: Is a directory"):
        load_mazes(tmp_path)


def test_a_file_that_is_not_text_is_named(tmp_path):
    path = tmp_path / "b.bin"
    path.write_bytes(b"maze x\n\xff\xfe\x00\x01\n")
    with pytest.raises(MazeError, match=r"b\.bin: not a text file \(byte 7 is not UTF-8\)"):
        load_mazes(path)
    path.write_bytes(b"maze x\nS G\x00\n")
    with pytest.raises(MazeError, match=r"b\.bin: not a text file \(it holds NUL bytes\)"):
        load_mazes(path)
    # a byte-order mark is text
    path.write_bytes("\ufeffmaze x\nS G\n. .\n".encode())
    assert load_mazes(path)[0].goal == 1


def test_a_maze_made_in_code_is_checked():
    with pytest.raises(MazeError, match=r"walls \[9\] are not among the 4 cells"):
        Maze("m", 2, 2, frozenset({9}), 0, 3)
    with pytest.raises(MazeError, match="rows=0: must be a positive integer"):
        Maze("m", 0, 2, frozenset(), 0, 1)
