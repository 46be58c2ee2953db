"""The multi-learner loop (:class:`hdl.multi.loop.MultiLoop`) under Amaranth's simulator:
every learner's trace equal to its own golden run (:class:`model.learner.Learner` stepping
:class:`hdl.world.reference.WorldReference`), each record on the clock :func:`learner_rounds` says,
and bad input refused."""

import pytest
from amaranth.sim import Simulator

from hdl.core.learner_core import LEARNER_CODES
from hdl.multi.loop import DEPTH, START_CLOCKS, MultiLoop, learner_rounds
from hdl.world.reference import world_seed_state
from model.lfsr import seed_state
from model.params import ParamError, Params
from model.trace import FIELD_NAMES, Event, TraceRecord
from step_reference import SMALL, SMALL_MAZES
from test_hdl_closed_loop import golden

BUSY = Params(trial_limit=30, success_run=2, rp_slots=2)


def run_multi(params, runs, steps, mazes=None, learners=None, idle=(), rewrite=None):
    """The records of each learner slot (``runs[i]`` = (kind, nc, seed)) and the clock,
    counted from the first clock of running, on which each record left, until every slot
    but those of ``idle`` has ``steps``. ``rewrite``: configurations written to the slots
    in turn while the loop runs, from its clock 100."""
    learners = learners or len(runs)
    dut = MultiLoop(params, learners, mazes)
    got = [[] for _ in range(learners)]
    when = [[] for _ in range(learners)]
    out = {}

    async def bench(ctx):
        for i, (kind, nc, seed) in enumerate(runs):
            ctx.set(dut.cfg_we, 1)
            ctx.set(dut.cfg_addr, i)
            code = LEARNER_CODES[kind] if isinstance(kind, str) else kind
            ctx.set(dut.cfg, {"learner": code, "seed": seed_state(seed) if seed else 0,
                              "world_seed": world_seed_state(seed), "nc": nc})
            await ctx.tick()
        ctx.set(dut.cfg_we, 0)
        ctx.set(dut.start, 1)
        while not ctx.get(dut.running):
            await ctx.tick()
        clock = 0
        while any(len(got[i]) < steps for i in range(len(runs)) if i not in idle):
            k = clock - 100
            if rewrite and 0 <= k <= len(rewrite):
                ctx.set(dut.cfg_we, k < len(rewrite))
                if k < len(rewrite):
                    ctx.set(dut.cfg_addr, k)
                    ctx.set(dut.cfg, rewrite[k])
            if ctx.get(dut.trace.valid):
                rec = ctx.get(dut.trace.payload)
                i = rec.learner
                got[i].append(TraceRecord(*(getattr(rec.record, f) for f in FIELD_NAMES)))
                when[i].append(clock)
            await ctx.tick()
            clock += 1
            assert clock < 60 * steps * learners + 2000, "the loop stopped"
        out["errors"] = ctx.get(dut.errors)

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    return got, when, out["errors"]


def check_learner(params, run, got, when, steps, slot, learners, mazes=None):
    kind, nc, seed = run
    want, agent = golden(params, kind, nc, seed, steps, mazes)
    assert got[:steps] == want, next((t, g, w) for t, (g, w) in enumerate(zip(got, want))
                                     if g != w)
    events = [r.events for r in want]
    # record t leaves on the learner's round learner_rounds(events[:t + 1]) - 1
    assert when[:steps] == [START_CLOCKS + slot + learners * (learner_rounds(params,
                            events[:t + 1]) - 1) for t in range(steps)]
    return agent


def test_every_learner_is_its_golden_run(tier):
    # the three learners, several Nc and seeds, one slot each; the SMALL world reaches every
    # RP event quickly (seed 87 by step 76 in the closed-loop test)
    steps = tier.pick(quick=120, long=2000)
    runs = [("rp", 10, 87), ("ppc", 10, 3), ("q", 7, 3), ("rp", 10, 5),
            ("rp", 20, 1), ("ppc", 5, 9), ("q", 10, 11), ("rp", 3, 87), ("ppc", 8, 87)]
    assert len(runs) == DEPTH
    got, when, errors = run_multi(SMALL, runs, steps, SMALL_MAZES)
    assert errors == 0
    agents = [check_learner(SMALL, r, got[i], when[i], steps, i, len(runs), SMALL_MAZES)
              for i, r in enumerate(runs)]
    rp_events = [sum(a.event_counts[j] for a in agents if a.kind == "rp")
                 for j in range(Event.WIDTH)]
    assert all(rp_events[j] for j in range(Event.WIDTH) if Event.NAMES[j] != "ppc")
    assert any(a.event_counts[Event.NAMES.index("ppc")] for a in agents)


def test_a_lane_one_longer_than_the_pipeline_is_its_golden_runs(tier):
    # P = DEPTH + 1: no stage 0 takes the written context's register; each learner's
    # write lands on the clock before its next round reads it (one later would be wrong)
    steps = tier.pick(quick=60, long=1000)
    runs = [(("rp", "ppc", "q")[i % 3], 4 + i, 40 + i) for i in range(DEPTH + 1)]
    got, when, errors = run_multi(SMALL, runs, steps, SMALL_MAZES)
    assert errors == 0
    for i, r in enumerate(runs):
        check_learner(SMALL, r, got[i], when[i], steps, i, len(runs), SMALL_MAZES)


def test_lanes_are_each_their_golden_runs(tier):
    # two lanes of P: learner lane * P + slot is slot `slot` of lane `lane`
    from hdl.multi.lanes import MultiLanes
    steps = tier.pick(quick=40, long=600)
    P = DEPTH
    runs = [(("rp", "ppc", "q")[i % 3], 5 + i, 80 + i) for i in range(2 * P)]
    dut = MultiLanes(SMALL, P, 2, SMALL_MAZES)
    got = [[] for _ in runs]

    async def bench(ctx):
        for i, (kind, nc, seed) in enumerate(runs):
            ctx.set(dut.cfg_we, 1)
            ctx.set(dut.cfg_addr, i)
            ctx.set(dut.cfg, {"learner": LEARNER_CODES[kind], "seed": seed_state(seed),
                              "world_seed": world_seed_state(seed), "nc": nc})
            await ctx.tick()
        ctx.set(dut.cfg_we, 0)
        ctx.set(dut.start, 1)
        for _ in range(60 * steps * P + 2000):
            for lane in range(2):
                if ctx.get(dut.trace[lane].valid):
                    rec = ctx.get(dut.trace[lane].payload)
                    got[lane * P + rec.learner].append(
                        TraceRecord(*(getattr(rec.record, f) for f in FIELD_NAMES)))
            if all(len(g) >= steps for g in got):
                break
            await ctx.tick()
        assert ctx.get(dut.errors) == 0

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    for i, (kind, nc, seed) in enumerate(runs):
        assert got[i][:steps] == golden(SMALL, kind, nc, seed, steps, SMALL_MAZES)[0], i


def test_a_configuration_written_while_the_loop_runs_is_refused():
    # every slot rewritten mid-run with another kind, seeds and Nc (one of them outside the
    # contract): each round reads its kind and Nc from the configuration, so a write taken
    # would show at once; the runs go on as configured before the start
    runs = [("rp", 10, 87), ("ppc", 10, 3), ("q", 7, 3), ("rp", 10, 5), ("rp", 20, 1),
            ("ppc", 5, 9), ("q", 10, 11), ("rp", 3, 87), ("ppc", 8, 87)]
    others = [{"learner": LEARNER_CODES[("q", "rp", "ppc")[i % 3]], "seed": seed_state(40 + i),
               "world_seed": world_seed_state(40 + i), "nc": 2 + i} for i in range(len(runs))]
    others[4] = {"learner": 3, "seed": 0, "world_seed": 0, "nc": 0}
    got, when, errors = run_multi(SMALL, runs, 60, SMALL_MAZES, rewrite=others)
    assert errors == 0
    for i, r in enumerate(runs):
        check_learner(SMALL, r, got[i], when[i], 60, i, len(runs), SMALL_MAZES)


def test_bad_configuration_is_refused_and_flagged():
    # a learner code of none, a zero seed: those slots flag an error and take no step; the
    # others run as ever (10 learners: more than the pipeline's depth)
    runs = [("rp", 10, 87), ("ppc", 10, 3), ("q", 7, 3), ("rp", 10, 5), ("rp", 20, 1),
            ("ppc", 5, 9), ("q", 10, 11), ("rp", 3, 87), (3, 10, 1), ("q", 10, 0)]
    got, when, errors = run_multi(SMALL, runs, 30, SMALL_MAZES, idle=(8, 9))
    assert len(runs) > DEPTH
    assert errors == 0b11 << 8
    assert got[8] == [] and got[9] == []
    for i, r in enumerate(runs[:8]):
        check_learner(SMALL, r, got[i], when[i], 30, i, len(runs), SMALL_MAZES)


@pytest.mark.parametrize("learners", [DEPTH - 1, 0, True, 2.0, 1025])
def test_impossible_learner_counts_are_refused(learners):
    with pytest.raises(ParamError, match="learners="):
        MultiLoop(Params(), learners)


def test_impossible_lane_counts_are_refused():
    from hdl.multi.lanes import MultiLanes
    with pytest.raises(ParamError, match="lanes="):
        MultiLanes(Params(), DEPTH, 0)


def test_the_context_copies_split_into_memories_of_at_most_chunk_bits():
    """Every field of the context in exactly one memory of the whole copy, in layout order,
    each memory at most CHUNK_BITS wide unless one field alone is wider, and none of them
    short of that but for the next field's width."""
    from amaranth.lib import data
    from hdl.multi.context import context_layout
    from hdl.multi.store import CHUNK_BITS, _chunks
    for p, mazes in ((Params(), 6), (SMALL, len(SMALL_MAZES))):
        layout = context_layout(p, mazes)
        runs = _chunks(layout, CHUNK_BITS)
        assert [name for run in runs for name in run] == [name for name, _ in layout]
        widths = [sum(layout[name].width for name in run) for run in runs]
        for run, width in zip(runs, widths):
            assert width <= CHUNK_BITS or len(run) == 1
        for width, after in zip(widths, runs[1:]):     # none could take the next field
            assert width + layout[after[0]].width > CHUNK_BITS
        assert len(runs) > 1
    wide = data.StructLayout({"a": 100, "b": 10, "c": 90, "d": 5})
    assert _chunks(wide, 96) == [["a"], ["b"], ["c", "d"]]
