"""What the multi-learner loop's round (:mod:`hdl.multi.loop`) carries from one stage to the
next: each of its values only as far as the last stage that reads it.

The learner's context is read twice, combinationally (LUT RAM) into a register: at stage 0
for the stages up to 7, which carry only the fields they read (:data:`CONTEXT_READS`), and
again at stage 7 for the last stage, which takes all of it (its write-back copies every field
it leaves as it was). The two reads of a round return the same word: the learner's previous
round wrote it on the clock before this round's stage 0 at the latest (``P > DEPTH``; with
``P = DEPTH`` it is written on the clock of stage 0, which takes the word from the register
it is written from), and its next write is this round's own, a clock after stage 8. On a learner's first round both reads take
the context from its configuration's seeds. What the configuration sets for the whole run
(the learner's kind, Nc - 1, the refusal) is not in the context: each round reads it from the
configuration (the loop refuses configuration writes while it runs).
"""

from amaranth.hdl import Signal
from amaranth.lib import data

from .context import Phase

__all__ = ["CONTEXT_READS", "LAST_READ", "context_fields", "carry_context", "carry",
           "pick_context"]

#: The context fields each stage from 1 to 7 reads (stage 8 reads the whole context, read
#: again at stage 7).
CONTEXT_READS = {
    # the reads' addresses, the R counter, the draw, the switch, the step limit, the visits
    1: ("phase", "state", "scan", "maze", "reward", "count", "window", "filled", "lfsr",
        "wphase", "trial_steps", "visits"),
    # the trial end, the TD step's constant part, the TD write and its patch of the row
    2: ("mode", "reward", "consec", "in_episode", "tries", "ppc_done", "cursor",
        "n_rps", "prev_q", "end", "phase", "started", "done", "prev_state", "state",
        "prev_action"),
    3: ("cursor", "maze", "next_maze"),                 # the RP's lane, the outcomes
    5: ("end", "scan", "counts"),                       # the TD step's end, the counts
    6: ("scan", "phase", "prev_state", "prev_action", "write_slot", "n_rps"),   # the writes
}

#: The last stage that reads each of the round's other values (``te_...``: the trial end's).
LAST_READ = {
    "v": 8, "c": 8, "fresh": 7, "window": 8, "count": 8, "filled": 8, "below": 2,
    # the configuration's (read at stage 0: the kind, Nc - 1; at stage 7: the refusal)
    "kind": 2, "nc_last": 1, "bad": 8,
    "draw": 7, "explore": 7, "switch": 8, "at_limit": 3, "over": 6,
    "row": 6, "rp": 5, "mv": 3, "td": 8, "const": 5, "patch": 7, "row_ge": 7,
    "lane": 6, "outcomes": 8, "rowmax": 5, "greedy": 6, "q_new": 8, "counts": 8,
    "new_ge": 7, "old_ge": 7, "rowp": 8, "all_below": 8, "action": 8,
    # stage 7's decode of stage 8's cases (hdl.multi.last_stage.decode)
    "k_clear": 8, "k_burst": 8, "k_commit": 8, "k_scan": 8, "k_corr": 8, "k_add": 8,
    "trial_end": 8, "last": 8, "early": 8, "restart": 8, "at_state": 8,
}


def context_fields(stage):
    """The context fields the stages from ``stage`` to 7 read."""
    return sorted({f for k, fields in CONTEXT_READS.items() if k >= stage for f in fields})


def carry_context(m, ctx, ctx_l, stage):
    """The fields of context ``ctx`` (layout ``ctx_l``) that stage ``stage`` or a later one
    reads (up to 7), registered: stage ``stage``'s narrower copy of the context."""
    fields = context_fields(stage)
    reg = Signal(data.StructLayout({f: ctx_l.members[f] for f in fields}),
                 name=f"ctx{stage}")
    m.d.sync += [reg[f].eq(ctx[f]) for f in fields]
    return reg


def carry(m, src, stage):
    """The values of ``src`` (a dict) that stage ``stage`` or a later one reads,
    registered."""
    out = {}
    for key, v in src.items():
        if (8 if key.startswith("te_") else LAST_READ[key]) >= stage:
            r = Signal(v.shape(), name=f"s{stage}_{key}")
            m.d.sync += r.eq(v)
            out[key] = r
    return out


def pick_context(m, ctx_l, stored, fresh, seeds, name):
    """The context of a round: ``stored``, the context memory's word, or on the learner's
    first round (``fresh``) the one its configuration starts from: 0 but for the phase and
    the LFSR registers ``seeds`` (a dict: field to the configuration's value)."""
    ctx = Signal(ctx_l, name=name)
    m.d.comb += ctx.eq(stored)
    with m.If(fresh):
        m.d.comb += [ctx.eq(0), ctx.phase.eq(Phase.CLEAR)]
        m.d.comb += [ctx[f].eq(v) for f, v in seeds.items()]
    return ctx
