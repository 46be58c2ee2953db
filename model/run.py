"""One run: a learner in the world for a number of steps."""

from dataclasses import dataclass, field

from .learner import Learner
from .mmrl import MMRL
from .params import LEARNERS, Params, ParamError
from .trace import TraceRecord
from .world import World, check_mazes

__all__ = ["RunResult", "run", "oracle_reward", "oracle_walk", "SOFTWARE_LEARNERS", "ALL_LEARNERS"]

#: Learners of the model only, in float mode only (not in the core: spec 2.4).
SOFTWARE_LEARNERS = ("mmrl",)

#: Every learner the experiments know: the core's (``LEARNERS``), then the software ones.
ALL_LEARNERS = LEARNERS + SOFTWARE_LEARNERS


@dataclass
class RunResult:
    learner: str
    mode: str
    nc: int
    seed: int
    steps: int
    total_reward: int
    rps_built: int
    n_rps: int
    trials: list
    switches: list
    events: dict
    records: list = field(default_factory=list)
    final: object = None

    def summary(self):
        n = len(self.trials)
        return {
            "learner": self.learner, "mode": self.mode, "nc": self.nc, "seed": self.seed,
            "steps": self.steps, "total_reward": self.total_reward, "trials": n,
            "successful_trials": sum(t[2] for t in self.trials),
            "rps_built": self.rps_built, "n_rps": self.n_rps, "events": self.events,
        }


def run(learner="rp", nc=1000, seed=0, steps=20000, mode="fixed", params=None, mazes=None,
        trace=False, first_maze=None, source=None):
    """Run ``learner`` for ``steps`` steps; with ``trace``, keep one
    :class:`~model.trace.TraceRecord` per step.

    ``source`` (an object with ``draw(k)``) replaces the learner's LFSR as its random source
    (:class:`model.learner.Learner`); None, the default, keeps the LFSR from ``seed``. The
    world's maze draws come from ``seed`` either way.

    ``"mmrl"`` (:class:`model.mmrl.MMRL`) has no fixed-point mode: it needs
    ``mode="float"`` and is refused otherwise. ``mazes`` (default: the six) must be of the
    grid of ``params`` (:func:`model.world.check_mazes`)."""
    params = Params() if params is None else params
    if not isinstance(steps, int) or steps < 1:
        raise ParamError(f"steps={steps!r}: must be a positive integer")
    if learner in SOFTWARE_LEARNERS and mode != "float":
        raise ParamError(f"learner {learner!r} with mode={mode!r}: it is a software baseline "
                         f"in floating point only, use mode='float'")
    world = World(nc, seed, params.trial_limit, check_mazes(mazes, params), first_maze)
    if learner == "mmrl":
        agent = MMRL(params, seed, trace=trace, source=source)
    else:
        agent = Learner(params, learner, mode, seed, trace=trace, source=source)
    state, reward, end = world.observe()
    step = agent.step
    wstep = world.step
    if trace:
        mazes_seen = []
        for _ in range(steps):
            mazes_seen.append(world.maze)
            state, reward, end = wstep(step(state, reward, end))
        records = [TraceRecord(r[0], m, *r[2:]) for r, m in zip(agent.records, mazes_seen)]
    else:
        for _ in range(steps):
            state, reward, end = wstep(step(state, reward, end))
        records = []
    from .trace import Event
    return RunResult(
        learner=learner, mode=mode, nc=nc, seed=seed, steps=steps,
        total_reward=world.total_reward, rps_built=agent.rps_built, n_rps=agent.n_rps,
        trials=world.trials, switches=world.switches,
        events=dict(zip(Event.NAMES, agent.event_counts)), records=records, final=agent)


def oracle_reward(nc, seed, steps=20000, params=None, mazes=None):
    """Reward of a robot that knows the active maze and walks its shortest path from where
    it stands, in the same world (same seed, same maze sequence) as the learners."""
    params = Params() if params is None else params
    return oracle_walk(World(nc, seed, params.trial_limit, check_mazes(mazes, params)),
                       steps)


def oracle_walk(world, steps):
    """The oracle's reward in ``world`` (fresh: a :class:`~model.world.World`, or any world
    with its ``mazes``, ``maze``, ``observe``, ``step`` and ``total_reward``, such as the
    hardware's maze world's reference) over ``steps`` steps."""
    policies = []
    for m in world.mazes:
        policies.append([(m.optimal_actions(s) or (0,))[0] for s in range(m.n_states)])
    state, _, _ = world.observe()
    for _ in range(steps):
        state, _, _ = world.step(policies[world.maze][state])
    return world.total_reward
