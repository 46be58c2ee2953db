"""Many closed loops on one chip: P learners, each in its own maze world, interleaved.

Each clock starts a *round* of a different learner (a barrel, learner ``i`` on the clocks
``i, i + P, i + 2P, ...``); a round runs through :data:`DEPTH` pipeline stages with the
learner's index travelling with its data, and writes the learner's state back before the
learner's next round reads it (``P >= DEPTH``). Everything a learner keeps lives in
memories indexed by the learner: its Q-table and RP memory (``P x 32`` rows each, one read
and one write per clock, registered: block RAM), and its registers, the core's and the
world's (:func:`hdl.multi.context.context_layout`), one word per learner.

A round is one step (TD update of the previous entry, the trial end, the decision, the
world's answer) or one state of a burst: the bursts of the single core (clearing the
Q-table, loading an RP, PPC, the correlation and the addition) take the learner's own rounds,
one state per round, while the other learners go on (:func:`burst_rounds`). The records are
those of :class:`hdl.world.closed_loop.ClosedLoop` with the same configuration: the golden model,
:class:`model.learner.Learner` stepping :class:`hdl.world.reference.WorldReference`
(``tests/test_multi_loop.py``).

Stages (``c`` the learner), each at most about one carry chain or a few levels of logic
deep: 0 read the context and pick it (the configuration on the first round); 1 address the
Q row, the RP row and the world's move table, the R counter's next values, the draw, the
world's switch and step limit, the visit count's test; 2 the reads registered, the
trial-end decision, the TD step's constant part; 3 the row's pairwise compares, the world's
outcome of each action; 4 the row's maximum and greedy action; 5 the TD step's end
(:mod:`hdl.multi.td_split`), the correlation counts; 6 the Q and RP writes, the row as the
write leaves it, the TD value's compares with each entry; 7 the compares of the row as the
write leaves it picked (no multiplexer before a compare), the epsilon-greedy decision, the
context read again (:mod:`hdl.multi.store`) and stage 8's cases decoded; 8
the world's outcome of the action taken, the context (registered, written on the next
clock; with ``P = DEPTH`` stage 0 takes that register's word) and the trace record
(:func:`hdl.multi.last_stage.last_stage`). Each value travels only as far as the last stage
that reads it (:mod:`hdl.multi.carry`): the stages carry a few of the context's fields,
stage 8 takes all of them from the second read.
"""

from types import SimpleNamespace

from amaranth.hdl import Array, Cat, Const, Module, Mux, Signal, signed
from amaranth.lib import data, memory, stream, wiring
from amaranth.lib.wiring import In, Out

from hdl.core.argmax import max_select, pairwise_ge
from hdl.core.learner_core import check_params
from hdl.world.closed_loop import loop_mazes, loop_trace_layout
from hdl.world.maze_world import NC_BITS
from model.params import ParamError
from model.trace import Event

from .context import (Choice, Phase, TrialEnd, config_layout, context_layout, lfsr_value,
                      moves_table, rate_next)
from .carry import CONTEXT_READS, carry, carry_context, pick_context
from .last_stage import decode, last_stage
from .store import ContextStore
from .td_split import TdConstant, TdFinish

__all__ = ["MultiLoop", "DEPTH", "multi_trace_layout", "burst_rounds", "learner_rounds",
           "START_CLOCKS"]

#: Pipeline stages of a round; the fewest learners the loop takes.
DEPTH = 9

#: The pairs ``(i, j)``, ``i != j``, of a row's entries, in the order of
#: :class:`hdl.multi.context.Choice`'s compares.
PAIRS = [(i, j) for i in range(4) for j in range(4) if i != j]

#: Clocks from the first clock of running (learner 0's first round issued) to the record
#: of learner ``i``'s round ``r`` on the trace output: ``START_CLOCKS + i + P * r``.
START_CLOCKS = DEPTH


def burst_rounds(params, events):
    """Rounds a step whose record holds ``events`` adds to its learner (0 for none): the
    burst's states, one per round, and the decision's round after it."""
    n = params.n_states
    if events & (Event.LOAD | Event.PPC):
        return n + 1
    if events & Event.ADD:
        return 2 * n + 1
    if events & Event.ELIMINATE:
        return n + 1
    return 0


def learner_rounds(params, events):
    """Rounds a learner takes for the steps whose records hold ``events``, from its first:
    the Q-table's clear (one row per round), one per step, and each burst's. The record of
    the last step leaves on the last round."""
    return params.n_states + len(events) + sum(burst_rounds(params, e) for e in events)


def multi_trace_layout(params, learners):
    """A record of learner ``learner``: the closed loop's whole record."""
    return data.StructLayout({"learner": range(learners),
                              "record": loop_trace_layout(params)})


class MultiLoop(wiring.Component):
    """P closed loops (learner and maze world), interleaved clock by clock.

    Parameters
    ----------
    params : model.params.Params
    learners : int
        P, at least :data:`DEPTH`.
    mazes : sequence of Maze, optional
        Defaults to the project's six.

    Attributes
    ----------
    cfg_we, cfg_addr, cfg : In(1), In(range(P)), In(config_layout)
        Write learner ``cfg_addr``'s configuration (learner code, LFSR seed, world seed, Nc),
        before ``start`` (a write while the loop runs is refused: it changes nothing).
    start : In(1)
        Start every learner from its configuration (sampled once a round of P clocks ends;
        then running until reset).
    running : Out(1)
    errors : Out(P)
        Bit ``i``: learner ``i``'s configuration was outside the contract (a learner code
        of none, a zero seed or world seed, Nc 0); it takes no step. Sticky until reset.
    trace : Out(stream.Signature(multi_trace_layout, always_ready=True))
        One record per step of any learner, at most one a clock.
    """

    def __init__(self, params, learners=DEPTH, mazes=None):
        try:
            check_params(params)
            if isinstance(learners, bool) or not isinstance(learners, int) \
                    or not DEPTH <= learners <= 1024:
                raise ParamError(f"learners={learners!r}: must be an integer from {DEPTH} "
                                 f"(the pipeline's depth) to 1024")
            if params.n_states < 3:
                raise ParamError(f"n_states={params.n_states}: the loop needs at least 3")
            self.mazes = loop_mazes(mazes, params)
        except ParamError:
            self._MustUse__silence = True   # refused: not an unused design
            raise
        self.params = params
        self.learners = learners
        super().__init__({
            "cfg_we": In(1), "cfg_addr": In(range(learners)), "cfg": In(config_layout()),
            "start": In(1), "running": Out(1), "errors": Out(learners),
            "trace": Out(stream.Signature(multi_trace_layout(params, learners),
                                          always_ready=True)),
        })

    def elaborate(self, platform):
        m = Module()
        p = self.params
        net = SimpleNamespace(p=p, ctx_l=context_layout(p, len(self.mazes)))
        self._memories(m, net)
        ctx, s = self._learner_counter(m, net)
        ctx, s = self._context_and_reads(m, net, ctx, s)
        ctx, s = self._trial_end_and_td_constant(m, net, ctx, s)
        ctx, s = self._compares_and_outcomes(m, net, ctx, s)
        ctx, s = self._row_maximum(m, net, ctx, s)
        ctx, s = self._td_finish_and_counts(m, net, ctx, s)
        ctx, s = self._writes_and_patched_row(m, net, ctx, s)
        ctx, s = self._decision(m, net, ctx, s)
        # stage 8: the world's answer, the context and the record; the context ends at a
        # register and is written from it on the next clock, so that stage 8's cases and
        # multiplexers end beside their logic, not at every LUT-RAM cell of the lane
        m.d.sync += net.written.eq(last_stage(m, self, ctx, s))
        net.store.write(m, net.written)
        return m

    def _memories(self, m, net):
        """The memories, indexed by the learner (the configurations, the contexts, the
        Q-tables, the RP memories) or by the maze (the move table), and the configuration
        port's write."""
        p, P = self.params, self.learners
        sb, qw, slots = p.state_bits, p.q_width, p.rp_slots
        n_mazes = len(self.mazes)
        # the configuration in two memories: what stage 0 reads (the kind and Nc - 1 on
        # every round, the seed on the first) and what stage 7 reads (the refusal on every
        # round, both seeds on the first)
        m.submodules.config = cfg_mem = memory.Memory(shape=data.StructLayout(
            {"kind": 2, "lfsr": 31, "nc_last": NC_BITS}), depth=P, init=[])
        m.submodules.config_seeds = seeds_mem = memory.Memory(shape=data.StructLayout(
            {"lfsr": 31, "wlfsr": 31, "bad": 1}), depth=P, init=[])
        net.store = ContextStore(m, net.ctx_l, P, DEPTH)
        net.written = Signal(net.ctx_l, name="ctx_written")
        m.submodules.qtable = q_mem = memory.Memory(shape=4 * qw, depth=P << sb, init=[])
        m.submodules.rp_memory = rp_mem = memory.Memory(shape=2 * slots, depth=P << sb,
                                                        init=[])
        m.submodules.moves = mv_mem = memory.Memory(
            shape=4 * (sb + 1), depth=n_mazes << sb, init=moves_table(self.mazes, sb))
        # (the read ports are named after the variables they are assigned to; the
        # configuration's are read combinationally: LUT RAM)
        cfg_wr, seeds_wr = cfg_mem.write_port(), seeds_mem.write_port()
        cfg_rd, cfg_rd8 = cfg_mem.read_port(domain="comb"), seeds_mem.read_port(domain="comb")
        q_wr, q_rd = q_mem.write_port(granularity=qw), q_mem.read_port()
        rp_wr, rp_rd = rp_mem.write_port(granularity=2), rp_mem.read_port()
        mv_rd = mv_mem.read_port()
        net.cfg_rd, net.cfg_rd8, net.mv_rd = cfg_rd, cfg_rd8, mv_rd
        net.q_wr, net.q_rd, net.rp_wr, net.rp_rd = q_wr, q_rd, rp_wr, rp_rd

        # a write while the loop runs is refused: each round reads the configuration
        cfg = self.cfg
        net.running = Signal()
        for wr in (cfg_wr, seeds_wr):
            m.d.comb += [wr.en.eq(self.cfg_we & ~net.running), wr.addr.eq(self.cfg_addr)]
        m.d.comb += [
            cfg_wr.data.kind.eq(cfg.learner), cfg_wr.data.lfsr.eq(cfg.seed),
            cfg_wr.data.nc_last.eq(cfg.nc - 1),
            seeds_wr.data.lfsr.eq(cfg.seed), seeds_wr.data.wlfsr.eq(cfg.world_seed),
            seeds_wr.data.bad.eq((cfg.learner >= 3) | (cfg.seed == 0) | (cfg.world_seed == 0)
                                 | (cfg.nc == 0)),
        ]

    def _learner_counter(self, m, net):
        """Stage 0: the learner counter, the start, and the context (from the configuration
        on the first round)."""
        P = self.learners
        c0 = Signal(range(P))
        running = net.running
        first = Signal()            # the first round: contexts from the configuration
        m.d.sync += c0.eq(Mux(c0 == P - 1, 0, c0 + 1))
        with m.If(c0 == P - 1):
            with m.If(~running & self.start):
                m.d.sync += [running.eq(1), first.eq(1)]
            with m.Else():
                m.d.sync += first.eq(0)
        m.d.comb += [self.running.eq(running), net.cfg_rd.addr.eq(c0)]
        cfg0 = net.cfg_rd.data
        # P = DEPTH: learner c0's last round is written on this clock (from its register)
        stored = net.store.read_early(m, c0, net.written if P == DEPTH else None)
        ctx0 = pick_context(m, net.ctx_l, stored, first, {"lfsr": cfg0.lfsr}, "ctx0")
        return (carry_context(m, ctx0, net.ctx_l, 1),
                carry(m, {"v": running, "c": c0, "fresh": first, "kind": cfg0.kind,
                          "nc_last": cfg0.nc_last}, 1))

    def _context_and_reads(self, m, net, ctx1, s1):
        """Stage 1: the Q row's, the RP row's and the move table's reads addressed, the R
        counter's next values, the draw, the world's switch and step limit, the visit
        count's test."""
        p, ctx_l = self.params, net.ctx_l
        c1 = s1["c"]
        row_addr = Mux(ctx1.phase == Phase.RUN, ctx1.state, ctx1.scan)
        m.d.comb += [net.q_rd.addr.eq(Cat(row_addr, c1)), net.rp_rd.addr.eq(Cat(ctx1.scan, c1)),
                     net.mv_rd.addr.eq(Cat(ctx1.state, ctx1.maze))]
        # the R counter after the trial's outcome (emptied instead on a load, stage 8)
        window1, count1, filled1, below1 = rate_next(m, p, ctx1, ctx1.reward, 0, "s1rate")
        draw1 = lfsr_value(ctx1.lfsr, p.random_bits)
        s2 = {**s1, "window": window1, "count": count1, "filled": filled1, "below": below1,
              "draw": draw1, "explore": draw1[4:] < p.epsilon_count,
              "switch": ctx1.wphase == s1["nc_last"],
              "at_limit": ctx1.trial_steps == p.trial_limit - 1,
              "over": Array(ctx1.visits[s] for s in range(p.n_states))[ctx1.scan]
              == p.visit_threshold}
        return carry_context(m, ctx1, ctx_l, 2), carry(m, s2, 2)

    def _trial_end_and_td_constant(self, m, net, ctx2, s2):
        """Stage 2: the reads registered, the trial-end decision, the TD step's constant
        part, the draw, the world's switch and step limit."""
        p = self.params
        m.submodules.trial_end = tend = TrialEnd(p, len(self.mazes))
        m.d.comb += [tend.ctx[f].eq(ctx2[f]) for f in CONTEXT_READS[2]]
        m.d.comb += [tend.kind.eq(s2["kind"]), tend.below.eq(s2["below"])]
        m.submodules.td_constant = tdc = TdConstant(p)
        m.d.comb += [tdc.q.eq(ctx2.prev_q), tdc.reward.eq(ctx2.reward), tdc.end.eq(ctx2.end)]
        s3 = {**s2, "row": net.q_rd.data, "rp": net.rp_rd.data, "mv": net.mv_rd.data,
              "td": (ctx2.phase == Phase.RUN) & ctx2.started & ~ctx2.done,
              "const": tdc.const,
              # the entry the TD write patches in the observed row, one-hot (0: none)
              "patch": Cat(*(((ctx2.phase == Phase.RUN) & ctx2.started & ~ctx2.done
                              & (ctx2.prev_state == ctx2.state) & (ctx2.prev_action == a))
                             for a in range(4))),
              **{f"te_{key}": getattr(tend, key) for key in TrialEnd.OUTPUTS}}
        return carry_context(m, ctx2, net.ctx_l, 3), carry(m, s3, 3)

    def _compares_and_outcomes(self, m, net, ctx3, s3):
        """Stage 3: the row's pairwise compares, each action's outcome in the world, the
        lane of the RP at the cursor."""
        qw, slots = self.params.q_width, self.params.rp_slots
        q3 = [s3["row"][a * qw:(a + 1) * qw].as_signed() for a in range(4)]
        ge3 = pairwise_ge(m, q3, "s3ge")
        outcomes3 = self._outcomes(m, ctx3, s3["mv"], s3["switch"], s3["at_limit"])
        s4 = {**s3, "lane": Array(s3["rp"][2 * i:2 * i + 2] for i in range(slots))[ctx3.cursor],
              "outcomes": outcomes3, "row_ge": Cat(*(ge3[i][j] for i, j in PAIRS))}
        return carry_context(m, ctx3, net.ctx_l, 4), carry(m, s4, 4)

    def _row_maximum(self, m, net, ctx4, s4):
        """Stage 4: the row's maximum and greedy action."""
        qw = self.params.q_width
        q4 = [s4["row"][a * qw:(a + 1) * qw].as_signed() for a in range(4)]
        ge4 = [[None] * 4 for _ in range(4)]
        for k, (i, j) in enumerate(PAIRS):
            ge4[i][j] = s4["row_ge"][k]
        rowmax4, winner4 = max_select(m, q4, ge4, range(4), "s4row")
        s5 = {**s4, "rowmax": rowmax4,
              "greedy": Mux(winner4[0], 0, Mux(winner4[1], 1, Mux(winner4[2], 2, 3)))}
        return carry_context(m, ctx4, net.ctx_l, 5), carry(m, s5, 5)

    def _td_finish_and_counts(self, m, net, ctx5, s5):
        """Stage 5: the TD step's end, the correlation counts."""
        p = self.params
        slots = p.rp_slots
        m.submodules.td_finish = tdf = TdFinish(p)
        m.d.comb += [tdf.const.eq(s5["const"]), tdf.max_next.eq(s5["rowmax"]),
                     tdf.end.eq(ctx5.end)]
        counts5 = [Signal(range(p.n_states + 1), name=f"s5count{i}") for i in range(slots)]
        m.d.comb += [counts5[i].eq(Mux(ctx5.scan == 0, 0, ctx5.counts[i])
                                   + (s5["rp"][2 * i:2 * i + 2] == s5["greedy"]))
                     for i in range(slots)]
        counts5 = Cat(*counts5)     # each exactly a count field wide
        s6 = {**s5, "q_new": tdf.q_new, "counts": counts5}
        return carry_context(m, ctx5, net.ctx_l, 6), carry(m, s6, 6)

    def _writes_and_patched_row(self, m, net, ctx6, s6):
        """Stage 6: the Q and RP writes (:meth:`_writes`), the row as the write leaves it,
        the TD value's compares with each of the row's entries (beside the row's own, taken
        at stage 3: the patch picks among them at stage 7), whether every stored RP's count
        is below the match threshold."""
        p = self.params
        qw, slots = p.q_width, p.rp_slots
        self._writes(m, ctx6, s6, net.q_wr, net.rp_wr)
        q6 = [s6["row"][a * qw:(a + 1) * qw].as_signed() for a in range(4)]
        q_new = s6["q_new"]
        new_ge = [Signal(name=f"s6new_ge{a}") for a in range(4)]    # q_new >= q[a]
        old_ge = [Signal(name=f"s6old_ge{a}") for a in range(4)]    # q[a] >= q_new
        for a in range(4):
            m.d.comb += [new_ge[a].eq(q_new >= q6[a]), old_ge[a].eq(~new_ge[a] | (q_new == q6[a]))]
        rowp6 = [Signal(signed(qw), name=f"s6rowp{a}") for a in range(4)]
        m.d.comb += [rowp6[a].eq(Mux(s6["patch"][a], q_new, q6[a])) for a in range(4)]
        width = len(s6["counts"]) // slots
        counts6 = [s6["counts"][i * width:(i + 1) * width] for i in range(slots)]
        s7 = {**s6, "rowp": Cat(*rowp6), "new_ge": Cat(*new_ge), "old_ge": Cat(*old_ge),
              "all_below": Cat(*((ctx6.n_rps <= i) | (counts6[i] < p.corr_match_threshold)
                                 for i in range(slots))).all()}
        return None, carry(m, s7, 7)

    def _decision(self, m, net, _, s7):
        """Stage 7: the patched row's compares picked, the epsilon-greedy decision, the
        context (and the configuration) read again for stage 8."""
        patch = s7["patch"]
        ge7 = []
        for k, (i, j) in enumerate(PAIRS):
            # row[i] >= row[j] as the TD write leaves the row (patch: one-hot or none)
            ge7.append(Mux(patch[i], s7["new_ge"][j],
                           Mux(patch[j], s7["old_ge"][i], s7["row_ge"][k])))
        m.submodules.choice = choice = Choice(self.params)
        m.d.comb += [choice.ge.eq(Cat(*ge7)), choice.draw.eq(s7["draw"]),
                     choice.explore.eq(s7["explore"]),
                     net.cfg_rd8.addr.eq(s7["c"])]
        seeds7 = net.cfg_rd8.data
        ctx7 = pick_context(m, net.ctx_l, net.store.read_all(m, s7["c"]), s7["fresh"],
                            {"lfsr": seeds7.lfsr, "wlfsr": seeds7.wlfsr}, "ctx7")
        ctx8 = Signal(net.ctx_l, name="ctx8")
        m.d.sync += ctx8.eq(ctx7)
        return ctx8, carry(m, {**s7, "action": choice.action, "bad": seeds7.bad,
                               **decode(self.params, ctx7, s7)}, 8)

    def _outcomes(self, m, c, moves, switch, at_limit):
        """For each action, the next observation ``(state, goal, end)`` in the world of
        context ``c`` (:meth:`hdl.world.reference.WorldReference.step`), from its move-table word
        (``switch``: the step switches the maze; ``at_limit``: the trial's last step)."""
        p = self.params
        sb, field = p.state_bits, p.state_bits + 1
        starts = Array(Const(mz.start, sb) for mz in self.mazes)
        bads = Array(Const(sum(1 << w for w in mz.walls) | 1 << mz.goal, p.n_states)
                     for mz in self.mazes)
        parts = []
        for a in range(4):
            s1, goal = moves[a * field:a * field + sb], moves[a * field + sb]
            end = goal | at_limit
            relocate = switch & (end | bads[c.next_maze].bit_select(s1, 1))
            parts.append(Cat(Mux(relocate, starts[c.next_maze], Mux(end, starts[c.maze], s1)),
                             goal, end))
        return Cat(*parts)

    def _writes(self, m, c, s, q_wr, rp_wr):
        """The Q-table's and the RP memory's writes of a round (stage 6)."""
        p = self.params
        qw, slots = p.q_width, p.rp_slots
        load_q = Const(p.fixed_q_load(), signed(qw))
        row = Cat(c.scan, s["c"])
        with m.If(s["v"]):
            with m.Switch(c.phase):
                with m.Case(Phase.CLEAR):
                    m.d.comb += [q_wr.addr.eq(row), q_wr.en.eq(0b1111), q_wr.data.eq(0)]
                with m.Case(Phase.RUN):
                    with m.If(s["td"]):
                        m.d.comb += [q_wr.addr.eq(Cat(c.prev_state, s["c"])),
                                     q_wr.en.eq(Const(1, 4) << c.prev_action),
                                     q_wr.data.eq(Cat(*([s["q_new"]] * 4)))]
                with m.Case(Phase.LOAD):
                    m.d.comb += [q_wr.addr.eq(row), q_wr.en.eq(0b1111),
                                 q_wr.data.eq(Cat(*(Mux(s["lane"] == a, load_q, 0)
                                                    for a in range(4))))]
                with m.Case(Phase.PPC):
                    with m.If(s["over"]):
                        m.d.comb += [q_wr.addr.eq(row), q_wr.data.eq(0),
                                     q_wr.en.eq(Const(1, 4) << s["greedy"])]
                with m.Case(Phase.ADD):
                    m.d.comb += [rp_wr.addr.eq(row),
                                 rp_wr.en.eq(Const(1, slots) << c.write_slot),
                                 rp_wr.data.eq(Cat(*([s["greedy"]] * slots)))]
