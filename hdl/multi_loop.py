"""Many closed loops on one chip: P learners, each in its own maze world, interleaved.

Each clock starts a *round* of a different learner (a barrel, learner ``i`` on the clocks
``i, i + P, i + 2P, ...``); a round runs through :data:`DEPTH` pipeline stages with the
learner's index travelling with its data, and writes the learner's state back before the
learner's next round reads it (``P >= DEPTH``). Everything a learner keeps lives in
memories indexed by the learner: its Q-table and RP memory (``P x 32`` rows each, one read
and one write per clock, registered: block RAM), and its registers, the core's and the
world's (:func:`hdl.multi_context.context_layout`), one word per learner.

A round is one step (TD update of the previous entry, the trial end, the decision, the
world's answer) or one state of a burst: the bursts of the single core (clearing the
Q-table, loading an RP, PPC, the correlation and the addition) take the learner's own rounds,
one state per round, while the other learners go on (:func:`burst_rounds`). The records are
those of :class:`hdl.closed_loop.ClosedLoop` with the same configuration: the golden model,
:class:`model.learner.Learner` stepping :class:`hdl.world.WorldReference`
(``tests/test_multi_loop.py``).

Stages (``c`` the learner): 0 read the context; 1 pick it (the configuration on the first
round), address the Q row, the RP row and the world's move table; 2 the row's pairwise
compares, the trial-end decision; 3 the row's maximum and greedy action; 4 the TD step, the
correlation counts; 5 the Q and RP writes, the row as the write leaves it and its compares;
6 the epsilon-greedy decision; 7 the world's step, the context and the trace record written.
"""

from amaranth.hdl import Array, Cat, Const, Module, Mux, Signal, Value, signed
from amaranth.lib import data, memory, stream, wiring
from amaranth.lib.wiring import In, Out

from model.params import ParamError
from model.trace import MAX_MAZES, Event
from model.world import check_mazes

from .argmax import max_select, pairwise_ge
from .closed_loop import loop_trace_layout
from .core import check_params
from .multi_context import (Choice, Phase, TrialEnd, config_layout, context_layout,
                            lfsr_advance, lfsr_value, moves_table)
from .update import UpdateDatapath
from .world import DRAW_BITS, NC_BITS

__all__ = ["MultiLoop", "DEPTH", "multi_trace_layout", "burst_rounds", "learner_rounds",
           "START_CLOCKS"]

#: Pipeline stages of a round; the fewest learners the loop takes.
DEPTH = 8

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
        before ``start``.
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
            self.mazes = check_mazes(mazes, params)
            if len(self.mazes) > MAX_MAZES:
                raise ParamError(f"mazes: {len(self.mazes)} mazes, but the trace's maze field "
                                 f"names at most {MAX_MAZES}")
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
        p, P = self.params, self.learners
        n, sb, qw, slots = p.n_states, p.state_bits, p.q_width, p.rp_slots
        k = p.random_bits
        n_mazes = len(self.mazes)
        ctx_l = context_layout(p, n_mazes)
        m = Module()

        def reg(value, name, shape=None):
            r = Signal(shape if shape is not None else Value.cast(value).shape(), name=name)
            m.d.sync += r.eq(value)
            return r

        # -- memories ----------------------------------------------------------------------
        store_l = data.StructLayout({"kind": 2, "lfsr": 31, "wlfsr": 31, "nc_last": NC_BITS,
                                     "bad": 1})
        m.submodules.config = cfg_mem = memory.Memory(shape=store_l, depth=P, init=[])
        m.submodules.context = ctx_mem = memory.Memory(shape=ctx_l, depth=P, init=[])
        m.submodules.qtable = q_mem = memory.Memory(shape=4 * qw, depth=P << sb, init=[])
        m.submodules.rp_memory = rp_mem = memory.Memory(shape=2 * slots, depth=P << sb,
                                                        init=[])
        m.submodules.moves = mv_mem = memory.Memory(
            shape=4 * (sb + 1), depth=n_mazes << sb, init=moves_table(self.mazes, sb))
        cfg_wr = cfg_mem.write_port()
        cfg_rd = cfg_mem.read_port()
        ctx_wr = ctx_mem.write_port()
        ctx_rd = ctx_mem.read_port()
        q_wr = q_mem.write_port(granularity=qw)
        q_rd = q_mem.read_port()
        rp_wr = rp_mem.write_port(granularity=2)
        rp_rd = rp_mem.read_port()
        mv_rd = mv_mem.read_port()

        cfg = self.cfg
        m.d.comb += [
            cfg_wr.en.eq(self.cfg_we), cfg_wr.addr.eq(self.cfg_addr),
            cfg_wr.data.kind.eq(cfg.learner), cfg_wr.data.lfsr.eq(cfg.seed),
            cfg_wr.data.wlfsr.eq(cfg.world_seed), cfg_wr.data.nc_last.eq(cfg.nc - 1),
            cfg_wr.data.bad.eq((cfg.learner >= 3) | (cfg.seed == 0) | (cfg.world_seed == 0)
                               | (cfg.nc == 0)),
        ]

        # -- stage 0: the learner counter ---------------------------------------------------
        c0 = Signal(range(P))
        running = Signal()
        first = Signal()            # the first round: contexts from the configuration
        m.d.sync += c0.eq(Mux(c0 == P - 1, 0, c0 + 1))
        with m.If(c0 == P - 1):
            with m.If(~running & self.start):
                m.d.sync += [running.eq(1), first.eq(1)]
            with m.Else():
                m.d.sync += first.eq(0)
        m.d.comb += [self.running.eq(running), ctx_rd.addr.eq(c0), cfg_rd.addr.eq(c0)]
        v1, c1, fresh1 = reg(running, "v1"), reg(c0, "c1"), reg(first, "fresh1")

        # -- stage 1: the context, the reads ------------------------------------------------
        ctx1 = Signal(ctx_l)
        m.d.comb += ctx1.eq(ctx_rd.data)
        with m.If(fresh1):
            st = cfg_rd.data
            m.d.comb += [ctx1.eq(0), ctx1.phase.eq(Phase.CLEAR), ctx1.kind.eq(st.kind),
                         ctx1.lfsr.eq(st.lfsr), ctx1.wlfsr.eq(st.wlfsr),
                         ctx1.nc_last.eq(st.nc_last), ctx1.bad.eq(st.bad)]
        row_addr = Mux(ctx1.phase == Phase.RUN, ctx1.state, ctx1.scan)
        m.d.comb += [q_rd.addr.eq(Cat(row_addr, c1)), rp_rd.addr.eq(Cat(ctx1.scan, c1)),
                     mv_rd.addr.eq(Cat(ctx1.state, ctx1.maze))]
        v2, c2, ctx2 = reg(v1, "v2"), reg(c1, "c2"), reg(ctx1, "ctx2", ctx_l)

        # -- stage 2: the row's compares, the trial end --------------------------------------
        q2 = [q_rd.data[a * qw:(a + 1) * qw].as_signed() for a in range(4)]
        ge2 = pairwise_ge(m, q2, "s2ge")
        td2 = Signal()
        m.d.comb += td2.eq((ctx2.phase == Phase.RUN) & ctx2.started & ~ctx2.done)
        m.submodules.trial_end = tend = TrialEnd(p, n_mazes)
        m.d.comb += tend.ctx.eq(ctx2)
        te2 = {key: getattr(tend, key) for key in ("mode", "cursor", "in_episode", "tries",
                                                    "ppc_done", "consec", "load", "ppc",
                                                    "correlate", "events")}
        window2, count2, filled2 = tend.window, tend.count, tend.filled
        draw2 = lfsr_value(ctx2.lfsr, k)
        lanes2 = Array(rp_rd.data[2 * i:2 * i + 2] for i in range(slots))

        v3, c3, ctx3 = reg(v2, "v3"), reg(c2, "c3"), reg(ctx2, "ctx3", ctx_l)
        row3 = reg(q_rd.data, "row3")
        rp3 = reg(rp_rd.data, "rp3")
        mv3 = reg(mv_rd.data, "mv3")
        ge3 = [[None if i == j else reg(ge2[i][j], f"s3ge{i}{j}") for j in range(4)]
               for i in range(4)]
        td3 = reg(td2, "td3")
        te3 = {key: reg(v, f"s3ctl_{key}") for key, v in te2.items()}
        rate3 = [reg(x, f"s3rate{i}") for i, x in enumerate((window2, count2, filled2))]
        draw3 = reg(draw2, "draw3")
        explore3 = reg(draw2[4:] < p.epsilon_count, "explore3")
        lane3 = reg(lanes2[ctx2.cursor], "lane3")
        over3 = reg(Array(ctx2.visits[s] for s in range(n))[ctx2.scan] == p.visit_threshold,
                    "over3")

        # -- stage 3: the row's maximum and greedy action ------------------------------------
        q3 = [row3[a * qw:(a + 1) * qw].as_signed() for a in range(4)]
        rowmax3, winner3 = max_select(m, q3, ge3, range(4), "s3row")
        greedy3 = Mux(winner3[0], 0, Mux(winner3[1], 1, Mux(winner3[2], 2, 3)))

        def carry(src, stage):
            return {key: reg(v, f"s{stage}{key}") for key, v in src.items()}

        late3 = {"v": v3, "c": c3, "row": row3, "rp": rp3, "mv": mv3, "td": td3,
                 "draw": draw3, "explore": explore3, "lane": lane3, "over": over3,
                 "window": rate3[0], "count": rate3[1], "filled": rate3[2],
                 **{f"te_{key}": v for key, v in te3.items()}}
        s4 = carry(late3, 4)
        ctx4 = reg(ctx3, "ctx4", ctx_l)
        rowmax4 = reg(rowmax3, "rowmax4")
        greedy4 = reg(greedy3, "greedy4", 2)

        # -- stage 4: the TD step, the correlation counts ------------------------------------
        m.submodules.update = upd = UpdateDatapath(p)
        m.d.comb += [upd.q.eq(ctx4.prev_q), upd.reward.eq(ctx4.reward),
                     upd.max_next.eq(rowmax4), upd.end.eq(ctx4.end)]
        counts4 = [Mux(ctx4.scan == 0, 0, ctx4.counts[i])
                   + (s4["rp"][2 * i:2 * i + 2] == greedy4) for i in range(slots)]
        s5 = carry(s4, 5)
        ctx5 = reg(ctx4, "ctx5", ctx_l)
        greedy5 = reg(greedy4, "greedy5")
        q_new5 = reg(upd.q_new, "q_new5")
        counts5 = [reg(x, f"counts5_{i}", range(n + 1)) for i, x in enumerate(counts4)]

        # -- stage 5: the writes, the row as written back, its compares ----------------------
        c5 = s5["c"]
        load_q = Const(p.fixed_q_load(), signed(qw))
        with m.If(s5["v"]):
            with m.Switch(ctx5.phase):
                with m.Case(Phase.CLEAR):
                    m.d.comb += [q_wr.addr.eq(Cat(ctx5.scan, c5)), q_wr.en.eq(0b1111), q_wr.data.eq(0)]
                with m.Case(Phase.RUN):
                    with m.If(s5["td"]):
                        m.d.comb += [q_wr.addr.eq(Cat(ctx5.prev_state, c5)),
                                     q_wr.en.eq(Const(1, 4) << ctx5.prev_action),
                                     q_wr.data.eq(Cat(*([q_new5] * 4)))]
                with m.Case(Phase.LOAD):
                    m.d.comb += [q_wr.addr.eq(Cat(ctx5.scan, c5)), q_wr.en.eq(0b1111),
                        q_wr.data.eq(Cat(*(Mux(s5["lane"] == a, load_q, 0)
                                           for a in range(4))))]
                with m.Case(Phase.PPC):
                    with m.If(s5["over"]):
                        m.d.comb += [q_wr.addr.eq(Cat(ctx5.scan, c5)),
                            q_wr.en.eq(Const(1, 4) << greedy5), q_wr.data.eq(0)]
                with m.Case(Phase.ADD):
                    m.d.comb += [rp_wr.addr.eq(Cat(ctx5.scan, c5)),
                        rp_wr.en.eq(Const(1, slots) << ctx5.write_slot),
                        rp_wr.data.eq(Cat(*([greedy5] * slots)))]
        q5 = [s5["row"][a * qw:(a + 1) * qw].as_signed() for a in range(4)]
        hit5 = s5["td"] & (ctx5.prev_state == ctx5.state)
        rowp5 = [Mux(hit5 & (ctx5.prev_action == a), q_new5, q5[a]) for a in range(4)]
        rowp5 = [reg(x, f"rowp6_{a}", signed(qw)) for a, x in enumerate(rowp5)]
        # (the compares of the written-back row are the next stage's first level)
        below_all = Cat(*((ctx5.n_rps <= i) | (counts5[i] < p.corr_match_threshold)
                          for i in range(slots))).all()
        s6 = carry(s5, 6)
        ctx6 = reg(ctx5, "ctx6", ctx_l)
        q_new6 = reg(q_new5, "q_new6")
        counts6 = [reg(x, f"counts6_{i}") for i, x in enumerate(counts5)]
        all_below6 = reg(below_all, "all_below6")
        rowp6 = rowp5

        # -- stage 6: the epsilon-greedy decision --------------------------------------------
        m.submodules.choice = choice = Choice(p)
        m.d.comb += [choice.row[a].eq(rowp6[a]) for a in range(4)]
        m.d.comb += [choice.draw.eq(s6["draw"]), choice.explore.eq(s6["explore"])]
        action6, chosen6 = choice.action, choice.chosen_q
        s7 = carry(s6, 7)
        ctx7 = reg(ctx6, "ctx7", ctx_l)
        q_new7 = reg(q_new6, "q_new7")
        counts7 = [reg(x, f"counts7_{i}") for i, x in enumerate(counts6)]
        all_below7 = reg(all_below6, "all_below7")
        action7 = reg(action6, "action7", 2)
        chosen7 = reg(chosen6, "chosen7", signed(qw))

        self._stage7(m, ctx7, s7, q_new7, counts7, all_below7, action7, chosen7, ctx_wr)
        return m

    def _stage7(self, m, c, s, q_new, counts, all_below, action, chosen, ctx_wr):
        """The world's step, the context's update and write, the trace record."""
        p, P = self.params, self.learners
        n, sb, slots = p.n_states, p.state_bits, p.rp_slots
        n_mazes = len(self.mazes)
        ctx_l = context_layout(p, n_mazes)
        te = {key[3:]: v for key, v in s.items() if key.startswith("te_")}
        nx = Signal(ctx_l)
        m.d.comb += [nx.eq(c), ctx_wr.addr.eq(s["c"]), ctx_wr.en.eq(s["v"]),
                     ctx_wr.data.eq(nx)]

        starts = Array(Const(mz.start, sb) for mz in self.mazes)
        bads = Array(Const(sum(1 << w for w in mz.walls) | 1 << mz.goal, p.n_states)
                     for mz in self.mazes)
        u = lfsr_value(c.wlfsr, DRAW_BITS)
        drawn = Signal(range(n_mazes))
        product = sum(u << i for i in range(n_mazes.bit_length()) if n_mazes >> i & 1)
        m.d.comb += drawn.eq(product >> DRAW_BITS)

        def draw_maze():
            m.d.comb += [nx.maze.eq(c.next_maze), nx.next_maze.eq(drawn),
                         nx.wlfsr.eq(lfsr_advance(c.wlfsr, DRAW_BITS))]

        last = c.scan == n - 1
        trial_end = s["td"] & c.end
        burst = te["load"] | te["ppc"] | te["correlate"]

        def take_trial_end():
            m.d.comb += [nx.mode.eq(te["mode"]), nx.cursor.eq(te["cursor"]),
                         nx.in_episode.eq(te["in_episode"]), nx.tries.eq(te["tries"]),
                         nx.ppc_done.eq(te["ppc_done"]), nx.consec.eq(te["consec"]),
                         nx.window.eq(s["window"]), nx.count.eq(s["count"]),
                         nx.filled.eq(s["filled"])]

        commit = Signal()
        errors = Signal(P)
        m.d.comb += self.errors.eq(errors)
        with m.If(s["v"]):
            with m.Switch(c.phase):
                with m.Case(Phase.CLEAR):
                    m.d.comb += nx.scan.eq(c.scan + 1)
                    with m.If(c.scan < 2):
                        draw_maze()
                    with m.If(last):
                        m.d.comb += [nx.scan.eq(0), nx.state.eq(starts[c.maze]),
                                     nx.phase.eq(Mux(c.bad, Phase.HALT, Phase.RUN))]
                        with m.If(c.bad):
                            m.d.sync += errors.eq(errors | (1 << s["c"]))
                with m.Case(Phase.RUN):
                    with m.If(trial_end & burst):
                        take_trial_end()
                        m.d.comb += [nx.done.eq(1), nx.scan.eq(0),
                                     nx.t_qstate.eq(c.prev_state),
                                     nx.t_qaction.eq(c.prev_action), nx.t_qvalue.eq(q_new),
                                     nx.t_events.eq(te["events"]),
                                     nx.phase.eq(Mux(te["load"], Phase.LOAD,
                                                     Mux(te["ppc"], Phase.PPC, Phase.CORR)))]
                    with m.Else():
                        m.d.comb += commit.eq(1)
                        with m.If(trial_end):
                            take_trial_end()
                        self._commit(m, c, nx, s["mv"], action, chosen, starts, bads, draw_maze)
                with m.Case(Phase.LOAD, Phase.PPC):
                    m.d.comb += nx.scan.eq(c.scan + 1)
                    with m.If(last):
                        m.d.comb += [nx.scan.eq(0), nx.phase.eq(Phase.RUN)]
                with m.Case(Phase.CORR):
                    m.d.comb += nx.scan.eq(c.scan + 1)
                    m.d.comb += [nx.counts[i].eq(counts[i]) for i in range(slots)]
                    with m.If(last):
                        m.d.comb += nx.scan.eq(0)
                        with m.If(all_below):
                            m.d.comb += nx.phase.eq(Phase.ADD)
                        with m.Else():
                            m.d.comb += [nx.phase.eq(Phase.RUN),
                                         nx.t_events.eq(c.t_events | Event.ELIMINATE)]
                with m.Case(Phase.ADD):
                    m.d.comb += nx.scan.eq(c.scan + 1)
                    with m.If(last):
                        m.d.comb += [
                            nx.scan.eq(0), nx.phase.eq(Phase.RUN),
                            nx.t_events.eq(c.t_events | Event.ADD),
                            nx.cursor.eq(c.write_slot),
                            nx.write_slot.eq(Mux(c.write_slot == slots - 1, 0,
                                                 c.write_slot + 1)),
                            nx.n_rps.eq(Mux(c.n_rps == slots, slots, c.n_rps + 1))]

        # The record: the values after the step (a burst step's from before the burst).
        done = c.done
        rec = {
            "step": c.step, "maze": c.maze, "state": c.state, "reward": c.reward,
            "end": c.end, "action": action, "n_rps": c.n_rps,
            "r_count": Mux(done | ~trial_end, c.count, s["count"]),
            "mode": Mux(done | ~trial_end, c.mode, te["mode"]),
            "cursor": Mux(done | ~trial_end, c.cursor, te["cursor"]),
            "q_write": done | s["td"],
            "q_state": Mux(done, c.t_qstate, c.prev_state),
            "q_action": Mux(done, c.t_qaction, c.prev_action),
            "q_value": Mux(done, c.t_qvalue, Mux(s["td"], q_new, 0)),
            "events": Mux(done, c.t_events, Mux(trial_end, te["events"], 0)),
        }
        out = self.trace.payload
        m.d.sync += [self.trace.valid.eq(commit), out.learner.eq(s["c"])]
        m.d.sync += [getattr(out.record, key).eq(v) for key, v in rec.items()]

    def _commit(self, m, c, nx, mv, action, chosen, starts, bads, draw_maze):
        """A step's decision taken: the core's registers after it, and the world's step."""
        p = self.params
        sb, v_max = p.state_bits, p.visit_threshold
        restart = c.end & c.started
        for st in range(p.n_states):
            base = Mux(restart, 0, c.visits[st])
            m.d.comb += nx.visits[st].eq(Mux(c.state == st,
                                             Mux(base == v_max, v_max, base + 1), base))
        m.d.comb += [nx.lfsr.eq(lfsr_advance(c.lfsr, p.random_bits)),
                     nx.prev_state.eq(c.state), nx.prev_action.eq(action),
                     nx.prev_q.eq(chosen), nx.step.eq(c.step + 1), nx.started.eq(1),
                     nx.done.eq(0)]
        # the world (hdl.world.WorldReference.step)
        field = sb + 1
        moves = Signal(4 * field)
        m.d.comb += moves.eq(mv)
        pick = moves.word_select(action, field)
        s1, goal = pick[:sb], pick[sb]
        end = goal | (c.trial_steps == p.trial_limit - 1)
        switch = c.wphase == c.nc_last
        relocate = switch & (end | bads[c.next_maze].bit_select(s1, 1))
        m.d.comb += [
            nx.state.eq(Mux(relocate, starts[c.next_maze], Mux(end, starts[c.maze], s1))),
            nx.reward.eq(goal), nx.end.eq(end),
            nx.trial_steps.eq(Mux(end, 0, c.trial_steps + 1)),
            nx.wphase.eq(Mux(switch, 0, c.wphase + 1)),
        ]
        with m.If(switch):
            draw_maze()
