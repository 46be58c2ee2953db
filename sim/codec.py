"""Packing and unpacking the core's stream payloads as the integers a simulator sees, from
the layouts ``hdl.core.learner_core`` defines (the one definition of the trace record)."""

from hdl.core.learner_core import obs_layout, trace_layout
from model.trace import CORE_FIELDS

__all__ = ["Codec"]


class Codec:
    """Observation and trace-record payloads of a core built from ``params``."""

    def __init__(self, params):
        self._obs = [(name, f.offset, f.width) for name, f in obs_layout(params)]
        self._trace = [(name, f.offset, f.width, f.shape.signed)
                       for name, f in trace_layout(params)]
        assert [name for name, *_ in self._trace] == list(CORE_FIELDS)

    def pack_obs(self, state, reward, end):
        values = {"state": state, "reward": int(reward), "end": int(bool(end))}
        word = 0
        for name, offset, width in self._obs:
            v = values[name]
            if not 0 <= v < 1 << width:
                raise ValueError(f"observation {name}={v} does not fit {width} bits")
            word |= v << offset
        return word

    def unpack_trace(self, word):
        """The record as a tuple in :data:`model.trace.CORE_FIELDS` order."""
        out = []
        for _, offset, width, signed in self._trace:
            v = (word >> offset) & ((1 << width) - 1)
            if signed and v >> (width - 1):
                v -= 1 << width
            out.append(v)
        return tuple(out)
