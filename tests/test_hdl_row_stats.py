"""hdl.core.row_stats.RowStats against its reference: the row with the late entry in place, its
maximum, the mask of its maxima, and the maximum and mask over the entries but one."""

import random

import pytest
from amaranth.sim import Simulator

from hdl.core.row_stats import RowStats
from model.params import Params
from step_reference import Inputs, covering

PARAMS = {"default": Params(), "q16": Params(q_width=16, q_frac=14)}
# what the random cases must reach, each more than 100 times
CORNERS = ("patch", "no_patch", "patch_is_max", "patch_ties")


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
def test_matches_reference(name, tier):
    p = PARAMS[name]
    dut = RowStats(p)
    rng = random.Random(name)
    lo, hi = -(1 << (p.q_width - 1)), (1 << (p.q_width - 1)) - 1

    def value():
        # few distinct values, so that ties (and the late value landing on one) are common
        return rng.choice((lo, -1, 0, 0, 1, 2, hi, rng.randint(lo, hi)))

    def case():
        row = [value() for _ in range(4)]
        patch = rng.random() < 0.6
        entry, excl = rng.randrange(4), rng.randrange(4)
        v = value()
        want = reference(row, patch, entry, v, excl)
        corners = {"patch": patch, "no_patch": not patch,
                   "patch_is_max": patch and want["max_mask"] >> entry & 1,
                   "patch_ties": patch and bin(want["max_mask"]).count("1") > 1}
        return row, patch, entry, excl, v, want, [c for c in CORNERS if corners[c]]

    # the long tier simulates 3000 random cases; the quick tier those of them that reach
    # each corner 101 times (about 330)
    cases = (case() for _ in range(3000))
    cases = list(cases) if tier.long else covering(cases, lambda c: c[-1], 101, CORNERS)

    async def bench(ctx):
        inputs = Inputs(ctx, row=dut.row, patch=dut.patch, entry=dut.patch_entry,
                        value=dut.patch_value, excl=dut.excl, v_ge=dut.v_ge, ge_v=dut.ge_v)
        seen = dict.fromkeys(CORNERS, 0)
        for row, patch, entry, excl, v, want, corners in cases:
            inputs.set(row=row, patch=patch, entry=entry, value=v, excl=excl,
                       v_ge=sum((v >= x) << k for k, x in enumerate(row)),
                       ge_v=sum((x >= v) << k for k, x in enumerate(row)))
            fig = ctx.get(dut.figures)
            got = {"row_out": [fig.row[i] for i in range(4)], "row_max": fig.row_max,
                   "max_mask": fig.max_mask, "m3": fig.m3, "below_mask": fig.below_mask}
            assert got == want, (row, patch, entry, v, excl)
            for c in corners:
                seen[c] += 1
        assert all(n > 100 for n in seen.values()), seen

    sim = Simulator(dut)
    sim.add_testbench(bench)
    sim.run()
