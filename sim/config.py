"""What one cosimulation run does, passed from the runner to the testbench in the
simulator's environment."""

import dataclasses
import json
import os
from dataclasses import dataclass, field

from model.params import LEARNERS, Params, ParamError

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
        The environment holds each observation back 0 to 3 clocks and refuses actions at
        random; the records must not change.
    stall_seed : int
        Seed of those random stalls.
    corrupt_step : int or None
        Corrupt the model's record at this step (the checker must then fail).
    out_dir : str
        Where the traces and the summary go.
    params : dict
        Overrides of :class:`model.params.Params`.
    timeout_clocks_per_step : int
        The run fails if the core gives no action for this many clocks.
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
    timeout_clocks_per_step: int = 100

    def __post_init__(self):
        if self.learner not in LEARNERS:
            raise ParamError(f"learner={self.learner!r}: must be one of {', '.join(LEARNERS)}")
        for name in ("nc", "steps"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ParamError(f"{name}={v!r}: must be a positive integer")
        self.make_params()

    def make_params(self):
        return Params().replace(**self.params)

    def to_env(self):
        return {ENV_VAR: json.dumps(dataclasses.asdict(self))}

    @classmethod
    def from_env(cls):
        return cls(**json.loads(os.environ[ENV_VAR]))
