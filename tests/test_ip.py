"""The core as IP (``make ip``, :mod:`flow.ip`): the files it writes, the AXI4-Stream wrapper
(Vivado's attributes, the padding, Verilator's lint), FuseSoC finding the core and running
its simulation target under Icarus through edalize, the wrapper under cocotbext-axi's
sources, sinks and monitor against the golden model, and the checked-in datasheet."""

import hashlib
import json
import re
import subprocess
import sys

import pytest

from eda.verilator import verilator_env
from flow import generate
from flow.ip import __main__ as ip_main
from flow.ip.axis import axis_ports, axis_wrapper, padded
from flow.ip.build import lint_wrapper
from flow.ip.datasheet import MEASURED, sections
from flow.ip.testbench import golden_run
from hdl.core.interface import trace_layout
from model import run
from model.params import Params
from sim.axis_run import axis_cosimulate

from cli_support import ROOT, refused

VLNV = "rp-robot-brain:ip:learner_core"


@pytest.fixture(scope="module")
def ip_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("ip")
    assert ip_main.main(["--out", str(out), "--steps", "600", "--lint"]) == 0
    return out


def _fusesoc(ip_dir, tmp_path, *args):
    config = tmp_path / "fusesoc.conf"
    config.write_text("")
    return subprocess.run([sys.executable, "-m", "fusesoc.main", "--config", str(config),
                           "--cores-root", str(ip_dir), *args], capture_output=True,
                          text=True, env=verilator_env(), cwd=tmp_path)


def test_make_ip_writes_every_file_with_a_manifest_of_their_hashes(ip_dir):
    made = json.loads((ip_dir / "manifest.json").read_text())
    expected = {"learner_core.v", "learner_core.ports.json", "learner_core_inst.v",
                "learner_core_axis.v", "learner_core.core", "learner_core.vlt",
                "datasheet.md", "sim/learner_core_icarus.v", "sim/learner_core_axis_tb.v", "sim/learner_core_tb.v",
                "sim/obs.hex", "sim/action.hex", "sim/trace.hex"}
    assert set(made["files"]) == expected
    for rel, digest in made["files"].items():
        assert hashlib.sha256((ip_dir / rel).read_bytes()).hexdigest() == digest, rel
    assert made["vlnv"] == f"{VLNV}:0.1.0" and made["sim_run"]["steps"] == 600
    # the core is flow.generate's, byte for byte
    assert (ip_dir / "learner_core.v").read_text() == generate.core_verilog(Params())


def test_a_bad_set_is_one_error_line(tmp_path, capsys):
    refused(capsys, ip_main.main(["--out", str(tmp_path), "--set", "rows=99"]), "rows=99")
    refused(capsys, ip_main.main(["--out", str(tmp_path), "--set", "rp_slots=0"]), "rp_slots")
    refused(capsys, ip_main.main(["--out", str(tmp_path), "--steps", "0"]), "--steps")
    assert not list(tmp_path.iterdir())


def test_the_wrapper_names_its_streams_for_vivado_and_pads_them_to_bytes():
    p = Params(rp_slots=3, rows=3, cols=3)      # trace 86 bits, obs 6
    pmap = generate.build(p).port_map
    text = axis_wrapper(pmap)
    ports = {q["name"]: q for q in axis_ports(pmap)}
    trace_bits = trace_layout(p).size
    assert trace_bits == 86
    assert ports["m_axis_trace_tdata"]["width"] == padded(trace_bits) == 88
    assert ports["s_axis_obs_tdata"]["width"] == 8 and ports["m_axis_action_tdata"]["width"] == 8
    for bus in ("s_axis_obs", "m_axis_action", "m_axis_trace"):
        for sig in ("TDATA", "TVALID", "TREADY"):
            assert f'X_INTERFACE_INFO = "xilinx.com:interface:axis:1.0 {bus} {sig}"' in text
    tdata_bytes = re.findall(r"TDATA_NUM_BYTES (\d+)", text)
    assert tdata_bytes == ["1", "1", "11"]
    assert "ASSOCIATED_BUSIF s_axis_obs:m_axis_action:m_axis_trace" in text
    assert 'POLARITY ACTIVE_LOW' in text
    assert "assign m_axis_trace_tdata = {2'b0, m_axis_trace_payload};" in text


def test_the_wrapper_lints_clean_with_verilator_wall(tmp_path):
    for p in (Params(), Params(rows=3, cols=4, rp_slots=5, q_width=16, q_frac=14)):
        out = generate.build(p)
        (tmp_path / "learner_core.v").write_text(out.verilog)
        (tmp_path / "learner_core_axis.v").write_text(axis_wrapper(out.port_map))
        assert lint_wrapper(tmp_path / "learner_core.v", tmp_path / "learner_core_axis.v",
                            "learner_core_axis") == 0
    # and a fault in it is caught: an input it does not use
    (tmp_path / "learner_core_axis.v").write_text(axis_wrapper(out.port_map).replace(
        "module learner_core_axis (", "module learner_core_axis (\n    input wire spare,"))
    assert lint_wrapper(tmp_path / "learner_core.v", tmp_path / "learner_core_axis.v",
                        "learner_core_axis") != 0


def test_the_plain_verilog_testbench_of_the_bare_core_passes_under_icarus(ip_dir, tmp_path):
    # README "Integrating the core", plain Verilog: the core alone, no wrapper, no FuseSoC
    vvp = tmp_path / "core_tb.vvp"
    subprocess.run(["iverilog", "-g2012", "-o", str(vvp), "-s", "learner_core_tb",
                    "sim/learner_core_icarus.v", "sim/learner_core_tb.v"], cwd=ip_dir,
                   check=True)
    r = subprocess.run(["vvp", "-n", str(vvp)], cwd=ip_dir / "sim", capture_output=True,
                       text=True)
    assert "PASS: 600 steps, every action and trace record bit-exact" in r.stdout, r.stdout


def test_the_axis_run_command_prints_its_figures(tmp_path, capsys):
    from sim.axis_run import main
    assert main(["--steps", "200", "--out", str(tmp_path)]) == 0
    assert "200 steps through the AXI4-Stream wrapper" in capsys.readouterr().out
    refused(capsys, main(["--set", "rp_slots=0", "--out", str(tmp_path)]), "rp_slots")


def test_fusesoc_finds_the_core_and_its_targets(ip_dir, tmp_path):
    r = _fusesoc(ip_dir, tmp_path, "core-info", VLNV)
    assert r.returncode == 0, r.stderr
    assert f"Name:        {VLNV}:0.1.0" in r.stdout
    assert {"default", "sim", "lint"} <= set(re.findall(r"^(\w+)\s*:", r.stdout, re.M))


def test_fusesoc_runs_the_simulation_target_under_icarus_against_the_model(ip_dir, tmp_path):
    # the testbench's expected words are the golden model's run, independently made here
    obs, actions, records = golden_run(Params(), "rp", 1000, 0, 600)
    assert (ip_dir / "sim/trace.hex").read_text().split() == [f"{w:024x}" for w in records]
    assert (ip_dir / "sim/action.hex").read_text().split() == [f"{w:02x}" for w in actions]
    r = _fusesoc(ip_dir, tmp_path, "run", "--build-root", str(tmp_path / "b"), "--target",
                 "sim", VLNV)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "PASS: 600 steps, every action and trace record bit-exact" in r.stdout
    assert "FAIL" not in r.stdout


def test_the_simulation_target_fails_on_a_record_that_is_not_the_models(ip_dir, tmp_path):
    broken = tmp_path / "ip"
    subprocess.run(["cp", "-r", str(ip_dir), str(broken)], check=True)
    words = (broken / "sim/trace.hex").read_text().split()
    words[417] = f"{int(words[417], 16) ^ (1 << 60):024x}"      # q_value's lowest bit
    (broken / "sim/trace.hex").write_text("\n".join(words) + "\n")
    r = _fusesoc(broken, tmp_path, "run", "--build-root", str(tmp_path / "b"), "--target",
                 "sim", VLNV)
    assert "FAIL: step 417: the trace record differs from the model's" in r.stdout, r.stdout
    assert "PASS" not in r.stdout


def test_fusesoc_lint_target_is_clean(ip_dir, tmp_path):
    r = _fusesoc(ip_dir, tmp_path, "run", "--build-root", str(tmp_path / "b"), "--target",
                 "lint", VLNV)
    assert r.returncode == 0, r.stdout + r.stderr
    vc = next((tmp_path / "b").rglob("*.vc")).read_text().split()
    assert "--lint-only" in vc and "-Wall" in vc


def test_the_wrapper_under_cocotbext_axi_with_pauses_is_the_models_run(tmp_path, tier):
    steps = tier.pick(quick=3000, long=20000)
    s = axis_cosimulate(Params(), tmp_path, steps, "rp", 1000, 0, pause_seed=3)
    assert (s["mismatches"], s["steps"], s["observations_taken"]) == (0, steps, steps), \
        s["first_mismatch"]
    model = run("rp", 1000, 0, steps)
    assert s["total_reward"] == model.total_reward


def test_aresetn_in_the_middle_of_a_run_starts_a_new_one(tmp_path):
    # the records a reset drops are the old run's last ones; the new run is the model's own
    s = axis_cosimulate(Params(), tmp_path, 1500, "rp", 1000, 0, pause_seed=4,
                        reset_after=700)
    assert s["mismatches"] == 0, s["first_mismatch"]
    first, second = s["runs"]
    assert 700 - 2 <= first <= 700 and second == 800


def test_the_cocotbext_axi_bench_fails_on_a_corrupted_model_record(tmp_path):
    s = axis_cosimulate(Params(), tmp_path, 400, "rp", 1000, 0, corrupt_step=123)
    assert s["mismatches"] == 1
    assert s["first_mismatch"].startswith("first mismatch at step 123, field q_value")


def test_the_checked_in_datasheet_is_the_generators(ip_dir):
    """Every section but the measured ones is the sources' own, for the default core."""
    checked_in = (ROOT / "docs" / "datasheet.md").read_text()
    made = json.loads((ip_dir / "manifest.json").read_text())
    out = generate.build(Params(), command="python -m flow.ip")
    for heading, body in sections(Params(), out.port_map, out.verilog, {}, made["vlnv"]):
        if heading in MEASURED:
            assert f"## {heading}\n" in checked_in
            continue
        assert f"## {heading}\n\n{body}\n" in checked_in, heading


def _make_n(*assignments):
    p = subprocess.run(["make", "-n", "-s", "ip", *assignments], cwd=ROOT, capture_output=True,
                       text=True)
    assert p.returncode == 0, p.stderr
    return p.stdout.strip().splitlines()[-2:]


def test_make_ip_passes_set_and_rewrites_the_checked_in_datasheet_only_for_the_defaults():
    line = " ".join(_make_n('SET=rows=4 cols=4', "STEPS=300"))
    assert "-m flow.ip --out build/ip --lint --set rows=4 --set cols=4" in line
    assert "--steps 300" in line and "--datasheet" not in line
    assert "--datasheet docs/datasheet.md" in " ".join(_make_n())
