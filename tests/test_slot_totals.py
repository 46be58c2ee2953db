"""The many-learner build's slot totals (hdl.link.slot_totals) under Amaranth's simulator,
against totals counted here from the same records: each slot counts its records up to its
run's length and no more, a slot not configured counts nothing, a record held while the
lanes are stopped counts once, the streamed slot's records come out as counted."""

import random

from amaranth.sim import Simulator

from hdl.link.slot_totals import SlotTotals
from model.params import Params
from model.trace import Event

P, L = 9, 2


def _records(rng, clocks):
    """Random records of the lanes' barrels: on clock ``c`` lane ``lane`` may hold a
    record of learner ``c % P`` (a learner's records at least P clocks apart, as the loop
    makes them). Per clock a list of ``(lane, learner, reward, end, events, mode, n_rps)``."""
    return [[(lane, c % P, rng.randrange(2), rng.randrange(2),
              rng.choice([0, Event.ADD, Event.LOAD, Event.ADD | Event.DETECT]),
              rng.randrange(3), rng.randrange(9))
             for lane in range(L) if rng.random() < 0.7] for c in range(clocks)]


def _expected(records, targets):
    """The totals of each configured slot, counted from ``records`` in order."""
    out = {s: {"steps": 0, "reward": 0, "trials": 0, "rps_built": 0, "mode": 0, "n_rps": 0}
           for s in targets}
    taps = []
    for lane, learner, reward, end, events, mode, n_rps in (r for c in records for r in c):
        slot = lane * P + learner
        if slot not in targets or out[slot]["steps"] == targets[slot]:
            continue
        t = out[slot]
        t["steps"] += 1
        t["reward"] += reward
        t["trials"] += end
        t["rps_built"] += bool(events & Event.ADD)
        t["mode"], t["n_rps"] = mode, n_rps
        taps.append(slot)
    return out, taps


def test_totals_match_a_count_of_the_same_records():
    rng = random.Random(7)
    p = Params()
    dut = SlotTotals(p, P, L)
    records = _records(rng, 300)
    targets = {s: rng.randrange(1, 30) for s in rng.sample(range(P * L), 11)}
    tap_slot = next(iter(targets))
    want, taps = _expected(records, targets)
    got, tapped = {}, []

    async def bench(ctx):
        ctx.set(dut.advance, 1)
        ctx.set(dut.tap_slot, tap_slot)
        for slot, steps in targets.items():
            ctx.set(dut.cfg_we, 1)
            ctx.set(dut.cfg_slot, slot)
            ctx.set(dut.cfg_steps, steps)
            await ctx.tick()
        ctx.set(dut.cfg_we, 0)
        # a slot configured twice is counted once
        ctx.set(dut.cfg_we, 1)
        ctx.set(dut.cfg_slot, tap_slot)
        ctx.set(dut.cfg_steps, targets[tap_slot])
        await ctx.tick()
        ctx.set(dut.cfg_we, 0)
        assert ctx.get(dut.configured) == len(targets)
        for slot in range(P * L):
            ctx.set(dut.ask_slot, slot)
            assert ctx.get(dut.ask_configured) == (slot in targets)
        for i, clock in enumerate(records):
            for lane in range(L):
                ctx.set(dut.trace[lane].valid, 0)
            for lane, learner, reward, end, events, mode, n_rps in clock:
                tr = dut.trace[lane]
                ctx.set(tr.valid, 1)
                ctx.set(tr.payload.learner, learner)
                for name, v in (("reward", reward), ("end", end), ("events", events),
                                ("mode", mode), ("n_rps", n_rps)):
                    ctx.set(getattr(tr.payload.record, name), v)
            # every fifth clock's records held for three clocks with the lanes stopped
            for _ in range(3 if i % 5 == 0 else 0):
                ctx.set(dut.advance, 0)
                await ctx.tick()
                if ctx.get(dut.tap.valid):
                    tapped.append(tap_slot)
            ctx.set(dut.advance, 1)
            await ctx.tick()
            if ctx.get(dut.tap.valid):
                tapped.append(tap_slot)
        for lane in range(L):
            ctx.set(dut.trace[lane].valid, 0)
        await ctx.tick()
        if ctx.get(dut.tap.valid):
            tapped.append(tap_slot)
        for slot in range(P * L):
            ctx.set(dut.rd_slot, slot)
            await ctx.tick()
            d = dut.rd_data
            got[slot] = {k: ctx.get(getattr(d, k)) for k in
                         ("steps", "reward", "trials", "rps_built", "mode", "n_rps")}
            got[slot]["configured"] = ctx.get(dut.rd_configured)
            got[slot]["target"] = ctx.get(d.target)
        done = sum(want[s]["steps"] == targets[s] for s in targets)
        assert ctx.get(dut.done) == done
        ctx.set(dut.clear, 1)
        await ctx.tick()
        ctx.set(dut.clear, 0)
        assert ctx.get(dut.configured) == 0 and ctx.get(dut.done) == 0

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
    for slot in range(P * L):
        if slot in targets:
            assert got[slot]["configured"] == 1 and got[slot]["target"] == targets[slot]
            assert {k: got[slot][k] for k in want[slot]} == want[slot], slot
        else:
            assert got[slot]["configured"] == 0 and got[slot]["steps"] == 0, slot
    assert tapped == [s for s in taps if s == tap_slot]
    # the test's records reach some targets and stop short of others
    assert any(want[s]["steps"] == targets[s] for s in targets)
    assert any(want[s]["steps"] < targets[s] for s in targets)
