"""make board-sim's quick tier: the simulated boards (the host link's Verilog under
Verilator, its UART on a pty) driven by the host driver, bit-exact with the golden model,
every injected bad frame and line fault refused; a run against a wrong model is caught; a
RESET stops a RUN; the host's command line against the simulated boards; the many-learner
build's sweep, its refusals and its streamed slot."""

import json

import pytest

from hdl.core.controller import LEARNER_CODES
from hdl.link import framing as lf
from hdl.world.reference import world_seed_state
from host.__main__ import main as host_main
from host.codec import encode, run_payload
from host.link import Link, LinkError, open_port
from model.lfsr import seed_state
from model.params import Params
from model.studies import experiments
from sim import board_sim, board_sweep
from sim.native_build import QUICK_MAKE_VARS
from sim.tracefile import golden_records


@pytest.fixture(scope="module")
def host_board():
    return board_sim.build(Params(), False, root="build/board-sim")


def test_quick_tier_bit_exact_and_refuses_every_bad_frame(tier, tmp_path):
    boards = tier.pick(quick=("host",), long=("chip", "host"))
    steps = tier.pick(quick=250, long=3000)
    s = board_sim.run(str(tmp_path), boards, "rp", nc=100, seed=1, steps=steps,
                      report=lambda m: None, build_root="build/board-sim")
    assert s["steps"] == steps * len(boards)
    assert s["mismatches"] == 0, [b["mismatch_text"] for b in s["boards"]]
    assert s["bad_frames_injected"] >= 11 * len(boards)
    assert s["bad_frames_rejected"] == s["bad_frames_injected"]
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved["steps"] == s["steps"] and saved["manifest"]["params"] == Params().to_dict()
    for b in s["boards"]:
        # a line fault may draw two NAKs: every NAK the chip sent is a refusal it counted
        assert b["status"]["frames_bad"] == b["naks"] > b["bad_frames_injected"]


def test_a_wrong_model_is_caught(host_board, monkeypatch):
    # the chip gets another seed than the model's: the records must differ
    monkeypatch.setattr(board_sim, "seed_state", lambda s: seed_state(s + 1))
    r = board_sim.run_board(host_board, Params(), "host", "q", 100, 0, 60, 2,
                            report=lambda m: None)
    assert r["mismatches"] > 0
    assert r["bad_frames_rejected"] == r["bad_frames_injected"]


def test_host_cli_against_the_simulated_board(host_board, tmp_path, capsys):
    with board_sim.SimBoard(host_board) as sim:
        assert host_main(["--port", sim.pty, "step", "--steps", "120", "--learner", "q"]) == 0
        out = capsys.readouterr().out
        assert "120 steps" in out and "world on the host" in out
        dump = tmp_path / "dump.json"
        assert host_main(["--port", sim.pty, "dump", "--out", str(dump)]) == 0
        d = json.loads(dump.read_text())
        assert len(d["q"]) == Params().n_states and d["status"]["steps"] == 120
        assert all(len(row) == 4 for row in d["q"]) and len(d["rp"][0]) == Params().rp_slots
        # run needs the world on the chip: a clear refusal, exit 1
        assert host_main(["--port", sim.pty, "run", "--steps", "10"]) == 1
        assert "world on the host" in capsys.readouterr().err


@pytest.fixture(scope="module")
def chip_board():
    return board_sim.build(Params(), True, root="build/board-sim")


def test_a_reset_stops_a_run_and_a_second_host_is_told_of_it(chip_board, capsys):
    p = Params()
    want, _ = golden_records(p, "q", 100, 4, 40)
    with board_sim.SimBoard(chip_board) as sim:
        link = Link(open_port(sim.pty), p, timeout=20)
        link.check()
        link.config(LEARNER_CODES["q"], seed_state(4), world_seed_state(4), 100)
        link.reset()
        # RUN's flags beyond bit 0 are refused, as STEP's beyond bit 1 are
        link.send_raw(encode(lf.Cmd.RUN, bytes([1, 0, 0, 0, 2])))
        code, payload = link.read_frame()
        assert code == lf.NAK and payload[0] == lf.Nak.VALUE
        link.drain(0.02)
        # a RUN of 2**32 - 1 steps (about 74 days at the board's rate with the trace)
        link.send_raw(encode(lf.Cmd.RUN, run_payload(0xFFFFFFFF, trace=True)))
        link.read_frame()
        link.close()
        second = Link(open_port(sim.pty), p, timeout=20)
        try:
            with pytest.raises(LinkError, match="in a RUN started before this host"):
                second.check()
            # the command line stops it, and the chip answers again from its first step
            assert host_main(["--port", sim.pty, "reset"]) == 0
            assert capsys.readouterr().out.startswith("reset (")
            second.check()
            assert second.status()["steps"] == 0
            got, steps, _ = second.run(40)
            assert steps == 40 and got == [tuple(int(v) for v in r) for r in want]
            # an untraced RUN is stopped the same way; a frame during it is refused (busy)
            second.send_raw(encode(lf.Cmd.RUN, run_payload(0xFFFFFFFF, trace=False)))
            second.send_raw(encode(lf.Cmd.STATUS))
            code, payload = second.read_frame()
            assert code == lf.NAK and payload[0] == lf.Nak.BUSY
            second.stop()
            assert second.status()["steps"] == 0
        finally:
            second.close()


def test_a_reset_right_behind_another_frame_stops_a_run(chip_board):
    # another host's frame and the RESET in one write, during a traced RUN: the RESET's
    # bytes come while the chip still holds the other frame, which it refuses between two
    # records; the chip must hear the RESET all the same (it dropped it as busy before)
    p = Params()
    with board_sim.SimBoard(chip_board) as sim:
        link = Link(open_port(sim.pty), p, timeout=20)
        try:
            link.check()
            link.config(LEARNER_CODES["q"], seed_state(4), world_seed_state(4), 100)
            link.reset()
            for records_first in (1, 3):
                link.send_raw(encode(lf.Cmd.RUN, run_payload(0xFFFFFFFF, trace=True)))
                for _ in range(records_first):
                    assert link.read_frame()[0] == lf.TRACE
                link.send_raw(encode(lf.Cmd.INFO) + encode(lf.Cmd.RESET))
                codes = []
                while lf.ack_code(lf.Cmd.RESET) not in codes:
                    assert len(codes) < 100, "the RESET was not heard: records kept coming"
                    code, payload = link.read_frame()
                    codes.append(code)
                    if code == lf.NAK:
                        assert tuple(payload) == (lf.Nak.BUSY, lf.Cmd.INFO)
                others = [c for c in codes if c != lf.TRACE]
                assert others == [lf.NAK, lf.ack_code(lf.Cmd.RUN), lf.ack_code(lf.Cmd.RESET)]
                assert link.status()["steps"] == 0
        finally:
            link.close()


def test_gym_adapter_drives_the_core(host_board):
    gym = pytest.importorskip("gymnasium")
    from host.gym_adapter import drive
    from model.gym_env import SixMazeEnv
    from model.learner import Learner
    with board_sim.SimBoard(host_board) as sim:
        link = Link(open_port(sim.pty), Params(), timeout=20)
        try:
            link.check()
            link.config(LEARNER_CODES["q"], seed_state(3))
            link.reset()
            env = SixMazeEnv(nc=100)
            _, _, records = drive(env, link, 80, continuing=True, seed=3)
        finally:
            link.close()
    # the same observations into the model's learner give the same records
    agent = Learner(Params(), "q", "fixed", 3, trace=True)
    for r in records:
        agent.step(r[2], r[3], r[4])
    assert [tuple(r) for r in agent.records] == [tuple(r) for r in records]
    with pytest.raises(Exception, match="Discrete"):
        from host.gym_adapter import check_env
        check_env(gym.make("CartPole-v1"), Params())


# -- the many-learner build ----------------------------------------------------------------

QUICK_MULTI = {"lanes": 1, "slots_per_lane": 9, "make_vars": QUICK_MAKE_VARS}


@pytest.fixture(scope="module")
def multi_board():
    return board_sweep.build_multi(Params(), "build/board-sim", lanes=1, learners=9,
                                   make_vars=QUICK_MAKE_VARS)


def test_many_learner_sweep_bit_exact_and_refuses_every_bad_frame(tier, tmp_path):
    seeds = tier.pick(quick=2, long=20)
    steps = tier.pick(quick=400, long=20000)
    s = board_sweep.run_multi(str(tmp_path), ("q", "rp"), (100, 1000), seeds, steps,
                              report=lambda m: None, build_root="build/board-sim",
                              **QUICK_MULTI)
    assert s["runs"] == 2 * 2 * seeds and s["slots"] == 9
    assert s["batches"] == -(-s["runs"] // 9)
    assert s["mismatches"] == 0, s["mismatch_text"]
    assert s["bad_frames_injected"] >= 25
    assert s["bad_frames_rejected"] == s["bad_frames_injected"]
    assert s["streamed_records"] == min(steps, 300)
    fig4 = json.loads((tmp_path / "fig4.json").read_text())
    want = set(experiments.fig4(ncs=(100,), seeds=1, steps=50, learners=("q",),
                                progress=False))
    assert want <= set(fig4) and fig4["nc"] == [100, 1000]
    assert set(fig4["learners"]) == {"q", "rp"} and fig4["seeds"] == seeds
    # the oracle walks the chip's world: above every learner's mean
    for v in fig4["learners"].values():
        assert all(m <= o for m, o in zip(v["mean"], fig4["oracle"]))


def test_many_learner_sweep_catches_a_wrong_model(multi_board, monkeypatch):
    # the chip gets other seeds than the model's: the totals must differ
    from host import sweep
    monkeypatch.setattr(sweep, "seed_state", lambda s: seed_state(s + 1))
    s, _ = board_sweep.run_sweep(multi_board, Params(), ("q",), (100,), 3, 300,
                                 report=lambda m: None)
    assert s["run_mismatches"] >= 2


def test_host_sweep_command_against_the_simulated_board(multi_board, tmp_path, capsys):
    with board_sim.SimBoard(multi_board) as sim:
        rc = host_main(["--port", sim.pty, "sweep", "--nc", "100,300", "--seeds", "2",
                        "--steps", "250", "--learners", "q", "ppc", "--check",
                        "--out", str(tmp_path)])
        out = capsys.readouterr()
        assert rc == 0, out.err
        assert "8 runs, 0 mismatches" in out.out
        data = json.loads((tmp_path / "fig4.json").read_text())
        assert data["chip"]["slots"] == 9 and data["chip"]["batches"] == 1
        assert (tmp_path / "fig4.png").stat().st_size > 1000
        # a single learner's command is refused on this build, in one line
        rc = host_main(["--port", sim.pty, "run", "--steps", "10"])
        err = capsys.readouterr().err
        assert rc == 1 and err.startswith("error: this board carries 9 learners")
