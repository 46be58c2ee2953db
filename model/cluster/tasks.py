"""Seeded tasks on the session's Dask cluster (:mod:`.scheduler`), gathered in task order.

:func:`run_tasks` is the Dask side of :func:`model.studies.sweep.run_jobs`: each task is
``job(task, report)`` run on a worker, its results handed back in the order of the tasks
(so a sweep's results do not depend on which worker ran what, or when), its run-steps
counted towards the progress line as each task ends. A task whose worker is lost is run
again on another by the scheduler (its ``allowed-failures``): tasks are seeded, so the
result is the same. :func:`pool` gives the commands that use a
:class:`concurrent.futures.Executor` (``sim.regress``, ``sim.rtl_fig4``) the cluster's
executor in a session, a process pool outside one.
"""

import concurrent.futures
import contextlib

from .scheduler import active

__all__ = ["run_tasks", "pool"]


def _counted(job, task):
    """On a worker: ``job(task, report)`` and the run-steps it reported."""
    done = [0]

    def report(n):
        done[0] += n
    results = job(task, report)
    return results, done[0]


def run_tasks(job, tasks, advance=None):
    """Each task's ``job(task, report)`` on the session's cluster; yields the tasks'
    results in task order, as soon as a task and those before it have ended.

    Parameters
    ----------
    job : callable
        A module-level function (workers import it by name) of a task and a ``report``
        callable that it tells the run-steps it has done.
    tasks : list
        The tasks, each picklable.
    advance : callable, optional
        Called with the run-steps done so far each time a task ends.
    """
    from distributed import as_completed
    client = active()
    if client is None:
        raise RuntimeError("run_tasks needs a Dask session (model.cluster.session)")
    futures = client.map(_counted, [job] * len(tasks), tasks, pure=False)
    index = {f.key: i for i, f in enumerate(futures)}
    held, following, steps = {}, 0, 0
    for future, (results, done) in as_completed(futures, with_results=True,
                                                loop=client.loop):
        steps += done
        if advance:
            advance(steps)
        held[index[future.key]] = results
        while following in held:
            yield held.pop(following)
            futures[following] = None           # its result is no longer kept on the cluster
            following += 1


@contextlib.contextmanager
def pool(jobs, mp_context=None):
    """A :class:`concurrent.futures.Executor`: the session's Dask cluster's (tasks not
    pure: each submitted task runs), or outside a session a process pool of ``jobs``
    processes (``mp_context``: their start method)."""
    client = active()
    if client is not None:
        executor = client.get_executor(pure=False)
        try:
            yield executor
        finally:
            executor.shutdown(wait=True)
        return
    with concurrent.futures.ProcessPoolExecutor(max_workers=jobs,
                                                mp_context=mp_context) as executor:
        yield executor
