"""What both step datapaths (hdl.core.step.StepDatapath and hdl.core.decision.Decision) are held to,
and the parameter sets they are run with: the TD update of the previous decision's entry
(FixedArith.update) and the decision (select_action) on the row as that update leaves it.
Also what the HDL testbenches share: :class:`Inputs`, which sets a clock's inputs in one
go, :func:`covering`, the quick tier's share of a test's random cases, and SMALL in
SMALL_MAZES, the quick tier's world for runs that must reach every RP event."""

from amaranth.hdl import Cat, Const, ShapeCastable, Value, ValueCastable

from model.learner import select_action
from model.maze import parse_mazes
from model.params import Params

PARAMS = {
    "default": Params(),
    "eps2_q16": Params(eps_bits=2, epsilon=0.25, q_width=16, q_frac=14),
    "floor": Params(rounding="floor", alpha=0.25, gamma=0.75),
}


# The quick tier's busy world: four 3x3 mazes (two that share a path, two others) and
# trials of 6 steps, in which the RP learner meets every event within 100 steps (seed 52
# with nc 8 in model.world.World: the first PPC at step 14, add 23, load 35, reject 65,
# eliminate 69; tests/test_hdl_core.py's BUSY run of seed 2 in the six 5x5 mazes takes
# 2433 steps), and a burst scans 9 states, not 25.
SMALL_MAZES = parse_mazes("""
maze a
. . G
. # .
S . .

maze b
. . G
. # #
S . .

maze c
S . .
. # .
G . .

maze d
. . .
. # .
S . G
""", rows=3, cols=3)
SMALL = Params(rows=3, cols=3, trial_limit=6, success_run=2, rp_slots=2)


def step_reference(arith, params, row, draw, hit, prev_action, prev_q, reward, end):
    """``(q_new, written-back row, action)`` for one step."""
    q_new = arith.update(prev_q, reward, max(row), end)
    back = list(row)
    if hit:
        back[prev_action] = q_new
    return q_new, back, select_action(back, draw, params.epsilon_count)


def covering(cases, corners, least, names):
    """The cases, in order, that a test needs to reach each corner ``least`` times: a case
    is kept while one of its ``corners(case)`` has been reached fewer times, and the rest
    are not drawn once each of ``names`` (every corner) has been reached so often. The
    quick tier simulates these of the long tier's random cases (a simulated case costs
    milliseconds), and still asserts what the long tier does: that every corner was
    reached, and as often."""
    seen = dict.fromkeys(names, 0)
    kept = []
    for case in cases:
        hit = list(corners(case))
        if any(seen[n] < least for n in hit):
            kept.append(case)
            for n in hit:
                seen[n] += 1
            if min(seen.values()) >= least:
                break
    return kept


class Inputs:
    """Inputs of a design under simulation, set together. ``ctx.set`` settles the design
    after every call, and the settling is most of a testbench's time: a clock's inputs set
    in one call (a :class:`~amaranth.hdl.Cat` of them) settle it once. An input keeps its
    value until it is set again, as with ``ctx.set``; inputs given to an ``Inputs`` are set
    through it only.

    ``inputs = Inputs(ctx, name=signal_or_view, ...)``, then ``inputs.set(name=value, ...)``
    with each value as ``ctx.set`` takes it for that signal."""

    def __init__(self, ctx, **signals):
        self._ctx = ctx
        self._cat = Cat(*(Value.cast(s) for s in signals.values()))
        self._fields = {}
        offset = 0
        for name, s in signals.items():
            shape = s.shape() if isinstance(s, ValueCastable) else None
            width = len(Value.cast(s))
            self._fields[name] = (offset, (1 << width) - 1,
                                  shape if isinstance(shape, ShapeCastable) else None)
            offset += width
        self._bits = ctx.get(self._cat)
        self._last = {}

    def set(self, **values):
        bits = self._bits
        for name, value in values.items():
            if isinstance(value, list):
                value = tuple(value)
            if self._last.get(name, self) == value:
                continue
            self._last[name] = value
            offset, mask, shape = self._fields[name]
            raw = Const.cast(shape.const(list(value) if isinstance(value, tuple) else value)
                             ).value if shape is not None else int(value)
            bits = bits & ~(mask << offset) | (raw & mask) << offset
        if bits != self._bits:
            self._bits = bits
            self._ctx.set(self._cat, bits)
