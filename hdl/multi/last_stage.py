"""The last stage of the multi-learner loop's round (:mod:`hdl.multi.loop`): the world's
answer to the action taken, the learner's context after the round, written back, and the
step's trace record. Logic built into the loop's module, from the round's registers."""

from amaranth.hdl import Array, Cat, Const, Mux, Signal
from amaranth.lib import data

from hdl.world.reference import DRAW_BITS
from model.trace import Event

from .context import Phase, context_layout, lfsr_advance, lfsr_value

__all__ = ["decode", "last_stage"]


def decode(p, c, s):
    """Stage 7's share of stage 8: what steers the round's write-back, from the context
    ``c`` (read again at stage 7) and the round's registers ``s``, by name (registered
    into stage 8, so that no decode lies on its paths). ``k_...``: which case the round
    is (at most one: none on a round that is not valid or of a halted learner)."""
    run = s["v"] & (c.phase == Phase.RUN)
    trial_end = s["td"] & c.end
    burst = trial_end & (s["te_load"] | s["te_ppc"] | s["te_correlate"])
    return {
        "k_clear": s["v"] & (c.phase == Phase.CLEAR), "k_burst": run & burst,
        "k_commit": run & ~burst,
        "k_scan": s["v"] & ((c.phase == Phase.LOAD) | (c.phase == Phase.PPC)),
        "k_corr": s["v"] & (c.phase == Phase.CORR), "k_add": s["v"] & (c.phase == Phase.ADD),
        "trial_end": trial_end, "last": c.scan == p.n_states - 1, "early": c.scan < 2,
        "restart": c.end & c.started,
        "at_state": Cat(*(c.state == st for st in range(p.n_states))),
    }


def last_stage(m, loop, c, s):
    """Build stage 8 of ``loop`` (a :class:`hdl.multi.loop.MultiLoop`) into ``m``: ``c`` is
    the round's context, ``s`` its other registers by name. Returns the context to write
    back (``c`` itself on a round that is not valid, ``s["v"]`` 0)."""
    p, P = loop.params, loop.learners
    sb, slots, qw = p.state_bits, p.rp_slots, p.q_width
    n_mazes = len(loop.mazes)
    te = {key[3:]: v for key, v in s.items() if key.startswith("te_")}
    nx = Signal(context_layout(p, n_mazes))
    m.d.comb += nx.eq(c)

    starts = Array(Const(mz.start, sb) for mz in loop.mazes)
    u = lfsr_value(c.wlfsr, DRAW_BITS)
    drawn = Signal(range(n_mazes))
    product = sum(u << i for i in range(n_mazes.bit_length()) if n_mazes >> i & 1)
    m.d.comb += drawn.eq(product >> DRAW_BITS)

    def draw_maze():
        m.d.comb += [nx.maze.eq(c.next_maze), nx.next_maze.eq(drawn),
                     nx.wlfsr.eq(lfsr_advance(c.wlfsr, DRAW_BITS))]

    last, trial_end, action = s["last"], s["trial_end"], s["action"]

    def take_trial_end():
        m.d.comb += [nx.mode.eq(te["mode"]), nx.cursor.eq(te["cursor"]),
                     nx.in_episode.eq(te["in_episode"]), nx.tries.eq(te["tries"]),
                     nx.ppc_done.eq(te["ppc_done"]), nx.consec.eq(te["consec"]),
                     nx.window.eq(Mux(te["load"], 0, s["window"])),
                     nx.count.eq(Mux(te["load"], 0, s["count"])),
                     nx.filled.eq(Mux(te["load"], 0, s["filled"]))]

    commit = Signal()
    errors = Signal(P)
    m.d.comb += loop.errors.eq(errors)
    # (the cases exclude each other: decoded at stage 7, see decode)
    with m.If(s["k_clear"]):
        m.d.comb += nx.scan.eq(c.scan + 1)
        with m.If(s["early"]):
            draw_maze()
        with m.If(last):
            m.d.comb += [nx.scan.eq(0), nx.state.eq(starts[c.maze]),
                         nx.phase.eq(Mux(s["bad"], Phase.HALT, Phase.RUN))]
            with m.If(s["bad"]):
                m.d.sync += errors.eq(errors | (1 << s["c"]))
    with m.Elif(s["k_burst"]):
        take_trial_end()
        m.d.comb += [nx.done.eq(1), nx.scan.eq(0), nx.t_qstate.eq(c.prev_state),
                     nx.t_qaction.eq(c.prev_action), nx.t_qvalue.eq(s["q_new"]),
                     nx.t_events.eq(te["events"]),
                     nx.phase.eq(Mux(te["load"], Phase.LOAD,
                                     Mux(te["ppc"], Phase.PPC, Phase.CORR)))]
    with m.Elif(s["k_commit"]):
        m.d.comb += commit.eq(1)
        with m.If(trial_end):
            take_trial_end()
        _commit(m, p, c, nx, s, draw_maze)
    with m.Elif(s["k_scan"]):
        m.d.comb += nx.scan.eq(c.scan + 1)
        with m.If(last):
            m.d.comb += [nx.scan.eq(0), nx.phase.eq(Phase.RUN)]
    with m.Elif(s["k_corr"]):
        width = len(s["counts"]) // slots
        m.d.comb += [nx.scan.eq(c.scan + 1)]
        m.d.comb += [nx.counts[i].eq(s["counts"][i * width:(i + 1) * width])
                     for i in range(slots)]
        with m.If(last):
            m.d.comb += nx.scan.eq(0)
            with m.If(s["all_below"]):
                m.d.comb += nx.phase.eq(Phase.ADD)
            with m.Else():
                m.d.comb += [nx.phase.eq(Phase.RUN),
                             nx.t_events.eq(c.t_events | Event.ELIMINATE)]
    with m.Elif(s["k_add"]):
        m.d.comb += nx.scan.eq(c.scan + 1)
        with m.If(last):
            m.d.comb += [
                nx.scan.eq(0), nx.phase.eq(Phase.RUN),
                nx.t_events.eq(c.t_events | Event.ADD), nx.cursor.eq(c.write_slot),
                nx.write_slot.eq(Mux(c.write_slot == slots - 1, 0, c.write_slot + 1)),
                nx.n_rps.eq(Mux(c.n_rps == slots, slots, c.n_rps + 1))]

    # The record: the values after the step (a burst step's from before the burst).
    done = c.done
    after = done | ~trial_end
    rec = {
        "step": c.step, "maze": c.maze, "state": c.state, "reward": c.reward,
        "end": c.end, "action": action, "n_rps": c.n_rps,
        "r_count": Mux(after, c.count, s["count"]),
        "mode": Mux(after, c.mode, te["mode"]),
        "cursor": Mux(after, c.cursor, te["cursor"]),
        "q_write": done | s["td"],
        "q_state": Mux(done, c.t_qstate, c.prev_state),
        "q_action": Mux(done, c.t_qaction, c.prev_action),
        "q_value": Mux(done, c.t_qvalue, Mux(s["td"], s["q_new"], 0)),
        "events": Mux(done, c.t_events, Mux(trial_end, te["events"], 0)),
    }
    out = loop.trace.payload
    m.d.sync += [loop.trace.valid.eq(commit), out.learner.eq(s["c"])]
    m.d.sync += [getattr(out.record, key).eq(v) for key, v in rec.items()]
    del qw
    return nx


def _commit(m, p, c, nx, s, draw_maze):
    """A step's decision taken: the core's registers after it, and the world's step (the
    outcome of the action taken, from the outcomes of stage 3)."""
    sb, qw, v_max = p.state_bits, p.q_width, p.visit_threshold
    action = s["action"]
    for st in range(p.n_states):
        base = Mux(s["restart"], 0, c.visits[st])
        m.d.comb += nx.visits[st].eq(Mux(s["at_state"][st],
                                         Mux(base == v_max, v_max, base + 1), base))
    chosen = s["rowp"].word_select(action, qw).as_signed()
    m.d.comb += [nx.lfsr.eq(lfsr_advance(c.lfsr, p.random_bits)),
                 nx.prev_state.eq(c.state), nx.prev_action.eq(action),
                 nx.prev_q.eq(chosen), nx.step.eq(c.step + 1), nx.started.eq(1),
                 nx.done.eq(0)]
    taken = Signal(data.StructLayout({"state": sb, "goal": 1, "end": 1}))
    m.d.comb += taken.eq(s["outcomes"].word_select(action, sb + 2))
    switch = s["switch"]
    m.d.comb += [
        nx.state.eq(taken.state), nx.reward.eq(taken.goal), nx.end.eq(taken.end),
        nx.trial_steps.eq(Mux(taken.end, 0, c.trial_steps + 1)),
        nx.wphase.eq(Mux(switch, 0, c.wphase + 1)),
    ]
    with m.If(switch):
        draw_maze()
