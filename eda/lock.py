"""One build at a time per build folder, across processes: the test workers and the
regression's processes often ask for the same build at once, and two builds of one folder
would cost twice and could overwrite each other."""

import contextlib
import fcntl
import os

__all__ = ["build_lock"]


@contextlib.contextmanager
def build_lock(folder):
    """Hold an exclusive lock on ``folder`` (a lock file beside it, ``folder.lock``) for
    the ``with`` block; another process asking for the same folder waits for it."""
    path = f"{os.fspath(folder).rstrip(os.sep)}.lock"
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    with open(path, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)
