"""The random source study (model.studies.random_source): the strong generator, the learners' source
injection (the default still the LFSR, bit for bit), the characterisation's claims, the
paired study and its command line."""

import json
import subprocess
import sys
import zlib

import numpy as np
import pytest

from model.learner import Learner
from model.lfsr import Lfsr, seed_state
from model.mmrl import MMRL, run_batch
from model.params import Params, ParamError
from model.run import run
from model.studies import random_source as rs
from model.world import World


# -- the strong generator ----------------------------------------------------------------

def test_pcg64_draws_have_their_width_and_fill_it():
    src = rs.Pcg64Source(3)
    for k in (1, 2, 8, 31, 64):
        draws = [src.draw(k) for _ in range(400)]
        assert all(0 <= d < 1 << k for d in draws)
        assert max(draws) >= 1 << (k - 1)       # the top bit is used
    assert len({src.draw(8) for _ in range(3000)}) == 256


def test_pcg64_is_deterministic_per_seed_and_differs_across_seeds():
    def first(seed, n=3000):        # beyond one block of outputs
        src = rs.Pcg64Source(seed)
        return [src.draw(8) for _ in range(n)]
    assert first(5) == first(5)
    assert first(5) != first(6)
    # a draw is one output whatever the widths before it
    a, b = rs.Pcg64Source(2), rs.Pcg64Source(2)
    a.draw(3)
    b.draw(60)
    assert a.draw(8) == b.draw(8)


def test_pcg64_is_not_the_numpy_default_stream_of_the_seed():
    top = [int(x) >> 56 for x in np.random.default_rng(4).bit_generator.random_raw(50)]
    src = rs.Pcg64Source(4)
    assert [src.draw(8) for _ in range(50)] != top


@pytest.mark.parametrize("bad", [0, 65])
def test_pcg64_refuses_a_width_outside_1_to_64(bad):
    with pytest.raises(ValueError, match="1 to 64"):
        rs.Pcg64Source(0).draw(bad)


@pytest.mark.parametrize("seed", [-1, 1.5, True])
def test_pcg64_refuses_a_seed_that_is_not_a_natural_number(seed):
    with pytest.raises(ValueError, match="seed"):
        rs.Pcg64Source(seed)


def test_make_source():
    assert rs.make_source("lfsr", 3) is None
    assert isinstance(rs.make_source("pcg64", 3), rs.Pcg64Source)
    with pytest.raises(ParamError, match="random source 'x'"):
        rs.make_source("x", 3)


# -- the learners' source ----------------------------------------------------------------

#: Made with the model as it was before the source injection (commit 346cca0): Nc 1000,
#: seed 0, 4000 steps: total reward, CRC-32 of the actions, the LFSR's state at the end.
BEFORE = {"q": (34, 404284090), "ppc": (34, 96128306), "rp": (165, 3068733934),
          "mmrl": (37, 1922129252)}
BEFORE_LFSR = 451882580


@pytest.mark.parametrize("learner", list(BEFORE))
def test_without_a_source_a_run_is_what_it_was(learner):
    r = run(learner, 1000, 0, 4000, "float" if learner == "mmrl" else "fixed", trace=True)
    assert (r.total_reward, zlib.crc32(bytes(x.action for x in r.records))) \
        == BEFORE[learner]
    lfsr = r.final.batch.lfsr[0] if learner == "mmrl" else r.final.lfsr.state
    assert lfsr == BEFORE_LFSR


def test_without_a_source_the_learner_draws_its_seed_lfsr_once_a_step():
    p = Params()
    lr = Learner(p, "rp", "fixed", seed=9)
    ref = Lfsr(seed_state(9))
    assert lr.source is lr.lfsr
    world = World(250, 9)
    obs = world.observe()
    for _ in range(500):
        obs = world.step(lr.step(*obs))
        ref.draw(p.random_bits)
        assert lr.lfsr.state == ref.state
    assert lr.snapshot()["lfsr"] == ref.state


def test_an_lfsr_given_as_source_is_the_default():
    a = run("rp", 500, 2, 3000, trace=True)
    b = run("rp", 500, 2, 3000, trace=True, source=Lfsr(seed_state(2)))
    assert a.records == b.records
    assert b.final.lfsr is None and b.final.snapshot()["lfsr"] is None


class Stub:
    """A source that always draws ``value``, and counts its draws and their widths."""

    def __init__(self, value):
        self.value, self.widths = value, []

    def draw(self, k):
        self.widths.append(k)
        return self.value


@pytest.mark.parametrize("learner", ["q", "ppc", "rp", "mmrl"])
def test_a_learner_given_a_source_draws_from_it(learner):
    # u = 0 explores (epsilon_count 1) and the random action is bits [1:0]: 2, left
    stub = Stub(0b0000_0010)
    r = run(learner, 100, 1, 300, "float" if learner == "mmrl" else "fixed", trace=True,
            source=stub)
    assert {x.action for x in r.records} == {2}
    assert stub.widths == [Params().random_bits] * 300


def test_a_greedy_draw_from_a_source_takes_its_tie_offset():
    # u = 15 never explores; every row of ties then goes to the tie offset, 3 (right)
    lr = Learner(Params(), "q", "fixed", source=Stub(0b1111_1100))
    assert lr.step(0, 0, False) == 3


def test_mmrl_batch_takes_one_source_per_run():
    a, b = Stub(0b0000_0001), Stub(0b0000_0011)
    worlds = run_batch([(100, 0), (100, 1)], 50, sources=[a, b])
    assert len(a.widths) == len(b.widths) == 50 and len(worlds) == 2
    with pytest.raises(ValueError, match="1 random sources for 2 runs"):
        run_batch([(100, 0), (100, 1)], 5, sources=[a])
    m = MMRL(Params(), 0, source=Stub(0b0000_0011))
    assert m.step(0, 0, False) == 3 and m.batch.lfsr is None


# -- the characterisation ----------------------------------------------------------------

def test_symbolic_draws_are_the_lfsr_draws():
    words = rs.symbolic_draws(40, 8)
    for state in (1, 0x5A5A5A5A & 0x7FFFFFFF, seed_state(3)):
        lfsr = Lfsr(state)
        for w in words:
            assert lfsr.draw(8) == sum((bin(m & state).count("1") & 1) << b
                                       for b, m in enumerate(w))


def test_every_8_bit_draw_is_the_xor_of_the_draws_28_and_31_back():
    lfsr = Lfsr(seed_state(1))
    w = [lfsr.draw(8) for _ in range(300)]
    assert all(w[t] == w[t - 28] ^ w[t - 31] for t in range(31, 300))
    lfsr = Lfsr(seed_state(1))      # not so for 7-bit draws: the claim can fail
    w = [lfsr.draw(7) for _ in range(300)]
    assert not all(w[t] == w[t - 28] ^ w[t - 31] for t in range(31, 300))


def test_exact_pairs_explore_independently_but_tie_the_random_actions():
    ex = rs.exact_pairs([1, 3, 4, 5, 7])
    for v in ex.values():
        assert v["explore_given_explore"] == pytest.approx(1 / 16, abs=1e-7)
        assert v["explore_given_greedy"] == pytest.approx(1 / 16, abs=1e-7)
    assert ex[1]["rank"] == ex[5]["rank"] == 16 and ex[5]["tv_decision"] < 1e-8
    assert ex[4]["earlier_up_given_both"] == 1.0 and ex[4]["action_pairs_given_both"] == 4
    assert ex[7]["same_action_given_both"] == 1.0 and ex[7]["rank"] == 14
    assert ex[3]["action_pairs_given_both"] == 8


def test_exact_pairs_are_what_the_lfsr_stream_gives():
    # lag 4: both explore only with the earlier's action up; lag 7: the same action
    w = rs._stream("lfsr", 2, 200_000, 8)
    e = (w >> 4) == 0
    both4 = e[:-4] & e[4:]
    assert both4.sum() > 500 and ((w[:-4] & 3)[both4] == 0).all()
    both7 = e[:-7] & e[7:]
    assert ((w[:-7] & 3)[both7] == (w[7:] & 3)[both7]).all()
    # a strong source has none of this
    v = rs._stream("pcg64", 2, 200_000, 8)
    f = (v >> 4) == 0
    assert not ((v[:-4] & 3)[f[:-4] & f[4:]] == 0).all()


def test_exact_triples_hold_explore_certain_28_after_two_explores_3_apart():
    tri = {(a, b): p for a, b, p in rs.exact_triples(32)}
    assert tri[(28, 31)] == 1.0 and tri[(7, 8)] == 0.25
    assert (1, 2) not in tri
    assert rs.exact_triples(32, Params(epsilon=0.1875)) is None     # 3/16: not linear


def test_characterise_in_small():
    c = rs.characterise(lags=[3, 4, 5], window=10, n=20_000)
    assert c["xor_28_31"] and set(c["exact"]) == {"3", "4", "5"}
    assert set(c["measured"]) == set(rs.SOURCES)
    assert c["measured"]["lfsr"]["pairs"]["4"]["earlier_up_given_both"] == 1.0
    json.dumps(c)


# -- the paired study --------------------------------------------------------------------

def test_study_pairs_the_runs_made_independently():
    ncs, seeds, steps, first = (100, 500), 3, 1500, 4
    res = rs.study(ncs=ncs, seeds=seeds, steps=steps, workers=2, progress=False,
                   first_seed=first)
    assert res["first_seed"] == first and res["seeds"] == seeds
    nonzero = 0
    for l, v in res["learners"].items():
        mode = "float" if l == "mmrl" else "fixed"
        for i, nc in enumerate(ncs):
            a = [run(l, nc, s, steps, mode) for s in range(first, first + seeds)]
            b = [run(l, nc, s, steps, mode, source=rs.Pcg64Source(s))
                 for s in range(first, first + seeds)]
            assert v["reward"]["lfsr"][i] == [r.total_reward for r in a]
            assert v["reward"]["pcg64"][i] == [r.total_reward for r in b]
            d = [y.total_reward - x.total_reward for x, y in zip(a, b)]
            assert v["diff"]["mean"][i] == pytest.approx(sum(d) / seeds)
            assert v["diff"]["ci95"][i] == pytest.approx(rs.ci95(d))
            e = [y.rps_built - x.rps_built for x, y in zip(a, b)]
            assert v["rps_diff"]["mean"][i] == pytest.approx(sum(e) / seeds)
            assert v["trapped"]["lfsr"][i] == sum(r.total_reward < rs.TRAPPED for r in a)
            assert v["trapped_alone"][i] == [
                sum(x.total_reward < rs.TRAPPED <= y.total_reward for x, y in zip(a, b)),
                sum(y.total_reward < rs.TRAPPED <= x.total_reward for x, y in zip(a, b))]
            nonzero += any(d)
    assert nonzero          # the two sources do differ, or the test would prove nothing


def test_study_in_one_process_is_the_same():
    kw = dict(learners=["q", "mmrl"], ncs=[100], seeds=2, steps=300, progress=False)
    assert rs.study(workers=1, **kw) == rs.study(workers=2, **kw)


@pytest.mark.parametrize("kw, match", [
    ({"seeds": 0}, "seeds=0"), ({"steps": -1}, "steps=-1"), ({"ncs": [0]}, "nc=0"),
    ({"learners": ["x"]}, "learner 'x'"), ({"strong": "lfsr"}, "strong source"),
    ({"first_seed": -1}, "first_seed=-1"),
])
def test_study_refuses_bad_arguments(kw, match):
    with pytest.raises(ParamError, match=match):
        rs.study(**{"seeds": 2, "steps": 10, "ncs": [100], "progress": False, **kw})


# -- the command line --------------------------------------------------------------------

def test_cli_writes_its_files(tmp_path, capsys):
    out = tmp_path / "figs"
    assert rs.main(["--seeds", "2", "--steps", "200", "--nc", "100", "250", "--workers", "1",
                    "--learners", "q,rp", "--first-seed", "7", "--out", str(out)]) == 0
    data = json.loads((out / "random_source.json").read_text())
    assert data["study"]["nc"] == [100, 250] and list(data["study"]["learners"]) == ["q", "rp"]
    assert data["manifest"]["params"] == Params().to_dict()
    assert data["characterisation"]["xor_28_31"] is True
    md = (out / "random_source.md").read_text()
    assert data["study"]["first_seed"] == 7
    assert "## Paired runs (2 seeds, 7 to 8, 200 steps)" in md
    assert "| Q-learning (fixed), reward |" in md and "| trapped runs | 100 | 250 |" in md
    assert sorted(p.name for p in out.iterdir()) == ["random_source.json", "random_source.md"]
    printed = capsys.readouterr()
    assert "strong − LFSR" in printed.out and "random_source: 16/16 runs" in printed.err


@pytest.mark.parametrize("argv, match", [
    (["--seeds", "1"], "at least 2 seeds"), (["--nc", "0"], "'0' is not a positive"),
    (["--steps", "x"], "'x' is not a positive"), (["--learners", "q,sarsa"], "q,sarsa"),
    (["--first-seed", "-1"], "'-1' is not an integer, 0 or more"), (["--bogus"], "unrecognized"),
])
def test_cli_refuses_a_bad_option(argv, match, capsys):
    with pytest.raises(SystemExit) as e:
        rs.main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and match in err


def test_cli_refuses_an_output_that_is_a_file(tmp_path):
    blocker = tmp_path / "f"
    blocker.write_text("")
    p = subprocess.run([sys.executable, "-m", "model.studies.random_source", "--seeds", "2",
                        "--out", str(blocker / "x")], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.startswith("error: cannot write") and p.stderr.count("\n") == 1
