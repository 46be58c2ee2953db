"""The one parameter object shared by the golden model and the hardware generator.

Every field is validated when the object is made; a value that cannot work is refused with a
:class:`ParamError` that names the field and the value. Symbols in brackets are the paper's
and the names of docs/spec.md.
"""

import dataclasses
import math
from dataclasses import dataclass
from fractions import Fraction

__all__ = ["ParamError", "Params", "LEARNERS", "READINGS", "RANGES"]

#: The learners the core runs, chosen at run time (spec 2.1 to 2.3).
LEARNERS = ("q", "ppc", "rp")

#: The ranges the numeric fields are checked against (:class:`Params`): integers as
#: ``(low, high)``, both included; numbers as the interval's text, with its bounds' test.
RANGES = {
    "rows": (2, 16), "cols": (2, 16), "rate_window": (1, 32), "success_run": (1, 255),
    "visit_threshold": (1, 255), "rp_slots": (0, 64), "trial_limit": (1, 65535),
    "q_width": (2, 32), "coef_frac": (1, 16), "eps_bits": (1, 16), "mmrl_modules": (1, 64),
    "alpha": ("(0, 1)", lambda v: 0 < v < 1), "gamma": ("[0, 1)", lambda v: 0 <= v < 1),
    "epsilon": ("[0, 1)", lambda v: 0 <= v < 1),
    "rate_threshold": ("(0, 1]", lambda v: 0 < v <= 1),
    "corr_threshold": ("(0, 1]", lambda v: 0 < v <= 1),
    "q_load": ("(0, 1]", lambda v: 0 < v <= 1),
    "mmrl_rho": ("[0, 1]", lambda v: 0 <= v <= 1), "mmrl_eta": ("(0, 1]", lambda v: 0 < v <= 1),
    "mmrl_init_noise": ("[0, 1]", lambda v: 0 <= v <= 1),
}

#: Rounding of the fixed-point TD step.
ROUNDINGS = ("nearest", "floor")

#: The readings of the paper's open choices (spec 2.3): each field's values, the first
#: the specification's reading and the default. Only the defaults are in the core.
READINGS = {
    "corr_domain": ("all", "visited", "path"),
    "ppc_trigger": ("episode", "failure"),
    "rp_load": ("replace", "raise"),
    "rp_judge": ("trial", "window"),
}


class ParamError(ValueError):
    """A parameter value that cannot be used; the message names the field and the value."""


def exact(value):
    """The exact rational a parameter written in decimal stands for (0.6 is 3/5, not the
    nearest binary float)."""
    return Fraction(str(value)) if isinstance(value, float) else Fraction(value)


@dataclass(frozen=True)
class Params:
    """Sizes, learning constants and word widths of the learner.

    Parameters
    ----------
    rows, cols : int
        Grid size; ``n_states = rows * cols``. There are always 4 actions.
    alpha : float
        Step size, ``0 < alpha < 1``.
    gamma : float
        Discount, ``0 <= gamma < 1``.
    epsilon : float
        Exploration probability, a multiple of ``2**-eps_bits`` in ``[0, 1)``.
    rate_window : int
        [K] trials over which the rate of reach achievement R is taken.
    rate_threshold : float
        [Rg] R below this is a detection, ``0 < Rg <= 1``.
    success_run : int
        [S] consecutive successful trials that end a detection episode and make a learned
        policy ready to be added or eliminated.
    visit_threshold : int
        [V] partial policy correction resets the greedy action of states visited at least this
        often in the failed trial.
    rp_slots : int
        [N_max] representation policies the RP memory holds.
    corr_threshold : float
        [c_th] a learned policy is added if its correlation with every stored RP is below this.
    q_load : float
        Value written to ``Q(s, RP(s))`` when an RP is loaded, ``0 < q_load <= 1``.
    trial_limit : int
        Steps after which a trial that has not reached the goal fails.
    q_width, q_frac : int
        Fixed-point Q value: signed, ``q_width`` bits of which ``q_frac`` are fraction bits.
        1.0 must be representable.
    coef_frac : int
        Fraction bits of the fixed-point alpha and gamma; both must be exact multiples of
        ``2**-coef_frac``.
    eps_bits : int
        Random bits drawn for the exploration decision.
    rounding : str
        How the fixed-point TD step is rounded to ``q_frac`` bits: ``"nearest"`` (half up)
        or ``"floor"`` (truncation toward minus infinity).
    corr_domain : str
        The states a learned policy is compared with a stored RP on (spec 2.3, a reading
        of the paper's): ``"all"`` the whole grid, ``"visited"`` the states where the
        learner decided since it last began learning, ``"path"`` the states of the trial
        that just ended (the last of the S successes). The correlation is the share of
        them on which the two choose the same action; an empty set counts as all states.
    ppc_trigger : str
        When partial policy correction fires (a reading): ``"episode"`` at the first
        failed trial of a detection episode with no RP left to try, ``"failure"`` at every
        failed trial while R is below Rg with no RP left to try.
    rp_load : str
        What loading an RP does to the Q-table (a reading): ``"replace"`` the table is
        cleared and ``Q(s, RP(s)) = q_load``, ``"raise"`` only ``Q(s, RP(s))`` is raised to
        ``q_load`` where it is below, the rest kept.
    rp_judge : str
        How a loaded RP is judged (a reading): ``"trial"`` by the one trial that follows
        (success keeps it), ``"window"`` by R over the K trials that follow (kept unless
        below Rg).
    mmrl_modules : int
        [M] modules of the MMRL comparison (spec 2.4), each a transition predictor and a
        Q-table. The ``mmrl_*`` fields are used by :mod:`model.mmrl` only (software, float).
    mmrl_rho : float
        [rho] exponent of MMRL's temporal prior,
        ``lambda_i(t) ~ lambda_i(t-1)**rho * P_i(s_t|s_{t-1},a_{t-1})``, ``0 <= rho <= 1``
        (1: no forgetting; 0: the last transition alone).
    mmrl_eta : float
        Learning rate of MMRL's transition predictors, ``0 < eta <= 1``.
    mmrl_floor : float
        Least likelihood a predictor gives a transition, ``0 < floor < 1/n_states``.
    mmrl_init_noise : float
        Relative noise on MMRL's uniform initial predictors, which breaks the modules'
        symmetry, ``0 <= noise <= 1``.
    """

    rows: int = 5
    cols: int = 5
    alpha: float = 0.125
    gamma: float = 0.875
    epsilon: float = 0.0625
    rate_window: int = 3
    rate_threshold: float = 0.5
    success_run: int = 10
    visit_threshold: int = 3
    rp_slots: int = 8
    corr_threshold: float = 0.6
    q_load: float = 0.5
    trial_limit: int = 100
    q_width: int = 24
    q_frac: int = 22
    coef_frac: int = 8
    eps_bits: int = 4
    rounding: str = "nearest"
    corr_domain: str = "all"
    ppc_trigger: str = "episode"
    rp_load: str = "replace"
    rp_judge: str = "trial"
    mmrl_modules: int = 6
    mmrl_rho: float = 0.9
    mmrl_eta: float = 0.25
    mmrl_floor: float = 0.001
    mmrl_init_noise: float = 0.1

    n_actions = 4

    def __post_init__(self):
        ints = ("rows", "cols", "rate_window", "success_run", "visit_threshold", "rp_slots",
                "trial_limit", "q_width", "q_frac", "coef_frac", "eps_bits", "mmrl_modules")
        for name in ints:
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool):
                raise ParamError(f"{name}={value!r}: must be an integer")
        for name in ("alpha", "gamma", "epsilon", "rate_threshold", "corr_threshold", "q_load",
                     "mmrl_rho", "mmrl_eta", "mmrl_floor", "mmrl_init_noise"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or isinstance(value, bool) \
                    or not math.isfinite(value):
                raise ParamError(f"{name}={value!r}: must be a finite number")

        def need(ok, name, why):
            if not ok:
                raise ParamError(f"{name}={getattr(self, name)!r}: {why}")

        def in_range(name, tag="", why=""):
            bounds = RANGES[name]
            if isinstance(bounds[0], int):
                need(bounds[0] <= getattr(self, name) <= bounds[1], name,
                     f"{tag}must be from {bounds[0]} to {bounds[1]}{why}")
            else:
                need(bounds[1](getattr(self, name)), name, f"{tag}must be in {bounds[0]}{why}")

        in_range("rows")
        in_range("cols")
        in_range("alpha")
        in_range("gamma", why=": a discount of 1 or more lets Q grow without bound")
        in_range("eps_bits")
        in_range("epsilon")
        need(exact(self.epsilon) * (1 << self.eps_bits) % 1 == 0, "epsilon",
             f"is not a multiple of 2**-{self.eps_bits} (eps_bits={self.eps_bits}), so the "
             f"random source cannot draw it exactly")
        in_range("rate_window", "[K] ")
        in_range("rate_threshold", "[Rg] ")
        in_range("success_run", "[S] ")
        in_range("visit_threshold", "[V] ")
        in_range("rp_slots", "[N_max] ")
        in_range("corr_threshold", "[c_th] ")
        in_range("q_load")
        in_range("trial_limit")
        in_range("q_width")
        need(0 <= self.q_frac, "q_frac", "must not be negative")
        need(self.q_frac <= self.q_width - 2, "q_width",
             f"with q_frac={self.q_frac} cannot hold 1.0 (a signed {self.q_width}-bit word "
             f"holds at most {((1 << (self.q_width - 1)) - 1)}/{1 << self.q_frac}); "
             f"q_width must be at least q_frac + 2")
        in_range("coef_frac")
        need(self.rounding in ROUNDINGS, "rounding", f"must be one of {', '.join(ROUNDINGS)}")
        for name, values in READINGS.items():
            need(getattr(self, name) in values, name, f"must be one of {', '.join(values)}")
        in_range("mmrl_modules", "[M] ")
        in_range("mmrl_rho", "[rho] ")
        in_range("mmrl_eta")
        need(0 < self.mmrl_floor < 1 / self.n_states, "mmrl_floor",
             f"must be in (0, 1/n_states) = (0, 1/{self.n_states}): above 0 so that no "
             f"likelihood is 0, below a uniform predictor's")
        in_range("mmrl_init_noise")

    # Derived sizes and thresholds, the same for model and hardware.

    @property
    def n_states(self):
        return self.rows * self.cols

    @property
    def state_bits(self):
        return max(1, (self.n_states - 1).bit_length())

    @property
    def rate_count_threshold(self):
        """R < Rg exactly when fewer than this many of the last K trials succeeded."""
        return math.ceil(exact(self.rate_threshold) * self.rate_window)

    @property
    def corr_match_threshold(self):
        """c_i < c_th exactly when fewer than this many states match."""
        return math.ceil(exact(self.corr_threshold) * self.n_states)

    @property
    def epsilon_count(self):
        """Exploration happens when the ``eps_bits`` drawn are below this."""
        return int(exact(self.epsilon) * (1 << self.eps_bits))

    @property
    def random_bits(self):
        """Random bits drawn per action decision: 2 for the random action, 2 for the tie
        offset, ``eps_bits`` for the exploration decision."""
        return 4 + self.eps_bits

    @property
    def visit_bits(self):
        return self.visit_threshold.bit_length()

    @property
    def rp_count_bits(self):
        return max(1, self.rp_slots.bit_length())

    @property
    def rp_index_bits(self):
        return max(1, (self.rp_slots - 1).bit_length())

    def fixed_coefficient(self, name):
        """``alpha`` or ``gamma`` as an integer multiple of ``2**-coef_frac``; refused if it is
        not exactly one."""
        value = exact(getattr(self, name)) * (1 << self.coef_frac)
        if value.denominator != 1:
            raise ParamError(f"{name}={getattr(self, name)!r}: not a multiple of "
                             f"2**-{self.coef_frac} (coef_frac={self.coef_frac}), so the "
                             f"fixed-point mode cannot hold it exactly")
        return int(value)

    def fixed_q_load(self):
        value = exact(self.q_load) * (1 << self.q_frac)
        if value.denominator != 1:
            raise ParamError(f"q_load={self.q_load!r}: not a multiple of 2**-{self.q_frac} "
                             f"(q_frac={self.q_frac})")
        return int(value)

    def readings(self):
        """The open choices (:data:`READINGS`) that differ from the specification's
        reading: ``{name: value}``, empty for the defaults."""
        return {name: getattr(self, name) for name, values in READINGS.items()
                if getattr(self, name) != values[0]}

    def check_fixed(self):
        """Check that the fixed-point mode (and so the hardware) can hold these values."""
        self.fixed_coefficient("alpha")
        self.fixed_coefficient("gamma")
        self.fixed_q_load()
        return self

    def replace(self, **changes):
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            raise ParamError(f"unknown parameter(s): {', '.join(unknown)}")
        return dataclasses.replace(self, **changes)

    def to_dict(self):
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values):
        return cls().replace(**values)

    @classmethod
    def parse_assignment(cls, text):
        """``"name=value"`` from a command line, with the value's type taken from the field."""
        name, sep, value = text.partition("=")
        fields = {f.name: f for f in dataclasses.fields(cls)}
        if not sep or name not in fields:
            raise ParamError(f"{text!r}: expected NAME=VALUE with NAME one of "
                             f"{', '.join(fields)}")
        kind = type(fields[name].default)
        try:
            return name, kind(value)
        except ValueError:
            raise ParamError(f"{name}={value!r}: not a valid {kind.__name__}") from None
