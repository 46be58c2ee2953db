"""The compiled engine's worlds and run loops (numba, ``@njit(cache=True)``): the maze
world of :class:`model.world.World` (and of :class:`hdl.world.WorldReference`, whose maze
draws differ only in where they come from: both are a schedule drawn up front), the random
observations of :class:`sim.stimulus.RandomObservations` with CPython's Mersenne Twister,
and the loops that step a learner of :mod:`model.engine.compiled_kernel` in them."""

import numpy as np
from numba import njit

from .compiled_kernel import (CORR_DOMAIN, CURSOR, ENV, EPS_COUNT, GRID_COLS, KIND, LEARN,
                              LFSR, MAZE, MODE, N_RPS, N_STATES, NC, OBS_END, OBS_REWARD,
                              OBS_STATE, ORACLE, PHASE, DRAWN, P_END, P_JUMP, P_REWARD, PREV, R_COUNT,
                              RANDOM_BITS, RANDOM_OBS, STATE, STEPS, TIE_STEP,
                              TOTAL_REWARD, TRIAL_LIMIT, TRIAL_STEPS, TRIALS, V_THRESHOLD,
                              VISITED, W_STEPS, lfsr_draw, row_max, select_action,
                              td_step, trial_end)

_MT_N, _MT_M = 624, 397


# -- the worlds ---------------------------------------------------------------------------

@njit(cache=True, inline="always")
def maze_step(cfg, wreg, state, action, moves, goal, start, blocked, schedule, trial_log):
    """:meth:`model.world.World.step` from ``state`` (``wreg[STATE]``): returns the next
    observation ``(state, reward, end)``.
    ``schedule[k]`` is the maze active from step ``k * nc``; a trial ended is written to
    ``trial_log`` (``(step, length, success, maze)``) if it has room."""
    m = wreg[MAZE]
    n = cfg[N_STATES]
    s = moves[(m * n + state) * 4 + action]
    wreg[W_STEPS] += 1
    wreg[TRIAL_STEPS] += 1
    reward = 0
    end = 0
    if s == goal[m]:
        reward = 1
        end = 1
    elif wreg[TRIAL_STEPS] >= cfg[TRIAL_LIMIT]:
        end = 1
    if end:
        t = wreg[TRIALS]
        if t < trial_log.shape[0]:
            trial_log[t, 0] = wreg[W_STEPS]
            trial_log[t, 1] = wreg[TRIAL_STEPS]
            trial_log[t, 2] = reward
            trial_log[t, 3] = m
        wreg[TRIALS] = t + 1
        wreg[TOTAL_REWARD] += reward
        wreg[TRIAL_STEPS] = 0
    wreg[PHASE] += 1                        # steps since the last maze draw
    if wreg[PHASE] == cfg[NC]:
        wreg[PHASE] = 0
        wreg[DRAWN] += 1
        m = schedule[wreg[DRAWN]]
        wreg[MAZE] = m
        if blocked[m * n + s]:
            s = start[m]
    if end:
        s = start[m]
    wreg[STATE] = s
    return s, reward, end


@njit(cache=True)
def mt_twist(mt):
    """CPython's regeneration of the Mersenne Twister's 624 words (``genrand_uint32``)."""
    for k in range(_MT_N - _MT_M):
        y = (mt[k] & 0x80000000) | (mt[k + 1] & 0x7FFFFFFF)
        mt[k] = mt[k + _MT_M] ^ (y >> 1) ^ (0x9908B0DF if y & 1 else 0)
    for k in range(_MT_N - _MT_M, _MT_N - 1):
        y = (mt[k] & 0x80000000) | (mt[k + 1] & 0x7FFFFFFF)
        mt[k] = mt[k + _MT_M - _MT_N] ^ (y >> 1) ^ (0x9908B0DF if y & 1 else 0)
    y = (mt[_MT_N - 1] & 0x80000000) | (mt[0] & 0x7FFFFFFF)
    mt[_MT_N - 1] = mt[_MT_M - 1] ^ (y >> 1) ^ (0x9908B0DF if y & 1 else 0)
    mt[_MT_N] = 0


@njit(cache=True)
def mt_next(mt):
    """CPython's ``genrand_uint32``: the next 32-bit word of the Mersenne Twister whose 624
    words and index (``random.getstate()[1]``) are ``mt``."""
    if mt[_MT_N] >= _MT_N:
        mt_twist(mt)
    i = mt[_MT_N]
    y = mt[i]
    mt[_MT_N] = i + 1
    y ^= y >> 11
    y ^= (y << 7) & 0x9D2C5680
    y ^= (y << 15) & 0xEFC60000
    return y ^ (y >> 18)


@njit(cache=True)
def mt_random(mt):
    """``random.Random.random()``: 53 bits from two words."""
    a = mt_next(mt) >> 5
    b = mt_next(mt) >> 6
    return (a * 67108864.0 + b) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def mt_below(mt, n):
    """``random.Random.randrange(n)`` (for ``n`` up to 2**32): words of ``n.bit_length()``
    bits until one is below ``n``."""
    k = 0
    while (n >> k) > 0:
        k += 1
    r = mt_next(mt) >> (32 - k)
    while r >= n:
        r = mt_next(mt) >> (32 - k)
    return r


@njit(cache=True)
def random_obs_step(cfg, fcfg, wreg, state, action, mt):
    """:meth:`sim.stimulus.RandomObservations.step`: returns the next observation."""
    n = cfg[N_STATES]
    if mt_random(mt) < fcfg[P_JUMP]:
        s = mt_below(mt, n)
    else:
        cols = wreg[GRID_COLS]
        r, c = divmod(state, cols)
        if action == 0:
            r = max(r - 1, 0)
        elif action == 1:
            r = min(r + 1, n // cols - 1)
        elif action == 2:
            c = max(c - 1, 0)
        else:
            c = min(c + 1, cols - 1)
        s = r * cols + c
    reward = 1 if mt_random(mt) < fcfg[P_REWARD] else 0
    end = 1 if mt_random(mt) < fcfg[P_END] else 0
    wreg[TOTAL_REWARD] += reward
    wreg[W_STEPS] += 1
    wreg[STATE] = s
    return s, reward, end


# -- the run loop -------------------------------------------------------------------------

@njit(cache=True)
def run_loop(cfg, fcfg, qc, reg, q, rp, visits, seen, counts, wreg, moves, goal, start,
             blocked, schedule, best, mt, trial_log, records, values, steps):
    """``steps`` steps of a learner (or of the oracle, ``cfg[KIND] == ORACLE``: it takes
    ``best[maze * n_states + state]``) in its world, from the observation in
    ``wreg[OBS_*]``. With ``records`` of ``steps`` rows, each step's trace record goes
    there (the fields of :data:`model.trace.FIELDS`; ``q_value`` in ``values``, of the
    Q-table's type); with none, no trace.

    One step is :meth:`model.learner.Learner.step` then the world's ``step``, written out
    here rather than called: a call of a kernel that takes a dozen arrays is not inlined
    and costs more than the step."""
    n = cfg[N_STATES]
    tracing = records.shape[0] > 0
    oracle = cfg[KIND] == ORACLE
    random_obs = cfg[ENV] == RANDOM_OBS
    bits, eps_count, tie_step = cfg[RANDOM_BITS], cfg[EPS_COUNT], cfg[TIE_STEP]
    visit_threshold, visited_domain = cfg[V_THRESHOLD], cfg[CORR_DOMAIN] == VISITED
    zero = qc[0]
    # the registers a step goes through, kept out of the arrays until the end
    lfsr, prev = reg[LFSR], reg[PREV]
    state, reward, end = wreg[OBS_STATE], wreg[OBS_REWARD], wreg[OBS_END]
    for t in range(steps):
        entry = -1
        value = zero
        events = 0
        if oracle:
            action = best[wreg[MAZE] * n + state]
        else:
            # the learner: the TD update of the previous decision, the trial end...
            entry = prev
            if entry >= 0:
                if end:
                    value = td_step(q[entry], reward, zero, True, cfg, fcfg)
                else:
                    value = td_step(q[entry], reward, row_max(q, state * 4), False, cfg,
                                    fcfg)
                q[entry] = value
                if end:
                    events = trial_end(cfg, qc, reg, q, rp, visits, seen, counts,
                                       reward > 0)
            # ... and the decision
            lfsr, draw = lfsr_draw(lfsr, bits)
            action = select_action(q, state * 4, draw, eps_count, tie_step)
            if visits[state] < visit_threshold:
                visits[state] += 1
            if visited_domain and reg[MODE] == LEARN:
                seen[state] = 1
            prev = state * 4 + action
        if tracing:
            write_record(records[t], reg, wreg, state, reward, end, action, entry, events)
            values[t] = value
        if random_obs:
            state, reward, end = random_obs_step(cfg, fcfg, wreg, state, action, mt)
        else:
            state, reward, end = maze_step(cfg, wreg, state, action, moves, goal, start,
                                           blocked, schedule, trial_log)
    reg[LFSR], reg[PREV] = lfsr, prev
    if not oracle:
        reg[STEPS] += steps
    wreg[OBS_STATE], wreg[OBS_REWARD], wreg[OBS_END] = state, reward, end


@njit(cache=True)
def write_record(rec, reg, wreg, state, reward, end, action, entry, events):
    """A step's trace record (:meth:`model.learner.Learner._record`) into ``rec``, but its
    ``q_value``: ``entry`` is the Q entry the step wrote, -1 for none."""
    rec[0] = wreg[W_STEPS]
    rec[1] = wreg[MAZE]
    rec[2] = state
    rec[3] = reward
    rec[4] = end
    rec[5] = action
    rec[6] = reg[R_COUNT]
    rec[7] = reg[MODE]
    rec[8] = reg[CURSOR]
    rec[9] = reg[N_RPS]
    if entry >= 0:
        rec[10] = 1
        rec[11] = entry // 4
        rec[12] = entry % 4
    rec[14] = events
