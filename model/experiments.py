"""The paper's experiments (SPEC section 3): Fig. 3, Fig. 4, the memory table, the oracle
bound, and a sensitivity sweep over the reconstructed constants."""

import functools
import math
import multiprocessing
import os
import statistics
import sys
import time

from .batch import batchable, run_many
from .learner import Learner
from .mmrl import MMRL, run_batch
from .params import LEARNERS, Params, ParamError
from .run import ALL_LEARNERS, SOFTWARE_LEARNERS, run
from .world import World, check_mazes

__all__ = ["FIG4_NC", "FIG4_SEEDS", "ALL_LEARNERS", "check_counts", "run_jobs", "sweep", "fig3", "fig4", "oracle_reward",
           "memory_table", "memory_totals", "sensitivity", "ci95", "learner_mode",
           "mmrl_modules", "mmrl_sensitivity", "param_docs", "Progress"]

FIG4_NC = (100, 250, 500, 1000, 2000, 5000, 10000)

#: Seeds of Fig. 4 by default (``make figures``): the lockstep batches make 100 cheap, and
#: at 20 most of the paired differences are within the noise.
FIG4_SEEDS = 100

# Two-sided 95% quantiles of Student's t, by degrees of freedom.
_T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306,
        9: 2.262, 10: 2.228, 11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145, 15: 2.131,
        16: 2.120, 17: 2.110, 18: 2.101, 19: 2.093, 20: 2.086, 24: 2.064, 29: 2.045,
        39: 2.023, 59: 2.001, 119: 1.980}


def ci95(values):
    """Half-width of the 95% confidence interval of the mean (Student's t)."""
    n = len(values)
    if n < 2:
        return 0.0
    df = n - 1
    t = _T95.get(df) or next((v for k, v in sorted(_T95.items()) if k >= df), 1.960)
    return t * statistics.stdev(values) / math.sqrt(n)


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
    :func:`model.batch.run_many`, or MMRL with :func:`model.mmrl.run_batch`), or one run;
    ``report`` (default :data:`_report`) is told the run-steps done as they are done. A
    batch of kind ``"trials"`` gives each run's trials and maze switches instead of its
    totals."""
    report = report or _report or (lambda n: None)
    kind = job[0]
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
    context; in this one for 1). ``job(task, report)`` (default :func:`_job`) runs one
    task, a module-level function returning a list of results and telling ``report`` the
    run-steps it has done; ``bar`` (a :class:`Progress` of whole runs of ``steps`` steps)
    shows them, batches under way included."""
    job = _job if job is None else job

    def advance(run_steps):
        if bar:
            bar.tick(min(bar.total, run_steps // steps) - bar.done)

    if workers > 1:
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
               progress=None):
    """The trials and maze switches of each run ``(learner, nc, seed)`` of ``tasks`` (the
    core's learners), as :func:`model.run.run` gives them, in lockstep batches over
    ``workers`` processes (default: every core); ``progress``, a :class:`Progress` of
    ``len(tasks)`` runs, shows them done. Returns ``{task: (trials, switches)}``."""
    params = Params() if params is None else params
    mazes = check_mazes(mazes, params)
    workers = (os.cpu_count() or 1) if workers is None else workers
    jobs = [("trials", part, steps, mode, params, mazes) for part in _split(list(tasks), workers)]
    return {task: (trials, switches)
            for task, trials, switches in run_jobs(jobs, workers, steps, progress)}


def sweep(learners=ALL_LEARNERS, ncs=FIG4_NC, seeds=20, steps=20000, mode="fixed", params=None,
          workers=None, progress=True, mazes=None):
    """Total reward (and RPs built) of every learner at every Nc over ``seeds`` seeds.

    Returns ``{(learner, nc): [(reward, rps), ...]}`` in seed order. ``"oracle"`` may be
    given as a learner. Runs are spread over ``workers`` processes (default: every core).
    ``mode`` is the arithmetic of the core's learners; MMRL always runs in float
    (:func:`learner_mode`). ``mazes`` (default: the six) must be of the grid of ``params``.
    ``progress`` reports on standard error (:class:`Progress`): what is run, then the runs
    done; a string is the name the lines start with (default ``"sweep (mode)"``).

    The runs go in lockstep batches, one per worker: the core's learners and the oracle
    with :func:`model.batch.run_many`, MMRL with :func:`model.mmrl.run_batch`; each run's
    result is that of :func:`model.run.run` for the same learner, Nc and seed. (A
    fixed-point format too wide for the batch's 64-bit integers,
    :func:`model.batch.batchable`, runs one run at a time.)
    """
    params = Params() if params is None else params
    if mode == "fixed":
        params.check_fixed()
    check_counts(seeds=seeds, steps=steps, workers=workers)
    for nc in ncs:
        check_counts(nc=nc)
    mazes = check_mazes(mazes, params)
    workers = (os.cpu_count() or 1) if workers is None else workers
    table = [(l, nc, s) for l in learners if l in LEARNERS for nc in ncs for s in range(seeds)]
    oracle = [("oracle", nc, s) for nc in ncs for s in range(seeds)] \
        if "oracle" in learners else []
    if batchable(params, mode):
        # each worker takes an equal share of the learners' runs, and of the oracle's
        jobs = [("batch", part, steps, mode, params, mazes) for part in _split(table, workers)]
        jobs += [("batch", part, steps, mode, params, mazes) for part in _split(oracle, workers)]
    else:
        jobs = [task + (steps, mode, params, mazes) for task in table + oracle]
    batches = 0
    if "mmrl" in learners:
        pairs = [(nc, s) for nc in ncs for s in range(seeds)]
        size = math.ceil(len(pairs) / max(1, workers))
        batches = math.ceil(len(pairs) / size)
        jobs += [("mmrl", pairs[i:i + size], steps, params, mazes)
                 for i in range(0, len(pairs), size)]
    total = len(learners) * len(ncs) * seeds
    bar = None
    if progress:
        names = ", ".join(l for l in learners if l != "oracle") \
            + (" and the oracle" if "oracle" in learners else "")
        intro = (f"{total} runs ({names}; {len(ncs)} Nc x {seeds} seeds, {steps} steps, "
                 f"{mode}) on {workers} process{'es' if workers > 1 else ''}, in lockstep "
                 f"batches")
        if batches:
            intro += f"; MMRL's {len(ncs) * seeds} in {batches}, last and longest"
        bar = Progress(progress if isinstance(progress, str) else f"sweep ({mode})", total,
                       intro=intro)
    out = {key: (reward, rps) for key, reward, rps in run_jobs(jobs, workers, steps, bar)}
    return {(l, nc): [out[(l, nc, s)] for s in range(seeds)] for l in learners for nc in ncs}


def fig4(ncs=FIG4_NC, seeds=FIG4_SEEDS, steps=20000, mode="fixed", params=None, workers=None,
         progress=True, learners=ALL_LEARNERS, mazes=None):
    """Total reward in ``steps`` steps against Nc: mean and 95% interval per learner, RPs
    built (mean and 95% interval), the oracle bound and each learner's fraction of it. The
    dictionary is what ``build/figures/fig4.json`` holds; each learner's ``mode`` is the
    arithmetic it ran in (``"float"`` for MMRL whatever ``mode`` is)."""
    res = sweep(tuple(learners) + ("oracle",), ncs, seeds, steps, mode, params, workers,
                progress, mazes)
    oracle = [statistics.mean(r for r, _ in res[("oracle", nc)]) for nc in ncs]
    out = {"nc": list(ncs), "seeds": seeds, "steps": steps, "mode": mode, "learners": {},
           "oracle": oracle}
    for l in learners:
        rewards = [[r for r, _ in res[(l, nc)]] for nc in ncs]
        out["learners"][l] = {
            "mode": learner_mode(l, mode),
            "mean": [statistics.mean(v) for v in rewards],
            "ci95": [ci95(v) for v in rewards],
            "rps": [statistics.mean(b for _, b in res[(l, nc)]) for nc in ncs],
            "rps_ci95": [ci95([b for _, b in res[(l, nc)]]) for nc in ncs],
            "oracle_fraction": [statistics.mean(v) / o for v, o in zip(rewards, oracle)],
        }
    out["paired"] = paired_differences(res, learners, ncs)
    return out


#: The differences Fig. 4's paired block holds, where both learners ran: (a, b) is a - b.
PAIRS = (("rp", "q"), ("rp", "ppc"), ("ppc", "q"), ("rp", "mmrl"))


def paired_differences(res, learners, ncs):
    """Seed by seed differences of total reward, ``{"a-b": {"mean": [...], "ci95": [...]}}``
    with one value per Nc: the mean of the per-seed differences and its Student's t
    interval. A seed gives every learner the same maze schedule (common random numbers),
    so the difference of two learners is far less noisy than either alone."""
    out = {}
    for a, b in PAIRS:
        if a in learners and b in learners:
            diffs = [[ra - rb for (ra, _), (rb, _) in zip(res[(a, nc)], res[(b, nc)])]
                     for nc in ncs]
            out[f"{a}-{b}"] = {"mean": [statistics.mean(d) for d in diffs],
                               "ci95": [ci95(d) for d in diffs]}
    return out


def fig3(nc=1000, seed=0, steps=20000, mode="fixed", params=None, learners=ALL_LEARNERS,
         mazes=None):
    """Steps per trial over time and the active maze, for each learner (one seed; MMRL in
    float, see :func:`learner_mode`).

    Returns what ``build/figures/fig3.json`` holds: ``switches``, the ``(step, maze)`` from
    which each maze is active, within the run (the world also draws a maze on the last
    step, for a step that is never taken: it is left out); ``maze_names``; and per learner
    its ``trials`` (``(step, length, success, maze)``), ``total_reward``, ``rps_built``,
    the ``events`` counted and, for the learners that detect changes, ``event_steps``: the
    steps of each event that happened (``{name: [step, ...]}``, the names of
    :data:`model.trace.Event.NAMES`; an event comes with the end of a trial and has
    that trial's step in ``trials``).
    """
    from .trace import Event
    mazes = check_mazes(mazes, params if params is not None else Params())
    out = {"nc": nc, "seed": seed, "steps": steps, "mode": mode,
           "maze_names": [m.name for m in mazes], "learners": {}}
    for l in learners:
        m = learner_mode(l, mode)
        traced = l in ("ppc", "rp")       # the learners with events
        r = run(l, nc, seed, steps, m, params, mazes, trace=traced)
        out["switches"] = [list(sw) for sw in r.switches if sw[0] < steps]
        info = {"mode": m, "trials": r.trials, "total_reward": r.total_reward,
                "rps_built": r.rps_built, "events": r.events}
        if traced:
            info["event_steps"] = {
                name: [x.step for x in r.records if x.events >> i & 1]
                for i, name in enumerate(Event.NAMES) if r.events[name]}
        out["learners"][l] = info
    return out


def oracle_reward(nc, seed, steps=20000, params=None, mazes=None):
    """Reward of a robot that knows the active maze and walks its shortest path from where
    it stands, in the same world (same seed, same maze sequence) as the learners."""
    params = Params() if params is None else params
    world = World(nc, seed, params.trial_limit, check_mazes(mazes, params))
    policies = []
    for m in world.mazes:
        policies.append([(m.optimal_actions(s) or (0,))[0] for s in range(m.n_states)])
    state, _, _ = world.observe()
    for _ in range(steps):
        state, _, _ = world.step(policies[world.maze][state])
    return world.total_reward


def memory_table(params=None, rps=None):
    """Data words and bits each learner holds, counted from its real structures.

    ``rps`` (per learner) is how many RPs count as used; the RP memory is also given as
    allocated (``rp_slots``). MMRL's rows are the sizes of its arrays, at the width they are
    stored in (float64). Returns ``{learner: [(structure, words, bits per word)]}``.
    """
    p = Params() if params is None else params
    rps = rps or {}
    probe = {k: Learner(p, k, "fixed" if _fixed_ok(p) else "float") for k in LEARNERS}
    table = {}
    for k, agent in probe.items():
        rows = [("Q-table", len(agent.q), p.q_width),
                ("LFSR", 1, 31),
                ("previous state and action", 1, p.state_bits + 2)]
        if agent.detect:
            rows += [("R window and fill count", 1, p.rate_window
                      + p.rate_window.bit_length()),
                     ("success run counter", 1, p.success_run.bit_length()),
                     ("visit counters", len(agent.visits), p.visit_bits),
                     ("mode and episode flags", 1, 2 + 2)]
        if agent.use_rp:
            used = rps.get(k, p.rp_slots)
            rows += [("RP memory (allocated)", p.rp_slots * p.n_states, 2),
                     ("RP memory (used)", used * p.n_states, 2),
                     ("RP cursor, count, write slot, tries", 1,
                      2 * p.rp_index_bits + 2 * p.rp_count_bits)]
        table[k] = rows
    m = MMRL(p)
    table["mmrl"] = [
        ("transition predictors", m.pred.size, 8 * m.pred.itemsize),
        ("Q-tables", m.qs.size, 8 * m.qs.itemsize),
        ("responsibilities", m.lam.size, 8 * m.lam.itemsize),
        ("LFSR", 1, 31),
        ("previous state and action", 1, p.state_bits + 2)]
    return table


def _fixed_ok(p):
    try:
        p.check_fixed()
        return True
    except ParamError:
        return False


#: The rows of :func:`memory_table` that count as data words: the learned tables.
DATA_ROWS = ("Q-table", "RP memory (used)", "transition predictors", "Q-tables")


def memory_totals(table):
    """Per learner: the data words (the learned tables, :data:`DATA_ROWS`: Q entries, used
    RP entries, MMRL's predictor and Q entries) and total bits of everything held
    (allocated RP memory, not the 'used' row)."""
    out = {}
    for k, rows in table.items():
        words = sum(w for name, w, _ in rows if name in DATA_ROWS)
        bits = sum(w * b for name, w, b in rows if name != "RP memory (used)")
        out[k] = {"data_words": words, "bits": bits}
    return out


SENSITIVITY = {
    "rate_window": (2, 3, 5),
    "rate_threshold": (0.3, 0.5, 0.9),
    "visit_threshold": (2, 3, 5),
    "success_run": (5, 10, 20),
    "corr_threshold": (0.6, 0.8, 0.9),
}


def sensitivity(ncs=(250, 1000, 5000), seeds=10, steps=20000, mode="fixed", params=None,
                workers=None, progress=True, grid=None, mazes=None):
    """Mean total reward of the RP and PPC learners as one reconstructed constant at a time
    moves away from its default.

    Returns ``{"nc", "seeds", "steps", "sweeps", "q", "defaults", "symbols"}``:
    ``sweeps[name][value]`` is ``{learner: [mean per nc], "ci95": {learner: [95% interval
    per nc]}}``; ``q`` is Q-learning's ``{"mean", "ci95"}`` per nc, the reference (it has no
    detection, so none of these constants moves it); ``defaults[name]`` is the value of
    ``params`` each sweep moves away from; ``symbols[name]`` the paper's symbol
    (:func:`param_docs`).
    """
    base = Params() if params is None else params
    grid = SENSITIVITY if grid is None else grid
    start = time.monotonic()
    runs = (1 + sum(len(v) for v in grid.values()) * 2) * len(ncs) * seeds
    if progress:
        sys.stderr.write(f"sensitivity: {runs} runs ({len(grid)} constants, "
                         f"{sum(len(v) for v in grid.values())} settings x PPC and RP, and "
                         f"Q-learning once; {len(ncs)} Nc x {seeds} seeds, {steps} steps)\n")
    res = sweep(("q",), ncs, seeds, steps, mode, base, workers, False, mazes)
    q = [[r for r, _ in res[("q", nc)]] for nc in ncs]
    out = {}
    for name, values in grid.items():
        out[name] = {}
        for v in values:
            t0 = time.monotonic()
            p = base.replace(**{name: v})
            res = sweep(("ppc", "rp"), ncs, seeds, steps, mode, p, workers, False, mazes)
            rewards = {l: [[r for r, _ in res[(l, nc)]] for nc in ncs] for l in ("ppc", "rp")}
            out[name][v] = {l: [statistics.mean(x) for x in rewards[l]] for l in rewards}
            out[name][v]["ci95"] = {l: [ci95(x) for x in rewards[l]] for l in rewards}
            if progress:
                sys.stderr.write(f"sensitivity: {name}={v} done, {time.monotonic() - t0:.1f} s "
                                 f"({time.monotonic() - start:.1f} s in all)\n")
    symbols = {name: doc[0] for name, doc in param_docs().items() if name in grid and doc[0]}
    return {"nc": list(ncs), "seeds": seeds, "steps": steps, "sweeps": out,
            "q": {"mean": [statistics.mean(x) for x in q], "ci95": [ci95(x) for x in q]},
            "defaults": {name: getattr(base, name) for name in grid}, "symbols": symbols}


def param_docs(keep_together=" "):
    """Each :class:`~model.params.Params` field's symbol in the paper (``"K"``, ``"c_th"``;
    None where it has none) and its description, read from the class's docstring, where
    they are written once: ``{name: (symbol, description)}`` in the order of the fields.

    The spaces inside the docstring's literals (``0 < Rg <= 1``) become ``keep_together``:
    a character a text wrapper does not break at keeps each on one line."""
    import dataclasses
    import re
    docs, names, lines = {}, [], []
    text = Params.__doc__.split("----------", 1)[1]
    for line in text.splitlines() + ["end : end"]:
        head = re.fullmatch(r"    (\w+(?:, \w+)*) : .*", line)
        if head or not line.strip():
            if names and lines:
                desc = re.sub(r"``([^`]*)``|:\w+:`~?([^`]*)`",
                              lambda m: (m[1] or m[2]).replace(" ", keep_together),
                              " ".join(lines))
                symbol = re.match(r"\[([^\]]+)\]\s*", desc)
                for name in names:
                    docs[name] = (symbol[1] if symbol else None,
                                  desc[symbol.end():] if symbol else desc)
                names, lines = [], []
            if head:
                names = head[1].split(", ")
        elif names:
            lines.append(line.strip())
    return {f.name: docs.get(f.name, (None, "")) for f in dataclasses.fields(Params)}


MMRL_SENSITIVITY = {
    "mmrl_rho": (0.5, 0.9, 0.99),
    "mmrl_eta": (0.05, 0.25, 1.0),
    "mmrl_floor": (1e-6, 1e-3, 1e-2),
    "mmrl_init_noise": (0.01, 0.1, 1.0),
    "mmrl_modules": (1, 2, 6, 12),
}


def _modules_job(job):
    pairs, steps, params, mazes = job
    worlds, (lam_sum, count) = run_batch(pairs, steps, params, mazes, by_maze=True)
    out = []
    for k, w in enumerate(worlds):
        seen = [m for m in range(count.shape[1]) if count[k, m]]
        mean = {m: lam_sum[k, m] / count[k, m] for m in seen}
        owners = {m: int(mean[m].argmax()) for m in seen}
        out.append((w.total_reward, len(set(owners.values())), len(seen),
                    statistics.mean(float(mean[m][owners[m]]) for m in seen)))
    return out


def mmrl_modules(ncs=(250, 1000, 5000), seeds=10, steps=20000, params=None, workers=None,
                 mazes=None):
    """Whether MMRL's modules specialise: per run, each maze's *owner* is the module with the
    largest mean responsibility over the decisions taken in that maze. Per Nc: the mean
    reward, the mean number of distinct owners over the mazes met (1: one module serves
    every maze), the mean number of mazes met, and the owners' mean responsibility."""
    params = Params() if params is None else params
    check_counts(seeds=seeds, steps=steps, workers=workers)
    for nc in ncs:
        check_counts(nc=nc)
    mazes = check_mazes(mazes, params)
    workers = (os.cpu_count() or 1) if workers is None else workers
    out = {"nc": list(ncs), "seeds": seeds, "steps": steps, "modules": params.mmrl_modules,
           "reward": [], "distinct_owners": [], "mazes_met": [], "owner_responsibility": []}
    for nc in ncs:
        pairs = [(nc, s) for s in range(seeds)]
        size = math.ceil(len(pairs) / max(1, workers))
        jobs = [(pairs[i:i + size], steps, params, mazes) for i in range(0, len(pairs), size)]
        if workers > 1:
            with multiprocessing.get_context("fork").Pool(workers) as pool:
                rows = [r for part in pool.map(_modules_job, jobs) for r in part]
        else:
            rows = [r for job in jobs for r in _modules_job(job)]
        for key, col in zip(("reward", "distinct_owners", "mazes_met",
                             "owner_responsibility"), zip(*rows)):
            out[key].append(statistics.mean(col))
    return out


def mmrl_sensitivity(ncs=(250, 1000, 5000), seeds=10, steps=20000, params=None, workers=None,
                     progress=True, grid=None, mazes=None):
    """Mean total reward of MMRL as one of its constants at a time moves away from its
    default, beside the float Q-learner's. Returns ``{"q": [mean per nc], "sweeps": {name:
    {value: [mean per nc]}}}``."""
    base = Params() if params is None else params
    grid = MMRL_SENSITIVITY if grid is None else grid
    res = sweep(("q",), ncs, seeds, steps, "float", base, workers, False, mazes)
    out = {"nc": list(ncs), "seeds": seeds,
           "q": [statistics.mean(r for r, _ in res[("q", nc)]) for nc in ncs], "sweeps": {}}
    for name, values in grid.items():
        out["sweeps"][name] = {}
        for v in values:
            res = sweep(("mmrl",), ncs, seeds, steps, "float", base.replace(**{name: v}),
                        workers, False, mazes)
            out["sweeps"][name][v] = [statistics.mean(r for r, _ in res[("mmrl", nc)])
                                      for nc in ncs]
            if progress:
                sys.stderr.write(f"mmrl sensitivity: {name}={v} done\n")
    return out


def detection_cost(nc=1000, seeds=20, steps=20000, mode="fixed", params=None, mazes=None):
    """What detecting a change costs the RP system: for every switch to a different maze,
    the steps until the next detection (within the same maze period), and how the steps of
    the run are spent (trying RPs, learning, holding)."""
    from .learner import TRY
    from .trace import Event
    check_counts(seeds=seeds)
    latencies, missed, switches = [], 0, 0
    loads = accepts = detects = try_steps = total = 0
    for seed in range(seeds):
        r = run("rp", nc, seed, steps, mode, params, mazes, trace=True)
        recs = r.records
        detect_steps = [x.step for x in recs if x.events & Event.DETECT]
        for (t0, m), (_, prev) in zip(r.switches[1:], r.switches):
            if m == prev or t0 >= steps:      # (a draw on the last step is for no step)
                continue
            switches += 1
            hit = next((t for t in detect_steps if t0 <= t < t0 + nc), None)
            if hit is None:
                missed += 1
            else:
                latencies.append(hit - t0)
        detects += r.events["detect"]
        loads += r.events["load"]
        accepts += r.events["accept"]
        try_steps += sum(1 for x in recs if x.mode == TRY)
        total += len(recs)
    return {
        "nc": nc, "seeds": seeds, "switches_to_another_maze": switches,
        "detected_within_period": switches - missed,
        "latency_median": statistics.median(latencies) if latencies else None,
        "latency_mean": statistics.mean(latencies) if latencies else None,
        "detections": detects, "loads_per_detection": loads / detects if detects else 0,
        "accepted_loads": accepts, "loads": loads,
        "fraction_of_steps_trying_rps": try_steps / total,
    }
