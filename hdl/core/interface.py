"""The learner core's interface, apart from its logic: the stream payloads' layouts, the error
codes, the trace buffer's depth and what each burst costs in clocks.
:mod:`hdl.core.learner_core` gives these names too."""

from amaranth.hdl import signed, unsigned
from amaranth.lib import data, enum

from model.maze import ACTION_NAMES
from model.trace import FIELDS, Event

__all__ = ["ACTION_ENCODING", "ErrorCode", "TRACE_DEPTH", "timing", "obs_layout", "outside_grid", "trace_layout",
           "burst_cycles", "step_burst_cycles"]

#: Records the trace stream holds while its receiver is not ready; two let the core commit
#: a step on every clock with no valid depending on a ready.
TRACE_DEPTH = 2

#: The action stream's payload: each move's code (``model.maze.ACTION_NAMES``' order).
ACTION_ENCODING = {name.upper(): code for code, name in enumerate(ACTION_NAMES)}


class ErrorCode(enum.Enum, shape=2):
    """Why the core stopped (the ``error_code`` output; ``error`` is high for any but NONE).

    The first error is kept until reset."""
    NONE = 0
    STATE = 1       # an observation named a state outside the grid (it was not taken)
    LEARNER = 2     # the learner input held no learner's code when it was sampled
    SEED = 3        # the seed input was zero when it was sampled (the LFSR would stick)


def obs_layout(params):
    """An observation: the robot's cell, the reward, whether the trial ended."""
    return data.StructLayout({"state": unsigned(params.state_bits), "reward": 1, "end": 1})


def outside_grid(state, n):
    """``state >= n`` (:data:`ErrorCode.STATE`'s test), as ANDs and ORs of the state's bits
    from the lowest up: a compare with a constant that maps to a few LUTs, where ``>=``
    becomes a carry chain on ECP5 (the observation arrives late in the closed loop)."""
    if n <= 0:
        return 1
    if n >= 1 << len(state):
        return 0
    result = 1              # the bits below the lowest: equal is not outside
    for i in range(len(state)):
        result = (state[i] & result) if n >> i & 1 else (state[i] | result)
    return result


def trace_layout(params):
    """The trace record, from :data:`model.trace.FIELDS` (the fields the core produces)."""
    return data.StructLayout({
        name: (signed if is_signed else unsigned)(width(params))
        for name, width, is_signed, core, _ in FIELDS if core})


def burst_cycles(params, lookahead=False):
    """Clocks each burst adds to a step (the stream stalls for them): the clock that starts
    it, the scan (one state per clock, plus one for the read latency), the re-read of the
    observed row, and with ``lookahead`` one more to take that row's figures."""
    n = params.n_states
    extra = 1 if lookahead else 0
    return {"clear (after reset)": n, "load RP": n + 3 + extra, "PPC": n + 3 + extra,
            "correlate, eliminate": n + 4 + extra, "correlate, add": 2 * n + 5 + extra}


def step_burst_cycles(params, events, lookahead=False):
    """Clocks the burst of a step whose trace record holds ``events`` adds (0 for none)."""
    costs = burst_cycles(params, lookahead)
    if events & Event.LOAD:
        return costs["load RP"]
    if events & Event.PPC:
        return costs["PPC"]
    if events & Event.ADD:
        return costs["correlate, add"]
    if events & Event.ELIMINATE:
        return costs["correlate, eliminate"]
    return 0


def timing(params, lookahead=False):
    """The interface's timing in clocks, for the port map and the datasheet: the clear after
    reset, the action after its observation, the trace record after its action, the trace
    buffer's depth, the read-back's latency, and each burst's cost (:func:`burst_cycles`)."""
    return {"clear_clocks": params.n_states, "action_after_observation_clocks": 1,
            "record_after_action_clocks": 1, "trace_buffer_records": TRACE_DEPTH,
            "read_back_latency_clocks": 1, "burst_clocks": burst_cycles(params, lookahead)}
