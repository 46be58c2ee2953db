"""The maze-set generator (model.mazeset): sets consistent with the paper's text, their
factors visible in the mazes, checked and written as maze files."""

import pytest

from model.maze import Maze, load_mazes, parse_mazes
from model.mazeset import FACTORS, features, generate, set_text, write_set
from model.mazeset.generator import MIN_STEPS
from model.world import check_mazes


def _common_path(mazes):
    """A path of actions from the (shared) start that is a shortest path in every one of
    ``mazes`` at once, by depth-first search over the cells; None if there is none."""
    dists = [m.distances() for m in mazes]
    start, goal = mazes[0].start, mazes[0].goal
    assert all(m.start == start and m.goal == goal for m in mazes)

    def search(s, path):
        if s == goal:
            return path
        for a in range(4):
            nxt = [m.move(s, a) for m in mazes]
            if len(set(nxt)) == 1 and all(d[n] == d[s] - 1 for d, n in zip(dists, nxt)):
                found = search(nxt[0], path + [(s, a)])
                if found is not None:
                    return found
        return None
    return search(start, [])


@pytest.mark.parametrize("seed", range(12))
def test_a_set_is_six_5x5_mazes_a_to_f_solvable_well_within_the_trial(seed):
    made = generate(seed)
    assert [m.name for m in made.mazes] == list("abcdef")
    assert check_mazes(made.mazes) == made.mazes
    for m in made.mazes:
        assert (m.rows, m.cols) == (5, 5)
        assert MIN_STEPS <= m.shortest_path_length() <= 14
    assert len({(m.walls, m.start, m.goal) for m in made.mazes}) == 6
    assert set(made.factors) == set(FACTORS)
    assert all(made.factors[k] in FACTORS[k] for k in FACTORS)


def test_the_same_seed_makes_the_same_set_and_another_another():
    assert generate(7) == generate(7)
    assert generate(7).mazes != generate(8).mazes


@pytest.mark.parametrize("families", FACTORS["families"])
def test_each_family_shares_one_optimal_path_and_the_odd_maze_walks_it_back(families):
    for seed in range(4):
        made = generate(seed, {"families": families, "odd": "yes", "starts": "shared"})
        groups = {}
        for m, f in zip(made.mazes, made.family):
            groups.setdefault(f, []).append(m)
        assert len(groups) == int(families) + 1 and len(groups["odd"]) == 1
        assert made.family[0] == "1" and made.family[1] == "odd"
        paths = {f: _common_path(ms) for f, ms in groups.items() if f != "odd"}
        assert all(p is not None for p in paths.values()), paths
        b, a = groups["odd"][0], made.mazes[0]
        assert (b.start, b.goal) == (a.goal, a.start)
        for s, act in paths["1"][1:]:       # on a's path, b's way is back the other way
            assert act ^ 1 in b.optimal_actions(a.move(s, act)), (seed, s, act)


def test_a_family_s_later_mazes_start_along_its_path_with_starts_along():
    moved = 0
    for seed in range(10):
        made = generate(seed, {"families": "1", "odd": "no", "starts": "along",
                               "lengths": "long"})
        a = made.mazes[0]
        for m in made.mazes[1:]:
            assert m.goal == a.goal
            assert a.distances()[m.start] == m.shortest_path_length()
            moved += m.start != a.start
    assert moved


def test_a_factor_level_that_does_not_exist_is_refused():
    with pytest.raises(ValueError, match="factor walls='none'"):
        generate(0, {"walls": "none"})


def test_a_set_is_written_as_a_maze_file_and_reads_back_the_same(tmp_path):
    made = generate(3)
    path = write_set(tmp_path / "set.txt", made, ["a note"])
    text = path.read_text()
    assert "; a note" in text and "factors: " in text
    assert load_mazes(path) == made.mazes
    assert parse_mazes(set_text(made.mazes)) == made.mazes


def test_the_features_of_agreeing_and_of_opposed_mazes():
    walls = frozenset(range(5, 25))         # a corridor: the top row
    there = Maze("there", 5, 5, walls, 0, 4)
    back = Maze("back", 5, 5, walls, 4, 0)
    same = features([there, there])
    assert same["agreement"] == 1 and same["opposition"] == 0
    assert same["starts"] == 1 and same["path_mean"] == 4 and same["walls"] == 20 / 25
    # the cells both can use: 1, 2, 3 (0 and 4 are a goal in one of them)
    opposed = features([there, back])
    assert opposed["agreement"] == 0 and opposed["opposition"] == 1
    assert opposed["goals"] == 2
