"""Which Dask scheduler the sweeps of this process run on, if any.

:func:`session` connects a :class:`distributed.Client` to a running scheduler (``--scheduler
ADDRESS``) or starts a :class:`distributed.LocalCluster` on this machine (``--scheduler
local``) for the time of a ``with`` block; :func:`active` is that client, or None outside
one (local processes, the default). The workers must have the project installed at the
same version (``pip install -e .`` on each, or one image); tasks carry their parameters
and mazes with them.
"""

import contextlib
import logging
import os
import re

from model.params import ParamError

__all__ = ["LOCAL", "CONNECT_TIMEOUT", "check_address", "session", "active", "parts",
           "where"]

#: ``--scheduler local``: a cluster of local worker processes started for the session.
LOCAL = "local"
#: Seconds to wait for a scheduler to answer.
CONNECT_TIMEOUT = 10
#: Tasks per worker thread a sweep is cut into on Dask: enough that progress moves, that
#: the workers end together and that a lost worker costs little.
TASKS_PER_THREAD = 4

#: The local cluster's workers: without the statistical profiler, which samples every
#: thread's stack every 10 ms (a cost of its own for tasks of pure computation).
WORKER_CONFIG = {"distributed.worker.profile.enabled": False}

_ADDRESS = re.compile(r"^(?:(tcp|tls|ws|wss)://)?([A-Za-z0-9_.\-]+|\[[0-9A-Fa-f:]+\]):"
                      r"(\d{1,5})$")

_client = None
_address = None


def check_address(text):
    """``text`` as a scheduler address: ``"local"``, or ``[tcp|tls|ws|wss://]HOST:PORT``
    (``tcp://`` added when no scheme is given); a :class:`ParamError` naming the problem
    otherwise."""
    if text == LOCAL:
        return LOCAL
    m = _ADDRESS.match(text or "")
    if not m or not 1 <= int(m.group(3)) <= 65535:
        raise ParamError(f"--scheduler {text!r}: give local or a scheduler's address, "
                         f"[tcp://]HOST:PORT (port 1 to 65535)")
    return f"{m.group(1) or 'tcp'}://{m.group(2)}:{m.group(3)}"


@contextlib.contextmanager
def session(address, workers=None, timeout=None):
    """Run the sweeps of the ``with`` block on Dask: on the scheduler at ``address``, or
    with ``"local"`` on a new :class:`distributed.LocalCluster` of ``workers`` processes
    (default one per core), one thread each. ``address`` None: local processes, as
    without Dask.

    Raises
    ------
    ParamError
        A bad address, or a scheduler that does not answer within ``timeout`` seconds.
    """
    global _client, _address
    if address is None:
        yield None
        return
    address = check_address(address)
    timeout = CONNECT_TIMEOUT if timeout is None else timeout
    from distributed import Client, LocalCluster
    import dask
    with contextlib.ExitStack() as stack:
        if address == LOCAL:
            stack.enter_context(dask.config.set(WORKER_CONFIG))
            cluster = stack.enter_context(LocalCluster(
                n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                processes=True, dashboard_address=None, silence_logs=logging.ERROR))
            target = cluster
        else:
            target = address
        try:
            client = stack.enter_context(Client(target, timeout=timeout,
                                                set_as_default=False))
        except (OSError, TimeoutError) as e:
            raise ParamError(f"--scheduler {address}: no Dask scheduler answered within "
                             f"{timeout} s ({type(e).__name__})") from None
        _client, _address = client, address
        try:
            yield client
        finally:
            _client = _address = None


def active():
    """The client of the :func:`session` under way, or None (local processes)."""
    return _client


def threads():
    """Worker threads of the session's cluster now (at least 1)."""
    info = _client.scheduler_info(n_workers=-1) if _client else {}
    return max(1, sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()))


def parts(workers):
    """How many jobs a sweep is cut into: ``workers`` (default one per core) for local
    processes; on Dask, :data:`TASKS_PER_THREAD` per worker thread of the cluster."""
    if _client is not None:
        return TASKS_PER_THREAD * threads()
    return (os.cpu_count() or 1) if workers is None else workers


def where(workers):
    """Where a sweep runs, for its progress line: ``"2 processes"``, or ``"Dask at
    tcp://...:8786 (2 workers)"``."""
    if _client is None:
        return f"{workers} process{'es' if workers > 1 else ''}"
    n = len(_client.scheduler_info(n_workers=-1).get("workers", {}))
    name = "a local cluster" if _address == LOCAL else _address
    return f"Dask at {name} ({n} worker{'s' if n != 1 else ''})"
