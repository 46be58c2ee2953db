"""The random configurations of the regression (:mod:`sim.regress`): every field of
:class:`model.params.Params` that reaches the core, drawn over its valid range, with random
solvable mazes of the grid's size, learners, seeds, Nc, stalls, receiver modes, resets and
random observation sequences, all from one :class:`random.Random`.

A draw is a *group*: one parameter set and two to four runs on it (four for the resets
focus, one aimed into each burst kind), which share one build and one simulation. Groups
rotate through :data:`FOCUSES`, each of which leans the draw towards corners that plain
draws reach rarely (a memory that fills and wraps, saturation, ties, resets inside bursts,
the smallest limits, the largest grids), so that a short regression reaches every coverage
bin too.
"""

from fractions import Fraction

from hdl.core.learner_core import check_params
from model.maze import Maze, MazeError
from model.params import LEARNERS, Params

from .config import CosimConfig, RESET_STATES
from .streams import RECEIVER_MODES

__all__ = ["FOCUSES", "draw_group", "random_maze", "maze_text"]

#: The bursts (and the state after one) each learner's core goes through.
_BURSTS = {"q": (), "ppc": ("PPC", "RESUME"),
           "rp": ("LOAD", "PPC", "CORRELATE", "ADD", "RESUME")}

FOCUSES = ("plain", "resets", "rp_memory", "saturate", "ties", "resets", "limits", "large",
           "small")


def _fraction(rng, lo, hi, bits):
    """A multiple of ``2**-bits`` in [lo, hi] (numerators), as a float whose decimal form
    is exact (a parameter is read from its decimal form)."""
    while True:
        value = rng.randint(lo, hi) / (1 << bits)
        if Fraction(str(value)) == Fraction(value):
            return value


def random_maze(rng, name, rows, cols, density):
    """A solvable maze of ``rows x cols`` with about ``density`` of its cells walls."""
    n = rows * cols
    while True:
        cells = list(range(n))
        rng.shuffle(cells)
        start, goal = cells[0], cells[1]
        walls = frozenset(s for s in cells[2:] if rng.random() < density)
        try:
            return Maze(name, rows, cols, walls, start, goal)
        except MazeError:
            density *= 0.9          # unreachable: fewer walls next time


def maze_text(mazes):
    """Mazes in the maze-file format (:func:`model.maze.parse_mazes`)."""
    return "".join(f"maze {m.name}\n{m.render()}\n" for m in mazes)


def _grid(rng, focus):
    if focus == "resets" and rng.random() < 0.5:
        return 5, 5
    if focus == "large":
        return rng.randint(10, 16), rng.randint(10, 16)
    if focus in ("small", "limits", "saturate", "ties"):
        return rng.randint(2, 4), rng.randint(2, 4)
    kind = rng.random()
    if kind < 0.3:
        return 5, 5
    if kind < 0.75:
        return rng.randint(2, 6), rng.randint(2, 6)
    return rng.randint(2, 16), rng.randint(2, 16)


def _small(rng, lo, hi, top):
    """Mostly from ``lo`` to ``hi``, now and then up to ``top``."""
    return rng.randint(lo, hi) if rng.random() < 0.85 else rng.randint(lo, top)


def draw_params(rng, focus):
    """The core's parameters (the ``mmrl_*`` fields belong to the software baseline and are
    left at their defaults)."""
    rows, cols = _grid(rng, focus)
    coef_frac = rng.randint(1, 16)
    one = 1 << coef_frac
    eps_bits = rng.randint(1, 16)
    q_width = rng.randint(2, 32)
    q_frac = rng.randint(0, q_width - 2)
    if focus == "saturate":
        coef_frac = rng.randint(3, 16)      # room for a discount of 3/4 or more
        one = 1 << coef_frac
    if focus in ("saturate", "ties"):
        q_width = rng.randint(2, 6)
        q_frac = q_width - 2 if focus == "saturate" else rng.randint(0, q_width - 2)
    eps_top = (1 << eps_bits) - 1          # mostly below 1/8, now and then up to 1
    eps_hi = eps_top if rng.random() < 0.2 else eps_top // 8
    p = dict(
        rows=rows, cols=cols,
        alpha=_fraction(rng, 1, one - 1, coef_frac),
        gamma=_fraction(rng, 0, one - 1, coef_frac),
        epsilon=_fraction(rng, 0, eps_hi, eps_bits),
        rate_window=_small(rng, 1, 6, 32),
        rate_threshold=rng.randint(1, 20) / 20,
        success_run=_small(rng, 1, 12, 255),
        visit_threshold=_small(rng, 1, 6, 255),
        rp_slots=_small(rng, 1, 8, 64),         # the core holds at least one
        corr_threshold=rng.randint(1, 20) / 20,
        q_load=_fraction(rng, 1, 1 << q_frac, q_frac),
        trial_limit=_small(rng, 1, 200, 65535),
        q_width=q_width, q_frac=q_frac, coef_frac=coef_frac, eps_bits=eps_bits,
        rounding=rng.choice(("nearest", "floor")))
    if focus == "rp_memory":
        p.update(rp_slots=rng.randint(1, 2), success_run=rng.randint(1, 3),
                 corr_threshold=1.0, trial_limit=rng.randint(5, 40))
    elif focus == "saturate":
        p.update(gamma=_fraction(rng, one * 3 // 4, one - 1, coef_frac))
    elif focus == "resets":
        p.update(rp_slots=rng.randint(2, 8), success_run=rng.randint(1, 2),
                 rate_window=rng.randint(1, 3), rate_threshold=rng.choice((0.5, 0.75, 1.0)),
                 corr_threshold=rng.choice((0.5, 0.8, 1.0)))
    elif focus == "limits":
        p.update(trial_limit=1)
    return p


def _run(rng, focus, params, index, turn, out_dir):
    n = params.n_states
    # each learner in turn, half the time
    learner = LEARNERS[index % 3] if rng.random() < 0.5 else rng.choice(("q", "ppc", "rp"))
    if focus in ("rp_memory", "resets"):
        learner = "rp"
    seed = rng.randint(-(1 << 31), (1 << 31) - 1)
    nc = rng.choice((1, rng.randint(1, 50), rng.randint(50, 2000)))
    if focus == "limits":
        nc = 1
    obs = None
    mazes = None
    if focus in ("saturate", "resets", "rp_memory") \
            or (focus == "ties" and rng.random() < 0.5) \
            or (focus == "plain" and rng.random() < 0.3):
        obs = {"seed": rng.randint(0, 1 << 30), "p_reward": round(rng.random(), 3),
               "p_end": round(rng.random() * 0.4, 3), "p_jump": round(rng.random(), 3)}
        if focus == "saturate":
            obs.update(p_reward=0.9, p_end=round(rng.random() * 0.05, 3))
        elif focus in ("resets", "rp_memory"):
            # trial ends often, half of them successful: detections, loads and adds come
            # every few trials
            obs.update(p_reward=round(rng.uniform(0.3, 0.7), 3),
                       p_end=round(rng.uniform(0.15, 0.4), 3))
    else:
        count = rng.randint(1, 8) if focus != "rp_memory" else rng.randint(4, 8)
        density = rng.random() * 0.45
        mazes = maze_text([random_maze(rng, f"m{i}", params.rows, params.cols, density)
                           for i in range(count)])
    stalls = rng.random() < 0.5
    receivers = [rng.choice(RECEIVER_MODES) if rng.random() < 0.7 else None
                 for _ in range(2)]
    # a budget of 1,500 to 5,000 clocks: slow receivers and large grids take fewer steps
    per_step = 1.0 + (1.5 if stalls else 0) + sum(
        {"stretches": 8, "toggle": 1, "random": 0.5}.get(r or ("random" if stalls else ""), 0)
        for r in receivers) + n / 40
    steps = max(50, int(rng.randint(1500, 5000) / per_step))
    if focus in ("rp_memory", "resets"):
        steps = max(steps, 1500 if focus == "rp_memory" else 800)
    resets = []
    # (a reset empties the RP memory: none in the focus that would fill it)
    if focus == "resets" or (focus != "rp_memory" and rng.random() < 0.3):
        # only where the learner goes: a reset aimed elsewhere never fires, nor do those
        # after it. The resets focus aims its first at each burst kind in turn (``turn``).
        reachable = [s for s in RESET_STATES
                     if s not in _BURSTS["rp"] or s in _BURSTS[learner]]
        for k in range(rng.randint(1, 3)):
            where = rng.choice(reachable)
            if focus == "resets" and k == 0:
                where = _BURSTS["rp"][turn % 4]
            # the clear comes only after a reset (or the start)
            after = 0 if where == "CLEAR" else rng.randint(0, max(1, steps // 8))
            if focus == "resets" and k == 0:
                # before the (few) bursts have gone by; the first add comes with the first
                # successful trial
                after = 0 if where == "ADD" else rng.randint(0, 20)
            point = {"after": after, "in": where}
            if where in ("CLEAR", "LOAD", "PPC", "CORRELATE", "ADD"):
                point["at"] = rng.randint(1, n - 1)
            resets.append(point)
    bad = None
    if rng.random() < 0.04 and (1 << params.state_bits) > n:
        bad = rng.randint(0, steps)
    return CosimConfig(learner=learner, nc=nc, seed=seed, steps=steps, stalls=stalls,
                       stall_seed=rng.randint(0, 1 << 30), out_dir=f"{out_dir}/{index:05d}",
                       params=_core_fields(params),
                       action_receiver=receivers[0], trace_receiver=receivers[1],
                       bad_state_at=bad, mazes=mazes, random_observations=obs,
                       resets=resets)


def _core_fields(params):
    defaults = Params()
    return {k: v for k, v in params.to_dict().items()
            if not k.startswith("mmrl_") and v != getattr(defaults, k)}


def draw_group(rng, group, first_index, out_dir):
    """Group ``group``'s parameter set and runs, numbered from ``first_index``, their
    outputs under ``out_dir``. Returns ``(configs, generator_errors)``: a draw the
    parameters or the configuration refuse is counted and drawn again."""
    focus = FOCUSES[group % len(FOCUSES)]
    errors = 0
    while True:
        try:
            params = Params(**draw_params(rng, focus))
            check_params(params)        # the core's own limits
            break
        except ValueError:
            errors += 1
    configs = []
    runs = 4 if focus == "resets" else rng.randint(2, 4)
    while len(configs) < runs:
        try:
            configs.append(_run(rng, focus, params, first_index + len(configs), len(configs),
                                out_dir))
        except ValueError:
            errors += 1
    return focus, configs, errors
