"""The hardware's command lines (``python -m sim``, the fast path, ``sim.rtl_fig4``,
``flow.synth``, ``make sim``) with maze files of other sizes, and bad input: each refused
with one ``error:`` line and exit code 2."""

import json
import os
import subprocess
import sys

import pytest

from cli_support import ROOT, four, refused  # noqa: F401 (four: a fixture)
from model.trace import read_trace
from sim.__main__ import main as sim_main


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
            "sim.regress": "pool"}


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
        (["--scheduler", "nowhere"], ["argument --scheduler: 'nowhere': give local or a "
                                      "scheduler's address"]),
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
        (["--scheduler", "host:0"], ["argument --scheduler: 'host:0': give local or a "
                                     "scheduler's address", "port 1 to 65535"]),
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


def test_the_summary_counts_one_rp_as_one():
    from sim.__main__ import summary_lines
    s = {"learner": "rp", "nc": 250, "seed": 1, "steps": 400, "simulator": "icarus",
         "mismatches": 0, "testbench_error": None, "total_reward": 12, "cycles": 420,
         "wall_s": 1.0, "steps_per_s": 400, "build_s": 0}
    for rps, text in ((0, "0 RPs"), (1, "1 RP,"), (2, "2 RPs")):
        assert f", {text}" in summary_lines({**s, "rps": rps}, "build/sim", ["summary.json"])
