"""The three learners of spec section 2 behind one step function: Q-learning, partial policy
correction (PPC) and the representation-policy (RP) system.

The learner sees only observations ``(state, reward, end)`` and answers each with an action,
as the hardware core does. One call of :meth:`Learner.step` is one core step; its order of
work is the contract's (``docs/hardware-contract.md``):

1. TD update of the previous decision's entry (target ``reward`` alone if ``end``);
2. on a trial end: the R counter, detection, RP load/accept/reject, PPC, addition or
   elimination, then the visit counters are cleared;
3. the epsilon-greedy decision in ``state`` from the Q-table as it now is, and the visit
   count of ``state``.
"""

import operator

from .arith import make_arith
from .lfsr import Lfsr, seed_state
from .params import LEARNERS, ParamError, exact
from .rate import RateCounter
from .trace import Event

__all__ = ["Learner", "ObservationError", "LEARN", "TRY", "HOLD", "greedy_lowest",
           "select_action", "correlation_matches"]


class ObservationError(ValueError):
    """An observation outside the contract (a state outside the grid, a reward or an end
    that is not 0 or 1): refused before it changes anything, as the core refuses it."""

LEARN, TRY, HOLD = 0, 1, 2


def greedy_lowest(row):
    """The greedy action of a Q row, ties to the lowest action (the learned policy pi and PPC)."""
    return row.index(max(row))


def select_action(row, draw, epsilon_count):
    """Epsilon-greedy choice from a Q row with one random draw of ``Params.random_bits`` bits.

    ``draw`` bits: ``[1:0]`` random action, ``[3:2]`` tie offset ``o``, the rest the
    exploration draw ``u``. Explore (return the random action) when
    ``u < Params.epsilon_count``;
    otherwise return the first action of ``o, o+1, o+2, o+3`` (mod 4) whose value is the row's
    maximum.
    """
    if (draw >> 4) < epsilon_count:
        return draw & 3
    m = max(row)
    a = (draw >> 2) & 3
    while row[a] != m:
        a = (a + 1) & 3
    return a


def correlation_matches(policy, rp):
    """States on which two policies choose the same action (c_i times n_states)."""
    return sum(1 for x, y in zip(policy, rp) if x == y)


class Learner:
    """One learner with its Q-table, counters, RP memory and random source.

    Parameters
    ----------
    params : Params
    kind : str
        ``"q"``, ``"ppc"`` or ``"rp"``.
    mode : str
        ``"float"`` or ``"fixed"`` arithmetic.
    seed : int
        Run seed; the LFSR starts from :func:`model.lfsr.seed_state` of it.
    trace : bool
        Keep a record tuple per step in :attr:`records` (fields of :data:`model.trace.FIELDS`
        but ``maze``, which the world fills in).
    source : object, optional
        The random source, anything with a method ``draw(k)`` that returns ``k`` random
        bits as an int; it is drawn once per step, ``Params.random_bits`` bits at a time.
        None (the default): the LFSR from ``seed``, the core's source. Another source is for
        studies of the random source only (:mod:`model.studies.random_source`); :attr:`lfsr` is
        then None.

    Attributes
    ----------
    lfsr : Lfsr or None
        The LFSR drawn from, None if a ``source`` was given.
    source : object
        What each step draws from: :attr:`lfsr`, or the ``source`` given.
    """

    def __init__(self, params, kind="rp", mode="fixed", seed=0, trace=False, source=None):
        if kind not in LEARNERS:
            raise ParamError(f"learner {kind!r}: must be one of {', '.join(LEARNERS)}")
        self.params = params
        self.kind = kind
        self.arith = make_arith(mode, params)
        self.detect = kind != "q"
        self.use_rp = kind == "rp" and params.rp_slots > 0
        self._window_judge = params.rp_judge == "window"
        self._every_failure = params.ppc_trigger == "failure"
        self._seen_domain = params.corr_domain == "visited"
        self.lfsr = Lfsr(seed_state(seed)) if source is None else None
        self.source = self.lfsr if source is None else source
        self.tracing = trace
        self._random_bits = params.random_bits
        self._eps_count = params.epsilon_count
        self._n_states = params.n_states
        self.records = []
        n = params.n_states
        self.q = [self.arith.zero] * (n * 4)
        self.rp = [[0] * n for _ in range(params.rp_slots)]
        self.n_rps = 0
        self.write_slot = 0
        self.cursor = 0
        self.rate = RateCounter(params.rate_window, params.rate_count_threshold)
        self.consec = 0          # consecutive successful trials, up to S
        self.mode = LEARN
        self.in_episode = False  # a detection episode is under way
        self.tries = 0           # RPs loaded since the episode began
        self.ppc_done = False    # PPC has fired in this episode
        self.visits = [0] * n    # visits in the current trial, up to V
        self.learn_seen = [False] * n   # states decided in since learning began (corr_domain)
        self.prev = None         # (state, action) of the last decision
        self.steps = 0
        self.rps_built = 0
        self.event_counts = [0] * Event.WIDTH

    # -- one core step ---------------------------------------------------------------------

    def step(self, state, reward, end):
        """Take an observation and return the action (see the module docstring).

        Raises :class:`ObservationError`, changing nothing, if the observation is outside
        the contract."""
        if state.__class__ is not int or not 0 <= state < self._n_states \
                or reward not in (0, 1) or end not in (0, 1):
            state = self._refuse(state, reward, end)
        p = self.params
        q = self.q
        events = 0
        written = None
        prev = self.prev
        if prev is not None:
            i = prev[0] * 4 + prev[1]
            if end:
                v = self.arith.update(q[i], reward, 0, True)
            else:
                b = state * 4
                v = self.arith.update(q[i], reward, max(q[b:b + 4]), False)
            q[i] = v
            written = (prev[0], prev[1], v)
            if end:
                events = self._trial_end(reward > 0)
        b = state * 4
        action = select_action(q[b:b + 4], self.source.draw(self._random_bits), self._eps_count)
        visits = self.visits
        if visits[state] < p.visit_threshold:
            visits[state] += 1
        if self._seen_domain and self.mode == LEARN:
            self.learn_seen[state] = True
        self.prev = (state, action)
        if self.tracing:
            self.records.append(self._record(state, reward, end, action, written, events))
        self.steps += 1
        return action

    def _refuse(self, state, reward, end):
        """The state as an int if the observation holds (an integer type other than
        ``int``, numpy's say); otherwise raise :class:`ObservationError`."""
        n = self._n_states
        try:
            index = None if isinstance(state, bool) else operator.index(state)
        except TypeError:
            index = None
        if index is None:
            raise ObservationError(f"observation state={state!r}: must be an integer")
        if not 0 <= index < n:
            raise ObservationError(f"observation state={state!r}: outside the grid "
                                   f"({n} states, 0 to {n - 1})")
        for name, value in (("reward", reward), ("end", end)):
            if value not in (0, 1):
                raise ObservationError(f"observation {name}={value!r}: must be 0 or 1")
        return index

    def _record(self, state, reward, end, action, written, events):
        w = written or (0, 0, self.arith.zero)
        return (self.steps, None, state, int(reward), int(bool(end)), action,
                self.rate.count, self.mode, self.cursor, self.n_rps,
                int(written is not None), w[0], w[1], w[2], events)

    # -- trial end -------------------------------------------------------------------------

    def _trial_end(self, success):
        p = self.params
        below = self.rate.record(success)
        if success:
            if self.consec < p.success_run:
                self.consec += 1
        else:
            self.consec = 0
        events = 0
        if self.detect:
            if self.mode == TRY:
                if self._window_judge:      # judged by R once K trials have followed
                    judged = self.rate.filled == p.rate_window
                    keep = not below
                else:                       # judged by the one trial that followed
                    judged, keep = True, success
                if judged and keep:
                    self.mode = HOLD
                    events |= Event.ACCEPT
                elif judged:
                    events |= Event.REJECT
                    if self.tries < self.n_rps:
                        events |= self._load_next()
                    else:
                        self._learn()
            elif below:
                if not self.in_episode:
                    self.in_episode = True
                    self.tries = 0
                    self.ppc_done = False
                    events |= Event.DETECT
                if self.tries < self.n_rps:
                    events |= self._load_next()
                else:
                    self._learn()
                    if not success and (self._every_failure or not self.ppc_done):
                        self._correct()
                        self.ppc_done = True
                        events |= Event.PPC
            if self.use_rp and self.mode == LEARN and self.consec >= p.success_run:
                events |= self._add_or_eliminate()
                self.mode = HOLD
            if self.in_episode and self.consec >= p.success_run:
                self.in_episode = False
        self.visits = [0] * p.n_states
        for i in range(Event.WIDTH):
            if events >> i & 1:
                self.event_counts[i] += 1
        return events

    def _learn(self):
        """Fall back to learning; the states of the learning episode begin anew."""
        self.mode = LEARN
        if self._seen_domain:
            self.learn_seen = [False] * self.params.n_states

    def _load_next(self):
        """Move the cursor to the next newer RP (wrapping to the oldest), load it into the
        Q-table (``Params.rp_load``) and clear R."""
        self.cursor = (self.cursor + 1) % self.n_rps
        self.tries += 1
        zero, load, q = self.arith.zero, self.arith.load, self.q
        replace = self.params.rp_load == "replace"
        for s, a in enumerate(self.rp[self.cursor]):
            b = s * 4
            if replace:
                q[b:b + 4] = [zero] * 4
                q[b + a] = load
            elif q[b + a] < load:
                q[b + a] = load
        self.rate.clear()
        self.mode = TRY
        return Event.LOAD

    def _correct(self):
        """Partial policy correction: zero the greedy value of every state visited at least
        V times in the failed trial."""
        q, v = self.q, self.params.visit_threshold
        for s, count in enumerate(self.visits):
            if count >= v:
                b = s * 4
                q[b + greedy_lowest(q[b:b + 4])] = self.arith.zero

    def policy(self):
        """The learned policy ``pi(s) = argmax_a Q(s, a)``, ties to the lowest action."""
        q = self.q
        return [greedy_lowest(q[b:b + 4]) for b in range(0, len(q), 4)]

    def correlation_domain(self):
        """The states a learned policy is compared on (``Params.corr_domain``), as a list
        of booleans; an empty set counts as every state."""
        domain = self.params.corr_domain
        if domain == "visited":
            chosen = self.learn_seen
        elif domain == "path":
            chosen = [v > 0 for v in self.visits]
        else:
            chosen = None
        return chosen if chosen and any(chosen) else [True] * self.params.n_states

    def _add_or_eliminate(self):
        p = self.params
        pi = self.policy()
        domain = self.correlation_domain()
        size = sum(domain)
        c_th = exact(p.corr_threshold)
        close = any(
            sum(1 for x, y, d in zip(pi, self.rp[i], domain) if d and x == y)
            >= c_th * size for i in range(self.n_rps))
        if not close:
            slot = self.write_slot
            self.rp[slot] = pi
            if self.n_rps < p.rp_slots:
                self.n_rps += 1
            self.write_slot = (slot + 1) % p.rp_slots
            self.cursor = slot
            self.rps_built += 1
            return Event.ADD
        return Event.ELIMINATE

    # -- inspection ------------------------------------------------------------------------

    def snapshot(self):
        """The learner's architectural state, for comparison with the hardware."""
        return {
            "q": list(self.q), "rp": [list(r) for r in self.rp[:self.n_rps]],
            "n_rps": self.n_rps, "cursor": self.cursor, "write_slot": self.write_slot,
            "window": self.rate.window, "filled": self.rate.filled, "consec": self.consec,
            "mode": self.mode, "in_episode": self.in_episode, "tries": self.tries,
            "ppc_done": self.ppc_done, "visits": list(self.visits),
            "lfsr": None if self.lfsr is None else self.lfsr.state,
        }
