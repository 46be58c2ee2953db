"""A deliberately broken core, on which the formal checks must fail; and
:func:`_elaborated`, which the harnesses share (a component elaborated directly, so that
its ``internals`` are there to be checked).
"""

from amaranth.hdl import Module, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In

from hdl.core.learner_core import LearnerCore

__all__ = ["BrokenCore"]


class BrokenCore(wiring.Component):
    """A deliberately broken core: :class:`hdl.core.learner_core.LearnerCore` behind a wrapper that
    breaks a stream rule of the action, so that the checks must fail on it.

    ``"valid_waits_ready"``: ``action.valid`` is dropped while ``action.ready`` is low (a
    valid that depends on its ready; the structural check finds the path).
    ``"valid_withdrawn"``: an action refused once is withdrawn for a clock (valid drops
    before its transfer; the stream proof finds the counterexample).
    """

    MUTATIONS = ("valid_waits_ready", "valid_withdrawn")

    def __init__(self, params, mutation, lookahead=False):
        if mutation not in self.MUTATIONS:
            raise ValueError(f"unknown mutation {mutation!r}")
        self.core = LearnerCore(params, lookahead)
        self.params = params
        self.mutation = mutation
        self.internals = None
        super().__init__(self.core.signature)

    def elaborate(self, platform):
        m = Module()
        m.submodules.core = _elaborated(self.core, platform)
        self.internals = self.core.internals
        self.inner = m.submodules.core
        mine = {path: value for path, _, value in self.signature.flatten(self)}
        for path, member, value in self.core.signature.flatten(self.core):
            if member.flow == In:
                m.d.comb += value.eq(mine[path])
            else:
                m.d.comb += mine[path].eq(value)
        if self.mutation == "valid_waits_ready":
            m.d.comb += self.action.valid.eq(self.core.action.valid & self.action.ready)
        else:
            refused = Signal()
            m.d.sync += refused.eq(self.action.valid & ~self.action.ready)
            m.d.comb += self.action.valid.eq(self.core.action.valid & ~refused)
        # the core sees the transfers the wrapper makes
        m.d.comb += self.core.action.ready.eq(self.action.ready & self.action.valid)
        return m


def _elaborated(component, platform):
    """``component.elaborate(platform)``, with the component marked used (it is not
    elaborated through ``Fragment.get``, which would mark it)."""
    component._MustUse__silence = True
    return component.elaborate(platform)
