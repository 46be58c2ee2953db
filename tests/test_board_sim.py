"""make board-sim's quick tier: the simulated board (the host link's Verilog under
Verilator, its UART on a pty) driven by the host driver, bit-exact with the golden model,
every injected bad frame refused; a run against a wrong model is caught; the host's command
line against the simulated board."""

import json

import pytest

from hdl.core.controller import LEARNER_CODES
from host.__main__ import main as host_main
from model.lfsr import seed_state
from model.params import Params
from sim import board_sim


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
        assert b["status"]["frames_bad"] == b["bad_frames_injected"]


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


def test_gym_adapter_drives_the_core(host_board):
    gym = pytest.importorskip("gymnasium")
    from host.gym_adapter import drive
    from host.link import Link, open_port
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
