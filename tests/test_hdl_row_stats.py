"""hdl.row_stats.RowStats against its reference: the row with the late entry in place, its
maximum, the mask of its maxima, and the maximum and mask over the entries but one."""

import random

import pytest
from amaranth.sim import Simulator

from hdl.row_stats import RowStats
from model.params import Params

PARAMS = {"default": Params(), "q16": Params(q_width=16, q_frac=14)}


def reference(row, patch, entry, value, excl):
    after = list(row)
    if patch:
        after[entry] = value
    top = max(after)
    others = [after[i] for i in range(4) if i != excl]
    m3 = max(others)
    return {
        "row_out": after,
        "row_max": top,
        "max_mask": sum(1 << i for i in range(4) if after[i] == top),
        "m3": m3,
        "below_mask": sum(1 << i for i in range(4) if i != excl and after[i] == m3),
    }


@pytest.mark.parametrize("name", PARAMS)
def test_matches_reference(name):
    p = PARAMS[name]
    dut = RowStats(p)
    rng = random.Random(name)
    lo, hi = -(1 << (p.q_width - 1)), (1 << (p.q_width - 1)) - 1

    def value():
        # few distinct values, so that ties (and the late value landing on one) are common
        return rng.choice((lo, -1, 0, 0, 1, 2, hi, rng.randint(lo, hi)))

    async def bench(ctx):
        seen = {"patch": 0, "patch_is_max": 0, "patch_ties": 0}
        for _ in range(3000):
            row = [value() for _ in range(4)]
            patch = rng.random() < 0.6
            entry, excl = rng.randrange(4), rng.randrange(4)
            v = value()
            want = reference(row, patch, entry, v, excl)
            for sig, x in ((dut.row, row), (dut.patch, patch), (dut.patch_entry, entry),
                           (dut.patch_value, v), (dut.excl, excl),
                           (dut.v_ge, sum((v >= x) << k for k, x in enumerate(row))),
                           (dut.ge_v, sum((x >= v) << k for k, x in enumerate(row)))):
                ctx.set(sig, x)
            fig = ctx.get(dut.figures)
            got = {"row_out": [fig.row[i] for i in range(4)], "row_max": fig.row_max,
                   "max_mask": fig.max_mask, "m3": fig.m3, "below_mask": fig.below_mask}
            assert got == want, (row, patch, entry, v, excl)
            seen["patch"] += patch
            seen["patch_is_max"] += patch and want["max_mask"] >> entry & 1
            seen["patch_ties"] += patch and bin(want["max_mask"]).count("1") > 1
        assert all(n > 100 for n in seen.values()), seen

    sim = Simulator(dut)
    sim.add_testbench(bench)
    sim.run()
