"""How the experiments' runs are spread: the sweep of learners over Nc and seeds in lockstep
batches over local processes, the progress it shows, and the interval every table gives.

:func:`sweep` (and :func:`trial_runs`) cut the runs into batches, one per worker
(:func:`model.engine.batch.run_many` for the core's learners and the oracle,
:func:`model.mmrl.run_batch` for MMRL), and :func:`run_jobs` runs any list of such jobs on a
``multiprocessing`` pool (fork context), counting the run-steps done as they are done, or
in a :func:`model.cluster.session` on its Dask cluster (:func:`model.cluster.run_tasks`).
"""

import functools
import math
import multiprocessing
import statistics
import sys
import time

from model.cluster import active, parts, run_tasks, where
from model.engine.batch import batchable, run_many
from model.mmrl import run_batch
from model.params import LEARNERS, Params, ParamError
from model.run import ALL_LEARNERS, SOFTWARE_LEARNERS, oracle_reward, run
from model.world import check_mazes

__all__ = ["FIG4_NC", "FIG4_SEEDS", "t95", "ci95", "Progress", "learner_mode", "check_counts",
           "run_jobs", "trial_runs", "sweep", "ENGINES", "set_engine", "check_engine",
           "engine_run"]

#: How a sweep runs its runs: ``"compiled"`` (:mod:`model.engine.compiled`, the default),
#: ``"batch"`` (the lockstep numpy batches, :mod:`model.engine.batch`,
#: :func:`model.mmrl.run_batch`) or ``"scalar"`` (:func:`model.run.run`, one run at a
#: time); the results are the same.
ENGINES = ("compiled", "batch", "scalar")

#: The engine of a sweep that names none (:func:`set_engine`; ``--engine`` of the CLI).
ENGINE = "compiled"


def check_engine(engine):
    """``engine`` (None: :data:`ENGINE`), refused with a :class:`ParamError` if it is not
    one of :data:`ENGINES`."""
    engine = ENGINE if engine is None else engine
    if engine not in ENGINES:
        raise ParamError(f"engine {engine!r}: must be one of {', '.join(ENGINES)}")
    return engine


def engine_run(*args, **kwargs):
    """:func:`model.run.run` on the default engine (:data:`ENGINE`): the compiled
    engine's :func:`model.engine.compiled.run` (no ``source``) for ``"compiled"``."""
    if ENGINE == "compiled" and kwargs.get("source") is None:
        from model.engine.compiled import run as compiled_run
        kwargs.pop("source", None)
        return compiled_run(*args, **kwargs)
    return run(*args, **kwargs)


def set_engine(engine):
    """Make ``engine`` the default of every sweep (and golden trace) in this process."""
    global ENGINE
    ENGINE = check_engine(engine)

FIG4_NC = (100, 250, 500, 1000, 2000, 5000, 10000)

#: Seeds of Fig. 4 by default (``make figures``): the lockstep batches make 100 cheap, and
#: at 20 most of the paired differences are within the noise.
FIG4_SEEDS = 100

# Two-sided 95% quantiles of Student's t, by degrees of freedom.
_T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306,
        9: 2.262, 10: 2.228, 11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145, 15: 2.131,
        16: 2.120, 17: 2.110, 18: 2.101, 19: 2.093, 20: 2.086, 24: 2.064, 29: 2.045,
        39: 2.023, 59: 2.001, 119: 1.980}


def t95(df):
    """Two-sided 95% quantile of Student's t with ``df`` degrees of freedom (between the
    table's entries, that of the next larger tabled ``df``; 1.960 beyond it)."""
    return _T95.get(df) or next((v for k, v in sorted(_T95.items()) if k >= df), 1.960)


def ci95(values):
    """Half-width of the 95% confidence interval of the mean (Student's t)."""
    n = len(values)
    if n < 2:
        return 0.0
    return t95(n - 1) * statistics.stdev(values) / math.sqrt(n)


class Progress:
    """A progress report on standard error: the counter of runs done and the time taken.

    On a terminal the line is rewritten in place (twice a second at most); into a file or
    a pipe a line is written every ``every`` seconds, so that a log is not one long line.

    Parameters
    ----------
    what : str
        What is counted, the start of each line (``"fig4"``).
    total : int
        Runs to be done.
    stream : file, optional
        Default: standard error.
    intro : str, optional
        A line written first: what the phase is about to do.
    every : float
        Seconds between lines when ``stream`` is not a terminal.
    """

    def __init__(self, what, total, stream=None, intro=None, every=10.0):
        self.what, self.total, self.done = what, total, 0
        self.stream = sys.stderr if stream is None else stream
        self.tty = getattr(self.stream, "isatty", lambda: False)()
        self.every = 0.5 if self.tty else every
        self.start = self.last = time.monotonic()
        if intro:
            self.stream.write(f"{what}: {intro}\n")
            self.stream.flush()

    def tick(self, n=1):
        """Count ``n`` runs done (0: only refresh the time shown)."""
        self.done += n
        now = time.monotonic()
        if now - self.last >= self.every or self.done == self.total and n:
            self.last = now
            end = "\n" if self.done == self.total or not self.tty else "\r"
            self.stream.write(f"{self.what}: {self.done}/{self.total} runs, "
                              f"{now - self.start:.1f} s{end}")
            self.stream.flush()


def learner_mode(learner, mode):
    """The arithmetic an experiment runs ``learner`` in when ``mode`` is asked for: the
    software learners (MMRL) run in float whatever is asked."""
    return "float" if learner in SOFTWARE_LEARNERS else mode


def _one(task):
    learner, nc, seed, steps, mode, params, mazes = task
    if learner == "oracle":
        return task[:3], oracle_reward(nc, seed, steps, params, mazes), 0
    r = run(learner, nc, seed, steps, learner_mode(learner, mode), params, mazes)
    return task[:3], r.total_reward, r.rps_built


#: In a worker of :func:`sweep`'s pool: adds run-steps done to the sweep's shared counter.
_report = None


def _share(counter):
    """Pool initializer: :data:`_report` adds to ``counter`` (a shared integer)."""
    global _report

    def report(n):
        with counter.get_lock():
            counter.value += n
    _report = report


def _job(job, report=None):
    """A batch of runs in lockstep (the core's learners and the oracle with
    :func:`model.engine.batch.run_many`, or MMRL with :func:`model.mmrl.run_batch`), or one run;
    ``report`` (default :data:`_report`) is told the run-steps done as they are done. A
    batch of kind ``"trials"`` gives each run's trials and maze switches instead of its
    totals."""
    report = report or _report or (lambda n: None)
    kind = job[0]
    if kind == "compiled":
        from model.engine.compiled import run_many as compiled_many
        _, tasks, steps, mode, params, mazes = job
        totals = compiled_many(tasks, steps, mode, params, mazes, report=report)
        return [(task, reward, rps) for task, (reward, rps) in zip(tasks, totals)]
    if kind == "compiled-mmrl":
        from model.engine.compiled_mmrl import run_batch as compiled_mmrl
        _, pairs, steps, params, mazes = job
        worlds = compiled_mmrl(pairs, steps, params, mazes, keep_trials=False)
        report(len(pairs) * steps)
        return [(("mmrl", nc, s), w.total_reward, 0) for (nc, s), w in zip(pairs, worlds)]
    if kind == "compiled-trials":
        from model.engine.compiled import trial_runs as compiled_trials
        _, tasks, steps, mode, params, mazes = job
        return compiled_trials(tasks, steps, mode, params, mazes, report)
    if kind == "batch":
        _, tasks, steps, mode, params, mazes = job
        learners, world, _ = run_many(tasks, steps, mode, params, mazes, report=report)
        built = [0] * len(tasks) if learners is None else learners.rps_built.tolist()
        return [(task, int(reward), rps)
                for task, reward, rps in zip(tasks, world.total_reward.tolist(), built)]
    if kind == "trials":
        _, tasks, steps, mode, params, mazes = job
        _, world, _ = run_many(tasks, steps, mode, params, mazes, report=report,
                               keep_trials=True)
        return [(task, world.trial_log[i], world.switches(i)) for i, task in enumerate(tasks)]
    if kind == "mmrl" and isinstance(job[1], list):
        _, pairs, steps, params, mazes = job
        worlds = run_batch(pairs, steps, params, mazes)
        report(len(pairs) * steps)
        return [(("mmrl", nc, s), w.total_reward, 0) for (nc, s), w in zip(pairs, worlds)]
    out = [_one(job)]
    report(job[3])
    return out


def check_counts(**counts):
    """Refuse a count (steps, seeds, workers) that is not a positive integer."""
    for name, v in counts.items():
        if v is not None and (not isinstance(v, int) or isinstance(v, bool) or v < 1):
            raise ParamError(f"{name}={v!r}: must be a positive integer")


def _split(items, parts):
    """``items`` dealt round-robin into at most ``parts`` lists of near-equal length (none
    if there are no items)."""
    parts = min(parts, len(items))
    return [items[i::parts] for i in range(parts)]


def _reporting(job, task):
    """In a worker: ``job(task, report)`` with the pool's shared counter as ``report``."""
    return job(task, _report or (lambda n: None))


def run_jobs(jobs, workers, steps, bar=None, job=None):
    """Every result of ``jobs``, as the jobs finish, on ``workers`` processes (fork
    context; in this one for 1), or in a :func:`model.cluster.session` on its Dask
    cluster, in the order of the jobs. ``job(task, report)`` (default :func:`_job`) runs one
    task, a module-level function returning a list of results and telling ``report`` the
    run-steps it has done; ``bar`` (a :class:`Progress` of whole runs of ``steps`` steps)
    shows them, batches under way included."""
    job = _job if job is None else job

    def advance(run_steps):
        if bar:
            bar.tick(min(bar.total, run_steps // steps) - bar.done)

    if active() is not None:
        for results in run_tasks(job, list(jobs), advance):
            yield from results
    elif workers > 1:
        ctx = multiprocessing.get_context("fork")
        counter = ctx.Value("q", 0)
        with ctx.Pool(workers, initializer=_share, initargs=(counter,)) as pool:
            it = pool.imap_unordered(functools.partial(_reporting, job), jobs, chunksize=1)
            for _ in jobs:
                while True:
                    try:
                        results = it.next(timeout=1.0)
                        break
                    except multiprocessing.TimeoutError:
                        advance(counter.value)      # a batch under way: the runs move
                advance(counter.value)
                yield from results
    else:
        done = [0]

        def report(n):
            done[0] += n
            advance(done[0])
        for task in jobs:
            yield from job(task, report)


def trial_runs(tasks, steps=20000, mode="fixed", params=None, mazes=None, workers=None,
               progress=None, engine=None):
    """The trials and maze switches of each run ``(learner, nc, seed)`` of ``tasks`` (the
    core's learners), as :func:`model.run.run` gives them, in lockstep batches over
    ``workers`` processes (default: every core); ``progress``, a :class:`Progress` of
    ``len(tasks)`` runs, shows them done. Returns ``{task: (trials, switches)}``. The
    ``engine`` (:data:`ENGINES`; default :data:`ENGINE`) is the compiled engine's or the
    lockstep batch's (``"scalar"`` runs the batch too)."""
    params = Params() if params is None else params
    mazes = check_mazes(mazes, params)
    workers = parts(workers)
    kind = "compiled-trials" if check_engine(engine) == "compiled" else "trials"
    jobs = [(kind, part, steps, mode, params, mazes) for part in _split(list(tasks), workers)]
    return {task: (trials, switches)
            for task, trials, switches in run_jobs(jobs, workers, steps, progress)}


def sweep(learners=ALL_LEARNERS, ncs=FIG4_NC, seeds=20, steps=20000, mode="fixed", params=None,
          workers=None, progress=True, mazes=None, engine=None):
    """Total reward (and RPs built) of every learner at every Nc over ``seeds`` seeds.

    Returns ``{(learner, nc): [(reward, rps), ...]}`` in seed order. ``"oracle"`` may be
    given as a learner. Runs are spread over ``workers`` processes (default: every core).
    ``mode`` is the arithmetic of the core's learners; MMRL always runs in float
    (:func:`learner_mode`). ``mazes`` (default: the six) must be of the grid of ``params``.
    ``progress`` reports on standard error (:class:`Progress`): what is run, then the runs
    done; a string is the name the lines start with (default ``"sweep (mode)"``).

    The runs go in lockstep batches, one per worker: the core's learners and the oracle
    with :func:`model.engine.batch.run_many`, MMRL with :func:`model.mmrl.run_batch`; each run's
    result is that of :func:`model.run.run` for the same learner, Nc and seed. (A
    fixed-point format too wide for the batch's 64-bit integers,
    :func:`model.engine.batch.batchable`, runs one run at a time.) That is the ``"batch"``
    engine; the default, ``"compiled"`` (:data:`ENGINES`, :data:`ENGINE`), runs each
    worker's share on :mod:`model.engine.compiled` and MMRL's on
    :mod:`model.engine.compiled_mmrl`, and ``"scalar"`` runs :func:`model.run.run` one
    run at a time; the results are the same.
    """
    engine = check_engine(engine)
    params = Params() if params is None else params
    if mode == "fixed":
        params.check_fixed()
    check_counts(seeds=seeds, steps=steps, workers=workers)
    for nc in ncs:
        check_counts(nc=nc)
    mazes = check_mazes(mazes, params)
    workers = parts(workers)
    table = [(l, nc, s) for l in learners if l in LEARNERS for nc in ncs for s in range(seeds)]
    oracle = [("oracle", nc, s) for nc in ncs for s in range(seeds)] \
        if "oracle" in learners else []
    if engine == "compiled":
        jobs = [("compiled", part, steps, mode, params, mazes)
                for part in _split(table + oracle, workers)]
    elif engine == "batch" and batchable(params, mode):
        # each worker takes an equal share of the learners' runs, and of the oracle's
        jobs = [("batch", part, steps, mode, params, mazes) for part in _split(table, workers)]
        jobs += [("batch", part, steps, mode, params, mazes) for part in _split(oracle, workers)]
    else:
        jobs = [task + (steps, mode, params, mazes) for task in table + oracle]
    batches = 0
    if "mmrl" in learners and engine == "scalar":
        jobs += [("mmrl", nc, s, steps, "float", params, mazes) for nc in ncs
                 for s in range(seeds)]
    elif "mmrl" in learners:
        pairs = [(nc, s) for nc in ncs for s in range(seeds)]
        size = math.ceil(len(pairs) / max(1, workers))
        batches = math.ceil(len(pairs) / size)
        jobs += [("compiled-mmrl" if engine == "compiled" else "mmrl", pairs[i:i + size],
                  steps, params, mazes) for i in range(0, len(pairs), size)]
    total = len(learners) * len(ncs) * seeds
    bar = None
    if progress:
        names = ", ".join(l for l in learners if l != "oracle") \
            + (" and the oracle" if "oracle" in learners else "")
        how = {"compiled": "on the compiled engine", "batch": "in lockstep batches",
               "scalar": "one run at a time"}[engine]
        intro = (f"{total} runs ({names}; {len(ncs)} Nc x {seeds} seeds, {steps} steps, "
                 f"{mode}) on {where(workers)}, {how}")
        if batches:
            intro += f"; MMRL's {len(ncs) * seeds} in {batches}, last and longest"
        bar = Progress(progress if isinstance(progress, str) else f"sweep ({mode})", total,
                       intro=intro)
    out = {key: (reward, rps) for key, reward, rps in run_jobs(jobs, workers, steps, bar)}
    return {(l, nc): [out[(l, nc, s)] for s in range(seeds)] for l in learners for nc in ncs}
