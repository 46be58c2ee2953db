"""The property groups of :class:`formal.harness.CoreHarness` (:data:`CHECKS`; see
docs/formal.md for what each says): one ``_check_<group>`` method each, in
:class:`PropertyGroups`, which the harness mixes in and calls on its environment's signals.

Helper invariants (assertions too, proved with the rest) make the properties inductive;
each group names the ones it needs (:data:`NEEDS`).
"""

from amaranth.hdl import Assert, Cat, Cover, Mux, Signal, Value

from hdl.core.interface import ErrorCode, burst_cycles
from model.trace import Event

__all__ = ["CHECKS", "NEEDS", "ACTION_PAYLOAD_REGISTERS", "LOOKAHEAD_PAYLOAD_REGISTERS",
           "payload_registers", "response_bound", "PropertyGroups", "core_register"]

#: The property groups a harness can check (see docs/formal.md for what each says).
CHECKS = ("stream", "transfers", "response", "control", "counters", "q_range", "error",
          "covers", "response_tight")

#: What each group needs besides itself (helper invariants shared between groups).
NEEDS = {
    "stream": ("transfers",),
    "response": ("transfers", "control", "counters"),
    "response_tight": ("response",),
    "control": ("counters",),
    "q_range": ("transfers", "counters"),
}

EVENT_BITS = {name: 1 << i for i, name in enumerate(Event.NAMES)}

#: The registers the action's payload is computed from (without look-ahead), by their
#: names in the core (a dotted name is a submodule's port): the harness proves that they
#: hold still while the action waits, :mod:`formal.cone` that the payload depends on
#: nothing else.
ACTION_PAYLOAD_REGISTERS = ("prev_state", "prev_action", "prev_q", "s_state", "s_reward",
                            "s_end", "s_first", "s_done", "s_bad", "full", "fsm_state",
                            "lfsr.state", "qtable.rd_data")

#: The same for the look-ahead core: the registered figures of the four candidate rows
#: take the place of the row read.
LOOKAHEAD_PAYLOAD_REGISTERS = (
    "prev_state", "prev_action", "prev_q", "s_state", "s_reward", "s_end", "s_first",
    "s_done", "s_bad", "full", "fsm_state", "lfsr.state",
    *(f"ahead{b}_figures" for b in range(4)), *(f"ahead{b}_bootstrap" for b in range(4)))


def payload_registers(lookahead):
    return LOOKAHEAD_PAYLOAD_REGISTERS if lookahead else ACTION_PAYLOAD_REGISTERS


def response_bound(params, lookahead=False):
    """Clocks from an observation's transfer to its action's, at most, with both receivers
    always ready: 1, plus the longest burst; with look-ahead, 2 more for an observation
    taken on a clock without a commit (its row is read, then its figures taken)."""
    bursts = burst_cycles(params, lookahead)
    return 1 + max(v for k, v in bursts.items() if not k.startswith("clear")) + \
        (2 if lookahead else 0)


def _popcount(value):
    return sum(value[i] for i in range(len(value)))


class PropertyGroups:
    """The property groups, mixed into :class:`formal.harness.CoreHarness`: they read its
    options (``params``, ``lookahead``, ``rewards``, ...) and, once it has elaborated the
    core, ``dut``, ``core_module`` and (with the register model) ``qt``."""

    def register(self, name):
        return core_register(self.dut, self.core_module, name)

    # -- the property groups ------------------------------------------------------------

    def _check_stream(self, m, dut, rst, was, past, **_):
        """1. The stream rules: no valid or ready while the reset is high; a raised valid
        stays up with a stable payload until its transfer (reset aside). For the action's
        payload, what is proved here is that the registers it is computed from
        (:data:`ACTION_PAYLOAD_REGISTERS`) hold still; that it is computed from them alone
        is the structural check :func:`formal.cone`."""
        with m.If(rst):
            m.d.comb += [Assert(~dut.action.valid, "action.valid in reset"),
                         Assert(~dut.trace.valid, "trace.valid in reset"),
                         Assert(~dut.obs.ready, "obs.ready in reset")]
        for name, stream in (("action", dut.action), ("trace", dut.trace)):
            p_valid = past(stream.valid, f"{name}_valid")
            p_ready = past(stream.ready, f"{name}_ready")
            if name == "action":
                held = [(reg_name, self.register(reg_name))
                        for reg_name in payload_registers(self.lookahead)]
            else:
                held = [("trace.payload", Value.cast(stream.payload))]
            held = [(what, value, past(value, f"{name}_{what}".replace(".", "_")))
                    for what, value in held]
            with m.If(was & p_valid & ~p_ready & ~rst):
                m.d.comb += Assert(stream.valid, f"{name}.valid dropped before its transfer")
                m.d.comb += [Assert(value == p_value, f"{what} changed while {name} waits")
                             for what, value, p_value in held]

    def _check_transfers(self, m, dut, ins, in_state, pending, lag, **_):
        """2. One action per observation taken, none without one; the records never ahead
        of the actions and at most TRACE_DEPTH behind."""
        m.d.comb += [
            Assert((pending >= 0) & (pending <= 1), "observations taken - actions not 0/1"),
            Assert(~dut.action.valid | (pending == 1), "an action without an observation"),
            Assert((lag >= 0) & (lag <= 2), "records ahead of actions or over 2 behind"),
            # helpers: what the core holds of them (a refused bad observation is held too,
            # marked)
            Assert(pending == (ins.full & ~self.register("s_bad")),
                   "helper: pending == full and not bad"),
            Assert(lag == ins.trace_buffer.level, "helper: lag == trace buffer level"),
        ]
        n = self.params.n_states
        s_bad, s_state = self.register("s_bad"), self.register("s_state")
        m.d.comb += [
            Assert(~s_bad | ins.full, "helper: a bad observation is held"),
            Assert(s_bad == (s_state >= n), "helper: bad is out of the grid"),
            Assert(self.register("prev_state") < n, "helper: the previous state in the grid"),
        ]
        with m.If(ins.full):        # the first observation is the one before any step
            m.d.comb += Assert(self.register("s_first") == ~ins.started,
                               "helper: the first observation held before the first step")
        # a burst belongs to a step taken (done, before its action), and so does a re-read
        bursts = in_state("LOAD", "PPC", "CORRELATE", "ADD")
        rereads = in_state(*(x for x in ("RESUME", "REFILL") if x in ins.fsm_encoding))
        s_done = self.register("s_done")
        with m.If(bursts | (rereads if not self.lookahead else 0)):
            m.d.comb += Assert(ins.full & ~s_bad & s_done & ins.started,
                               "helper: a burst's step is taken and done")
        with m.If(rereads):
            m.d.comb += Assert(ins.full & ~s_bad, "helper: a re-read for a step taken")
        with m.If(in_state("CLEAR")):    # only after the reset: nothing taken nor given yet
            m.d.comb += Assert(~ins.full & ~ins.started & (ins.trace_buffer.level == 0),
                               "helper: nothing in flight while clearing")

    def _check_response(self, m, dut, ins, in_state, obs_t, act_t, pending, **_):
        """3. With both receivers always ready, an observation taken gets its action within
        ``response_bound`` clocks (counted from the clock after it was taken)."""
        p = self.params
        n = p.n_states
        self.bound = response_bound(p, self.lookahead)
        bound = self.bound + self.response_slack      # the bound asserted
        age = Signal(range(self.bound + 2), name="age")
        # look-ahead: taken without a commit on its clock (no figures: its row is read)
        late = Signal(name="late")
        with m.If(obs_t):
            m.d.sync += [age.eq(1), late.eq(~act_t)]
        with m.Elif((pending == 1) & (age <= self.bound)):
            m.d.sync += age.eq(age + 1)
        self.age = age
        m.d.comb += Assert((pending != 1) | (age <= bound), "response over the bound")
        # helpers: where a pending step is, by the clocks since it was taken
        scan = ins.scan
        s_done = self.register("s_done")
        t_events = self.register("t_events")
        load_ppc = (t_events & (Event.LOAD | Event.PPC)) != 0
        added = (t_events & Event.ADD) != 0
        elim = (t_events & Event.ELIMINATE) != 0
        refill = 1 if self.lookahead else 0            # the look-ahead's figures stage
        late2 = Mux(late, 2, 0) if self.lookahead else 0
        after = Mux(added, 2 * n + 5, Mux(elim, n + 4, n + 3)) + late2   # age in RESUME
        with m.If(pending == 1):
            with m.If(in_state("RUN") & ~s_done):
                m.d.comb += Assert(age == 1 + late2, "helper: age in RUN")
            with m.If(in_state("LOAD", "PPC", "CORRELATE")):
                m.d.comb += Assert(age == scan + 2 + late2, "helper: age in a scan")
            with m.If(in_state("ADD")):
                m.d.comb += Assert(age == scan + n + 4 + late2, "helper: age in ADD")
            with m.If(s_done):
                with m.If(in_state("RESUME")):
                    m.d.comb += Assert(age == after, "helper: age in RESUME")
                if self.lookahead:
                    with m.If(in_state("REFILL")):
                        m.d.comb += Assert(age == after + 1, "helper: age in REFILL")
                with m.If(in_state("RUN")):
                    m.d.comb += Assert(age == after + 1 + refill, "helper: age in RUN after "
                                                                  "a burst")
                with m.If(in_state("RESUME", "RUN", *(["REFILL"] if self.lookahead else []))):
                    m.d.comb += Assert(added | elim | load_ppc, "helper: a burst's kind")
            if self.lookahead:
                with m.If(~s_done):
                    with m.If(in_state("RESUME")):
                        m.d.comb += Assert(late & (age == 1), "helper: a late one read")
                    with m.If(in_state("REFILL")):
                        m.d.comb += Assert(late & (age == 2), "helper: a late one's figures")
            with m.If(in_state("LOAD", "PPC")):
                m.d.comb += Assert(load_ppc & ~added & ~elim, "helper: burst kind")
            with m.If(in_state("CORRELATE", "ADD")):
                m.d.comb += Assert(~load_ppc & ~added & ~elim, "helper: burst kind")
        with m.Else():
            m.d.comb += Assert(in_state("RUN", "CLEAR"), "helper: no burst without a step")
        with m.If(self.register("s_bad")):
            m.d.comb += Assert(in_state("RUN") & ins.full, "helper: a bad one held in RUN")
        m.d.comb += Assert(ins.trace_buffer.level <= 1, "helper: trace buffer <= 1")

    def _check_response_tight(self, m, **_):
        """The response bound is reached (a cover)."""
        m.d.comb += Cover((self.age == self.bound) & self.dut.action.valid,
                          "response at the bound")

    def _check_control(self, m, ins, ctl, in_state, **_):
        """4. The controller's registers stay in their ranges."""
        p = self.params
        slots = p.rp_slots
        enc = ins.fsm_encoding
        m.d.comb += [
            Assert(ctl.cursor < Mux(ctl.n_rps > 1, ctl.n_rps, 1), "cursor >= max(n_rps, 1)"),
            Assert(ctl.n_rps <= slots, "n_rps > rp_slots"),
            Assert(ctl.mode <= 2, "mode outside learn/try/hold"),
            Assert(Cat(*(ins.fsm_state == v for v in enc.values())).any(),
                   "FSM state not one of its states"),
            Assert(ctl.tries <= ctl.n_rps, "tries > n_rps"),
            # helper: the write slot is the next free one until the memory is full
            Assert((ctl.n_rps == slots) | (ctl.write_slot == ctl.n_rps),
                   "helper: write slot == n_rps below a full memory"),
            Assert(ctl.write_slot < slots, "helper: write slot in range"),
        ]

    def _check_counters(self, m, ins, ctl, in_state, **_):
        """5. No counter wraps: the R fill, the visit counters, the success run, the scan."""
        p = self.params
        n = p.n_states
        k = p.rate_window
        rate, scan = ins.rate, ins.scan
        m.d.comb += [
            Assert(rate.filled <= k, "R fill > K"),
            Assert(rate.count <= rate.filled, "R count > fill"),
            Assert(ctl.consec <= p.success_run, "success run > S"),
            # helpers: the count is the window's, which holds `filled` outcomes
            Assert(rate.count == _popcount(rate.window), "helper: R count == popcount"),
            Assert((rate.window >> rate.filled) == 0, "helper: R window beyond its fill"),
        ]
        for s, count in enumerate(ins.visits.counts):
            m.d.comb += Assert(count <= p.visit_threshold, f"visit counter {s} > V")
        with m.If(in_state("CLEAR")):
            m.d.comb += Assert(scan <= n - 1, "scan in CLEAR")
        with m.If(in_state("LOAD", "PPC", "ADD")):
            m.d.comb += Assert(scan <= n, "scan in LOAD/PPC/ADD")
        with m.If(in_state("CORRELATE")):
            m.d.comb += Assert(scan <= n + 1, "scan in CORRELATE")
        others = [name for name in ins.fsm_encoding
                  if name not in ("CLEAR", "LOAD", "PPC", "ADD", "CORRELATE")]
        with m.If(in_state(*others)):
            m.d.comb += Assert((scan == 0) | (scan == n + 1), "scan between bursts")

    def _check_q_range(self, m, dut, ins, in_state, **_):
        """6. Every value written to the Q-table, every Q value after the clear, the row read
        and the previous decision's value stay in [0, top]: top = 2**q_frac (1.0) when
        rewards come only with trial ends, the largest q_width-bit value otherwise (so
        that with any rewards the property is that no Q value goes negative)."""
        p = self.params
        qt = self.qt
        top = (1 << p.q_frac) if self.rewards == "end" else (1 << (p.q_width - 1)) - 1
        self.q_top = top

        def ok(v):
            return (v >= 0) & (v <= top)

        # the core's registers the TD step reads; the harness reaches them by name
        prev_q = self.register("prev_q")
        for a in range(p.n_actions):
            with m.If(qt.wr_en[a]):
                m.d.comb += Assert(ok(qt.wr_data[a]), f"Q write of action {a} out of range")
        clearing = in_state("CLEAR")
        for s, row in enumerate(qt.cells):
            with m.If(~clearing | (ins.scan > s)):
                m.d.comb += [Assert(ok(v), f"Q({s},{a}) out of range")
                             for a, v in enumerate(row)]
        with m.If(~clearing & (ins.full | ins.started) & ~self.register("s_bad")):
            m.d.comb += [Assert(ok(v), "row read out of range") for v in qt.read_data]
        m.d.comb += Assert(ok(prev_q), "previous decision's Q out of range")
        if self.rewards == "end":
            m.d.comb += Assert(~self.register("s_reward") | self.register("s_end"),
                               "helper: the observation held has no reward without an end")
        m.d.comb += Cover(Cat(*(qt.wr_en[a] & (qt.wr_data[a] > (1 << p.q_frac) // 2)
                                for a in range(p.n_actions))).any() & in_state("RUN"),
                          "a TD write above q_load")

    def _check_error(self, m, dut, ins, was, p_rst, past, in_state, **_):
        """7. ``error`` rises exactly on the clock after a bad state was offered or the
        clear ended with a bad learner or seed; it stays up; obs.ready is low under it."""
        p = self.params
        n = p.n_states
        bad = Signal(name="bad_offer")
        cfg_end = Signal(name="clear_ends")
        bad_learner = dut.learner >= 3
        bad_seed = dut.seed == 0
        m.d.comb += [bad.eq(dut.obs.valid & (dut.obs.payload.state >= n)),
                     cfg_end.eq(in_state("CLEAR") & (ins.scan == n - 1))]
        p_error = past(dut.error, "error")
        p_code = past(Value.cast(dut.error_code), "error_code")
        p_bad = past(bad, "bad_offer")
        p_cfg = past(cfg_end & (bad_learner | bad_seed), "bad_config")
        p_learner = past(bad_learner, "bad_learner")
        code = Value.cast(dut.error_code)
        with m.If(was & p_rst):
            m.d.comb += Assert(~dut.error, "error after reset")
        with m.If(was & ~p_rst):
            m.d.comb += Assert(dut.error == (p_error | p_bad | p_cfg), "error rose wrongly")
            with m.If(p_error):
                m.d.comb += Assert(code == p_code, "error code changed")
            with m.Elif(p_cfg):
                m.d.comb += Assert(code == Mux(p_learner, ErrorCode.LEARNER.value,
                                               ErrorCode.SEED.value), "wrong config code")
            with m.Elif(p_bad):
                m.d.comb += Assert(code == ErrorCode.STATE.value, "wrong state code")
        with m.If(dut.error):
            m.d.comb += Assert(~dut.obs.ready, "obs.ready under error")
        with m.If(bad):
            m.d.comb += Assert(~dut.obs.ready, "a bad state taken")
        if n < (1 << p.state_bits):
            m.d.comb += Cover(dut.error & (code == ErrorCode.STATE.value), "state error")
        m.d.comb += Cover(dut.error & (code == ErrorCode.SEED.value), "seed error")

    def _check_covers(self, m, dut, trc_t, **_):
        """Covers: the events ``events`` (all by default) of the trace record, each on a
        record's transfer."""
        events = dut.trace.payload.events
        for name in self.events:
            bit = EVENT_BITS[name]
            m.d.comb += Cover(trc_t & ((events & bit) != 0), f"event {name}")


def _assigned_signals(statements):
    """The signals assigned by ``statements`` (assignments, and inside if/switch bodies)."""
    for stmt in statements:
        if hasattr(stmt, "lhs"):
            yield from stmt.lhs._lhs_signals()
        for case in getattr(stmt, "cases", ()):
            yield from _assigned_signals(case[1])


def core_register(dut, module, name):
    """A register of the core's: ``sub.port`` is a port of the core's submodule ``sub``;
    else from ``internals`` where it is listed there, else found by name among the clocked
    assignments of the core's module (the harness only reads it)."""
    if "." in name:
        sub, port = name.split(".")
        return Value.cast(getattr(module.submodules[sub], port))
    ins = dut.internals
    if hasattr(ins, name):
        return Value.cast(getattr(ins, name))
    found = {id(sig): sig for sig in _assigned_signals(module._statements.get("sync", ()))
             if sig.name == name}
    if len(found) != 1:
        raise LookupError(f"the core has {len(found)} signals named {name!r}")
    return next(iter(found.values()))
