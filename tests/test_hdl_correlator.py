"""hdl.core.correlator.Correlator against model.learner.correlation_matches."""

import random

import pytest
from amaranth.back import verilog
from amaranth.sim import Simulator

from hdl.core.correlator import Correlator
from model.learner import correlation_matches
from model.params import Params
from step_reference import Inputs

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
def test_matches_model(name, tier):
    params = PARAMS[name]
    dut = Correlator(params)
    rng = random.Random(name)
    passes = [random_pass(rng, params) for _ in range(40)]
    # the quick tier's passes are the first 10 of the long tier's 40: each set's both
    # outcomes (slots64's first all-below is its ninth)
    passes = passes[:tier.pick(quick=10, long=40)]
    slots, n = params.rp_slots, params.n_states
    seen_all_below = set()

    def junk():
        return rng.randrange(4), [rng.randrange(4) for _ in range(slots)]

    async def bench(ctx):
        inputs = Inputs(ctx, n_rps=dut.n_rps, start=dut.start, valid=dut.valid, pi=dut.pi,
                        rps=dut.rps)
        for pi, rps, n_rps in passes:
            states = [(pi[s], [rp[s] for rp in rps]) for s in range(n)]
            if rng.random() < 0.5:
                inputs.set(n_rps=n_rps, start=1, valid=1, pi=states[0][0], rps=states[0][1])
                states = states[1:]
            else:
                inputs.set(n_rps=n_rps, start=1)
            await ctx.tick()
            inputs.set(start=0)
            while states:
                assert not ctx.get(dut.done)
                valid = rng.random() < 0.8
                pi_s, rps_s = states.pop(0) if valid else junk()
                inputs.set(valid=valid, pi=pi_s, rps=rps_s)
                await ctx.tick()
            # States after the pass's last are ignored.
            for _ in range(rng.randint(0, 2)):
                inputs.set(valid=1, pi=junk()[0], rps=junk()[1])
                await ctx.tick()
            inputs.set(valid=0)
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
