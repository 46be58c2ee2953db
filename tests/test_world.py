from model.maze import parse_mazes
from model.world import World

GRID = """maze {name}
{rows}
"""


def maze(name, rows):
    return parse_mazes(GRID.format(name=name, rows="\n".join(rows)))[0]


# Corridor along the top row: start at 0, goal at 4; row 1 free, the rest walls.
TOP = maze("top", ["S . . . G", ". . . . .", "# # # # #", "# # # # #", "# # # # #"])
# The same cells, but the goal moved to 9 and cell 2 blocked.
MOVED = maze("moved", [". . # . .", "S . . . G", "# # # # #", "# # # # #", "# # # # #"])


def test_goal_gives_reward_ends_trial_and_returns_to_start():
    w = World(nc=10_000, mazes=[TOP], trial_limit=100)
    assert w.observe() == (0, 0, False)
    assert [w.step(3) for _ in range(3)] == [(1, 0, False), (2, 0, False), (3, 0, False)]
    assert w.step(3) == (0, 1, True)        # entered G: reward, trial end, back at S
    assert w.trials == [(4, 4, 1, 0)] and w.total_reward == 1


def test_step_limit_fails_the_trial():
    w = World(nc=10_000, mazes=[TOP], trial_limit=100)
    out = [w.step(0) for _ in range(100)]   # bump into the top edge
    assert all(o == (0, 0, False) for o in out[:99])
    assert out[99] == (0, 0, True)
    assert w.trials == [(100, 100, 0, 0)] and w.total_reward == 0
    # the next trial starts counting again
    assert [w.step(0)[2] for _ in range(99)] == [False] * 99


def test_reaching_goal_on_the_last_step_is_a_success():
    w = World(nc=10_000, mazes=[TOP], trial_limit=4)
    assert [w.step(3) for _ in range(4)][-1] == (0, 1, True)


def test_switching_every_nc_keeps_the_cell_or_relocates():
    w = World(nc=2, mazes=[TOP, MOVED], first_maze="top", seed=3)
    w.step(1)                               # to 5, free in both
    s, _, _ = w.step(3)                     # to 6 at step 2: a switch happens
    assert w.switches[1][0] == 2
    assert s == 6                           # free in both mazes: the robot stays
    # force a switch onto a cell that is a wall in the new maze
    w2 = World(nc=2, mazes=[TOP, MOVED], first_maze="top", seed=0)
    w2.step(3)
    w2.rng.randrange = lambda n: 1          # the next draw is MOVED
    s, r, end = w2.step(3)                  # at cell 2, a wall in MOVED
    assert (s, r, end) == (MOVED.start, 0, False)
    assert w2.trial_steps == 2              # the trial goes on


def test_switch_draws_are_uniform_and_seeded():
    a = World(nc=1, seed=7)
    b = World(nc=1, seed=7)
    for _ in range(6000):
        a.step(0)
        b.step(0)
    assert a.switches == b.switches
    counts = [sum(1 for _, m in a.switches if m == i) for i in range(6)]
    assert all(850 < c < 1150 for c in counts), counts
