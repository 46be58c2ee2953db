"""The cocotb cosimulation: the generated Verilog under Icarus Verilog and Verilator against
the golden model, and the checker's own behaviour."""

import json
import re

import pytest

from flow import generate
from hdl.core.learner_core import obs_layout, trace_layout
from model import Params, run
from model.learner import Learner
from model.params import ParamError
from model.trace import CORE_FIELDS, FIELD_NAMES
from sim.checker import Checker, Mismatch
from sim.codec import Codec
from sim.config import CosimConfig
from sim.runner import cosimulate, strip_initial_values


def test_codec_agrees_with_the_layouts():
    p = Params()
    codec = Codec(p)
    values = {"step": 123456, "state": 17, "reward": 1, "end": 1, "action": 2, "r_count": 3,
              "mode": 2, "cursor": 5, "n_rps": 8, "q_write": 1, "q_state": 24, "q_action": 3,
              "q_value": -(1 << 23), "events": 0b1010101}
    word = trace_layout(p).const(values).as_bits()
    assert codec.unpack_trace(word) == tuple(values[f] for f in CORE_FIELDS)
    obs = obs_layout(p).const({"state": 19, "reward": 1, "end": 0}).as_bits()
    assert codec.pack_obs(19, 1, False) == obs
    with pytest.raises(ValueError, match="state=40 does not fit 5 bits"):
        codec.pack_obs(40, 0, False)


def core_fields(record):
    return tuple(record[FIELD_NAMES.index(f)] for f in CORE_FIELDS)


def test_checker_passes_the_models_own_records_and_reports_the_first_difference():
    p = Params()
    reference = Learner(p, "rp", "fixed", 5, trace=True)
    checker = Checker(p, "rp", 250, 5, history=3)
    obs = checker.obs
    for t in range(400):
        action = reference.step(*obs)
        obs = checker.check(core_fields(reference.records[t]), action)
    assert checker.steps == 400
    action = reference.step(*obs)
    bad = list(core_fields(reference.records[400]))
    bad[CORE_FIELDS.index("q_value")] += 1
    with pytest.raises(Mismatch) as e:
        checker.check(tuple(bad), action)
    text = str(e.value)
    good = reference.records[400][FIELD_NAMES.index("q_value")]
    assert text.startswith(f"first mismatch at step 400, field q_value: core {good + 1}, "
                           f"model {good}")
    assert len(text.splitlines()) == 3 + 2 * 3      # the last three records of both sides


@pytest.mark.parametrize("learner", ["q", "ppc", "rp"])
def test_each_learner_on_icarus_with_stalls(learner, tmp_path, tier):
    steps = tier.pick(quick=1000, long=3000)
    cfg = CosimConfig(learner=learner, nc=250, seed=4, steps=steps, stalls=True,
                      out_dir=str(tmp_path))
    s = cosimulate(cfg, "icarus", root="build/sim")
    assert (s["mismatches"], s["steps"], s["simulator"]) == (0, steps, "icarus")
    assert s["cycles"] > 1.5 * steps                       # the stalls did stall
    assert s["total_reward"] == run(learner, 250, 4, steps).total_reward


@pytest.mark.parametrize("learner,nc,action_rx,trace_rx", [
    ("rp", 1000, "after-valid", "after-valid"),    # receivers that wait for valid
    ("ppc", 250, "stretches", "toggle"),          # ready low for long stretches; every other
])                                                # clock (both ways round: tests/test_hdl_core)
def test_receivers_that_wait_or_lag_get_the_same_run(learner, nc, action_rx, trace_rx,
                                                     tmp_path, tier):
    # the testbench's stream monitors fail on a valid that falls or a payload that changes;
    # the long tier runs the whole 20,000 steps
    steps = tier.pick(quick=4000, long=20000)
    cfg = CosimConfig(learner=learner, nc=nc, seed=5, steps=steps, action_receiver=action_rx,
                      trace_receiver=trace_rx, out_dir=str(tmp_path))
    s = cosimulate(cfg, "verilator", root="build/sim")
    assert (s["mismatches"], s["steps"]) == (0, steps), s["first_mismatch"]
    assert s["receivers"] == {"action": action_rx, "trace": trace_rx}
    assert s["cycles"] > 1.8 * steps                       # the receivers did hold back
    model = run(learner, nc, 5, steps)
    assert (s["total_reward"], s["rps"]) == (model.total_reward, model.rps_built)


def test_a_state_outside_the_grid_is_refused_by_core_and_model(tmp_path):
    # 5x5: states 25 to 31 fit the 5-bit field; the testbench fails unless the core never
    # takes it, raises error with code STATE and keeps it, and the model refuses it too
    cfg = CosimConfig(learner="rp", nc=250, seed=6, steps=3000, bad_state_at=1234,
                      stalls=True, out_dir=str(tmp_path))
    s = cosimulate(cfg, "icarus", root="build/sim")
    assert (s["mismatches"], s["steps"], s["error"]) == (0, 1234, "STATE"), s["first_mismatch"]
    with pytest.raises(ParamError, match="bad_state_at=5: every 4-bit state is in the 4x4"):
        CosimConfig(bad_state_at=5, params={"rows": 4, "cols": 4})


def test_fig3_run_on_verilator_with_stalls(tmp_path):
    cfg = CosimConfig(learner="rp", nc=1000, seed=0, steps=20000, stalls=True,
                      out_dir=str(tmp_path))
    s = cosimulate(cfg, "verilator", root="build/sim")
    model = run("rp", 1000, 0, 20000)
    assert (s["mismatches"], s["steps"], s["simulator"]) == (0, 20000, "verilator")
    assert (s["total_reward"], s["rps"]) == (model.total_reward, model.rps_built)
    saved = json.loads((tmp_path / "summary.json").read_text())
    for key in ("simulator", "learner", "nc", "seed", "steps", "total_reward", "rps",
                "cycles", "mismatches", "wall_s"):
        assert saved[key] == s[key]


def test_a_corrupted_model_value_makes_the_check_fail(tmp_path):
    cfg = CosimConfig(learner="ppc", nc=250, seed=2, steps=800, corrupt_step=321,
                      out_dir=str(tmp_path))
    s = cosimulate(cfg, "icarus", root="build/sim")
    assert s == json.loads((tmp_path / "summary.json").read_text())
    assert s["mismatches"] == 1 and s["steps"] == 322
    assert s["first_mismatch"].startswith("first mismatch at step 321, field q_value")
    assert "first mismatch at step 321" in (tmp_path / "sim.log").read_text()
    assert (tmp_path / "trace_core.tsv").exists() and (tmp_path / "trace_model.tsv").exists()


def test_strip_initial_values_leaves_only_the_time_zero_trigger():
    text = generate.core_verilog(Params())
    assert "initial begin" in text and re.search(r"reg \[2:0\] fsm_state = 3'h0;", text)
    stripped = strip_initial_values(text)
    assert "initial" not in stripped
    inits = [line for line in stripped.splitlines() if re.match(r"\s*reg\b[^;]*=", line)]
    assert inits and all("$auto$verilog_backend" in line for line in inits)
    assert "reg [2:0] fsm_state ;" in stripped


def test_the_core_without_initial_values_has_no_x_on_its_outputs(tmp_path):
    # Every register and memory word starts as X under Icarus, as in silicon: after the
    # reset every output is 0 or 1 on every clock (the Q read-back too: rows the clear has
    # not reached read 0), with the read-back addresses at random, and the run is the
    # model's, through resets inside an add, a load and a PPC burst (random observations:
    # bursts come often)
    cfg = CosimConfig(learner="rp", seed=2, steps=1500, stalls=True, x_check=True,
                      params={"trial_limit": 30, "success_run": 2, "rp_slots": 2},
                      random_observations={"seed": 3, "p_reward": 0.5, "p_end": 0.3,
                                           "p_jump": 0.5},
                      resets=[{"after": 0, "in": "ADD", "at": 2},
                              {"after": 30, "in": "LOAD", "at": 3},
                              {"after": 30, "in": "PPC", "at": 7}], out_dir=str(tmp_path))
    s = cosimulate(cfg, "icarus", root="build/sim", strip=True)
    assert (s["mismatches"], s["steps"]) == (0, 1500), s["first_mismatch"]
    assert s["resets_fired"] == ["ADD", "LOAD", "PPC"]
    assert s["coverage"]["event_add"] and s["coverage"]["event_load"]


def test_the_rp_read_back_is_defined_on_the_edge_an_add_writes_its_state(tmp_path):
    # Initial values stripped, the RP read-back held on the last state: the add of step
    # 1819 writes that state's word on the edge that raises n_rps, and the lane of the new
    # slot must not show the word from before the write (X here; stale on silicon)
    cfg = CosimConfig(learner="rp", nc=1000, seed=0, steps=1830, x_check=True,
                      read_back=24, out_dir=str(tmp_path))
    s = cosimulate(cfg, "icarus", root="build/sim", strip=True)
    assert (s["mismatches"], s["steps"]) == (0, 1830), (s["first_mismatch"], s["testbench_error"])
    assert s["rps"] >= 1


def test_every_read_back_address_the_ports_carry_reads_a_defined_word(tmp_path):
    # Every address of the ports' 5 bits in turn, 25 to 31 past the 5x5 grid among them
    # (those read 0), with initial values stripped, through adds and loads
    cfg = CosimConfig(learner="rp", seed=2, steps=600, stalls=True, x_check=True,
                      read_back="sweep",
                      params={"trial_limit": 30, "success_run": 2, "rp_slots": 2},
                      random_observations={"seed": 3, "p_reward": 0.5, "p_end": 0.3,
                                           "p_jump": 0.5}, out_dir=str(tmp_path))
    s = cosimulate(cfg, "icarus", root="build/sim", strip=True)
    assert (s["mismatches"], s["steps"]) == (0, 600), (s["first_mismatch"], s["testbench_error"])
    assert s["coverage"]["event_add"]
