"""The LSI flow's stages and options (:mod:`flow.asic.project`, the command line): the
design's placement density, the router's script, which qflow stops go on, a stage's
progress, the packages it needs. No tool runs: qflow is a stand-in where one is needed."""

import json
import os
from pathlib import Path

import pytest

from flow.asic import __main__ as cli
from flow.asic import reports, tools
from flow.asic.run import power_window


@pytest.mark.parametrize("args, message", [
    (["--design", "core", "--set", "q_width=1"], "q_width"),
    (["--design", "core", "--density", "5"], "--density 5"),
    (["--design", "core", "--out", "/proc/x/y"], "cannot"),
    (["--design", "core", "--steps", "3000", "--routed-steps", "4000"], "--routed-steps 4000"),
])
def test_cli_refuses_bad_input(args, message, capsys, monkeypatch):
    monkeypatch.setattr(cli, "run", lambda *a, **k: pytest.fail("the flow ran"))
    assert cli.main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and message in err[0]


def test_the_placement_density_and_seed_are_the_designs_unless_given(monkeypatch, capsys):
    from flow.asic.designs import DESIGNS
    seen = []

    def fake_run(design, *a, place=None, **k):
        seen.append((design, place.density, place.seed))
        raise tools.FlowError("stopped here")
    monkeypatch.setattr(cli, "run", fake_run)
    for design in ("core-small", "lfsr"):
        assert cli.main(["--design", design]) == 2
    assert cli.main(["--design", "core-small", "--density", "0.5", "--seed", "7"]) == 2
    capsys.readouterr()
    # the paper-sized core's own (at 0.5 and 0.35 the router took hours), the others' 0.6
    assert seen == [("core-small", 0.28, 3), ("lfsr", 0.6, 12345),
                    ("core-small", 0.5, 7)]
    assert DESIGNS["lfsr"].density == 0.6


def test_drc_errors_and_an_lvs_mismatch_do_not_stop_the_flow_other_failures_do(
        tmp_path, monkeypatch):
    from flow.asic.project import run_stage
    # a qflow that prints what qflow 1.3.17's drc.sh prints on the paper-sized core, and
    # exits 1 as it does
    fake = tmp_path / "bin" / "qflow"
    fake.parent.mkdir()
    fake.write_text("#!/bin/sh\nprintf \"$QFLOW_SAYS\"\nexit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{fake.parent}:{os.environ['PATH']}")
    (tmp_path / "log").mkdir()
    said = []
    monkeypatch.setenv("QFLOW_SAYS", "drc = 5\nDRC failure:  There are 5 DRC errors in the "
                       "layout.\nPremature exit.\n")
    _, reused = run_stage(tmp_path, "top", "drc", "k1", progress=said.append)
    assert not reused and json.loads((tmp_path / "drc.done").read_text())["key"] == "k1"
    assert any("There are 5 DRC errors" in line for line in said)
    with pytest.raises(tools.FlowError, match="qflow lvs failed"):
        run_stage(tmp_path, "top", "lvs", "k2", progress=said.append)
    # and an LVS mismatch, as 1.3.17 said it on the same layout (19 errors)
    lvs_says = ("Total errors = 19\nDesign fails LVS with 19 errors.\n"
                "See lvs.log and comp.out for error details.\n")
    monkeypatch.setenv("QFLOW_SAYS", lvs_says)
    _, reused = run_stage(tmp_path, "top", "lvs", "k2", progress=said.append)
    assert not reused and (tmp_path / "lvs.done").exists()
    assert reports.lvs_errors(lvs_says) == 19 and reports.lvs_errors("Circuits match") == 0
    monkeypatch.setenv("QFLOW_SAYS", "magic: no such cell\nPremature exit.\n")
    with pytest.raises(tools.FlowError, match="qflow drc failed"):
        run_stage(tmp_path, "top", "drc", "k3", progress=said.append)
    assert not (tmp_path / "drc.done").exists()


def test_the_power_window_lies_in_the_routed_run():
    assert power_window(20_000) == (2_000, 3_999)
    assert power_window(20_000, 4_000) == (2_000, 3_999)
    assert power_window(20_000, 3_000) == (300, 599)
    assert power_window(2_000, 2_000) == (200, 399)


def test_the_router_script_takes_the_via_stack_and_stage3_and_they_key_the_routing_only(
        tmp_path):
    from flow.asic.project import PlaceOptions, TECH_VIA_STACK, set_router_script
    cfg = tmp_path / "top.cfg"
    # as qflow's placement writes it for these cells
    script = ("read_lef x.lef\nvia stack 1\nvdd vdd\nread_def top.def\n"
              "qrouter::standard_route top_route.def false\nquit\n")
    cfg.write_text(script)
    set_router_script(tmp_path, "top", PlaceOptions(via_stack=3))
    assert cfg.read_text() == script.replace("stack 1", "stack 3").replace(
        "def false", "def false true")
    set_router_script(tmp_path, "top", PlaceOptions(stage3=True))     # and back
    assert cfg.read_text() == script.replace("def false", "def false false")
    default, stacked = PlaceOptions(), PlaceOptions(via_stack=2)
    cleaned = PlaceOptions(stage3=True)
    assert default.via_stack == TECH_VIA_STACK and not default.stage3
    assert default.route_dict() == {**default.as_dict(), "stage3": False}
    assert stacked.as_dict() == cleaned.as_dict() == default.as_dict()  # the same placement
    assert stacked.route_dict() == {**default.as_dict(), "stage3": False, "via_stack": 2}
    assert cleaned.route_dict() == {**default.as_dict(), "stage3": True}
    cfg.write_text("read_lef x.lef\nqrouter::standard_route top_route.def false\n")
    with pytest.raises(tools.FlowError, match="no 'via stack' line"):
        set_router_script(tmp_path, "top", default)
    cfg.write_text("read_lef x.lef\nvia stack 1\n")
    with pytest.raises(tools.FlowError, match="no 'qrouter::standard_route' line"):
        set_router_script(tmp_path, "top", default)


def test_a_running_stage_says_how_far_it_is(tmp_path):
    from flow.asic.project import progress_line
    log = tmp_path / "route.log"
    log.write_text("*** Running stage1 routing with defaults\nNets remaining: 22183\n"
                   "Finished routing net clk_bF$buf63\nNets remaining: 21953\n"
                   "Finished routing net _1234_\n")
    assert progress_line(log) == "Nets remaining: 21953"
    plain = tmp_path / "synth.log"
    plain.write_text("Running yosys\n\nRunning abc\n\n")
    assert progress_line(plain) == "Running abc"      # nothing telling: the last line
    assert progress_line(tmp_path / "none.log") is None


def test_missing_packages_without_root_name_the_command(monkeypatch):
    monkeypatch.setattr(tools, "missing_packages", lambda: ["qflow", "opensta"])
    monkeypatch.setattr(tools.os, "geteuid", lambda: 1000)
    with pytest.raises(tools.FlowError, match="apt-get install -y qflow opensta"):
        tools.ensure_packages(progress=lambda text: None)


def test_the_gds_stage_may_run_after_drc_errors_the_flow_counted(tmp_path):
    from flow.asic.project import go_on_after_drc_errors
    log = tmp_path / "log" / "drc.log"
    log.parent.mkdir()
    # qflow 1.3.17's drc.log on the paper-sized core: gdsii.sh refuses on its last line
    stopped = ("drc = 5\nDRC failure:  There are 5 DRC errors in the layout.\n"
               "Premature exit.\nSynthesis flow stopped due to error condition.\n")
    log.write_text(stopped)
    go_on_after_drc_errors(tmp_path)
    lines = log.read_text().splitlines()
    assert log.read_text().startswith(stopped) and "error condition" not in lines[-1]
    go_on_after_drc_errors(tmp_path)                    # once is enough
    assert log.read_text().splitlines() == lines
    clean = "drc = 0\nDRC checking script ended\n"
    log.write_text(clean)
    go_on_after_drc_errors(tmp_path)
    assert log.read_text() == clean


def test_the_synthesized_run_beside_the_layout_runs_in_a_process_of_its_own(monkeypatch,
                                                                            tmp_path):
    import time
    from flow.asic import gate_level_runs

    def fake_run(folder, name, params, netlist, steps, progress):
        Path(folder, "ran").write_text(f"{name} {steps} {os.getpid()}")
        if steps == 13:
            raise tools.FlowError("the run failed")
        if steps == 99:
            time.sleep(60)
        return {"steps": steps, "mismatches": 0}
    monkeypatch.setattr(gate_level_runs, "gate_level_run", fake_run)
    seconds, summary = gate_level_runs.SynthesizedRunBeside(tmp_path, None, "n.v", 7).result()
    assert summary == {"steps": 7, "mismatches": 0} and seconds >= 0
    name, steps, pid = Path(tmp_path, "ran").read_text().split()
    assert (name, steps) == ("synthesized", "7") and int(pid) != os.getpid()
    # its error reaches the flow; a run the flow no longer needs is ended, not waited for
    with pytest.raises(tools.FlowError, match="the run failed"):
        gate_level_runs.SynthesizedRunBeside(tmp_path, None, "n.v", 13).result()
    beside = gate_level_runs.SynthesizedRunBeside(tmp_path, None, "n.v", 99)
    t = time.perf_counter()
    beside.stop()
    assert time.perf_counter() - t < 30
