"""The golden model's command line (``python -m model``) with maze files of other sizes, its
help, and bad input: each refused with one ``error:`` line and exit code 2."""

import json
import subprocess
import sys

import pytest

from cli_support import FOUR, ROOT, four, refused  # noqa: F401 (four: a fixture)
from model.__main__ import main as model_main
from model.trace import read_trace
from sim.__main__ import main as sim_main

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
