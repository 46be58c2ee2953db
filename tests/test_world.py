import pytest

from model.maze import default_mazes, parse_mazes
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


SMALL = parse_mazes("""maze p
S . .
. # .
. . G
maze q
G . .
. # .
. . S
""")


def test_check_mazes_refuses_what_no_learner_can_use():
    from model.maze import Maze
    from model.params import Params, ParamError
    from model.world import check_mazes
    assert check_mazes(None) == tuple(default_mazes())
    assert check_mazes(SMALL, Params(rows=3, cols=3)) == SMALL
    with pytest.raises(ParamError, match="at least one maze"):
        check_mazes([])
    with pytest.raises(ParamError, match="'x' is not a Maze"):
        check_mazes(["x"])
    with pytest.raises(ParamError, match="all must have the same size, got 3x3, 5x5"):
        check_mazes([TOP, SMALL[0]])
    with pytest.raises(ParamError, match="rows=6, cols=6: the default mazes are 5x5; give "
                                         "mazes of 6x6"):
        check_mazes(None, Params(rows=6, cols=6))
    with pytest.raises(ParamError, match="rows=5, cols=5: the mazes are 3x3"):
        check_mazes(SMALL, Params())
    # a 2x3 maze is not a 3x2 one, though both have 6 cells
    wide = Maze("w", 2, 3, frozenset(), 0, 5)
    with pytest.raises(ParamError, match="the mazes are 2x3"):
        check_mazes([wide], Params(rows=3, cols=2))


def test_world_refuses_bad_arguments():
    from model.params import ParamError
    with pytest.raises(ParamError, match="nc=True"):
        World(nc=True)
    with pytest.raises(ParamError, match="trial_limit=0"):
        World(nc=5, trial_limit=0)


def test_a_learner_is_not_run_in_mazes_of_another_grid():
    from model.params import Params, ParamError
    from model.run import run
    # 36 states in the 5x5 world used to run without a word
    with pytest.raises(ParamError, match="the default mazes are 5x5"):
        run("rp", 100, 0, 10, params=Params(rows=6, cols=6))
    with pytest.raises(ParamError, match="the mazes are 3x3"):
        run("q", 100, 0, 10, mazes=SMALL)
    r = run("q", 50, 0, 2000, params=Params(rows=3, cols=3), mazes=SMALL)
    # 4-step paths: a learner that has learnt reaches the goal often
    assert r.total_reward > 100 and {m for _, m in r.switches} == {0, 1}


def test_one_maze_is_a_world():
    w = World(nc=3, mazes=SMALL[:1], seed=4)
    for _ in range(10):
        w.step(1)
    assert {m for _, m in w.switches} == {0} and len(w.switches) == 4


def closed_loop_records(params, kind, nc, seed, steps, mazes):
    """The hardware closed loop's records under Amaranth's simulator."""
    from amaranth.sim import Simulator

    from hdl.world.closed_loop import ClosedLoop
    from hdl.core.learner_core import LEARNER_CODES
    from hdl.world.reference import world_seed_state
    from model.lfsr import seed_state
    from model.trace import FIELD_NAMES

    dut = ClosedLoop(params, nc, mazes)
    records = []

    async def bench(ctx):
        ctx.set(dut.learner, LEARNER_CODES[kind])
        ctx.set(dut.seed, seed_state(seed))
        ctx.set(dut.world_seed, world_seed_state(seed))
        clocks = 0
        while len(records) < steps:
            if ctx.get(dut.trace.valid):
                rec = ctx.get(dut.trace.payload)
                records.append([getattr(rec, f) for f in FIELD_NAMES])
            await ctx.tick()
            clocks += 1
            assert clocks < 40 * steps + 1000, "the loop stopped"

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    return records


@pytest.mark.parametrize("mazes", [SMALL, SMALL[1:]], ids=["two 3x3", "one 3x3"])
def test_the_hardware_world_takes_any_maze_file(mazes, tier):
    from model.params import Params
    from sim.tracefile import golden_records
    p = Params(rows=3, cols=3, trial_limit=20, rp_slots=2, success_run=2)
    steps = tier.pick(quick=150, long=400)
    got = closed_loop_records(p, "rp", 30, 2, steps, mazes)
    want, world = golden_records(p, "rp", 30, 2, steps, mazes)
    assert got == want.tolist()
    assert {m for _, m in world.switches} == set(range(len(mazes)))


def test_the_hardware_world_refuses_mazes_it_cannot_hold():
    from hdl.world.closed_loop import ClosedLoop
    from hdl.world.maze_world import MazeWorld
    from model.params import Params, ParamError
    from model.trace import MAX_MAZES
    with pytest.raises(ParamError, match="the mazes are 3x3"):
        MazeWorld(Params(), 10, SMALL)
    many = parse_mazes("".join(f"maze m{i}\nS .\n. G\n" for i in range(MAX_MAZES + 1)))
    with pytest.raises(ParamError, match=f"{MAX_MAZES + 1} mazes, but the trace's maze field "
                                         f"names at most {MAX_MAZES}"):
        ClosedLoop(Params(rows=2, cols=2), 10, many)
    from amaranth.hdl import Fragment
    Fragment.get(ClosedLoop(Params(rows=2, cols=2), 10, many[:MAX_MAZES]), None)  # 32 are fine
