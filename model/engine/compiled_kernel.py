"""The compiled engine's learner kernels (numba, ``@njit(cache=True)``): the learners of
:mod:`model.learner`, one run at a time, over flat arrays (the worlds and the run loop are
:mod:`model.engine.compiled_world`'s, MMRL :mod:`model.engine.compiled_mmrl`'s).

Each function here is the scalar model's of the same name, in its order of work; the
state a scalar object keeps in attributes lives in small integer arrays indexed by the
constants below (``cfg`` the run's constants, ``reg`` the learner's registers, ``wreg`` the
world's). The Q-table is ``int64`` in fixed point and ``float64`` in floating point; the
two arithmetics are the one overloaded :func:`td_step`. The driver is
:mod:`model.engine.compiled`.

numba keeps a compiled kernel next to its source and checks that source alone when it
loads it; a kernel here is compiled with the others it calls, from all three files, so
:func:`_check_cache` drops every cached kernel when any of the three changed (on import of
this module, which the other two import).
"""

import hashlib
from pathlib import Path

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic, overload

_HERE = Path(__file__).resolve().parent
_KERNEL_SOURCES = ("compiled_kernel.py", "compiled_world.py", "compiled_mmrl.py")


def _check_cache():
    """Remove numba's cached kernels if a kernel source changed since they were cached
    (numba itself checks only the file of the function it loads, not those it calls)."""
    digest = hashlib.sha256()
    for name in _KERNEL_SOURCES:
        path = _HERE / name
        digest.update(path.read_bytes() if path.exists() else b"")
    cache = _HERE / "__pycache__"
    stamp = cache / "compiled_sources.sha256"
    try:
        if stamp.read_text() == digest.hexdigest():
            return
    except OSError:
        pass
    try:
        cache.mkdir(exist_ok=True)
        for path in cache.glob("compiled_*.nb[ic]"):
            path.unlink(missing_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:             # a read-only tree: numba then caches elsewhere or not
        pass


_check_cache()


# cfg: the run's constants (integers)
(KIND, N_STATES, K, R_THRESHOLD, S_RUN, V_THRESHOLD, RP_SLOTS, RANDOM_BITS, EPS_COUNT,
 CORR_DOMAIN, CORR_NUM, CORR_DEN, EVERY_FAILURE, WINDOW_JUDGE, REPLACE_LOAD, A, G, CF, ONE,
 HALF, LO, HI, TIE_STEP, TRIAL_LIMIT, ENV, N_CFG) = range(26)
# fcfg: floating-point constants
ALPHA, GAMMA, P_JUMP, P_REWARD, P_END, N_FCFG = range(6)
# reg: the learner's registers
(LFSR, PREV, N_RPS, WRITE_SLOT, CURSOR, WINDOW, FILLED, R_COUNT, CONSEC, MODE, IN_EPISODE,
 TRIES, PPC_DONE, STEPS, RPS_BUILT, N_REG) = range(16)
# wreg: the world's registers and constants and the observation it last gave
(MAZE, STATE, W_STEPS, TRIAL_STEPS, TOTAL_REWARD, TRIALS, OBS_STATE, OBS_REWARD, OBS_END,
 GRID_COLS, PHASE, DRAWN, PERIOD, N_WREG) = range(14)

Q, PPC, RP, ORACLE = range(4)               # cfg[KIND]
ALL, VISITED, PATH = range(3)               # cfg[CORR_DOMAIN]
MAZES, RANDOM_OBS = range(2)                # cfg[ENV]
LEARN, TRY, HOLD = range(3)                 # reg[MODE], as model.learner's
DETECT, LOAD, ACCEPT, REJECT, ADD, ELIMINATE, PPC_EVENT = (1 << i for i in range(7))
EVENT_WIDTH = 7
#: The record's columns (model.trace.FIELD_NAMES)
N_FIELDS = 15
# the LFSR of model.lfsr
LFSR_WIDTH, LFSR_TAP, LFSR_MASK = 31, 28, (1 << 31) - 1


# -- the two arithmetics ------------------------------------------------------------------

def td_step(value, reward, max_next, end, cfg, fcfg):
    """The TD step of :mod:`model.arith` (overloaded on the Q value's type)."""
    raise NotImplementedError("td_step runs in compiled code only")


@njit(cache=True)
def td_fixed(value, reward, max_next, end, cfg):
    """:meth:`model.arith.FixedArith.update` in 64-bit integers. The product
    ``d = a*(t - q*2**cf)`` can pass 64 bits (up to about 2**66); with
    ``x = t - q*2**cf = xh*2**cf + xl``, ``floor((d + h) / 2**(2cf))`` is
    ``floor((a*xh + floor((a*xl + h) / 2**cf)) / 2**cf)``, whose terms stay below 2**50."""
    cf = cfg[CF]
    t = (reward * cfg[ONE]) << cf
    if not end:
        t += cfg[G] * max_next
    x = t - (value << cf)
    a = cfg[A]
    low = a * (x & ((1 << cf) - 1)) + cfg[HALF]
    v = value + ((a * (x >> cf) + (low >> cf)) >> cf)
    if v < cfg[LO]:
        return cfg[LO]
    if v > cfg[HI]:
        return cfg[HI]
    return v


@njit(cache=True)
def td_float(value, reward, max_next, end, fcfg):
    """:meth:`model.arith.FloatArith.update`, the same float operations in their order."""
    if end:
        target = float(reward)
    else:
        target = reward + fcfg[GAMMA] * max_next
    return value + fcfg[ALPHA] * (target - value)


@overload(td_step)
def _td_step_typed(value, reward, max_next, end, cfg, fcfg):
    if isinstance(value, types.Integer):
        return lambda value, reward, max_next, end, cfg, fcfg: \
            td_fixed(value, reward, max_next, end, cfg)
    return lambda value, reward, max_next, end, cfg, fcfg: \
        td_float(value, reward, max_next, end, fcfg)


@intrinsic
def prefetch(typingctx, array, index):
    """Ask the processor to bring ``array[index]`` (a 1-D array) into its caches
    (``llvm.prefetch``: a read, kept at every level); it changes nothing."""
    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, sig.args[0], ary, [args[1]])
        i32 = ir.IntType(32)
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.VoidType(), [ptr.type, i32, i32, i32]),
            "llvm.prefetch.p0")
        builder.call(fn, [ptr, i32(0), i32(3), i32(1)])
        return context.get_dummy_value()
    return types.void(array, index), codegen


# -- the random source and the decision ---------------------------------------------------

@njit(cache=True)
def lfsr_draw(r, k):
    """:meth:`model.lfsr.Lfsr.draw` of ``k`` bits from the register ``r``: returns the
    register after the draw and the bits drawn."""
    new = ((r >> (LFSR_WIDTH - k)) ^ (r >> (LFSR_TAP - k))) & ((1 << k) - 1)
    return ((r << k) | new) & LFSR_MASK, new


@njit(cache=True)
def row_max(q, b):
    """``max(q[b:b + 4])``, the first of equal values as Python's ``max``."""
    m = q[b]
    for i in range(b + 1, b + 4):
        if q[i] > m:
            m = q[i]
    return m


@njit(cache=True)
def greedy_lowest(q, b):
    """:func:`model.learner.greedy_lowest` of the row at ``b``."""
    m = row_max(q, b)
    a = 0
    while q[b + a] != m:
        a += 1
    return a


#: ``(_LOWEST_BIT >> 2*v) & 3``: the lowest set bit of a 4-bit ``v`` (0 for 0)
_LOWEST_BIT = sum((((v & -v).bit_length() - 1) % 4) << (2 * v) for v in range(16))


@njit(cache=True)
def select_action(q, b, draw, eps_count, tie_step):
    """:func:`model.learner.select_action` of the row at ``b``; the tie search goes
    ``o, o + tie_step, ...`` (mod 4), ``tie_step`` 1 in the model (any other value is
    for the tests that must catch a tie broken another way)."""
    if (draw >> 4) < eps_count:
        return draw & 3
    m = row_max(q, b)
    o = (draw >> 2) & 3
    if tie_step == 1:       # without a branch: the first tied action from o on
        tied = (q[b] == m) | ((q[b + 1] == m) << 1) | ((q[b + 2] == m) << 2) \
            | ((q[b + 3] == m) << 3)
        turned = ((tied | (tied << 4)) >> o) & 15
        return (o + ((_LOWEST_BIT >> (2 * turned)) & 3)) & 3
    a = o
    while q[b + a] != m:
        a = (a + tie_step) & 3
    return a


# -- the trial end ------------------------------------------------------------------------

@njit(cache=True)
def record_rate(cfg, reg, success):
    """:meth:`model.rate.RateCounter.record`: shift in a trial outcome; whether R is now
    below Rg. ``reg[R_COUNT]`` is the window's count of successes."""
    k = cfg[K]
    window = reg[WINDOW]
    reg[R_COUNT] += success - ((window >> (k - 1)) & 1)
    reg[WINDOW] = ((window << 1) | success) & ((1 << k) - 1)
    if reg[FILLED] < k:
        reg[FILLED] += 1
    return reg[FILLED] == k and reg[R_COUNT] < cfg[R_THRESHOLD]


@njit(cache=True)
def trial_end(cfg, qc, reg, q, rp, visits, seen, counts, success):
    """:meth:`model.learner.Learner._trial_end`; returns the Event bits."""
    below = record_rate(cfg, reg, np.int64(success))
    if success:
        if reg[CONSEC] < cfg[S_RUN]:
            reg[CONSEC] += 1
    else:
        reg[CONSEC] = 0
    events = 0
    kind = cfg[KIND]
    if kind == PPC or kind == RP:
        if reg[MODE] == TRY:
            if cfg[WINDOW_JUDGE]:           # judged by R once K trials have followed
                judged = reg[FILLED] == cfg[K]
                keep = not below
            else:                           # judged by the one trial that followed
                judged = True
                keep = success
            if judged and keep:
                reg[MODE] = HOLD
                events |= ACCEPT
            elif judged:
                events |= REJECT
                if reg[TRIES] < reg[N_RPS]:
                    events |= load_next(cfg, qc, reg, q, rp)
                else:
                    learn(cfg, reg, seen)
        elif below:
            if not reg[IN_EPISODE]:
                reg[IN_EPISODE] = 1
                reg[TRIES] = 0
                reg[PPC_DONE] = 0
                events |= DETECT
            if reg[TRIES] < reg[N_RPS]:
                events |= load_next(cfg, qc, reg, q, rp)
            else:
                learn(cfg, reg, seen)
                if not success and (cfg[EVERY_FAILURE] or not reg[PPC_DONE]):
                    correct(cfg, qc, q, visits)
                    reg[PPC_DONE] = 1
                    events |= PPC_EVENT
        if kind == RP and cfg[RP_SLOTS] > 0 and reg[MODE] == LEARN \
                and reg[CONSEC] >= cfg[S_RUN]:
            events |= add_or_eliminate(cfg, reg, q, rp, visits, seen)
            reg[MODE] = HOLD
        if reg[IN_EPISODE] and reg[CONSEC] >= cfg[S_RUN]:
            reg[IN_EPISODE] = 0
    visits[:] = 0
    for i in range(EVENT_WIDTH):
        counts[i] += (events >> i) & 1
    return events


@njit(cache=True)
def learn(cfg, reg, seen):
    """:meth:`model.learner.Learner._learn`: back to learning, its states anew."""
    reg[MODE] = LEARN
    if cfg[CORR_DOMAIN] == VISITED:
        seen[:] = 0


@njit(cache=True)
def load_next(cfg, qc, reg, q, rp):
    """:meth:`model.learner.Learner._load_next`: the next newer RP into the Q-table, R
    cleared."""
    cursor = (reg[CURSOR] + 1) % reg[N_RPS]
    reg[CURSOR] = cursor
    reg[TRIES] += 1
    zero, load = qc[0], qc[1]
    for s in range(cfg[N_STATES]):
        b = s * 4
        a = rp[cursor, s]
        if cfg[REPLACE_LOAD]:
            q[b:b + 4] = zero
            q[b + a] = load
        elif q[b + a] < load:
            q[b + a] = load
    reg[WINDOW] = 0
    reg[FILLED] = 0
    reg[R_COUNT] = 0
    reg[MODE] = TRY
    return LOAD


@njit(cache=True)
def correct(cfg, qc, q, visits):
    """:meth:`model.learner.Learner._correct`: partial policy correction."""
    for s in range(cfg[N_STATES]):
        if visits[s] >= cfg[V_THRESHOLD]:
            b = s * 4
            q[b + greedy_lowest(q, b)] = qc[0]


@njit(cache=True)
def add_or_eliminate(cfg, reg, q, rp, visits, seen):
    """:meth:`model.learner.Learner._add_or_eliminate`; returns ADD or ELIMINATE."""
    n = cfg[N_STATES]
    pi = np.empty(n, dtype=np.int64)
    domain = np.ones(n, dtype=np.bool_)
    size = 0
    for s in range(n):
        pi[s] = greedy_lowest(q, s * 4)
        if cfg[CORR_DOMAIN] == VISITED:
            domain[s] = seen[s] != 0
        elif cfg[CORR_DOMAIN] == PATH:
            domain[s] = visits[s] > 0
        size += domain[s]
    if size == 0:                           # an empty set counts as every state
        domain[:] = True
        size = n
    for i in range(reg[N_RPS]):
        matches = 0
        for s in range(n):
            if domain[s] and pi[s] == rp[i, s]:
                matches += 1
        if matches * cfg[CORR_DEN] >= cfg[CORR_NUM] * size:    # c_i >= c_th, exactly
            return ELIMINATE
    slot = reg[WRITE_SLOT]
    rp[slot, :] = pi
    if reg[N_RPS] < cfg[RP_SLOTS]:
        reg[N_RPS] += 1
    reg[WRITE_SLOT] = (slot + 1) % cfg[RP_SLOTS]
    reg[CURSOR] = slot
    reg[RPS_BUILT] += 1
    return ADD
