"""What one learner of the multi-learner loop (:mod:`hdl.multi.loop`) keeps between its
steps, and the logic that takes it from one step to the next, as functions that build
combinational logic into a module (the state lives in a memory, not in components).

Each function mirrors a component of the single core or world: :func:`trial_end_logic` is
:class:`hdl.core.controller.Controller`'s trial-end decision, :func:`rate_next` is
:class:`hdl.core.rate_counter.RateCounter`'s, :func:`lfsr_value` and :func:`lfsr_advance`
are :class:`hdl.core.lfsr.Lfsr`'s, :func:`moves_table` is
:class:`hdl.world.maze_world.MazeWorld`'s move table. :class:`TrialEnd` and :class:`Choice`
are the loop's stage-2 trial end and stage-7 decision as components. The reference for all
of it is the golden model (``tests/test_multi_loop.py``).
"""

from amaranth.hdl import Cat, Const, Module, Mux, Signal, signed
from amaranth.lib import data, enum, wiring
from amaranth.lib.wiring import In, Out

from hdl.core.argmax import first_from
from hdl.core.controller import LEARNER_CODES
from hdl.world.maze_world import NC_BITS
from model import lfsr as ref_lfsr
from model.learner import HOLD, LEARN, TRY
from model.trace import Event

__all__ = ["Phase", "context_layout", "config_layout", "lfsr_value", "lfsr_advance",
           "trial_end_logic", "rate_next", "moves_table", "TrialEnd", "Choice"]


class Phase(enum.Enum, shape=3):
    """What a learner's next round does."""
    CLEAR = 0       # clear Q row ``scan`` (and draw the world's first mazes)
    RUN = 1         # a step: TD update, trial end, decision, the world's answer
    LOAD = 2        # load RP ``cursor``'s action of state ``scan`` into its Q row
    PPC = 3         # zero the greedy entry of state ``scan`` if it was visited V times
    CORR = 4        # count state ``scan`` for the correlation of pi with every RP
    ADD = 5         # write pi of state ``scan`` into RP slot ``write_slot``
    HALT = 6        # the learner's configuration was outside the contract


def config_layout():
    """One learner's configuration as the host writes it."""
    return data.StructLayout({"learner": 2, "seed": ref_lfsr.WIDTH,
                              "world_seed": ref_lfsr.WIDTH, "nc": NC_BITS})


def context_layout(p, n_mazes):
    """Everything of one learner that changes from one round to the next: the core's
    registers (controller, R counter, visit counters, correlator, LFSR, the previous
    decision, what a burst step reports) and the world's. What stays as the configuration
    set it (the learner's kind, Nc - 1, the refusal) is read from the configuration."""
    n, slots = p.n_states, p.rp_slots
    sb, qw = p.state_bits, p.q_width
    return data.StructLayout({
        "phase": Phase, "scan": sb, "lfsr": ref_lfsr.WIDTH, "wlfsr": ref_lfsr.WIDTH,
        # the world
        "maze": range(n_mazes), "next_maze": range(n_mazes), "state": sb, "reward": 1,
        "end": 1, "trial_steps": range(p.trial_limit), "wphase": NC_BITS,
        # the core's pipeline registers
        "started": 1, "done": 1, "prev_state": sb, "prev_action": 2,
        "prev_q": signed(qw), "step": 32,
        # the controller
        "mode": 2, "cursor": p.rp_index_bits, "n_rps": range(slots + 1),
        "write_slot": p.rp_index_bits, "in_episode": 1, "tries": range(slots + 1),
        "ppc_done": 1, "consec": range(p.success_run + 1),
        # the R counter, the visit counters, the correlator
        "window": p.rate_window, "count": range(p.rate_window + 1),
        "filled": range(p.rate_window + 1),
        "visits": data.ArrayLayout(range(p.visit_threshold + 1), n),
        "counts": data.ArrayLayout(range(n + 1), slots),
        # what a step that went through a burst reports
        "t_qstate": sb, "t_qaction": 2, "t_qvalue": signed(qw), "t_events": Event.WIDTH,
    })


def lfsr_value(x, k):
    """The ``k``-bit word a draw from LFSR register ``x`` returns (:class:`hdl.core.lfsr.Lfsr`)."""
    return x[ref_lfsr.WIDTH - k:] ^ x[ref_lfsr.TAP - k:ref_lfsr.TAP]


def lfsr_advance(x, k):
    """The register after a draw of ``k`` bits."""
    return Cat(lfsr_value(x, k), x[:ref_lfsr.WIDTH - k])


def rate_next(m, p, c, success, clear, name):
    """The R counter after a trial's outcome (``clear``: emptied instead), and ``below``
    once the outcome is counted (:class:`hdl.core.rate_counter.RateCounter`): returns
    ``(window, count, filled, below_next)``."""
    k = p.rate_window
    window = Signal(k, name=f"{name}_window")
    count = Signal(range(k + 1), name=f"{name}_count")
    filled = Signal(range(k + 1), name=f"{name}_filled")
    below = Signal(name=f"{name}_below")
    count_n = Signal(range(k + 1), name=f"{name}_count_next")
    m.d.comb += [
        count_n.eq(c.count + success - c.window[k - 1]),
        below.eq(((c.filled == k) | (c.filled == k - 1))
                 & (count_n < p.rate_count_threshold)),
        window.eq(Mux(clear, 0, ((c.window << 1) | success)[:k])),
        count.eq(Mux(clear, 0, count_n)),
        filled.eq(Mux(clear, 0, Mux(c.filled == k, k, c.filled + 1))),
    ]
    return window, count, filled, below


def trial_end_logic(m, p, c, kind, success, below, name):
    """The controller's trial-end decision from a context ``c`` of a learner of ``kind`` (as
    :class:`hdl.core.controller.Controller` computes it from its registers): returns a dict of
    the registers' next values (``mode``, ``cursor``, ``in_episode``, ``tries``,
    ``ppc_done``, ``consec``), the bursts it sets off (``load``, ``ppc``, ``correlate``) and
    its ``events``."""
    s_max = p.success_run
    detect = kind != LEARNER_CODES["q"]
    use_rp = kind == LEARNER_CODES["rp"]
    sig = {key: Signal(shape, name=f"{name}_{key}") for key, shape in (
        ("consec", range(s_max + 1)), ("mode_a", 2), ("in_episode_a", 1),
        ("tries_e", range(p.rp_slots + 1)), ("ppc_done_e", 1),
        ("tries", range(p.rp_slots + 1)), ("ppc_done", 1), ("cursor", p.rp_index_bits),
        ("load", 1), ("ppc", 1), ("correlate", 1), ("detect", 1), ("accept", 1),
        ("reject", 1), ("mode", 2), ("in_episode", 1), ("events", Event.WIDTH))}
    s = sig
    m.d.comb += [
        s["consec"].eq(Mux(success, Mux(c.consec == s_max, c.consec, c.consec + 1), 0)),
        s["mode_a"].eq(c.mode), s["in_episode_a"].eq(c.in_episode),
        s["tries_e"].eq(c.tries), s["ppc_done_e"].eq(c.ppc_done),
        s["tries"].eq(c.tries), s["ppc_done"].eq(c.ppc_done), s["cursor"].eq(c.cursor),
    ]

    def load_next():
        m.d.comb += [s["load"].eq(1), s["mode_a"].eq(TRY), s["tries"].eq(s["tries_e"] + 1),
                     s["cursor"].eq(Mux(c.cursor + 1 == c.n_rps, 0, c.cursor + 1))]

    with m.If(detect):
        with m.If(c.mode == TRY):
            with m.If(success):
                m.d.comb += [s["mode_a"].eq(HOLD), s["accept"].eq(1)]
            with m.Else():
                m.d.comb += s["reject"].eq(1)
                with m.If(c.tries < c.n_rps):
                    load_next()
                with m.Else():
                    m.d.comb += s["mode_a"].eq(LEARN)
        with m.Elif(below):
            with m.If(~c.in_episode):
                m.d.comb += [s["in_episode_a"].eq(1), s["tries_e"].eq(0),
                             s["ppc_done_e"].eq(0), s["tries"].eq(0), s["ppc_done"].eq(0),
                             s["detect"].eq(1)]
            with m.If(s["tries_e"] < c.n_rps):
                load_next()
            with m.Else():
                m.d.comb += s["mode_a"].eq(LEARN)
                with m.If(~success & ~s["ppc_done_e"]):
                    m.d.comb += [s["ppc"].eq(1), s["ppc_done"].eq(1)]
        m.d.comb += s["correlate"].eq(use_rp & (s["mode_a"] == LEARN)
                                      & (s["consec"] == s_max))
    assert [1 << i for i in (0, 1, 2, 3, 6)] == [
        Event.DETECT, Event.LOAD, Event.ACCEPT, Event.REJECT, Event.PPC]
    m.d.comb += [
        s["mode"].eq(Mux(s["correlate"], HOLD, s["mode_a"])),
        s["in_episode"].eq(s["in_episode_a"] & (s["consec"] != s_max)),
        s["events"].eq(Cat(s["detect"], s["load"], s["accept"], s["reject"], Const(0, 2),
                           s["ppc"])),
    ]
    return {key: s[key] for key in ("mode", "cursor", "in_episode", "tries", "ppc_done",
                                     "consec", "load", "ppc", "correlate", "events")}


def moves_table(mazes, sb):
    """The world's move table (:class:`hdl.world.maze_world.MazeWorld`'s): at ``(maze << sb)
    | state``, for each action ``a`` in field ``a`` of ``sb + 1`` bits, the cell it leads to
    and whether that is the goal."""
    field = sb + 1
    table = [0] * (len(mazes) << sb)
    for i, mz in enumerate(mazes):
        moves_i = mz.transitions()
        for s in range(mz.n_states):
            table[(i << sb) | s] = sum(
                (moves_i[s * 4 + a] | (moves_i[s * 4 + a] == mz.goal) << sb) << (a * field)
                for a in range(4))
    return table


class TrialEnd(wiring.Component):
    """A learner's trial-end decision from its context, combinational
    (:func:`trial_end_logic` as one part of the loop's stage 2).

    Parameters
    ----------
    params : model.params.Params
    n_mazes : int

    Attributes
    ----------
    ctx : In(context_layout)
        The context; its ``reward`` is the trial's outcome.
    kind : In(2)
        The learner's code (its configuration's).
    below : In(1)
        R is below Rg once the outcome is counted (:func:`rate_next`).
    mode, cursor, in_episode, tries, ppc_done, consec : Out
        The controller's registers after the trial end.
    load, ppc, correlate : Out(1)
        The burst it sets off.
    events : Out(Event.WIDTH)
    """

    #: the outputs, by name
    OUTPUTS = ("mode", "cursor", "in_episode", "tries", "ppc_done", "consec", "load", "ppc",
               "correlate", "events")

    def __init__(self, params, n_mazes):
        self.params = params
        p = params
        super().__init__({
            "ctx": In(context_layout(p, n_mazes)), "kind": In(2), "below": In(1),
            "mode": Out(2), "cursor": Out(p.rp_index_bits), "in_episode": Out(1),
            "tries": Out(range(p.rp_slots + 1)), "ppc_done": Out(1),
            "consec": Out(range(p.success_run + 1)), "load": Out(1), "ppc": Out(1),
            "correlate": Out(1), "events": Out(Event.WIDTH),
        })

    def elaborate(self, platform):
        m = Module()
        te = trial_end_logic(m, self.params, self.ctx, self.kind, self.ctx.reward,
                             self.below, "ctl")
        m.d.comb += [getattr(self, key).eq(v) for key, v in te.items()]
        return m


class Choice(wiring.Component):
    """The epsilon-greedy decision (:func:`model.learner.select_action`) from a row's
    pairwise compares, combinational: the loop's stage 7.

    Attributes
    ----------
    ge : In(12)
        ``row[i] >= row[j]`` for the pairs ``i != j`` in order (``(0, 1), (0, 2), (0, 3),
        (1, 0), ...``), as :func:`hdl.core.argmax.pairwise_ge` makes them.
    draw : In(random_bits)
        Bits ``[1:0]`` the random action, ``[3:2]`` the tie offset.
    explore : In(1)
        The draw's exploration test (``draw[4:] < epsilon_count``, taken earlier).
    action : Out(2)
    """

    def __init__(self, params):
        super().__init__({"ge": In(12), "draw": In(params.random_bits), "explore": In(1),
                          "action": Out(2)})

    def elaborate(self, platform):
        m = Module()
        pairs = [(i, j) for i in range(4) for j in range(4) if i != j]
        ge = {pair: self.ge[k] for k, pair in enumerate(pairs)}
        is_max = Cat(*(Cat(*(ge[i, j] for j in range(4) if j != i)).all() for i in range(4)))
        tie = first_from(m, is_max, self.draw[2:4], "tie")
        m.d.comb += self.action.eq(Mux(self.explore, self.draw[:2], tie))
        return m
