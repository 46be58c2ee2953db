"""The native fast path (sim.fastpath, sim.tracefile): a small closed loop (a 2x3 grid,
three mazes) built under Verilator with its C++ main, its runs compared bit-exact with the
golden model's, Nc and the learner chosen at run time; the trace file's layout; and a
corrupted record reported as a mismatch with its step and field."""

import json
from pathlib import Path

import numpy as np
import pytest

from model.maze import parse_mazes
from model.params import Params, ParamError
from model.trace import FIELD_NAMES
from sim import fastpath
from sim.tracefile import (Mismatch, decode, encode, first_mismatch, golden_records,
                           layout_fields, read_trace, record_words)

MAZES = parse_mazes("""
maze a
. . G
S . .

maze b
S # .
. . G

maze c
G . .
. # S
""", rows=2, cols=3)

SMALL = Params(rows=2, cols=3, trial_limit=12, success_run=2, rp_slots=2)


@pytest.fixture(scope="module")
def native():
    try:
        return fastpath.build(SMALL, MAZES, make_vars=fastpath.QUICK_MAKE_VARS)
    except RuntimeError as e:           # no Verilator package: the environment, not the code
        pytest.skip(str(e))


RUNS = [("q", 7, 1, 3000), ("ppc", 20, 2, 3000), ("rp", 30, 3, 4000), ("rp", 1, 4, 1500),
        ("q", 100000, 5, 800)]


def test_native_runs_are_the_golden_runs(native, tmp_path):
    runs = [fastpath.Run(k, nc, seed, steps, str(tmp_path / f"{k}-{nc}-{seed}.trace"))
            for k, nc, seed, steps in RUNS]
    reports = fastpath.simulate(native, runs)
    events = []
    for run, rep in zip(runs, reports):
        assert rep["status"] == "ok" and rep["steps"] == run.steps
        header, got = read_trace(run.path)
        assert (header["nc"], header["steps"]) == (run.nc, run.steps)
        want, world = golden_records(SMALL, run.learner, run.nc, run.seed, run.steps, MAZES)
        result = fastpath.check(SMALL, run, rep, MAZES, want=want)
        assert result["mismatch"] is None, (run, result["mismatch"])
        assert result["reward"] == result["model_reward"] > 0
        assert result["clocks"] == fastpath.expected_clocks(SMALL, want[:, -1])
        if run.nc < run.steps:
            assert len({m for _, m in world.switches}) == len(MAZES)
        events.append(np.bitwise_or.reduce(want[:, FIELD_NAMES.index("events")]))
    assert events[2] == 0b111_1111 and events[1]     # every event in the RP run, PPC fired


def test_a_corrupted_record_is_a_mismatch(native, tmp_path):
    run = fastpath.Run("rp", 30, 3, 2000, str(tmp_path / "good.trace"))
    rep, = fastpath.simulate(native, [run])
    assert fastpath.check(SMALL, run, rep, MAZES)["mismatch"] is None
    text = Path(run.path).read_bytes()
    head = text.index(b"\n") + 1
    header = json.loads(text[:head])
    words = np.frombuffer(text[head:], dtype="<u4").reshape(-1, header["record_words"])
    records = decode(words, header["layout"])
    j = FIELD_NAMES.index("q_value")
    t = int(np.flatnonzero(records[:, FIELD_NAMES.index("q_write")])[40])
    good = int(records[t, j])
    records[t, j] = good ^ 1
    bad = tmp_path / "bad.trace"
    bad.write_bytes(text[:head] + encode(records, header["layout"], words.shape[1]).tobytes())
    result = fastpath.check(SMALL, fastpath.Run("rp", 30, 3, 2000, str(bad)), rep, MAZES)
    assert result["mismatch"] == {"index": t, "field": "q_value", "got": good ^ 1, "want": good,
                                  "text": f"step {t}: q_value = {good ^ 1}, expected {good}"}
    # a run cut short is a mismatch of the record count
    short = tmp_path / "short.trace"
    short.write_bytes(text[:head + 4 * header["record_words"] * 1500])
    result = fastpath.check(SMALL, fastpath.Run("rp", 30, 3, 2000, str(short)), None, MAZES)
    assert result["mismatch"]["field"] == "records"
    assert (result["mismatch"]["got"], result["mismatch"]["want"]) == (1500, 2000)


def test_trace_layout_round_trips():
    p = Params()
    layout = layout_fields(p)
    assert [e[0] for e in layout] == list(FIELD_NAMES)
    assert record_words(p) == 3                  # 96 bits
    rng = np.random.default_rng(1)
    rec = np.stack([rng.integers(-(1 << (w - 1)) if s else 0, 1 << (w - 1 if s else w),
                                 size=500, dtype=np.int64) for _, _, w, s in layout], axis=1)
    assert (decode(encode(rec, layout, 3), layout) == rec).all()
    assert first_mismatch(rec, rec) is None
    other = rec.copy()
    other[77, 3] += 1
    assert first_mismatch(other, rec) == Mismatch(77, FIELD_NAMES[3], rec[77, 3] + 1, rec[77, 3])


def test_bad_runs_are_refused(tmp_path):
    with pytest.raises(ParamError, match="nc=0"):
        fastpath.Run("q", 0, 1, 10, str(tmp_path / "x")).line()
    with pytest.raises(ParamError, match="learner 'x'"):
        fastpath.Run("x", 5, 1, 10, str(tmp_path / "x")).line()
    with pytest.raises(ParamError, match="no blanks"):
        fastpath.Run("q", 5, 1, 10, str(tmp_path / "a b")).line()


def test_sweep_batches_compare_every_run(native, tmp_path):
    from sim.rtl_fig4 import sweep
    lines = []
    build, batches = sweep(SMALL, ("q", "rp"), (5, 40), seeds=2, steps=600, jobs=2,
                           out=str(tmp_path), mazes=MAZES, report=lines.append,
                           make_vars=fastpath.QUICK_MAKE_VARS)
    assert build.folder == native.folder and not build.build_s      # the test's build
    checks = [c for b in batches for c in b["checks"]]
    assert len(checks) == 8 and all(c["mismatch"] is None for c in checks)
    assert sum(line.startswith("[") for line in lines) == 4           # a line per batch
    assert not list((tmp_path / "traces").iterdir())                  # traces removed


@pytest.fixture(scope="module")
def multi_native():
    try:
        return fastpath.build(SMALL, MAZES, make_vars=fastpath.QUICK_MAKE_VARS,
                              design="multi_loop")
    except RuntimeError as e:           # no Verilator package: the environment, not the code
        pytest.skip(str(e))


def test_multi_loop_native_runs_are_the_golden_runs(multi_native, tmp_path):
    # more runs than slots: a full group and one with slots left empty (refused, idle)
    from hdl.multi.loop import DEPTH, learner_rounds
    P = multi_native.learners
    assert P == DEPTH
    runs = [fastpath.Run(k, nc, seed, steps // 2, str(tmp_path / f"m{i}.trace"))
            for i, (k, nc, seed, steps) in enumerate(RUNS * 3)]
    reports = fastpath.simulate(multi_native, runs)
    assert [r["slot"] for r in reports] == [i % P for i in range(len(runs))]
    for run, rep in zip(runs, reports):
        want, _ = golden_records(SMALL, run.learner, run.nc, run.seed, run.steps, MAZES)
        result = fastpath.check(SMALL, run, rep, MAZES, want=want)
        assert result["mismatch"] is None, (run, result["mismatch"])
        events = [int(e) for e in want[:, FIELD_NAMES.index("events")]]
        assert rep["clocks"] == DEPTH + rep["slot"] + P * (learner_rounds(SMALL, events) - 1)


def test_multi_loop_sweep_runs_on_the_slots(multi_native, tmp_path):
    from sim.rtl_fig4 import sweep
    build, batches = sweep(SMALL, ("rp",), (5, 40), seeds=3, steps=400, jobs=1,
                           out=str(tmp_path), mazes=MAZES, report=lambda line: None,
                           make_vars=fastpath.QUICK_MAKE_VARS, design="multi_loop")
    assert build.folder == multi_native.folder and build.design == "multi_loop"
    checks = [c for b in batches for c in b["checks"]]
    assert len(checks) == 6 and all(c["mismatch"] is None for c in checks)


def test_multi_loop_group_ends_when_a_slot_stalls(multi_native, tmp_path):
    # slot 0 refused (learner code 3: it takes no step), slot 1 runs to its end and keeps
    # stepping: the group still ends, slot 0 stalled and slot 1's run bit-exact
    import subprocess
    run = fastpath.Run("rp", 5, 9, 300, str(tmp_path / "ok.trace"))
    refused = "3" + fastpath.Run("q", 5, 8, 50, str(tmp_path / "refused.trace")).line()[1:]
    proc = subprocess.run([str(multi_native.binary)], input=refused + run.line(),
                          capture_output=True, text=True, timeout=300)
    reports = [json.loads(line) for line in proc.stdout.splitlines()]
    assert proc.returncode == 1
    assert [(r["slot"], r["status"], r["steps"]) for r in reports] == [
        (0, "stalled", 0), (1, "ok", 300)]
    want, _ = golden_records(SMALL, run.learner, run.nc, run.seed, run.steps, MAZES)
    assert fastpath.check(SMALL, run, reports[1], MAZES, want=want)["mismatch"] is None
