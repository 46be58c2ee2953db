"""The command lines (``python -m model``, ``python -m sim``, ``make sim``) with maze files of
other sizes, and bad input: each refused with one ``error:`` line and exit code 2."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from model.__main__ import main as model_main
from model.trace import read_trace
from sim.__main__ import main as sim_main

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


# --- python -m model: other grids ---------------------------------------------------------

def test_run_takes_the_grid_from_the_maze_file(four, tmp_path, capsys):
    trace = tmp_path / "t.tsv"
    assert model_main(["run", "--mazes", str(four), "--steps", "400", "--nc", "100",
                       "--trace", str(trace)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["steps"] == 400 and summary["oracle_reward"] > 0
    records = read_trace(trace)
    assert len(records) == 400
    assert {r.maze for r in records} == {0, 1}
    assert all(0 <= r.state < 16 and 0 <= r.q_state < 16 for r in records)
    # the two starts: 0 in x, 3 in y
    assert records[0].state in (0, 3)


def test_fig3_and_fig4_run_in_the_file_s_world(four, tmp_path, capsys):
    out = tmp_path / "fig"
    assert model_main(["fig3", "--mazes", str(four), "--steps", "300", "--nc", "50",
                       "--out", str(out)]) == 0
    data = json.loads((out / "fig3.json").read_text())
    assert {m for _, m in data["switches"]} <= {0, 1}
    # the oracle knows the 4x4 shortest paths: 6 steps in either maze
    assert model_main(["fig4", "--mazes", str(four), "--steps", "200", "--seeds", "1",
                       "--workers", "1", "--out", str(out)]) == 0
    data = json.loads((out / "fig4.json").read_text())
    assert all(o >= 200 // 6 for o in data["oracle"])     # no trial is longer
    assert (out / "fig4.png").stat().st_size > 0


def test_detection_runs_in_the_file_s_world(four, capsys):
    assert model_main(["detection", "--mazes", str(four), "--steps", "500", "--nc", "100",
                       "--seeds", "2"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["seeds"] == 2 and data["switches_to_another_maze"] > 0


@pytest.mark.parametrize("command", ["run", "fig3", "fig4", "figures", "sensitivity", "mmrl",
                                     "detection"])
def test_every_command_with_a_world_reads_the_maze_file(command, tmp_path, capsys):
    bad = tmp_path / "bad.txt"
    bad.write_text("maze x\nS . .\n. # G\nmaze y\nS . .\n. # #\n. . G\n")
    code = model_main([command, "--mazes", str(bad), *(
        ["--out", str(tmp_path / "o")] if command not in ("run", "detection") else [])])
    refused(capsys, code, "bad.txt:7: maze 'y' has more than 2 rows",
            "maze 'y' must be 2x3, the size of the first maze, 'x'")


@pytest.mark.parametrize("sets, parts", [
    (["rows=4"], ["rows=4, cols=5: the default mazes are 5x5; give mazes of 4x5",
                  "--mazes FILE"]),
    (["rows=6", "cols=6"], ["rows=6, cols=6: the default mazes are 5x5"]),
])
def test_another_grid_without_a_maze_file_is_refused(sets, parts, capsys):
    argv = ["run", "--steps", "10"]
    for s in sets:
        argv += ["--set", s]
    refused(capsys, model_main(argv), *parts)


def test_a_grid_that_disagrees_with_the_maze_file_is_refused(four, capsys):
    refused(capsys, model_main(["run", "--mazes", str(four), "--set", "rows=5"]),
            "--set rows=5 disagrees with", "four.txt, whose mazes are 4x4")
    refused(capsys, model_main(["run", "--mazes", str(four), "--set", "cols=6"]),
            "--set cols=6 disagrees with")
    # agreeing is fine
    assert model_main(["run", "--mazes", str(four), "--set", "rows=4", "--steps", "10"]) == 0


def test_a_maze_file_of_a_grid_the_learner_cannot_take(tmp_path, capsys):
    path = tmp_path / "line.txt"
    path.write_text("maze x\nS . . . G\n")
    refused(capsys, model_main(["run", "--mazes", str(path)]),
            "line.txt: the mazes are 1x5; the learner takes grids of 2x2 to 16x16")


def test_memory_takes_any_grid_without_mazes(capsys):
    assert model_main(["memory", "--set", "rows=4", "--out", ""]) == 0
    assert "| q | Q-table | 80 |" in capsys.readouterr().out     # 4x5 states, 4 actions


# --- python -m model: bad input -----------------------------------------------------------

def test_binary_and_non_utf8_maze_files_are_named(tmp_path, capsys):
    path = tmp_path / "b.bin"
    path.write_bytes(b"\x7fELF\x02\x01\x01\x00\xd0\xff")
    refused(capsys, model_main(["run", "--mazes", str(path)]), "b.bin: not a text file")
    path.write_bytes(b"maze x\nS . G\x00\n")
    refused(capsys, model_main(["run", "--mazes", str(path)]), "b.bin: not a text file")
    refused(capsys, model_main(["run", "--mazes", str(tmp_path)]),
            "cannot read maze file", "Is a directory")


def test_an_unreachable_goal_names_the_file_the_maze_and_its_line(tmp_path, capsys):
    path = tmp_path / "u.txt"
    path.write_text(FOUR + "\nmaze z\nS . . .\n. . . .\n# # # #\n. . . G\n")
    refused(capsys, model_main(["run", "--mazes", str(path)]),
            "u.txt:14: maze 'z': the goal cannot be reached from the start")


@pytest.mark.parametrize("argv, parts", [
    (["run", "--learner", "mmrl"], ["learner 'mmrl' with mode='fixed'"]),
    (["run", "--set", "alpha=0.1"], ["alpha=0.1: not a multiple of 2**-8"]),
    (["run", "--set", "alpha=nan"], ["alpha=nan: must be a finite number"]),
    (["run", "--set", "nope=1"], ["'nope=1': expected NAME=VALUE"]),
    (["run", "--set", "rows=x"], ["rows='x': not a valid int"]),
    (["fig3", "--set", "trial_limit=0"], ["trial_limit=0: must be from 1 to 65535"]),
    (["memory", "--set", "rp_slots=99"], ["rp_slots=99: [N_max] must be from 0 to 64"]),
])
def test_bad_parameters_are_refused_by_name(argv, parts, tmp_path, capsys):
    if argv[0] in ("fig3", "memory"):
        argv = argv + ["--out", str(tmp_path / "o")]
    refused(capsys, model_main(argv), *parts)


@pytest.mark.parametrize("argv, part", [
    (["run", "--steps", "0"], "argument --steps: '0' is not a positive integer"),
    (["run", "--nc", "-1"], "argument --nc: '-1' is not a positive integer"),
    (["fig3", "--nc", "0"], "argument --nc: '0' is not a positive integer"),
    (["fig4", "--seeds", "0"], "argument --seeds: '0' is not a positive integer"),
    (["fig4", "--workers", "0"], "argument --workers: '0' is not a positive integer"),
    (["figures", "--seeds", "0"], "argument --seeds"),     # before Fig. 3 is run
    (["fig4", "--steps", "-5"], "argument --steps: '-5' is not a positive integer"),
    (["sensitivity", "--seeds", "0"], "argument --seeds"),
    (["mmrl", "--workers", "-1"], "argument --workers: '-1' is not a positive integer"),
    (["detection", "--seeds", "0"], "argument --seeds"),
    (["detection", "--steps", "x"], "argument --steps: 'x' is not a positive integer"),
])
def test_bad_counts_are_refused_before_any_work(argv, part, capsys):
    with pytest.raises(SystemExit) as e:
        model_main(argv)
    refused(capsys, e.value.code, part)


def test_the_library_refuses_bad_counts_too():
    from model.studies import experiments
    from model.params import ParamError
    with pytest.raises(ParamError, match="seeds=0: must be a positive integer"):
        experiments.fig4(seeds=0)
    with pytest.raises(ParamError, match="workers=0: must be a positive integer"):
        experiments.sweep(workers=0)
    with pytest.raises(ParamError, match="steps=0: must be a positive integer"):
        experiments.mmrl_modules(steps=0)
    with pytest.raises(ParamError, match="seeds=0: must be a positive integer"):
        experiments.detection_cost(seeds=0)


def test_outputs_that_cannot_be_written_are_refused_before_the_work(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    refused(capsys, model_main(["run", "--trace", str(blocker / "t.tsv")]),
            f"cannot write {blocker / 't.tsv'}: {blocker} is a file, not a folder")
    refused(capsys, model_main(["run", "--trace", str(tmp_path)]),
            f"cannot write {tmp_path}: it is a folder")
    for command in ("fig3", "fig4", "figures", "sensitivity", "mmrl", "memory"):
        refused(capsys, model_main([command, "--out", str(blocker / "o" / "p")]),
                f"cannot write {blocker / 'o' / 'p'}", f"{blocker} is a file, not a folder")


def test_no_traceback_from_a_real_process(tmp_path):
    path = tmp_path / "b.bin"
    path.write_bytes(bytes(range(256)))
    for argv in (["run", "--mazes", str(path)], ["run", "--trace", "/proc/none/t.tsv"],
                 ["run", "--set", "rows=6", "--set", "cols=6"]):
        p = subprocess.run([sys.executable, "-m", "model", *argv], cwd=ROOT,
                           capture_output=True, text=True)
        assert p.returncode == 2, p.stderr
        assert p.stderr.startswith("error: ") and "Traceback" not in p.stderr
        assert len(p.stderr.strip().splitlines()) == 1, p.stderr


# --- python -m sim: refused before any build ----------------------------------------------

@pytest.mark.parametrize("argv, parts", [
    (["--set", "alpha=0.1"], ["alpha=0.1: not a multiple of 2**-8"]),
    (["--set", "rp_slots=0"], ["rp_slots=0"]),
    (["--set", "rows=4"], ["rows=4, cols=5: the default mazes are 5x5", "--mazes FILE"]),
    (["--set", "rows=6", "--set", "cols=6"], ["rows=6, cols=6: the default mazes are 5x5"]),
    (["--corrupt-step", "200", "--steps", "200"], ["--corrupt-step 200: must be a step of "
                                                   "the run, 0 to 199"]),
    (["--bad-state-at", "-1"], ["--bad-state-at -1: must be a step of the run"]),
    (["--nc", "0"], ["nc=0: must be a positive integer"]),
])
def test_sim_refuses_bad_options(argv, parts, tmp_path, capsys):
    refused(capsys, sim_main(argv + ["--out", str(tmp_path / "o")]), *parts)


def test_sim_refuses_bad_maze_files(four, tmp_path, capsys):
    out = ["--out", str(tmp_path / "o")]
    refused(capsys, sim_main(["--mazes", str(four), "--set", "cols=5", *out]),
            "--set cols=5 disagrees with", "whose mazes are 4x4")
    path = tmp_path / "b.bin"
    path.write_bytes(b"\xff\xfe")
    refused(capsys, sim_main(["--mazes", str(path), *out]), "b.bin: not a text file")
    path = tmp_path / "u.txt"
    path.write_text("maze x\nS #\n# G\n")
    refused(capsys, sim_main(["--mazes", str(path), *out]),
            "u.txt:1: maze 'x': the goal cannot be reached")
    refused(capsys, sim_main(["--mazes", str(tmp_path / "none.txt"), *out]),
            "cannot read maze file")


def test_sim_checks_the_simulator_from_the_environment(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("SIM", "modelsim")
    refused(capsys, sim_main(["--steps", "10", "--out", str(tmp_path / "o")]),
            "SIM=modelsim: must be one of verilator, icarus")


def test_sim_refuses_options_a_config_file_replaces(tmp_path, capsys):
    from sim.config import CosimConfig
    path = tmp_path / "c.json"
    CosimConfig(steps=50).write(path)
    refused(capsys, sim_main(["--config", str(path), "--steps", "10", "--seed", "3"]),
            "--seed, --steps: not with --config")
    path.write_text(json.dumps({"format": "rp-brain cosimulation config 1",
                                "config": {"params": [1]}}))
    refused(capsys, sim_main(["--config", str(path)]), "c.json:")
    path.write_text(json.dumps({"format": "rp-brain cosimulation config 1",
                                "config": {"nc": 0}}))
    refused(capsys, sim_main(["--config", str(path)]), "c.json: nc=0: must be a positive")
    path.write_text(json.dumps({"format": "rp-brain cosimulation config 1",
                                "config": {"mazes": "maze x\nS G\n"}}))
    refused(capsys, sim_main(["--config", str(path)]), "c.json: ", "mazes:2: row has 2 cells")


def test_sim_refuses_an_output_folder_it_cannot_write(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    refused(capsys, sim_main(["--out", str(blocker / "o")]), "cannot write")


def test_sim_runs_a_4x4_maze_file_on_icarus(four, tmp_path, capsys):
    out = tmp_path / "o"
    assert sim_main(["--sim", "icarus", "--steps", "150", "--nc", "40", "--mazes", str(four),
                     "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["mismatches"] == 0 and summary["steps"] == 150
    records = read_trace(out / "trace_model.tsv")
    assert {r.maze for r in records} == {0, 1}
    assert all(r.state < 16 for r in records)


# --- python -m sim.fastpath, python -m sim.rtl_fig4, python -m flow.synth, python -m sim.regress

#: The modules of the command lines that build hardware, and what each would start: the
#: refusals below must come before it (a stand-in that fails the test takes its place).
HARDWARE = {"sim.fastpath": "build", "sim.rtl_fig4": "sweep", "flow.synth": "run",
            "sim.regress": "ProcessPoolExecutor"}


def hardware_main(module, monkeypatch):
    """The ``main`` of ``module`` (one of :data:`HARDWARE`), with what would start a build
    or a simulation replaced by a stand-in that fails the test."""
    import importlib
    mod = importlib.import_module(module)

    def started(*args, **kwargs):
        raise AssertionError(f"{module}: {HARDWARE[module]} was started")
    monkeypatch.setattr(mod, HARDWARE[module], started)

    def main(argv):
        try:
            return mod.main(argv)
        except SystemExit as e:         # argparse's refusals
            return e.code
    return main


@pytest.fixture
def files(tmp_path, four):
    """Maze files and paths that must be refused, by name."""
    (tmp_path / "b.bin").write_bytes(b"\x7fELF\x02\x01\x01\x00\xd0\xff")
    (tmp_path / "short.txt").write_text("maze x\nS . .\n. # G\nmaze y\nS #\n")
    (tmp_path / "many.txt").write_text("".join(f"maze m{i}\nS .\n. G\n" for i in range(33)))
    (tmp_path / "blocker").write_text("")
    return {"four": str(four), "tmp": str(tmp_path), **{
        name.split(".")[0]: str(tmp_path / name)
        for name in ("b.bin", "short.txt", "many.txt", "blocker")}}


#: (argv, parts of the error line) for every command with a world
WORLD_REFUSALS = [
    (["--set", "alpha=0.1"], ["alpha=0.1: not a multiple of 2**-8"]),
    (["--set", "rp_slots=0"], ["rp_slots=0: the core needs at least one RP slot"]),
    (["--set", "nope=1"], ["'nope=1': expected NAME=VALUE"]),
    (["--set", "q_width=x"], ["q_width='x': not a valid int"]),
    (["--set", "rows=4"], ["rows=4, cols=5: the default mazes are 5x5", "--mazes FILE"]),
    (["--mazes", "{four}", "--set", "cols=5"], ["--set cols=5 disagrees with",
                                                "four.txt, whose mazes are 4x4"]),
    (["--mazes", "{tmp}/none.txt"], ["cannot read maze file", "none.txt"]),
    (["--mazes", "{tmp}"], ["cannot read maze file", "Is a directory"]),
    (["--mazes", "{b}"], ["b.bin: not a text file"]),
    (["--mazes", "{short}"], ["short.txt:5: row has 2 cells, expected 3"]),
    (["--mazes", "{many}"], ["mazes: 33 mazes, but the trace's maze field names at most 32"]),
]

REFUSALS = {
    "sim.fastpath": WORLD_REFUSALS + [
        (["--steps", "0"], ["argument --steps: '0' is not a positive integer"]),
        (["--nc", "0"], ["argument --nc: '0' is not an integer from 1 to 2**32 - 1"]),
        (["--nc", str(2**32)], ["argument --nc: '4294967296' is not an integer from 1"]),
        (["--seed", "x"], ["argument --seed: invalid int value: 'x'"]),
        (["--learner", "mmrl"], ["argument --learner: invalid choice: 'mmrl'"]),
        (["--trace", "{blocker}/t.trace"], ["cannot write", "blocker is a file, not a folder"]),
        (["--trace", "{tmp}"], ["cannot write", "it is a folder"]),
        (["--trace", "{tmp}/a b.trace"], ["a b.trace", "no blanks, quotes or backslashes"]),
        (["--bogus"], ["unrecognized arguments: --bogus (see python -m sim.fastpath --help)"]),
    ],
    "sim.rtl_fig4": WORLD_REFUSALS + [
        (["--seeds", "0"], ["argument --seeds: '0' is not a positive integer"]),
        (["--steps", "-1"], ["argument --steps: '-1' is not a positive integer"]),
        (["--jobs", "0"], ["argument --jobs: '0' is not a positive integer"]),
        (["--nc", "100", "0"], ["argument --nc: '0' is not an integer from 1 to 2**32 - 1"]),
        (["--nc", "100", "100"], ["--nc 100 100: each at most once"]),
        (["--learners", "q", "q"], ["--learners q q: each at most once"]),
        (["--learners", "mmrl"], ["argument --learners: invalid choice: 'mmrl'"]),
        (["--out", "{blocker}/o"], ["cannot write", "blocker is a file, not a folder"]),
    ],
    "flow.synth": WORLD_REFUSALS + [
        (["--jobs", "0"], ["argument --jobs: '0' is not a positive integer"]),
        (["--nc", "0"], ["argument --nc: '0' is not a positive integer"]),
        (["--design", "cpu"], ["argument --design: invalid choice: 'cpu'"]),
        (["--target", "gates", "--target", "xc7"], ["argument --target: invalid choice"]),
        (["--out", "{blocker}/o"], ["cannot write", "blocker is a file, not a folder"]),
    ],
    "sim.regress": [
        (["--n", "0"], ["argument --n: '0' is not a positive integer"]),
        (["--jobs", "-2"], ["argument --jobs: '-2' is not a positive integer"]),
        (["--shrink-budget", "-1"], ["argument --shrink-budget: '-1' is not an integer 0"]),
        (["--inject", "3"], ["argument --inject: '3' is not CONFIG:STEP"]),
        (["--inject", "1:2:3"], ["argument --inject: '1:2:3' is not CONFIG:STEP"]),
        (["--inject", "a:b"], ["argument --inject: 'a:b' is not CONFIG:STEP"]),
        (["--inject", "1:2", "--inject", "1:3"], ["each configuration at most once"]),
        (["--inject", "1000:3"], ["--inject 1000:3: there is no configuration 1000 (the 1000 "
                                  "configurations are 0 to 999)"]),
        (["--n", "2", "--inject", "1:99999"], ["--inject 1:99999: configuration 1 runs",
                                               "steps, so STEP must be 0 to"]),
        (["--out", "{blocker}/o"], ["cannot write", "blocker is a file, not a folder"]),
    ],
}


@pytest.mark.parametrize("module, argv, parts", [
    (module, argv, parts) for module, cases in REFUSALS.items() for argv, parts in cases])
def test_hardware_commands_refuse_bad_input_before_any_build(module, argv, parts, files,
                                                            monkeypatch, capsys):
    argv = [a.format(**files) for a in argv]
    if "--out" not in argv and module != "sim.fastpath":
        argv += ["--out", os.path.join(files["tmp"], "out")]
    refused(capsys, hardware_main(module, monkeypatch)(argv),
            *(p.format(**files) for p in parts))


@pytest.mark.parametrize("module, argv", [
    ("sim.fastpath", ["--set", "rp_slots=0"]),
    ("sim.fastpath", ["--mazes", "{b}"]),
    ("sim.rtl_fig4", ["--set", "rp_slots=0"]),
    ("sim.rtl_fig4", ["--mazes", "{b}", "--out", "{tmp}/o"]),
    ("flow.synth", ["--jobs", "0", "--out", "{tmp}/o"]),
    ("flow.synth", ["--mazes", "{b}", "--out", "{tmp}/o"]),
    ("sim.regress", ["--out", "{blocker}/o"]),
])
def test_hardware_commands_give_no_traceback_from_a_real_process(module, argv, files):
    p = subprocess.run([sys.executable, "-m", module, *(a.format(**files) for a in argv)],
                       cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert p.returncode == 2, p.stderr
    assert p.stderr.startswith("error: ") and "Traceback" not in p.stderr, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr


@pytest.mark.parametrize("module, option, text", [
    ("sim.fastpath", "--nc", "(default: 1000)"),
    ("sim.fastpath", "--steps", "(default: 20000)"),
    ("sim.fastpath", "--mazes", "(default: the six 5x5 mazes)"),
    ("sim.rtl_fig4", "--seeds", "(default: 20)"),
    ("sim.rtl_fig4", "--nc", "(default: 100 250 500 1000 2000 5000 10000)"),
    ("sim.rtl_fig4", "--mazes", "the grid size comes from it"),
    ("flow.synth", "--jobs", "(default: 2)"),
    ("flow.synth", "--mazes", "the grid size of both designs comes from it"),
    ("sim.regress", "--shrink-budget", "(default: 40; 0: do not shrink)"),
    ("sim.regress", "--out", "(default: build/regress)"),
])
def test_hardware_commands_help_shows_options_and_defaults(module, option, text, monkeypatch,
                                                           capsys):
    assert hardware_main(module, monkeypatch)(["--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert f" {option} " in out and text in out, (option, out)


#: test_fastpath.py's small closed loop: its build is shared (the same key).
SMALL_SETS = ["--set", "trial_limit=12", "--set", "success_run=2", "--set", "rp_slots=2"]


@pytest.fixture
def small_loop(tmp_path, monkeypatch):
    """A 2x3 maze file; the native builds of this test without C++ optimisation."""
    from sim import fastpath
    monkeypatch.setattr(fastpath, "MAKE_VARS", fastpath.QUICK_MAKE_VARS)
    from sim.regress_draw import maze_text
    from test_fastpath import MAZES
    path = tmp_path / "small.txt"
    path.write_text(maze_text(MAZES))
    return path


def test_fastpath_runs_in_the_maze_file_s_world(small_loop, tmp_path, capsys):
    from sim import fastpath
    from sim.tracefile import read_trace as read_native_trace
    from model.trace import FIELD_NAMES
    trace = tmp_path / "run.trace"
    code = fastpath.main(["--mazes", str(small_loop), *SMALL_SETS, "--learner", "rp",
                          "--nc", "30", "--steps", "900", "--seed", "3", "--trace", str(trace)])
    captured = capsys.readouterr()
    if code == 1 and "verilator is not on the PATH" in captured.err:
        pytest.skip(captured.err)       # no Verilator package: the environment, not the code
    assert code == 0, captured.err
    result = json.loads(captured.out)
    assert result["mismatch"] is None and result["steps"] == 900
    assert result["reward"] == result["model_reward"] > 0
    header, records = read_native_trace(trace)
    assert header["steps"] == 900
    assert set(records[:, FIELD_NAMES.index("maze")]) == {0, 1, 2}
    assert records[:, FIELD_NAMES.index("state")].max() < 6


def test_rtl_fig4_runs_in_the_maze_file_s_world(small_loop, tmp_path, capsys):
    from sim import rtl_fig4
    out = tmp_path / "rf4"
    code = rtl_fig4.main(["--mazes", str(small_loop), *SMALL_SETS, "--seeds", "2",
                          "--steps", "300", "--nc", "7", "50", "--learners", "q", "rp",
                          "--jobs", "2", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["runs"], summary["mismatches"]) == (8, 0)
    made = summary["manifest"]
    assert made["mazes"] == str(small_loop) and made["overrides"] == SMALL_SETS[1::2]
    assert (made["params"]["rows"], made["params"]["cols"]) == (2, 3)
    assert made["command"].startswith("python -m sim.rtl_fig4 --mazes")
    assert (out / "fig4_rtl.png").stat().st_size > 0


def test_synth_takes_the_grid_and_the_closed_loop_s_mazes_from_the_file(small_loop,
                                                                        monkeypatch):
    from flow import synth
    from flow.synth_harness import design_verilog
    from model.maze import parse_mazes
    from model.params import Params, ParamError
    calls = []
    monkeypatch.setattr(synth, "run", lambda *args, **kwargs: calls.append((args, kwargs))
                        or [])
    out = str(small_loop.parent / "synth")
    assert synth.main(["--mazes", str(small_loop), "--target", "gates", "--out", out]) == 0
    (args, kwargs), = calls
    assert args[1:3] == (("core", "closed_loop", "multi_loop"), ("gates",))
    params = args[3]
    assert (params.rows, params.cols) == (2, 3)
    assert [m.name for m in kwargs["mazes"]] == ["a", "b", "c"]
    assert kwargs["maze_file"] == str(small_loop)
    # the core alone has no world: another grid needs no maze file
    assert synth.main(["--design", "core", "--set", "rows=4", "--out", out]) == 0
    assert calls[-1][0][3].rows == 4 and calls[-1][1]["mazes"] is None
    # the mazes reach the closed loop in its harness (33 are more than it takes)
    many = parse_mazes("".join(f"maze m{i}\nS .\n. G\n" for i in range(33)))
    with pytest.raises(ParamError, match="33 mazes"):
        design_verilog("closed_loop", Params(rows=2, cols=2), nc=10, mazes=many)


def make_n(target, *assignments):
    """The last command ``make TARGET`` would run (``make -n``), its lines joined."""
    p = subprocess.run(["make", "-n", "-s", target, *assignments], cwd=ROOT,
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p.stdout.replace("\\\n", " ").strip().splitlines()[-1]


def test_make_rtl_fig4_and_synth_pass_the_maze_file():
    for target, module in (("rtl-fig4", "sim.rtl_fig4"), ("synth", "flow.synth")):
        line = make_n(target, "MAZES=m4.txt")
        assert f"-m {module} " in line and "--mazes m4.txt" in line
        assert "--mazes" not in make_n(target)
    assert "--jobs 3" in make_n("rtl-fig4", "JOBS=3", "MAZES=m4.txt")


# --- make sim -----------------------------------------------------------------------------

def make_sim(*assignments):
    """The command ``make sim`` would run (``make -n``), and make's exit code."""
    p = subprocess.run(["make", "-n", "-s", "sim", *assignments], cwd=ROOT,
                       capture_output=True, text=True, env={**os.environ, "SIM": ""})
    return p.returncode, (p.stdout.strip().splitlines() or [""])[-1], p.stderr


@pytest.mark.parametrize("assignments, on", [
    (("STALLS=0", "WAVES=0"), ()),
    (("STALLS=no", "WAVES=false"), ()),
    (("STALLS=1", "WAVES=0"), ("--stalls",)),
    (("STALLS=yes", "WAVES=true"), ("--stalls", "--waves")),
])
def test_make_sim_flags_are_on_for_1_yes_true_only(assignments, on):
    code, line, _ = make_sim(*assignments)
    assert code == 0 and "-m sim" in line
    for flag in ("--stalls", "--waves"):
        assert (flag in line.split()) == (flag in on), line


def test_make_sim_passes_the_maze_file_and_refuses_bad_flags():
    code, line, _ = make_sim("MAZES=m4.txt")
    assert code == 0 and "--mazes m4.txt" in line
    code, line, _ = make_sim("OUT=build/sim-2", "CONFIG=r.json")
    assert code == 0 and "--config r.json --out build/sim-2" in line
    code, _, err = make_sim("STALLS=on")
    assert code == 2 and "STALLS=on: must be 1, yes or true (on) or 0, no or false" in err


@pytest.mark.parametrize("main, argv, part", [
    (model_main, ["run", "--seed", "x"], "argument --seed: invalid int value: 'x' (see "
                                         "python -m model run --help)"),
    (model_main, ["bogus"], "argument command: invalid choice: 'bogus'"),
    (sim_main, ["--sim", "modelsim"], "argument --sim: invalid choice: 'modelsim'"),
    (sim_main, ["--steps", "many"], "argument --steps: invalid int value: 'many'"),
])
def test_a_malformed_command_line_is_one_error_line(main, argv, part, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    refused(capsys, e.value.code, part)


@pytest.mark.parametrize("setting,message", [
    ("rp_slots=0", "rp_slots=0: the core needs at least one RP slot"),
    ("alpha=0.1", "alpha=0.1: not a multiple of 2**-8")])
def test_synth_refuses_parameters_the_core_cannot_take(setting, message, tmp_path, capsys):
    from flow import synth
    assert synth.main(["--set", setting, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and len(err.splitlines()) == 1


# --- python -m model --help ---------------------------------------------------------------

def model_help(capsys, *argv):
    """The help text of ``python -m model ARGV --help``, its whitespace made single spaces
    (argparse wraps it to the terminal's width)."""
    with pytest.raises(SystemExit) as e:
        model_main([*argv, "--help"])
    assert e.value.code == 0
    return " ".join(capsys.readouterr().out.split())


def test_model_help_describes_the_tool_and_lists_every_command(capsys):
    text = model_help(capsys)
    assert "Command line" not in text and "``" not in text     # not the module's docstring
    assert "golden model of the module-based learning system of Ono, Sasaki and Iwata" in text
    for command in ("run", "fig3", "fig4", "figures", "memory", "sensitivity", "mmrl",
                    "detection"):
        assert f" {command} " in text and f"python -m model {command}" in text, command
    assert "K is rate_window" in text and "c_th corr_threshold" in text


def test_each_command_shows_only_its_own_options_with_true_texts(capsys):
    fig4 = model_help(capsys, "fig4")
    assert "Fig. 3" not in fig4 and "--nc" not in fig4 and "--seed " not in fig4
    assert "--seeds SEEDS seeds per learner and Nc (default: 100)" in fig4
    fig3 = model_help(capsys, "fig3")
    assert "Fig. 4" not in fig3 and "--seeds" not in fig3 and "--workers" not in fig3
    assert "--nc NC Nc: steps between maze changes (default: 1000)" in fig3
    figures = model_help(capsys, "figures")
    assert "--nc NC Nc of Fig. 3 (default: 1000)" in figures
    assert "--seed SEED seed of Fig. 3 (default: 0)" in figures
    assert "--seeds SEEDS seeds of Fig. 4 (default: 100)" in figures
    # MMRL and the memory table run in one arithmetic whatever --mode says: none offered
    for command in ("memory", "mmrl"):
        assert "--mode" not in model_help(capsys, command), command
    assert "--mazes" not in model_help(capsys, "memory")


@pytest.mark.parametrize("command", ["run", "fig3", "figures", "detection"])
def test_counts_show_their_defaults(command, capsys):
    text = model_help(capsys, command)
    assert "--nc NC Nc" in text and "(default: 1000)" in text
    assert "--steps STEPS" in text and "(default: 20000)" in text
    if command != "detection":
        assert "(default: 0)" in text           # the seed
    assert "(default: fixed)" in text
    assert "(default: None)" not in text


@pytest.mark.parametrize("command", ["run", "fig3", "fig4", "figures", "memory",
                                     "sensitivity", "mmrl", "detection"])
def test_set_help_names_each_parameter_with_its_symbol_and_default(command, capsys):
    from model.params import Params
    text = model_help(capsys, command)
    for entry in ("rate_window = 3 [K]", "rate_threshold = 0.5 [Rg]",
                  "visit_threshold = 3 [V]", "success_run = 10 [S]",
                  "corr_threshold = 0.6 [c_th]", "rp_slots = 8 [N_max]",
                  "rows, cols = 5, 5", "alpha = 0.125", "rounding = nearest"):
        assert entry in text, (command, entry)
    names = [f for f in Params().to_dict()]
    runs_mmrl = command not in ("sensitivity", "detection")
    for name in names:
        assert (name in text) == (runs_mmrl or not name.startswith("mmrl_")), name
    assert "mmrl_modules = 6 [M]" in text or not runs_mmrl


def test_every_parameter_has_a_description():
    from model.studies.experiments import param_docs
    from model.params import Params
    docs = param_docs()
    assert list(docs) == list(Params().to_dict())
    assert all(desc for _, desc in docs.values())
    assert {k: s for k, (s, _) in docs.items() if s} == {
        "rate_window": "K", "rate_threshold": "Rg", "success_run": "S",
        "visit_threshold": "V", "rp_slots": "N_max", "corr_threshold": "c_th",
        "mmrl_modules": "M", "mmrl_rho": "rho"}
