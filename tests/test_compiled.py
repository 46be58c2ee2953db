"""The compiled engine (model.engine.compiled) against the scalar model, record by record:
the regression's random configurations (every parameter over its range, grids 2x2 to
16x16, every learner and reading, Nc down to 1, negative seeds, random mazes and random
observations), fixed point and float; and injected faults the comparison must catch."""

import random

import numpy as np
import pytest

from model import Learner, Params, World, run
from model.arith import FixedArith
from model.engine import compiled
from model.engine import compiled_kernel as K
from model.engine.compiled_world import mt_below, mt_next, mt_random
from model.lfsr import MASK, TAP, WIDTH
from model.maze import parse_mazes
from model.params import LEARNERS, READINGS, ParamError
from sim.regress_draw import FOCUSES, draw_params, maze_text, random_maze
from sim.stimulus import RandomObservations


def first_difference(ref, got):
    """The first way a compiled run ``got`` differs from the scalar run ``ref`` (both
    :class:`model.run.RunResult`), or None: the records one by one, then the totals, the
    trials and switches, the event counts and the learner's final state."""
    for k, (a, b) in enumerate(zip(ref.records, got.records)):
        if a != b or type(a.q_value) is not type(b.q_value):
            return f"record {k}: {b} != {a}"
    if len(ref.records) != len(got.records):
        return f"{len(got.records)} records, not {len(ref.records)}"
    for name in ("total_reward", "rps_built", "n_rps", "trials", "switches", "events"):
        if getattr(ref, name) != getattr(got, name):
            return name
    return state_difference(ref.final, got.final)


def state_difference(learner, got):
    """The first field of the learner's snapshot (Q-table, RP memory, registers, LFSR)
    and event counts where ``got`` differs, or None."""
    want, have = learner.snapshot(), got.snapshot()
    for name in want:
        if want[name] != have[name]:
            return f"final {name}"
    if learner.event_counts != got.event_counts:
        return "event counts"
    return None


def random_readings(rng):
    return {name: rng.choice(values) for name, values in READINGS.items()}


def draw_config(rng, index):
    """A configuration as the regression draws them (:func:`sim.regress_draw.draw_params`
    over its focuses), with a random reading of each open choice: ``(params, mazes,
    learner, nc, seed, steps)``; ``mazes`` None for random observations."""
    focus = FOCUSES[index % len(FOCUSES)]
    while True:
        try:
            params = Params(**draw_params(rng, focus), **random_readings(rng))
            break
        except ParamError:
            continue
    learner = LEARNERS[index % 3]
    seed = rng.randint(-(1 << 31), (1 << 31) - 1)
    nc = rng.choice((1, rng.randint(1, 50), rng.randint(50, 2000)))
    mazes = None
    if rng.random() < 0.7:
        density = rng.random() * 0.45
        text = maze_text([random_maze(rng, f"m{i}", params.rows, params.cols, density)
                          for i in range(rng.randint(1, 8))])
        mazes = parse_mazes(text)
    return params, mazes, learner, nc, seed, rng.randint(200, 2500)


def random_observations(rng, params):
    return RandomObservations(params, rng.randint(0, 1 << 30), p_reward=rng.random(),
                              p_end=rng.random() * 0.4, p_jump=rng.random())


def scalar_in(env, params, learner, mode, seed, steps):
    """The scalar learner stepped ``steps`` times in ``env`` (any world): its run as a
    :class:`model.run.RunResult`-like object for :func:`first_difference`."""
    agent = Learner(params, learner, mode, seed, trace=True)
    obs, mazes_at = env.observe(), []
    for _ in range(steps):
        mazes_at.append(env.maze)
        obs = env.step(agent.step(*obs))
    return agent, [tuple(r[:1]) + (m,) + tuple(r[2:]) for r, m in zip(agent.records,
                                                                     mazes_at)]


def compare_observations(params, learner, mode, seed, steps, make_env, counts=None):
    """The first difference of the compiled engine from the scalar learner in the
    environment ``make_env()`` gives (a fresh one for each), or None; the scalar run's
    event counts are added to ``counts``, if given."""
    agent, want = scalar_in(make_env(), params, learner, mode, seed, steps)
    if counts is not None:
        counts += agent.event_counts
    run_ = compiled.CompiledRun(params, learner, mode, seed, make_env())
    got = run_.advance(steps, trace=True)
    for k, (a, b) in enumerate(zip(want, got)):
        if a != tuple(b) or type(a[13]) is not type(b.q_value):
            return f"record {k}: {tuple(b)} != {a}"
    return state_difference(agent, run_)


@pytest.mark.parametrize("mode", ["fixed", "float"])
def test_random_configurations_record_by_record(mode, tier):
    """The regression's draws, every learner and reading, in the maze world or under
    random observations; the runs go through every event between them."""
    rng = random.Random(27 + (mode == "float"))
    events = np.zeros(7, dtype=int)
    for index in range(tier.pick(quick=36, long=300)):
        params, mazes, learner, nc, seed, steps = draw_config(rng, index)
        if mazes is None:
            env_rng = random.Random(rng.random())
            state = env_rng.getstate()

            def make_env():
                env_rng.setstate(state)
                return random_observations(env_rng, params)
            diff = compare_observations(params, learner, mode, seed, steps, make_env,
                                        events)
        else:
            ref = run(learner, nc, seed, steps, mode, params, mazes, trace=True)
            got = compiled.run(learner, nc, seed, steps, mode, params, mazes, trace=True)
            diff = first_difference(ref, got)
            events += ref.final.event_counts
        assert diff is None, (index, params, learner, nc, seed, steps, diff)
    assert all(events), events


@pytest.mark.parametrize("mode", ["fixed", "float"])
def test_the_default_world_every_learner_and_oracle(mode):
    for learner in LEARNERS:
        for nc, seed in ((100, 0), (1000, -3), (1, 5)):
            ref = run(learner, nc, seed, 3000, mode, trace=True)
            got = compiled.run(learner, nc, seed, 3000, mode, trace=True)
            assert first_difference(ref, got) is None, (learner, nc, seed)
    first = run("rp", 500, 2, 2000, mode, trace=True, first_maze="c")
    assert first_difference(first, compiled.run("rp", 500, 2, 2000, mode, trace=True,
                                                first_maze="c")) is None


def test_stepping_in_chunks_is_one_run():
    params = Params(rp_slots=2, success_run=3)
    whole = compiled.CompiledRun(params, "rp", "fixed", 4, World(37, 4))
    records = whole.advance(3000, trace=True)
    parts = compiled.CompiledRun(params, "rp", "fixed", 4, World(37, 4))
    first = parts.advance(1, trace=True)
    assert parts.advance(1200) is None
    assert first + parts.advance(1799, trace=True) == records[:1] + records[1201:]
    assert parts.snapshot() == whole.snapshot() and parts.trials == whole.trials
    assert parts.switches == whole.switches


def test_run_many_gives_each_run_s_totals():
    from model.run import oracle_reward
    tasks = [(l, nc, s) for l in LEARNERS + ("oracle",) for nc in (100, 1000) for s in (0, -1)]
    got = compiled.run_many(tasks, 2000)
    for task, (reward, rps) in zip(tasks, got):
        learner, nc, seed = task
        if learner == "oracle":
            assert (reward, rps) == (oracle_reward(nc, seed, 2000), 0)
        else:
            r = run(learner, nc, seed, 2000)
            assert (reward, rps) == (r.total_reward, r.rps_built), task


def test_the_fixed_point_step_past_64_bits_is_exact():
    """The TD step of the widest formats, whose product passes 64 bits, at the extremes
    of the word and of the coefficients."""
    rng = random.Random(5)
    for _ in range(300):
        cf = rng.randint(1, 16)
        q_width = rng.randint(2, 32)
        q_frac = rng.randint(0, q_width - 2)
        one = 1 << cf
        p = Params(q_width=q_width, q_frac=q_frac, coef_frac=cf,
                   alpha=rng.choice((1, rng.randint(1, one - 1), one - 1)) / one,
                   gamma=rng.choice((0, rng.randint(0, one - 1), one - 1)) / one,
                   q_load=1, rounding=rng.choice(("nearest", "floor")))
        arith = FixedArith(p)
        cfg = compiled.kernel_config(p, "q", "fixed")[0]
        for _ in range(20):
            q, m = (rng.choice((arith.lo, arith.hi, rng.randint(arith.lo, arith.hi)))
                    for _ in range(2))
            reward, end = rng.randint(0, 1), rng.random() < 0.3
            assert K.td_fixed(q, reward, m, end, cfg) == arith.update(q, reward, m, end)


def test_the_mersenne_twister_is_cpython_s():
    for seed in (0, 1, -7, 2 ** 40):
        rng = random.Random(seed)
        mt = np.array(rng.getstate()[1], dtype=np.int64)
        for _ in range(700):              # past a regeneration of the 624 words
            assert mt_next(mt) == rng.getrandbits(32)
        for n in (1, 4, 25, 256, 1000):
            assert mt_below(mt, n) == rng.randrange(n)
        assert mt_random(mt) == rng.random()


def test_the_kernels_constants_are_the_model_s():
    from model.learner import HOLD, LEARN, TRY
    from model.trace import Event, FIELD_NAMES
    assert (K.LFSR_WIDTH, K.LFSR_TAP, K.LFSR_MASK) == (WIDTH, TAP, MASK)
    assert (K.LEARN, K.TRY, K.HOLD) == (LEARN, TRY, HOLD)
    assert (K.DETECT, K.LOAD, K.ACCEPT, K.REJECT, K.ADD, K.ELIMINATE, K.PPC_EVENT) == (
        Event.DETECT, Event.LOAD, Event.ACCEPT, Event.REJECT, Event.ADD, Event.ELIMINATE,
        Event.PPC)
    assert K.EVENT_WIDTH == Event.WIDTH and K.N_FIELDS == len(FIELD_NAMES)


def test_bad_arguments_are_refused_by_name():
    with pytest.raises(ParamError, match="learner 'sarsa'"):
        compiled.run("sarsa")
    with pytest.raises(ParamError, match="steps=0"):
        compiled.run("q", steps=0)
    with pytest.raises(ParamError, match="mode='fixed'"):
        compiled.run("mmrl", mode="fixed")
    with pytest.raises(ParamError, match="mode 'double'"):
        compiled.run("q", mode="double")


# -- injected faults: the comparison must catch each ---------------------------------------

def _faulty(monkeypatch, change):
    """Make the engine's constants go through ``change(cfg, fcfg)`` (a fault)."""
    real = compiled.kernel_config

    def config(*args, **kwargs):
        cfg, fcfg, qc = real(*args, **kwargs)
        change(cfg, fcfg)
        return cfg, fcfg, qc
    monkeypatch.setattr(compiled, "kernel_config", config)


def _flip_rounding(cfg, fcfg):
    cfg[K.HALF] = 0 if cfg[K.HALF] else 1 << (2 * cfg[K.CF] - 1)


def _window_longer(cfg, fcfg):
    cfg[K.K] += 1


def _ties_downward(cfg, fcfg):
    cfg[K.TIE_STEP] = 3


def _slot_replaced_early(cfg, fcfg):
    cfg[K.RP_SLOTS] -= 1


def _visits_one_more(cfg, fcfg):
    cfg[K.V_THRESHOLD] += 1


def _alpha_one_ulp_up(cfg, fcfg):
    fcfg[K.ALPHA] = np.nextafter(fcfg[K.ALPHA], 1.0)


#: (name, fault, learner, mode, params, world): the world the maze world (Nc 250, seed 1)
#: or random observations ``(p_reward, p_end, p_jump)``, where a fault that needs tied
#: maxima or frequent corrections shows sooner
FAULTS = [
    ("rounding mode", _flip_rounding, "rp", "fixed", Params(), None),
    ("rounding mode, floor to nearest", _flip_rounding, "q", "fixed",
     Params(rounding="floor"), None),
    ("rate window off by one", _window_longer, "ppc", "fixed", Params(), None),
    ("tie broken the other way", _ties_downward, "ppc", "fixed",
     Params(rows=2, cols=3, q_width=5, q_frac=3, q_load=1), (0.9, 0.05, 0.1)),
    ("RP slot replaced early", _slot_replaced_early, "rp", "fixed",
     Params(rp_slots=2, success_run=1, corr_threshold=1.0, trial_limit=60), None),
    ("PPC's visit threshold off by one", _visits_one_more, "ppc", "fixed",
     Params(rows=3, cols=3, rate_window=1, ppc_trigger="failure"), (0.3, 0.2, 0.5)),
    ("float alpha one ulp off", _alpha_one_ulp_up, "rp", "float", Params(), None),
]


def _difference(learner, mode, params, world):
    """The first difference of the engine from the scalar model in one run of ``world``
    (see :data:`FAULTS`), or None."""
    if world is None:
        return first_difference(run(learner, 250, 1, 4000, mode, params, trace=True),
                                compiled.run(learner, 250, 1, 4000, mode, params,
                                             trace=True))
    return compare_observations(params, learner, mode, 1, 3000,
                                lambda: RandomObservations(params, 3, *world))


@pytest.mark.parametrize("name, fault, learner, mode, params, world", FAULTS,
                         ids=[f[0] for f in FAULTS])
def test_an_injected_fault_is_caught(name, fault, learner, mode, params, world,
                                     monkeypatch):
    assert _difference(learner, mode, params, world) is None
    _faulty(monkeypatch, fault)
    assert _difference(learner, mode, params, world) is not None, name


def test_a_world_that_has_stepped_is_refused():
    world = World(100, 0)
    world.step(0)
    with pytest.raises(ParamError, match="stepped already"):
        compiled.CompiledRun(Params(), "q", "fixed", 0, world)


def test_the_kernel_cache_is_dropped_when_a_kernel_source_changes(tmp_path, monkeypatch):
    """numba checks only a kernel's own file; a change in any kernel file drops them all."""
    for name in K._KERNEL_SOURCES:
        (tmp_path / name).write_text(f"# {name}\n")
    cache = tmp_path / "__pycache__"
    monkeypatch.setattr(K, "_HERE", tmp_path)
    K._check_cache()
    kept = cache / "compiled_world.run_loop-1.py311.nbi"
    kept.write_text("index")
    K._check_cache()                     # nothing changed: the cache stays
    assert kept.exists()
    (tmp_path / "compiled_kernel.py").write_text("# changed\n")
    K._check_cache()
    assert not kept.exists() and (cache / "compiled_sources.sha256").exists()
