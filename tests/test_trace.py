import dataclasses

import pytest

from model import Params, run
from model.trace import CORE_FIELDS, FIELD_NAMES, FIELDS, field_width, read_trace, \
    write_trace


@pytest.mark.parametrize("learner", ["q", "ppc", "rp"])
@pytest.mark.parametrize("mode", ["fixed", "float"])
def test_same_seed_same_trace(learner, mode):
    a = run(learner, nc=250, seed=4, steps=3000, mode=mode, trace=True)
    b = run(learner, nc=250, seed=4, steps=3000, mode=mode, trace=True)
    assert a.records == b.records
    c = run(learner, nc=250, seed=5, steps=3000, mode=mode, trace=True)
    assert [r.action for r in a.records] != [r.action for r in c.records]


def test_trace_records_are_consistent_with_the_run():
    r = run("rp", nc=500, seed=2, steps=5000, trace=True)
    assert len(r.records) == 5000
    assert [rec.step for rec in r.records] == list(range(5000))
    # the learner sees every trial end but one ending on the last action's step
    last_unseen = r.trials[-1][0] == 5000
    assert sum(rec.reward for rec in r.records) == \
        r.total_reward - (last_unseen and r.trials[-1][2])
    assert sum(rec.end for rec in r.records) == len(r.trials) - last_unseen
    # every write but the first step's, to the previous step's state and action
    for prev, rec in zip(r.records, r.records[1:]):
        assert rec.q_write == 1
        assert (rec.q_state, rec.q_action) == (prev.state, prev.action)
    assert r.records[0].q_write == 0


def test_every_core_field_fits_its_width():
    p = Params()
    r = run("rp", nc=250, seed=1, steps=20000, params=p, trace=True)
    for name, width, signed, core, _ in FIELDS:
        if not core:
            continue
        w = width(p)
        lo, hi = (-(1 << (w - 1)), (1 << (w - 1)) - 1) if signed else (0, (1 << w) - 1)
        values = [getattr(rec, name) for rec in r.records]
        assert lo <= min(values) and max(values) <= hi, name


def test_file_round_trip(tmp_path):
    r = run("ppc", nc=100, seed=0, steps=500, trace=True)
    path = tmp_path / "t.tsv"
    write_trace(path, r.records)
    assert path.read_text().splitlines()[0].split("\t") == list(FIELD_NAMES)
    assert read_trace(path) == r.records
    f = run("q", nc=100, seed=0, steps=200, mode="float", trace=True)
    write_trace(path, f.records)
    assert read_trace(path) == f.records
    (tmp_path / "bad.tsv").write_text("a\tb\n1\t2\n")
    with pytest.raises(ValueError, match="not a trace file"):
        read_trace(tmp_path / "bad.tsv")


def test_widths_follow_the_parameters():
    p = Params(rp_slots=3, q_width=16, q_frac=14, rate_window=5)
    assert field_width("cursor", p) == 2 and field_width("n_rps", p) == 2
    assert field_width("q_value", p) == 16 and field_width("r_count", p) == 3
    assert "maze" not in CORE_FIELDS and "q_value" in CORE_FIELDS
    assert dataclasses.is_dataclass(p)


def test_the_maze_field_is_the_world_s_and_fits_the_native_record():
    from sim.tracefile import decode, encode, layout_fields, record_words
    from model.trace import MAX_MAZES, MAZE_BITS
    p = Params()
    assert field_width("maze", p) == MAZE_BITS == 5 and MAX_MAZES == 32
    assert field_width("maze", Params(rows=16, cols=16)) == MAZE_BITS    # not the grid's
    # the default record fills three 32-bit words exactly
    layout = layout_fields(p)
    assert sum(w for _, _, w, _ in layout) == 96 and record_words(p) == 3
    rec = [[0] * len(layout), [0] * len(layout)]
    rec[0][FIELD_NAMES.index("maze")] = MAX_MAZES - 1
    rec[1][FIELD_NAMES.index("step")] = 7
    assert decode(encode(rec, layout, 3), layout).tolist() == rec
