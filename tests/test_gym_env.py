"""The Gymnasium wrapper of the world (model/gym_env.py)."""

import random
import re
import subprocess
import sys
from pathlib import Path

import pytest

gymnasium = pytest.importorskip("gymnasium")

import numpy as np  # noqa: E402  (after the skip: numpy comes with gymnasium)
from gymnasium.utils.env_checker import check_env  # noqa: E402

from model.gym_env import ENV_ID, SixMazeEnv, register  # noqa: E402
from model.maze import default_mazes  # noqa: E402
from model.params import ParamError  # noqa: E402
from model.world import World  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def actions(n, seed=5):
    rng = random.Random(seed)
    return [rng.randrange(4) for _ in range(n)]


def rollout(env, seed, acts):
    out = [env.reset(seed=seed)]
    out += [env.step(a) for a in acts]
    return out


def test_check_env_passes():
    # Made through the registry so that check_env has a spec to test the render modes with
    # (without one it warns); the raw env is checked, as check_env asks.
    env = gymnasium.make(register(), nc=50)
    assert env.unwrapped.spec.id == ENV_ID
    check_env(env.unwrapped)
    env.close()


def test_register_is_idempotent():
    assert register() == register() == ENV_ID
    assert gymnasium.spec(ENV_ID).max_episode_steps is None


def test_spaces():
    env = SixMazeEnv()
    assert env.observation_space == gymnasium.spaces.Discrete(25)
    assert env.action_space == gymnasium.spaces.Discrete(4)


def test_same_seed_same_trajectory():
    acts = actions(3000)
    a = rollout(SixMazeEnv(nc=37, trial_limit=20), 11, acts)
    b = rollout(SixMazeEnv(nc=37, trial_limit=20), 11, acts)
    assert a == b
    c = rollout(SixMazeEnv(nc=37, trial_limit=20), 12, acts)
    assert a != c


def test_unseeded_reset_follows_np_random():
    env = SixMazeEnv(nc=5)
    env.reset(seed=3)
    first = [env.reset()[1]["maze"]] + [env.step(0)[4]["maze"] for _ in range(200)]
    env.reset(seed=3)
    again = [env.reset()[1]["maze"]] + [env.step(0)[4]["maze"] for _ in range(200)]
    assert first == again


def test_matches_world_driven_directly():
    # Short nc and trial_limit so that switches, goals and truncations all happen.
    acts = actions(5000, seed=9)
    env = SixMazeEnv(nc=13, trial_limit=15)
    obs, info = env.reset(seed=42)
    world = World(13, seed=42, trial_limit=15)
    assert obs == world.observe()[0]
    assert info == {"maze": world.mazes[world.maze].name, "step": 0}
    seen = {"terminated": 0, "truncated": 0, "switched": 0}
    for a in acts:
        before = world.maze
        state, reward, end = world.step(a)
        obs, r, terminated, truncated, info = env.step(a)
        assert (obs, r, terminated or truncated) == (state, float(reward), end)
        assert terminated == (end and reward == 1)
        assert info["maze"] == world.mazes[world.maze].name
        assert info["step"] == world.steps
        assert info["switched"] == (world.maze != before)
        assert ("final_obs" in info) == end
        seen["terminated"] += terminated
        seen["truncated"] += truncated
        seen["switched"] += info["switched"]
    assert all(seen.values()), seen
    assert env.world.trials == world.trials


@pytest.mark.parametrize("maze", default_mazes(), ids=lambda m: m.name)
def test_shortest_path_reaches_goal(maze):
    env = SixMazeEnv(nc=10**6, first_maze=maze.name)
    obs, info = env.reset(seed=0)
    assert obs == maze.start and info["maze"] == maze.name
    for n in range(1, maze.shortest_path_length() + 1):
        obs, reward, terminated, truncated, info = env.step(maze.optimal_actions(obs)[0])
        assert not truncated
        if terminated:
            break
    assert n == maze.shortest_path_length()
    assert terminated and reward == 1.0
    assert info["final_obs"] == maze.goal and info["trial_steps"] == n
    # The world goes on: the observation is already the next trial's start.
    assert obs == maze.start
    obs, reward, terminated, truncated, info = env.step(maze.optimal_actions(obs)[0])
    assert not (terminated or truncated) and info["trial_steps"] == 1


def test_truncation_after_trial_limit_against_a_wall():
    maze = default_mazes()[0]
    bump = next(a for a in range(4) if maze.move(maze.start, a) == maze.start)
    env = SixMazeEnv(nc=10**6, trial_limit=5, first_maze=maze.name)
    env.reset(seed=0)
    for k in range(1, 5):
        obs, reward, terminated, truncated, info = env.step(bump)
        assert (obs, reward, terminated, truncated) == (maze.start, 0.0, False, False)
        assert info["trial_steps"] == k
    obs, reward, terminated, truncated, info = env.step(bump)
    assert (obs, reward, terminated, truncated) == (maze.start, 0.0, False, True)
    assert info["trial_steps"] == 5 and info["final_obs"] == maze.start
    assert env.step(bump)[4]["trial_steps"] == 1


def test_stepping_on_without_reset_through_make():
    # The continuing world under Gymnasium's default wrappers: no warning, no error.
    env = gymnasium.make(register(), nc=10**6, trial_limit=3, first_maze="a")
    env.reset(seed=0)
    ends = sum(env.step(0)[3] for _ in range(30))
    assert ends == 10
    env.close()


def test_ansi_render_shows_robot():
    maze = default_mazes()[0]
    env = SixMazeEnv(first_maze=maze.name, render_mode="ansi")
    env.reset(seed=0)
    step = next(a for a in range(4) if maze.move(maze.start, a) != maze.start)
    obs = env.step(step)[0]
    text = env.render()
    assert isinstance(text, str)
    head, *grid = text.splitlines()
    assert head == f"maze {maze.name} step 1"
    cells = [row.split() for row in grid]
    assert len(cells) == maze.rows and all(len(row) == maze.cols for row in cells)
    r, c = divmod(obs, maze.cols)
    assert cells[r][c] == "R"
    assert sum(row.count("R") for row in cells) == 1
    assert "S" in text and "G" in text


def test_render_without_mode_returns_none():
    env = SixMazeEnv()
    env.reset(seed=0)
    assert env.render() is None


@pytest.mark.parametrize("bad", [4, -1, 1.0, "up", None, True, np.int64(7)])
def test_invalid_action_raises(bad):
    env = SixMazeEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=re.escape(f"action {bad!r} is not valid")):
        env.step(bad)


def test_numpy_actions_accepted():
    env = SixMazeEnv()
    env.reset(seed=0)
    env.step(np.int64(1))
    env.step(np.array(2))


def test_step_before_reset():
    with pytest.raises(gymnasium.error.ResetNeeded):
        SixMazeEnv().step(0)


def test_bad_arguments():
    with pytest.raises(ParamError, match="nc=0"):
        SixMazeEnv(nc=0)
    with pytest.raises(ParamError, match="trial_limit=0"):
        SixMazeEnv(trial_limit=0)
    with pytest.raises(ParamError, match="first_maze='z'"):
        SixMazeEnv(first_maze="z")
    with pytest.raises(ValueError, match="render_mode='human'"):
        SixMazeEnv(render_mode="human")
    with pytest.raises(ValueError, match="options"):
        SixMazeEnv().reset(seed=0, options={"x": 1})
    with pytest.raises(ParamError, match="nc=True"):
        SixMazeEnv(nc=True)
    with pytest.raises(ParamError, match="nc='5'"):
        SixMazeEnv(nc="5")
    with pytest.raises(ParamError, match="trial_limit=2.5"):
        SixMazeEnv(trial_limit=2.5)


def test_bad_mazes_are_refused_by_name(tmp_path):
    from model.maze import MazeError, parse_mazes
    with pytest.raises(ParamError, match="at least one maze"):
        SixMazeEnv(mazes=[])
    with pytest.raises(ParamError, match="3 is not a Maze"):
        SixMazeEnv(mazes=[3])
    small = parse_mazes("maze s\nS .\n. G\n")
    with pytest.raises(ParamError, match="all must have the same size, got 2x2, 5x5"):
        SixMazeEnv(mazes=[default_mazes()[0], small[0]])
    with pytest.raises(MazeError, match="cannot read maze file"):
        SixMazeEnv(mazes=str(tmp_path / "none.txt"))
    bad = tmp_path / "b.bin"
    bad.write_bytes(b"\xff\x00")
    with pytest.raises(MazeError, match="b.bin: not a text file"):
        SixMazeEnv(mazes=bad)


@pytest.mark.parametrize("kwargs, message", [
    ({"mazes": 5}, "mazes: 5 is not a sequence of Maze"),
    ({"mazes": default_mazes()[0]}, "mazes: one Maze ('a'), not a sequence of them"),
    ({"mazes": "maze x\nS . G\n"}, "mazes: a str is a maze file's path, and this one holds "
                                    "line breaks; parse maze text with model.maze.parse_mazes"),
    ({"first_maze": 0}, "first_maze=0: must be a maze's name (a str) or None"),
    ({"nc": np.bool_(True)}, f"nc={np.bool_(True)!r}: must be a positive integer"),
    ({"nc": 2.0}, "nc=2.0: must be a positive integer"),
    ({"trial_limit": np.int64(0)}, f"trial_limit={np.int64(0)!r}: must be a positive integer"),
])
def test_bad_arguments_are_value_errors_that_name_them(kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        SixMazeEnv(**kwargs)


def test_numpy_integers_and_byte_paths_are_accepted(tmp_path):
    env = SixMazeEnv(nc=np.int64(7), trial_limit=np.int32(20))
    assert (env.nc, env.trial_limit) == (7, 20) and type(env.nc) is int
    path = tmp_path / "2x2.txt"
    path.write_text("maze x\nS .\n. G\n")
    assert SixMazeEnv(mazes=bytes(path)).observation_space.n == 4


def test_a_maze_file_of_another_size(tmp_path):
    path = tmp_path / "4x4.txt"
    path.write_text("maze x\nS . . .\n. # . .\n. . . .\n. . . G\n")
    env = SixMazeEnv(nc=50, mazes=path)
    assert env.observation_space.n == 16
    obs, info = env.reset(seed=0)
    assert obs == 0 and info["maze"] == "x"
    # right along the top row, then down the right column: 6 steps to the goal
    for a in (3, 3, 3, 1, 1):
        assert not env.step(a)[2]
    obs, reward, terminated, truncated, info = env.step(1)
    assert (obs, reward, terminated, info["final_obs"]) == (0, 1.0, True, 15)


def test_model_package_does_not_import_gymnasium():
    code = "import sys, model; assert 'gymnasium' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)
