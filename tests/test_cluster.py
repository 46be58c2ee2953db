"""The sweeps on Dask (model.cluster): a real scheduler and two workers started as
processes on localhost (``dask scheduler``, ``dask worker``), the results the same as local
processes give, and a worker killed in the middle of a sweep losing no task."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from model.cluster import active, check_address, session
from model.params import ParamError
from model.studies import sweep as sweep_module
from model.studies.mazes_study import mazes_study
from model.studies.sweep import sweep
from cli_support import ROOT, refused

DASK = os.path.join(os.path.dirname(sys.executable), "dask")


def _start(args, log):
    """A ``dask`` command as a process of its own, the project's sources first on its path,
    its output to ``log``."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONWARNINGS": "ignore"}
    return subprocess.Popen([DASK, *args], cwd=ROOT, env=env, stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A scheduler and two single-threaded workers (no nanny: a killed worker is gone);
    yields ``(address, {name: worker process}, start another worker)``."""
    folder = tmp_path_factory.mktemp("dask")
    file = folder / "scheduler.json"
    log = open(folder / "log.txt", "w")
    procs = [_start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                     "--scheduler-file", str(file)], log)]

    def worker(name):
        procs.append(_start(["worker", "--scheduler-file", str(file), "--nthreads", "1",
                             "--no-nanny", "--no-dashboard", "--name", name], log))
        return procs[-1]
    try:
        deadline = time.monotonic() + 60
        while not file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(file.read_text())["address"]
        workers = {name: worker(name) for name in ("w1", "w2")}
        yield address, workers, worker
    finally:                # test processes: killed, not asked to close
        for p in procs:
            if p.poll() is None:
                p.kill()
            p.wait()
        log.close()


def _wait_for(client, n):
    client.wait_for_workers(n, timeout=60)


SWEEP = dict(learners=("q", "ppc", "rp", "oracle"), ncs=(100, 500, 2000), seeds=4,
             steps=2000)


def test_a_sweep_on_two_workers_is_the_local_sweep(cluster):
    address, _, _ = cluster
    local = sweep(**SWEEP, workers=2, progress=False)
    with session(address) as client:
        _wait_for(client, 2)
        remote = sweep(**SWEEP, progress=False)
        sets = mazes_study(sets=2, seeds=2, steps=1000, ncs=(100, 1000), fig3_nc=500,
                           progress=False)
    assert remote == local
    assert sets == mazes_study(sets=2, seeds=2, steps=1000, ncs=(100, 1000), fig3_nc=500,
                               workers=1, progress=False)


def test_a_worker_killed_in_the_middle_of_a_sweep_loses_no_task(cluster, monkeypatch):
    """The scalar engine makes each run a task of its own, long enough that a worker is
    killed with most still to do; the compiled engine's local run is the expectation."""
    address, workers, start_worker = cluster
    small = dict(learners=("q", "rp"), ncs=(100, 1000), seeds=6, steps=1500)
    want = sweep(**small, workers=1, progress=False)
    killed = {}

    class KillAtFirstRun(sweep_module.Progress):
        def tick(self, n=1):
            super().tick(n)
            if self.done and not killed:
                client = active()
                w2 = next(a for a, w in client.scheduler_info()["workers"].items()
                          if w["name"] == "w2")
                killed["at"] = self.done
                killed["running"] = len(client.processing()[w2])
                workers["w2"].send_signal(signal.SIGKILL)
                killed["rc"] = workers["w2"].wait(timeout=10)
    monkeypatch.setattr(sweep_module, "Progress", KillAtFirstRun)
    with session(address) as client:
        _wait_for(client, 2)
        got = sweep(**small, progress="killing", engine="scalar")
        left = len(client.scheduler_info()["workers"])
    workers["w2"] = start_worker("w2")             # for any test after this one
    assert killed["rc"] == -signal.SIGKILL and killed["at"] < 24 and left == 1
    assert killed["running"] >= 1           # it held tasks, which ran again elsewhere
    assert got == want


def test_addresses():
    assert check_address("127.0.0.1:8786") == "tcp://127.0.0.1:8786"
    assert check_address("tls://sched.example:443") == "tls://sched.example:443"
    assert check_address("local") == "local"
    for bad in ("", "host", "host:0", "http://host:80", "host:8786/x"):
        with pytest.raises(ParamError, match="give local or a scheduler's address"):
            check_address(bad)


def test_a_scheduler_that_does_not_answer_is_one_error_line(capsys, monkeypatch, tmp_path):
    import socket
    from model.__main__ import main
    from model.cluster import scheduler as scheduler_module
    with socket.socket() as s:                  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.setattr(scheduler_module, "CONNECT_TIMEOUT", 1)
    code = main(["fig4", "--seeds", "2", "--steps", "100", "--scheduler",
                 f"127.0.0.1:{port}", "--out", str(tmp_path)])
    refused(capsys, code, f"--scheduler tcp://127.0.0.1:{port}: no Dask scheduler answered")
