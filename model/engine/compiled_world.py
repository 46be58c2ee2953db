"""The compiled engine's worlds and run loops (numba, ``@njit(cache=True)``): the maze
world of :class:`model.world.World` (and of :class:`hdl.world.WorldReference`, whose maze
draws differ only in where they come from: both are a schedule drawn up front), the random
observations of :class:`sim.stimulus.RandomObservations` with CPython's Mersenne Twister,
and the loops that step a learner of :mod:`model.engine.compiled_kernel` in them."""

import numpy as np
from numba import njit

from .compiled_kernel import (CORR_DOMAIN, CURSOR, ENV, EPS_COUNT, GRID_COLS, KIND, LEARN,
                              LFSR, MAZE, MODE, N_RPS, N_STATES, OBS_END, OBS_REWARD,
                              OBS_STATE, ORACLE, PERIOD, PHASE, DRAWN, P_END, P_JUMP, P_REWARD, PREV,
                              R_COUNT,
                              RANDOM_BITS, RANDOM_OBS, STATE, STEPS, TIE_STEP,
                              TOTAL_REWARD, TRIAL_LIMIT, TRIAL_STEPS, TRIALS, V_THRESHOLD,
                              VISITED, W_STEPS, lfsr_draw, row_max, select_action,
                              td_step, trial_end)

_MT_N, _MT_M = 624, 397


# -- the worlds ---------------------------------------------------------------------------

@njit(cache=True, _nrt=False)
def maze_step(cfg, wregs, r, state, action, moves, goal, start, blocked, schedules,
              trial_logs):
    """:meth:`model.world.World.step` of run ``r`` (its registers ``wregs[r]``) from
    ``state``: returns the next observation ``(state, reward, end)``. ``schedules[r, k]``
    is the maze active from step ``k * wregs[r, PERIOD]``; a trial ended is written to
    ``trial_logs[r]`` (``(step, length, success, maze)``) if it has room. (The run is
    an index, not a row of the arrays: a view a step costs more than the step.)"""
    m = wregs[r, MAZE]
    n = cfg[N_STATES]
    s = moves[(m * n + state) * 4 + action]
    wregs[r, W_STEPS] += 1
    wregs[r, TRIAL_STEPS] += 1
    reward = 0
    end = 0
    if s == goal[m]:
        reward = 1
        end = 1
    elif wregs[r, TRIAL_STEPS] >= cfg[TRIAL_LIMIT]:
        end = 1
    if end:
        t = wregs[r, TRIALS]
        if t < trial_logs.shape[1]:
            trial_logs[r, t, 0] = wregs[r, W_STEPS]
            trial_logs[r, t, 1] = wregs[r, TRIAL_STEPS]
            trial_logs[r, t, 2] = reward
            trial_logs[r, t, 3] = m
        wregs[r, TRIALS] = t + 1
        wregs[r, TOTAL_REWARD] += reward
        wregs[r, TRIAL_STEPS] = 0
    wregs[r, PHASE] += 1                    # steps since the last maze draw
    if wregs[r, PHASE] == wregs[r, PERIOD]:
        wregs[r, PHASE] = 0
        wregs[r, DRAWN] += 1
        m = schedules[r, wregs[r, DRAWN]]
        wregs[r, MAZE] = m
        if blocked[m * n + s]:
            s = start[m]
    if end:
        s = start[m]
    wregs[r, STATE] = s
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
def random_obs_step(cfg, fcfg, wregs, state, action, mt):
    """:meth:`sim.stimulus.RandomObservations.step` (of the one run of ``wregs``): returns
    the next observation."""
    n = cfg[N_STATES]
    if mt_random(mt) < fcfg[P_JUMP]:
        s = mt_below(mt, n)
    else:
        cols = wregs[0, GRID_COLS]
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
    wregs[0, TOTAL_REWARD] += reward
    wregs[0, W_STEPS] += 1
    wregs[0, STATE] = s
    return s, reward, end


# -- the run loop -------------------------------------------------------------------------

@njit(cache=True)
def run_loop(cfg, fcfg, qc, reg, q, rp, visits, seen, counts, wregs, moves, goal, start,
             blocked, schedules, best, mt, trial_logs, records, values, steps):
    """``steps`` steps of a learner (or of the oracle, ``cfg[KIND] == ORACLE``: it takes
    ``best[maze * n_states + state]``) in its world (``wregs``, ``schedules`` and
    ``trial_logs`` of one row, :func:`maze_step`'s), from the observation in
    ``wregs[0, OBS_*]``. With ``records`` of ``steps`` rows, each step's trace record goes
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
    state, reward, end = wregs[0, OBS_STATE], wregs[0, OBS_REWARD], wregs[0, OBS_END]
    for t in range(steps):
        entry = -1
        value = zero
        events = 0
        if oracle:
            action = best[wregs[0, MAZE] * n + state]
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
            write_record(records, t, reg, wregs, state, reward, end, action, entry, events)
            values[t] = value
        if random_obs:
            state, reward, end = random_obs_step(cfg, fcfg, wregs, state, action, mt)
        else:
            state, reward, end = maze_step(cfg, wregs, 0, state, action, moves, goal, start,
                                           blocked, schedules, trial_logs)
    reg[LFSR], reg[PREV] = lfsr, prev
    if not oracle:
        reg[STEPS] += steps
    wregs[0, OBS_STATE], wregs[0, OBS_REWARD], wregs[0, OBS_END] = state, reward, end


@njit(cache=True)
def write_record(records, t, reg, wregs, state, reward, end, action, entry, events):
    """Step ``t``'s trace record (:meth:`model.learner.Learner._record`) into
    ``records[t]``, but its ``q_value``: ``entry`` is the Q entry the step wrote, -1 for
    none."""
    records[t, 0] = wregs[0, W_STEPS]
    records[t, 1] = wregs[0, MAZE]
    records[t, 2] = state
    records[t, 3] = reward
    records[t, 4] = end
    records[t, 5] = action
    records[t, 6] = reg[R_COUNT]
    records[t, 7] = reg[MODE]
    records[t, 8] = reg[CURSOR]
    records[t, 9] = reg[N_RPS]
    if entry >= 0:
        records[t, 10] = 1
        records[t, 11] = entry // 4
        records[t, 12] = entry % 4
    records[t, 14] = events
