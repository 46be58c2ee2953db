"""What the compiled engine's kernels read of a run, made once on the Python side: the
constants of its parameters, learner and arithmetic (:func:`kernel_config`), the tables of a
set of mazes (:class:`Tables`), a world's maze draws (:class:`Draws`) and the start of a
maze world without building one (:class:`FreshWorld`)."""

import copy
import random

import numpy as np

from ..params import ParamError, exact
from . import compiled_kernel as K

__all__ = ["kernel_config", "Tables", "tables", "Draws", "FreshWorld"]

_KIND_CODES = {"q": K.Q, "ppc": K.PPC, "rp": K.RP, "oracle": K.ORACLE}
_DOMAIN_CODES = {"all": K.ALL, "visited": K.VISITED, "path": K.PATH}


def kernel_config(params, kind, mode, env=K.MAZES):
    """The kernels' constants of a run: ``(cfg, fcfg, qc)``, the integer and float
    constants (indexed by :mod:`model.engine.compiled_kernel`'s names) and the Q-table's
    zero and load value in its type (``int64`` in fixed point, ``float64`` in float)."""
    p = params
    cfg = np.zeros(K.N_CFG, dtype=np.int64)
    c_th = exact(p.corr_threshold)
    values = {
        K.KIND: _KIND_CODES[kind], K.N_STATES: p.n_states, K.K: p.rate_window,
        K.R_THRESHOLD: p.rate_count_threshold, K.S_RUN: p.success_run,
        K.V_THRESHOLD: p.visit_threshold, K.RP_SLOTS: p.rp_slots,
        K.RANDOM_BITS: p.random_bits, K.EPS_COUNT: p.epsilon_count,
        K.CORR_DOMAIN: _DOMAIN_CODES[p.corr_domain], K.CORR_NUM: c_th.numerator,
        K.CORR_DEN: c_th.denominator, K.EVERY_FAILURE: p.ppc_trigger == "failure",
        K.WINDOW_JUDGE: p.rp_judge == "window", K.REPLACE_LOAD: p.rp_load == "replace",
        K.TIE_STEP: 1, K.TRIAL_LIMIT: p.trial_limit, K.ENV: env}
    fcfg = np.zeros(K.N_FCFG)
    if mode == "fixed":
        p.check_fixed()
        values.update({
            K.A: p.fixed_coefficient("alpha"), K.G: p.fixed_coefficient("gamma"),
            K.CF: p.coef_frac, K.ONE: 1 << p.q_frac,
            K.HALF: 1 << (2 * p.coef_frac - 1) if p.rounding == "nearest" else 0,
            K.LO: -(1 << (p.q_width - 1)), K.HI: (1 << (p.q_width - 1)) - 1})
        qc = np.array([0, p.fixed_q_load()], dtype=np.int64)
    elif mode == "float":
        fcfg[K.ALPHA], fcfg[K.GAMMA] = p.alpha, p.gamma
        qc = np.array([0.0, float(p.q_load)])
    else:
        raise ParamError(f"arithmetic mode {mode!r}: must be one of fixed, float")
    for i, v in values.items():
        cfg[i] = v
    return cfg, fcfg, qc


class Tables:
    """The maze world's tables of a set of mazes, as the kernels read them."""

    def __init__(self, mazes):
        n = mazes[0].n_states
        self.mazes = mazes
        self.moves = np.array([m.transitions() for m in mazes], dtype=np.int64).ravel()
        self.goal = np.array([m.goal for m in mazes], dtype=np.int64)
        self.start = np.array([m.start for m in mazes], dtype=np.int64)
        self.blocked = np.zeros(len(mazes) * n, dtype=np.bool_)
        for i, m in enumerate(mazes):
            self.blocked[[i * n + w for w in m.walls] + [i * n + m.goal]] = True
        self._best = None

    @property
    def best(self):
        """The oracle's action in each maze and cell: the first that leads one step closer
        to the goal (:func:`model.run.oracle_reward`), 0 where none does."""
        if self._best is None:
            best = []
            for m in self.mazes:
                dist = m.distances()
                for s in range(m.n_states):
                    d = dist[s]
                    closer = [a for a in range(4) if d and dist[m.move(s, a)] == d - 1]
                    best.append(closer[0] if closer else 0)
            self._best = np.array(best, dtype=np.int64)
        return self._best


_LAST_TABLES = None


def tables(mazes):
    """:class:`Tables` of ``mazes``, the last set kept (a sweep asks for one set)."""
    global _LAST_TABLES
    if _LAST_TABLES is None or _LAST_TABLES.mazes != mazes:
        _LAST_TABLES = Tables(mazes)
    return _LAST_TABLES


class Draws:
    """The maze schedule of a fresh maze world, drawn as far as a run needs it: from a
    copy of a :class:`model.world.World`'s ``random.Random``, or of a
    :class:`hdl.world.WorldReference`'s draw (which has drawn one maze ahead)."""

    def __init__(self, world):
        self.world = world
        if hasattr(world, "next_maze"):             # hdl.world.WorldReference
            self.draw = copy.deepcopy(world.draw)
            self.drawn = [world.maze, world.next_maze]
        else:                                       # model.world.World
            rng = random.Random()
            rng.setstate(world.rng.getstate())
            self.draw = lambda: rng.randrange(len(world.mazes))
            self.drawn = [world.maze]
        self.array = np.array(self.drawn, dtype=np.int64)

    def upto(self, k):
        """The schedule with entries 0 to ``k`` at least."""
        if len(self.drawn) <= k:
            self.drawn += [self.draw() for _ in range(k + 1 - len(self.drawn))]
            self.array = np.array(self.drawn, dtype=np.int64)
        return self.array


class FreshWorld:
    """The start of :class:`model.world.World` ``(nc, seed, trial_limit, mazes)``, what a
    run here reads of a world (its first maze, drawn from ``random.Random(seed)``, and that
    generator for the next draws), without the work of building one."""

    def __init__(self, nc, seed, trial_limit, mazes):
        if not isinstance(nc, int) or isinstance(nc, bool) or nc < 1:
            raise ParamError(f"nc={nc!r}: must be a positive integer")
        self.nc, self.trial_limit, self.mazes = nc, trial_limit, mazes
        self.rng = random.Random(seed)
        self.maze = self.rng.randrange(len(mazes))
        self.state = mazes[self.maze].start
