"""Property harnesses of the learner core, for SymbiYosys (``mode prove``/``bmc``/``cover``).

A :class:`CoreHarness` instantiates :class:`hdl.core.learner_core.LearnerCore` (elaborated
here, so that its ``internals`` can be checked), drives every input from the solver
(``AnySeq``, and ``AnyConst`` for the configuration) and adds the assumptions on the
environment and the assertions of the chosen property groups (:data:`CHECKS`). It is
converted to RTLIL with ``platform="formal"`` (so that :class:`amaranth.lib.fifo.SyncFIFO`
adds its own pointer invariants) and read into SymbiYosys with ``read_rtlil``.

Environment (assumed in every harness):

- the reset ``rst`` (synchronous, active high) is high on the first cycle and low on every
  later one (``resets="first"``); with ``resets="any"`` it is free on every cycle;
- ``obs.valid``, once up, stays up with a stable payload until ``obs.ready`` (the stream
  rule the core needs of its sender); the payload is otherwise free, states outside the grid
  included;
- ``learner`` and ``seed`` are constants (any value, the out-of-contract ones included);
- everything else is free on every cycle: ``action.ready``, ``trace.ready`` (or both held
  high with ``receivers="ready"``), the read-back addresses, ``preview`` (look-ahead);
- with ``rewards="end"`` a reward comes only with a trial end (the contract's world: the
  goal ends the trial); the default leaves the reward free.

The property groups are :mod:`formal.properties`'s; the deliberately broken core
:mod:`formal.broken_core`'s; the Q-table's register model :mod:`formal.qtable_model`'s
(``__all__`` re-exports what :mod:`formal.tasks` and the tests import).
"""

from amaranth.asserts import AnyConst, AnySeq, Initial
from amaranth.hdl import (Array, Assume, Cat, Elaboratable, Module, ResetSignal, Signal,
                          Value, signed)

from hdl.core.learner_core import LearnerCore
from model.lfsr import WIDTH as SEED_WIDTH
from model.trace import Event

from .broken_core import BrokenCore, _elaborated
from .properties import (ACTION_PAYLOAD_REGISTERS, CHECKS, LOOKAHEAD_PAYLOAD_REGISTERS,
                         NEEDS, PropertyGroups, payload_registers, response_bound)
from .qtable_model import QTableModelHarness, RegisterQTable

__all__ = ["CHECKS", "ACTION_PAYLOAD_REGISTERS", "LOOKAHEAD_PAYLOAD_REGISTERS",
           "payload_registers", "CoreHarness", "RegisterQTable", "QTableModelHarness",
           "BrokenCore", "response_bound"]


class CoreHarness(PropertyGroups, Elaboratable):
    """The learner core with the environment's assumptions and the assertions of ``checks``.

    Parameters
    ----------
    params : model.params.Params
    checks : iterable of str
        Groups from :data:`CHECKS`; the helper groups they need (:data:`NEEDS`) are added.
    lookahead : bool
        Build the look-ahead core.
    receivers : "free" or "ready"
        The action and trace receivers' ``ready``: free on every cycle, or always high.
    rewards : "free" or "end"
        ``"end"``: the environment gives a reward only with a trial end.
    resets : "first" or "any"
        The reset: high on the first cycle only, or free on every cycle.
    script : None or (learner code, seed, rewards)
        For covers, which then reach deep quickly: the sender offers an observation on
        every clock, every one a trial end in state 0, the k-th with reward
        ``rewards[k]`` (the last one repeated); learner and seed fixed.
    events : names of :attr:`model.trace.Event.NAMES`
        The events the ``covers`` group covers.
    response_slack : int
        Added to the response bound the ``response`` group asserts (its helpers keep the
        true bound): -1 asserts a false bound, which must fail.
    broken : None or one of :attr:`BrokenCore.MUTATIONS`
        Check that :class:`BrokenCore` instead of the core.
    qtable : "memory" or "registers"
        The core's Q-table as it is (an Amaranth memory), or its register model
        (:class:`RegisterQTable`), which the ``q_range`` group needs.
    """

    def __init__(self, params, checks, *, lookahead=False, receivers="free", rewards="free",
                 resets="first", broken=None, qtable="memory", script=None,
                 events=tuple(Event.NAMES), response_slack=0):
        try:
            checks = self._checks(checks, lookahead, receivers, qtable)
        except ValueError:
            self._MustUse__silence = True   # refused: not an unused design
            raise
        assert receivers in ("free", "ready") and rewards in ("free", "end")
        assert resets in ("first", "any") and broken in (None, *BrokenCore.MUTATIONS)
        self.params = params
        self.checks = checks
        self.lookahead = lookahead
        self.receivers = receivers
        self.rewards = rewards
        self.resets = resets
        self.broken = broken
        self.qtable = qtable
        self.script = script
        self.events = tuple(events)
        self.response_slack = response_slack

    @staticmethod
    def _checks(checks, lookahead, receivers, qtable):
        """The groups asked for and those they need; refused if the options do not fit."""
        checks = set(checks)
        unknown = checks - set(CHECKS)
        if unknown:
            raise ValueError(f"unknown check group(s): {', '.join(sorted(unknown))}")
        todo = list(checks)
        while todo:
            for need in NEEDS.get(todo.pop(), ()):
                if need not in checks:
                    checks.add(need)
                    todo.append(need)
        if "q_range" in checks and qtable != "registers":
            raise ValueError("the q_range group needs qtable='registers'")
        if {"response", "response_tight"} & checks and receivers != "ready":
            raise ValueError("the response groups need receivers='ready'")
        if lookahead and "q_range" in checks:
            raise ValueError("the q_range group is written for the core without look-ahead")
        return checks

    # -- the environment ----------------------------------------------------------------

    def elaborate(self, platform):
        p = self.params
        m = Module()
        if self.broken:
            dut = BrokenCore(p, self.broken, self.lookahead)
        else:
            dut = LearnerCore(p, self.lookahead)
        inner = _elaborated(dut, platform)
        m.submodules.dut = inner
        core_module = dut.inner if self.broken else inner
        if self.qtable == "registers":
            # the core's QTable is elaborated later, in Fragment.get: as the model
            self.qt = RegisterQTable.adopt(core_module.submodules.qtable)
        self.dut = dut
        self.core_module = core_module
        ins = dut.internals
        ctl = ins.controller

        rst = ResetSignal()
        if self.resets == "first":
            m.d.comb += Assume(rst == Initial())

        # The inputs: free, the configuration constant.
        m.d.comb += [
            dut.obs.valid.eq(AnySeq(1)),
            dut.obs.payload.eq(AnySeq(len(Value.cast(dut.obs.payload)))),
            dut.learner.eq(AnyConst(2)),
            dut.seed.eq(AnyConst(SEED_WIDTH)),
            dut.q_rb_addr.eq(AnySeq(len(dut.q_rb_addr))),
            dut.rp_rb_addr.eq(AnySeq(len(dut.rp_rb_addr))),
        ]
        ready = 1 if self.receivers == "ready" else None
        m.d.comb += [dut.action.ready.eq(AnySeq(1) if ready is None else ready),
                     dut.trace.ready.eq(AnySeq(1) if ready is None else ready)]
        if self.lookahead:
            m.d.comb += [dut.preview.eq(AnySeq(len(Value.cast(dut.preview)))),
                         dut.preview_end.eq(AnySeq(4))]

        # Last cycle's values (registers that are never reset, so that they sample on the
        # reset cycle too); `was` is low on the first cycle only.
        def past(value, name):
            reg = Signal.like(value, name=f"past_{name}", reset_less=True)
            m.d.sync += reg.eq(value)
            return reg

        was = Signal(reset_less=True)
        m.d.sync += was.eq(1)
        obs, action, trace = dut.obs, dut.action, dut.trace
        p_rst = past(rst, "rst")

        # The sender keeps the stream rules.
        p_obs_valid, p_obs_ready = past(obs.valid, "obs_valid"), past(obs.ready, "obs_ready")
        p_obs_payload = past(Value.cast(obs.payload), "obs_payload")
        with m.If(was & p_obs_valid & ~p_obs_ready & ~rst):
            m.d.comb += Assume(obs.valid & (Value.cast(obs.payload) == p_obs_payload))
        if self.rewards == "end":
            with m.If(obs.valid):
                m.d.comb += Assume(~obs.payload.reward | obs.payload.end)
        # Transfers, counted from the reset.
        obs_t = Signal()
        act_t = Signal()
        trc_t = Signal()
        m.d.comb += [obs_t.eq(obs.valid & obs.ready), act_t.eq(action.valid & action.ready),
                     trc_t.eq(trace.valid & trace.ready)]
        pending = Signal(signed(4))         # observations taken - actions transferred
        lag = Signal(signed(4))             # actions transferred - records transferred
        m.d.sync += [pending.eq(pending + obs_t - act_t), lag.eq(lag + act_t - trc_t)]

        if self.script is not None:
            # covers: a scripted sender, an observation on every clock (out of reset), each
            # a trial end in state 0, the k-th with reward script[k]; a fixed learner and
            # seed. Only assumptions are added, so what a cover reaches this way is
            # reachable in the free environment too.
            learner, seed, rewards = self.script
            taken = Signal(range(len(rewards)), name="script_step")
            with m.If(obs_t & (taken != len(rewards) - 1)):
                m.d.sync += taken.eq(taken + 1)
            m.d.comb += [Assume(obs.valid | rst), Assume(obs.payload.end),
                         Assume(obs.payload.state == 0),
                         Assume(obs.payload.reward == Array(rewards)[taken]),
                         Assume(dut.seed == seed), Assume(dut.learner == learner)]

        fsm = ins.fsm_state
        enc = ins.fsm_encoding

        def in_state(*names):
            return Cat(*(fsm == enc[name] for name in names)).any()

        env = dict(m=m, dut=dut, ins=ins, ctl=ctl, rst=rst, was=was, p_rst=p_rst, past=past,
                   obs_t=obs_t, act_t=act_t, trc_t=trc_t, pending=pending, lag=lag,
                   in_state=in_state)
        for group in CHECKS:
            if group in self.checks:
                getattr(self, f"_check_{group}")(**env)
        return m
