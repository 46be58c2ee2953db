"""What one cosimulation run does, passed from the runner to the testbench in the
simulator's environment."""

import dataclasses
import json
import os
from dataclasses import dataclass, field

from hdl.core.learner_core import burst_cycles, check_params
from model.maze import parse_mazes
from model.output import write_atomic
from model.params import LEARNERS, Params, ParamError
from model.world import World, check_mazes

from .stimulus import RandomObservations
from .streams import LONGEST_LOW, RECEIVER_MODES

__all__ = ["CosimConfig", "ENV_VAR", "DEBUG_ENV", "SIMULATORS", "RESET_STATES", "FILE_FORMAT"]

ENV_VAR = "RP_COSIM_CONFIG"
#: The build's facts the testbench needs (controller state codes, output ports), as JSON.
DEBUG_ENV = "RP_COSIM_DEBUG"
SIMULATORS = ("verilator", "icarus")

#: Where a reset can be aimed: the core controller's states (the scans of the clear and of
#: each burst kind, a step with its action offered, the re-read after a burst), or ANY
#: clock.
RESET_STATES = ("ANY", "CLEAR", "RUN", "LOAD", "PPC", "CORRELATE", "ADD", "RESUME")

#: The ``format`` of a configuration file (:meth:`CosimConfig.write`).
FILE_FORMAT = "rp-brain cosimulation config 1"


@dataclass(frozen=True)
class CosimConfig:
    """One run.

    Parameters
    ----------
    learner, nc, seed, steps
        As for :func:`model.run.run`.
    stalls : bool
        The environment holds each observation back 0 to 3 clocks, and the receivers
        default to ``random``; the records must not change.
    stall_seed : int
        Seed of those random stalls and of the receivers.
    action_receiver, trace_receiver : str or None
        How the action's and the trace's receivers raise ``ready``
        (:data:`sim.streams.RECEIVER_MODES`); by default ``random`` with ``stalls``,
        ``ready`` without.
    bad_state_at : int or None
        That step's observation names a state outside the grid: the core must refuse it
        (never take it, raise ``error`` with code STATE) and the model must refuse it too;
        the run then ends.
    corrupt_step : int or None
        Corrupt the model's record at this step (the checker must then fail).
    out_dir : str
        Where the traces and the summary go.
    params : dict
        Overrides of :class:`model.params.Params`.
    timeout_clocks_per_step : int or None
        The run fails if no step completes for this many clocks; by default the longest
        burst, the longest receiver stretch and a margin (:meth:`timeout_clocks`).
    mazes : str or None
        The world's mazes, in the maze-file format (:func:`model.maze.parse_mazes`), of the
        grid size of ``params``; by default the project's six 5x5 mazes.
    random_observations : dict or None
        Put the core in :class:`sim.stimulus.RandomObservations` (its keyword arguments:
        ``seed``, ``p_reward``, ``p_end``, ``p_jump``) instead of the maze world.
    resets : list of dict
        Resets in the middle of the run, in order, each ``{"after": k, "in": STATE,
        "at": j}``: once ``k`` actions have been taken since the last reset, the reset is
        raised for one clock the first time the controller is in ``STATE``
        (:data:`RESET_STATES`) with its scan at ``j`` (the clear and the bursts), with an
        action offered (``RUN``), or at once (``ANY``). A new run starts, from the same
        seeds; the records after it must be its own. ``steps`` counts the records of all.
    x_check : bool
        Fail if any output of the core is X or Z on a clock after the first reset.
    read_back : str or int
        What the X check drives on the read-back addresses: ``"random"`` (a state of the
        grid, drawn each clock), ``"sweep"`` (every address the ports carry in turn, past
        the grid too, where the words must read 0) or an address held throughout.
    """

    learner: str = "rp"
    nc: int = 1000
    seed: int = 0
    steps: int = 20000
    stalls: bool = False
    stall_seed: int = 1
    corrupt_step: int = None
    out_dir: str = "build/sim"
    params: dict = field(default_factory=dict)
    timeout_clocks_per_step: int = None
    action_receiver: str = None
    trace_receiver: str = None
    bad_state_at: int = None
    mazes: str = None
    random_observations: dict = None
    resets: list = field(default_factory=list)
    x_check: bool = False
    read_back: object = "random"

    def __post_init__(self):
        if self.learner not in LEARNERS:
            raise ParamError(f"learner={self.learner!r}: must be one of {', '.join(LEARNERS)}")
        for name in ("nc", "steps"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ParamError(f"{name}={v!r}: must be a positive integer")
        for name in ("action_receiver", "trace_receiver"):
            v = getattr(self, name)
            if v is not None and v not in RECEIVER_MODES:
                raise ParamError(f"{name}={v!r}: must be one of {', '.join(RECEIVER_MODES)}")
        params = self.make_params()
        check_params(params)
        rb = self.read_back
        if rb not in ("random", "sweep") and not (
                isinstance(rb, int) and not isinstance(rb, bool)
                and 0 <= rb < 1 << params.state_bits):
            raise ParamError(f"read_back={rb!r}: must be 'random', 'sweep' or an address "
                             f"from 0 to {(1 << params.state_bits) - 1}")
        if self.bad_state_at is not None and (1 << params.state_bits) == params.n_states:
            raise ParamError(f"bad_state_at={self.bad_state_at!r}: every "
                             f"{params.state_bits}-bit state is in the "
                             f"{params.rows}x{params.cols} grid, so none can be bad")
        self.make_environment(params)
        for i, point in enumerate(self.resets):
            if not isinstance(point, dict) or set(point) - {"after", "in", "at"} \
                    or point.get("in") not in RESET_STATES \
                    or not isinstance(point.get("after"), int) or point["after"] < 0 \
                    or not isinstance(point.get("at", 0), int):
                raise ParamError(f"resets[{i}]={point!r}: must be {{'after': k >= 0, 'in': "
                                 f"one of {', '.join(RESET_STATES)}, 'at': scan}}")

    def receivers(self):
        """The action's and the trace's receiver modes."""
        default = "random" if self.stalls else "ready"
        return (self.action_receiver or default, self.trace_receiver or default)

    def timeout_clocks(self, params):
        """Clocks without a completed step after which the run fails."""
        if self.timeout_clocks_per_step is not None:
            return self.timeout_clocks_per_step
        # the longest burst, a receiver's longest low stretch on each stream, and a margin
        # for the observation's hold
        return max(burst_cycles(params, lookahead=True).values()) + 2 * LONGEST_LOW + 100

    def make_params(self):
        return Params().replace(**self.params)

    def make_environment(self, params):
        """A fresh environment of the run (the same one after each reset)."""
        if self.random_observations is not None:
            return RandomObservations(params, **self.random_observations)
        mazes = None
        if self.mazes is not None:
            mazes = parse_mazes(self.mazes, "mazes", params.rows, params.cols)
        return World(self.nc, self.seed, params.trial_limit, check_mazes(mazes, params))

    def to_dict(self):
        return dataclasses.asdict(self)

    @staticmethod
    def to_env(configs):
        """The environment that passes ``configs`` (run one after another on one build) to
        the testbench."""
        return {ENV_VAR: json.dumps([c.to_dict() for c in configs])}

    @classmethod
    def from_env(cls):
        return [cls(**values) for values in json.loads(os.environ[ENV_VAR])]

    def write(self, path, about=None):
        """Write the configuration as a JSON file that ``python -m sim --config`` replays;
        ``about`` (a dict: what made it, why) goes with it. Written atomically."""
        doc = {"format": FILE_FORMAT, "about": about or {}, "config": self.to_dict()}
        write_atomic(path, json.dumps(doc, indent=1) + "\n")

    @classmethod
    def read(cls, path):
        """A configuration written by :meth:`write`; a file that is not one is refused with
        an error that says why."""
        try:
            with open(path, encoding="utf-8") as f:
                doc = json.load(f)
        except OSError as e:
            raise ParamError(f"cannot read config file {path}: {e.strerror}") from None
        except json.JSONDecodeError as e:
            raise ParamError(f"{path}: not JSON ({e})") from None
        if not isinstance(doc, dict) or doc.get("format") != FILE_FORMAT:
            raise ParamError(f"{path}: not a cosimulation config (no format "
                             f"{FILE_FORMAT!r})")
        values = doc.get("config")
        known = {f.name for f in dataclasses.fields(cls)}
        if not isinstance(values, dict) or set(values) - known:
            unknown = sorted(set(values) - known) if isinstance(values, dict) else values
            raise ParamError(f"{path}: config has unknown fields {unknown!r}")
        return cls(**values)
