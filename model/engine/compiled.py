"""The compiled engine: the learners of :mod:`model.learner` in the worlds of
:mod:`model.world` (and :class:`hdl.world.WorldReference`,
:class:`sim.stimulus.RandomObservations`) as numba kernels, bit for bit the scalar model's.

A run here gives what :func:`model.run.run` gives for the same learner, Nc, seed, mode and
parameters: the same trace record at every step, the same Q-table, RP memory, registers,
LFSR state and event counts after it, the same trials and maze switches
(``tests/test_compiled.py`` holds it, record by record, over the regression's random
configurations). The scalar model stays the readable reference; this is the fast one.

- :func:`run`: one run, :func:`model.run.run`'s interface (``learner="mmrl"`` included);
- :class:`CompiledRun`: a learner and its world, stepped in chunks, from any fresh world
  object of the three kinds (:meth:`CompiledRun.from_world`);
- :func:`run_many`: many runs' totals, for the sweeps;
- :func:`model.engine.compiled_mmrl.run_batch`: MMRL's runs in lockstep.

The kernels are :mod:`model.engine.compiled_kernel` (the learner) and
:mod:`model.engine.compiled_world` (the worlds and the run loops). They are compiled on
first use and cached next to their sources (``__pycache__``); :func:`_check_cache` drops
that cache when any of the kernels' sources changed, since numba checks only the file of
the function it loads.
"""

import numpy as np

from ..lfsr import seed_state
from ..params import LEARNERS, Params, ParamError
from ..trace import Event, TraceRecord
from ..world import World, check_mazes
from . import compiled_kernel as K
from .compiled_config import Draws, FreshWorld, kernel_config, tables
from .compiled_world import run_loop

__all__ = ["CompiledRun", "FreshWorld", "run", "run_many", "trial_runs", "trace_array",
           "kernel_config", "ENGINE_KINDS"]

#: What the compiled engine runs: the core's learners and the oracle.
ENGINE_KINDS = LEARNERS + ("oracle",)

_EMPTY = np.zeros(0, dtype=np.int64)
_NO_RECORDS = np.zeros((0, len(TraceRecord._fields)), dtype=np.int64)


class CompiledRun:
    """A learner (or the oracle) and its world on the compiled kernels, stepped in chunks
    (:meth:`advance`); the state of :class:`model.learner.Learner` and of the world after
    the steps taken.

    Parameters
    ----------
    params : Params
    kind : str
        ``"q"``, ``"ppc"``, ``"rp"`` or ``"oracle"`` (:func:`model.run.oracle_reward`'s
        walker: the first shortest-path action of the active maze).
    mode : str
        ``"fixed"`` or ``"float"``.
    seed : int
        The learner's seed (its LFSR starts from :func:`model.lfsr.seed_state` of it).
    world : object
        A world that has not stepped yet: a :class:`model.world.World`, a
        :class:`hdl.world.WorldReference` or a :class:`sim.stimulus.RandomObservations`.
        It is read, not stepped: the run steps its own copy.
    keep_trials : bool
        Keep the trials (:attr:`trials`); a maze world's only.
    config : tuple, optional
        :func:`kernel_config` of the run's parameters, kind, mode and world, when the
        caller has it (the kernels do not change it).
    draws : Draws, optional
        The world's maze draws, when another run of the same world has them.

    Attributes
    ----------
    q : ndarray
        The Q-table, ``q[4*s + a]`` (integers in units of ``2**-q_frac`` in fixed point).
    rp : ndarray, shape (rp_slots, n_states)
        The RP memory.
    reg, wreg : ndarray
        The learner's and the world's registers (:mod:`model.engine.compiled_kernel`).
    """

    def __init__(self, params, kind, mode, seed, world, keep_trials=True, config=None,
                 draws=None):
        if kind not in ENGINE_KINDS:
            raise ParamError(f"learner {kind!r}: must be one of {', '.join(ENGINE_KINDS)}")
        if getattr(world, "steps", 0) or getattr(world, "total_reward", 0):
            raise ParamError("the world has stepped already: a run starts in a fresh one")
        n = params.n_states
        self.params, self.kind, self.mode, self.seed = params, kind, mode, seed
        randomly = hasattr(world, "p_jump")         # sim.stimulus.RandomObservations
        nc = 1 if randomly else world.nc
        self.cfg, self.fcfg, self.qc = config or kernel_config(
            params, kind, mode, K.RANDOM_OBS if randomly else K.MAZES)
        if randomly:
            self.fcfg[[K.P_JUMP, K.P_REWARD, K.P_END]] = world.p_jump, world.p_reward, \
                world.p_end
            self.mt = np.array(world.rng.getstate()[1], dtype=np.int64)
            self.tables, self.draws = None, None
            self.cfg[K.TRIAL_LIMIT] = 1
        else:
            mazes = check_mazes(world.mazes, params)
            self.cfg[K.TRIAL_LIMIT] = world.trial_limit
            self.tables, self.draws = tables(mazes), draws or Draws(world)
            self.mt = _EMPTY
        self.reg = np.zeros(K.N_REG, dtype=np.int64)
        self.reg[K.LFSR], self.reg[K.PREV] = seed_state(seed), -1
        self.q = np.zeros(4 * n, dtype=self.qc.dtype)
        self.rp = np.zeros((params.rp_slots, n), dtype=np.int64)
        self.visits = np.zeros(n, dtype=np.int64)
        self.seen = np.zeros(n, dtype=np.int64)
        self.counts = np.zeros(Event.WIDTH, dtype=np.int64)
        self.wregs = np.zeros((1, K.N_WREG), dtype=np.int64)    # the kernels' one run
        self.wreg = self.wregs[0]
        self.wreg[K.MAZE] = 0 if randomly else world.maze
        self.wreg[K.STATE] = self.wreg[K.OBS_STATE] = world.state
        self.wreg[K.GRID_COLS] = params.cols
        self.wreg[K.PERIOD] = nc
        self._log = np.zeros((1, 1024 if keep_trials and not randomly else 0, 4), np.int64)

    def advance(self, steps, trace=False):
        """Take ``steps`` steps; with ``trace``, return their records (a list of
        :class:`~model.trace.TraceRecord`, as :func:`model.run.run` gives them)."""
        args = self._kernel_args(steps)
        if not trace:
            run_loop(*args, _NO_RECORDS, self.qc[:0], steps)
            return None
        records = np.zeros((steps, len(TraceRecord._fields)), dtype=np.int64)
        values = np.zeros(steps, dtype=self.qc.dtype)
        run_loop(*args, records, values, steps)
        rows = records.tolist()
        for row, v in zip(rows, values.tolist()):
            row[13] = v
        return [TraceRecord._make(row) for row in rows]

    def _kernel_args(self, steps):
        """:func:`~model.engine.compiled_world.run_loop`'s arguments but the trace's and
        the count, for ``steps`` more steps (the maze draws and the trial log made long
        enough)."""
        t = self.tables
        if t is None:
            moves = goal = start = best = _EMPTY
            schedule = _EMPTY[None]
            blocked = np.zeros(0, dtype=np.bool_)
        else:
            moves, goal, start, blocked = t.moves, t.goal, t.start, t.blocked
            best = t.best if self.kind == "oracle" else _EMPTY
            last = (int(self.wreg[K.W_STEPS]) + steps) // int(self.wreg[K.PERIOD])
            schedule = self.draws.upto(last)[None]
        if self._log.shape[1]:
            need = int(self.wreg[K.TRIALS]) + steps
            if need > self._log.shape[1]:
                grown = np.zeros((1, max(need, 2 * self._log.shape[1]), 4), np.int64)
                grown[:, :self._log.shape[1]] = self._log
                self._log = grown
        return (self.cfg, self.fcfg, self.qc, self.reg, self.q, self.rp, self.visits,
                self.seen, self.counts, self.wregs, moves, goal, start, blocked, schedule,
                best, self.mt, self._log)

    # -- what the scalar objects hold -------------------------------------------------------

    @property
    def total_reward(self):
        return int(self.wreg[K.TOTAL_REWARD])

    @property
    def steps(self):
        return int(self.wreg[K.W_STEPS])

    @property
    def trials(self):
        """The trials ended, as :attr:`model.world.World.trials`: ``(step at which it
        ended, length, success, maze)``."""
        return [tuple(r) for r in self._log[0, :int(self.wreg[K.TRIALS])].tolist()]

    @property
    def switches(self):
        """:attr:`model.world.World.switches`: ``(step from which the maze is active,
        maze)``."""
        nc = int(self.wreg[K.PERIOD])
        return [(k * nc, m) for k, m in enumerate(self.draws.drawn[:1 + self.steps // nc])]

    @property
    def maze(self):
        return int(self.wreg[K.MAZE])

    @property
    def n_rps(self):
        return int(self.reg[K.N_RPS])

    @property
    def rps_built(self):
        return int(self.reg[K.RPS_BUILT])

    @property
    def event_counts(self):
        return self.counts.tolist()

    def snapshot(self):
        """:meth:`model.learner.Learner.snapshot`'s dictionary."""
        r = self.reg
        return {
            "q": self.q.tolist(), "rp": self.rp[:int(r[K.N_RPS])].tolist(),
            "n_rps": int(r[K.N_RPS]), "cursor": int(r[K.CURSOR]),
            "write_slot": int(r[K.WRITE_SLOT]), "window": int(r[K.WINDOW]),
            "filled": int(r[K.FILLED]), "consec": int(r[K.CONSEC]), "mode": int(r[K.MODE]),
            "in_episode": bool(r[K.IN_EPISODE]), "tries": int(r[K.TRIES]),
            "ppc_done": bool(r[K.PPC_DONE]), "visits": self.visits.tolist(),
            "lfsr": int(r[K.LFSR])}


def run(learner="rp", nc=1000, seed=0, steps=20000, mode="fixed", params=None, mazes=None,
        trace=False, first_maze=None):
    """:func:`model.run.run` on the compiled engine: the same :class:`model.run.RunResult`
    (its ``final`` the :class:`CompiledRun`; for ``"mmrl"``, which runs in float only, the
    :class:`model.engine.compiled_mmrl.MMRLRun`)."""
    from ..run import RunResult, SOFTWARE_LEARNERS
    params = Params() if params is None else params
    if not isinstance(steps, int) or isinstance(steps, bool) or steps < 1:
        raise ParamError(f"steps={steps!r}: must be a positive integer")
    if learner in SOFTWARE_LEARNERS and mode != "float":
        raise ParamError(f"learner {learner!r} with mode={mode!r}: it is a software baseline "
                         f"in floating point only, use mode='float'")
    if learner not in LEARNERS + SOFTWARE_LEARNERS:
        raise ParamError(f"learner {learner!r}: must be one of "
                         f"{', '.join(LEARNERS + SOFTWARE_LEARNERS)}")
    world = World(nc, seed, params.trial_limit, check_mazes(mazes, params), first_maze)
    if learner == "mmrl":
        from .compiled_mmrl import MMRLRun
        agent = MMRLRun(params, seed, world, trace)
    else:
        agent = CompiledRun(params, learner, mode, seed, world)
    records = agent.advance(steps, trace) or []
    return RunResult(
        learner=learner, mode=mode, nc=nc, seed=seed, steps=steps,
        total_reward=agent.total_reward, rps_built=agent.rps_built, n_rps=agent.n_rps,
        trials=agent.trials, switches=agent.switches,
        events=dict(zip(Event.NAMES, agent.event_counts)), records=records, final=agent)


def trial_runs(tasks, steps=20000, mode="fixed", params=None, mazes=None, report=None):
    """Each run's trials and maze switches, :func:`model.studies.sweep.trial_runs`' batch: a
    list of ``(task, trials, switches)`` for the runs ``(learner, nc, seed)`` of ``tasks``."""
    params = Params() if params is None else params
    mazes = check_mazes(mazes, params)
    out = []
    for task in tasks:
        learner, nc, seed = task
        agent = CompiledRun(params, learner, mode, seed,
                            FreshWorld(nc, seed, params.trial_limit, mazes))
        agent.advance(steps)
        out.append((task, agent.trials, agent.switches))
        if report:
            report(steps)
    return out


def trace_array(params, kind, seed, steps, world):
    """The records of a fixed-point run in ``world`` (a fresh world, see
    :class:`CompiledRun`) as an ``int64`` array, one row per step in the order of
    :data:`model.trace.FIELD_NAMES`, and the :class:`CompiledRun` after it."""
    agent = CompiledRun(params, kind, "fixed", seed, world)
    args = agent._kernel_args(steps)
    records = np.zeros((steps, len(TraceRecord._fields)), dtype=np.int64)
    values = np.zeros(steps, dtype=np.int64)
    run_loop(*args, records, values, steps)
    records[:, 13] = values
    return records, agent


def run_many(tasks, steps=20000, mode="fixed", params=None, mazes=None, report=None):
    """The totals of runs ``(learner, nc, seed)`` (``learner`` one of
    :data:`ENGINE_KINDS`): a list of ``(total_reward, rps_built)``, in task order, those of
    :func:`model.run.run` (and :func:`model.run.oracle_reward`). ``report``, if given, is
    called with the run-steps of each run as it is done."""
    params = Params() if params is None else params
    if not isinstance(steps, int) or isinstance(steps, bool) or steps < 1:
        raise ParamError(f"steps={steps!r}: must be a positive integer")
    mazes = check_mazes(mazes, params)
    out, configs, draws = [], {}, {}
    for learner, nc, seed in tasks:
        if learner not in configs:
            configs[learner] = kernel_config(params, learner, mode) \
                if learner in ENGINE_KINDS else None
        if (nc, seed) not in draws:     # the learners of a world meet the same mazes
            draws[nc, seed] = Draws(FreshWorld(nc, seed, params.trial_limit, mazes))
        agent = CompiledRun(params, learner, mode, seed, draws[nc, seed].world,
                            keep_trials=False, config=configs[learner],
                            draws=draws[nc, seed])
        agent.advance(steps)
        out.append((agent.total_reward, agent.rps_built))
        if report:
            report(steps)
    return out
