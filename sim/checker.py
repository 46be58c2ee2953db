"""The scoreboard of the cosimulation: the golden model in lockstep with the core, and the
comparison of every step's trace record (cocotb's model-and-checker pattern)."""

from collections import deque

from model.learner import Learner
from model.trace import CORE_FIELDS, FIELD_NAMES, TraceRecord, write_trace
from model.world import World

__all__ = ["Mismatch", "Checker"]

_CORE_INDEX = [FIELD_NAMES.index(f) for f in CORE_FIELDS]


class Mismatch(AssertionError):
    """The core's record differs from the model's; the message says where and how."""


class Checker:
    """The model's world and learner, stepped with the core.

    The world answers the core's actions; the learner, given the same observations, says
    what the core's trace record must be. :meth:`check` compares one record; the first
    difference raises :class:`Mismatch` naming the step, the field, both values and the last
    ``history`` records of both sides. The core's actions and records are independent
    streams, so they are checked apart: :meth:`act` for an action, :meth:`record` for a
    record (which may come later).

    Parameters
    ----------
    params, learner, nc, seed
        As for :func:`model.run.run` (fixed-point arithmetic).
    corrupt_step : int or None
        Flip the lowest bit of the model's ``q_value`` at that step, to prove that the
        comparison can fail.
    world : object or None
        The environment (the interface of :class:`model.world.World`); by default the six
        mazes' world of ``nc`` and ``seed``.
    coverage : sim.coverage.Coverage or None
        Given, it counts the corners the model's steps reach.
    """

    def __init__(self, params, learner, nc, seed, history=5, corrupt_step=None, world=None,
                 coverage=None):
        self.world = World(nc, seed, params.trial_limit) if world is None else world
        self.model = Learner(params, learner, "fixed", seed, trace=True)
        self.corrupt_step = corrupt_step
        self.coverage = coverage
        if coverage is not None:
            coverage.watch(self.model)
        self.hw_records = []
        self.model_records = []
        self._recent = deque(maxlen=history)
        self.obs = self.world.observe()     # what the core is given next
        self._maze = self.world.maze

    @property
    def steps(self):
        """Records checked."""
        return len(self.hw_records)

    @property
    def actions(self):
        """Actions checked."""
        return len(self.model_records)

    def act(self, action):
        """Step the model with the observation the core was given and compare the core's
        action with the model's, then step the world with it; return the next observation
        for the core. The model's record waits for the core's (:meth:`record`)."""
        t = self.actions
        coverage = self.coverage
        if coverage is not None:
            coverage.before(self.model)
        expected_action = self.model.step(*self.obs)
        want = list(self.model.records[t])
        if coverage is not None:
            coverage.after(self.model, want)
        want[FIELD_NAMES.index("maze")] = self._maze
        if t == self.corrupt_step:
            want[FIELD_NAMES.index("q_value")] ^= 1
        want = TraceRecord(*want)
        self.model_records.append(want)
        if action != expected_action:
            self._recent.append((None, want))
            raise Mismatch(self._report(t, "action (stream)", action, expected_action))
        self.obs = self.world.step(action)
        self._maze = self.world.maze
        return self.obs

    def record(self, hw):
        """Compare the core's next trace record (a tuple in ``CORE_FIELDS`` order) with the
        model's."""
        t = self.steps
        if t >= self.actions:
            raise Mismatch(f"trace record {t} came before its step's action: {hw}")
        want = self.model_records[t]
        hw_full = list(want)
        for i, v in zip(_CORE_INDEX, hw):
            hw_full[i] = v
        hw_full = TraceRecord(*hw_full)
        self.hw_records.append(hw_full)
        self._recent.append((hw_full, want))
        for name in CORE_FIELDS:
            if getattr(hw_full, name) != getattr(want, name):
                raise Mismatch(self._report(t, name, getattr(hw_full, name),
                                            getattr(want, name)))

    def check(self, hw, action):
        """:meth:`act` then :meth:`record`, for a step whose action and record are both
        there; returns the next observation."""
        obs = self.act(action)
        self.record(hw)
        return obs

    def _report(self, step, field, hw, model):
        lines = [f"first mismatch at step {step}, field {field}: core {hw}, model {model}",
                 "last records (core, then model):", "  " + "\t".join(FIELD_NAMES)]
        for hw_rec, model_rec in self._recent:
            if hw_rec is not None:
                lines.append("  " + "\t".join(map(str, hw_rec)))
            lines.append("  " + "\t".join(map(str, model_rec)))
        return "\n".join(lines)

    def write_traces(self, hw_path, model_path):
        write_trace(hw_path, self.hw_records)
        write_trace(model_path, self.model_records)
