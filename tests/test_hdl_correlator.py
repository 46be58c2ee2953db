"""hdl.correlator.Correlator against model.learner.correlation_matches."""

import random

import pytest
from amaranth.back import verilog
from amaranth.sim import Simulator

from hdl.correlator import Correlator
from model.learner import correlation_matches
from model.params import Params

PARAMS = {
    "default": Params(),
    "slots3": Params(rows=4, cols=3, rp_slots=3, corr_threshold=0.5),
    "slots1": Params(rows=2, cols=2, rp_slots=1, corr_threshold=1.0),
    "no_slots": Params(rows=3, cols=2, rp_slots=0),
    "wide": Params(rows=16, cols=16, rp_slots=2),
    "slots64": Params(rows=2, cols=3, rp_slots=64, corr_threshold=0.5),
}


def policy_with_matches(rng, pi, matches):
    """A policy that agrees with ``pi`` on exactly ``matches`` random states."""
    agree = set(rng.sample(range(len(pi)), matches))
    return [a if s in agree else (a + rng.randint(1, 3)) % 4 for s, a in enumerate(pi)]


def random_pass(rng, params):
    n, threshold = params.n_states, params.corr_match_threshold
    pi = [rng.randrange(4) for _ in range(n)]
    choices = sorted({0, n, max(0, threshold - 1), min(n, threshold)})
    rps = [policy_with_matches(rng, pi, rng.choice(choices) if rng.random() < 0.6
                               else rng.randint(0, n))
           for _ in range(params.rp_slots)]
    n_rps = rng.randint(0, params.rp_slots)
    return pi, rps, n_rps


@pytest.mark.parametrize("name", PARAMS)
def test_matches_model(name):
    params = PARAMS[name]
    dut = Correlator(params)
    rng = random.Random(name)
    passes = [random_pass(rng, params) for _ in range(40)]
    slots, n = params.rp_slots, params.n_states
    seen_all_below = set()

    def junk():
        return rng.randrange(4), [rng.randrange(4) for _ in range(slots)]

    async def bench(ctx):
        for pi, rps, n_rps in passes:
            ctx.set(dut.n_rps, n_rps)
            states = [(pi[s], [rp[s] for rp in rps]) for s in range(n)]
            ctx.set(dut.start, 1)
            if rng.random() < 0.5:
                ctx.set(dut.valid, 1)
                ctx.set(dut.pi, states[0][0])
                ctx.set(dut.rps, states[0][1])
                states = states[1:]
            await ctx.tick()
            ctx.set(dut.start, 0)
            while states:
                assert not ctx.get(dut.done)
                valid = rng.random() < 0.8
                pi_s, rps_s = states.pop(0) if valid else junk()
                ctx.set(dut.valid, valid)
                ctx.set(dut.pi, pi_s)
                ctx.set(dut.rps, rps_s)
                await ctx.tick()
            # States after the pass's last are ignored.
            for _ in range(rng.randint(0, 2)):
                ctx.set(dut.valid, 1)
                ctx.set(dut.pi, junk()[0])
                ctx.set(dut.rps, junk()[1])
                await ctx.tick()
            ctx.set(dut.valid, 0)
            assert ctx.get(dut.done)
            counts = ctx.get(dut.counts)
            matches = [correlation_matches(pi, rp) for rp in rps]
            assert [counts[i] for i in range(slots)] == matches
            expected = all(m < params.corr_match_threshold for m in matches[:n_rps])
            assert ctx.get(dut.all_below) == expected
            seen_all_below.add(expected)

    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
    assert seen_all_below == ({True} if params.rp_slots == 0 else {False, True})


def test_converts_to_verilog():
    for params in (Params(), PARAMS["no_slots"]):
        assert "module" in verilog.convert(Correlator(params), name="correlator")
