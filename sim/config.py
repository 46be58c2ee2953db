"""What one cosimulation run does, passed from the runner to the testbench in the
simulator's environment."""

import dataclasses
import json
import os
from dataclasses import dataclass, field

from model.params import LEARNERS, Params, ParamError

from hdl.core import burst_cycles

from .streams import LONGEST_LOW, RECEIVER_MODES

__all__ = ["CosimConfig", "ENV_VAR", "SIMULATORS"]

ENV_VAR = "RP_COSIM_CONFIG"
SIMULATORS = ("verilator", "icarus")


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
        if self.bad_state_at is not None and (1 << params.state_bits) == params.n_states:
            raise ParamError(f"bad_state_at={self.bad_state_at!r}: every "
                             f"{params.state_bits}-bit state is in the "
                             f"{params.rows}x{params.cols} grid, so none can be bad")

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

    def to_env(self):
        return {ENV_VAR: json.dumps(dataclasses.asdict(self))}

    @classmethod
    def from_env(cls):
        return cls(**json.loads(os.environ[ENV_VAR]))
