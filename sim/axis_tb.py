"""The cocotb testbench of the AXI4-Stream wrapper (``flow.ip``): cocotbext-axi's
``AxiStreamSource`` gives the observations, ``AxiStreamSink`` takes the actions and the
trace records, an ``AxiStreamMonitor`` watches the observations taken, every stream paused
at random; the golden model (:class:`sim.checker.Checker`) answers each action with the
next observation and checks every action and record, bit for bit with the padding. A
protocol check runs on every clock: no ``tvalid`` or ``tready`` raised while the reset is
on, and a master's ``tvalid`` and ``tdata`` held until the transfer.

The run's configuration comes in :data:`AXIS_ENV` (JSON: ``params``, ``learner``, ``nc``,
``seed``, ``steps``, ``pause_seed``, ``out``; ``corrupt_step``, a step whose model record
is corrupted to prove the check fails; ``reset_after``, actions after which ``aresetn`` is
pulled low for three clocks and a new run starts, its records its own: ``steps`` counts the
actions of both); the summary goes to ``out/summary.json``.
"""

import json
import logging
import os
import random
import time
import warnings

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import ClockCycles, RisingEdge, with_timeout
from cocotbext.axi import (AxiStreamBus, AxiStreamFrame, AxiStreamMonitor, AxiStreamSink,
                           AxiStreamSource)

from hdl.core.controller import LEARNER_CODES
from hdl.core.interface import trace_layout
from model.lfsr import seed_state
from model.output import write_atomic
from model.params import Params
from sim.checker import Checker, Mismatch
from sim.codec import Codec

__all__ = ["AXIS_ENV", "PAUSE", "axis_run"]

AXIS_ENV = "RP_AXIS_CONFIG"
#: The share of clocks each stream's source or sink pauses.
PAUSE = 0.3
#: Clocks the run may go without a trace record (the longest burst and the pauses).
QUIET_LIMIT = 2000


def _pauses(rng):
    """A pause generator: each clock, paused with probability :data:`PAUSE`."""
    while True:
        yield rng.random() < PAUSE


class _Protocol:
    """The AXI4-Stream rules on every clock (a coroutine of its own)."""

    def __init__(self, dut):
        self.dut = dut
        self.masters = [(getattr(dut, f"{b}_tvalid"), getattr(dut, f"{b}_tready"),
                         getattr(dut, f"{b}_tdata")) for b in ("m_axis_action", "m_axis_trace")]
        self.failure = None

    async def run(self):
        dut = self.dut
        held = [None, None]
        while True:
            await RisingEdge(dut.aclk)
            if dut.aresetn.value == 0:
                live = [h for h in (dut.s_axis_obs_tready, dut.m_axis_action_tvalid,
                                    dut.m_axis_trace_tvalid) if h.value == 1]
                if live:
                    self.failure = f"{live[0]._name} high while aresetn is low"
                held = [None, None]
                continue
            for i, (valid, ready, data) in enumerate(self.masters):
                if held[i] is not None and (valid.value != 1 or data.value != held[i]):
                    self.failure = f"{valid._name[:-7]}: tvalid or tdata changed before the " \
                                   f"transfer"
                held[i] = data.value if valid.value == 1 and ready.value != 1 else None


def _frame(word, nbytes):
    return AxiStreamFrame(word.to_bytes(nbytes, "little"))


def _word(frame):
    return int.from_bytes(bytes(frame.tdata), "little")


@cocotb.test()
async def axis_run(dut):
    """The golden model's run through the wrapper's three streams."""
    cfg = json.loads(os.environ[AXIS_ENV])
    # cocotbext-axi 0.1.28 calls cocotb 2's deprecated APIs (setimmediatevalue, kill, ...)
    warnings.filterwarnings("ignore", category=DeprecationWarning, module=r"cocotbext\.")
    params = Params().replace(**cfg["params"])
    codec = Codec(params)
    steps = cfg["steps"]
    for name in ("s_axis_obs", "m_axis_action", "m_axis_trace"):
        logging.getLogger(f"cocotb.{dut._name}.{name}").setLevel(logging.WARNING)
    Clock(dut.aclk, 10, unit="ns").start()
    dut.aresetn.value = 0
    dut.learner.value = LEARNER_CODES[cfg["learner"]]
    dut.seed.value = seed_state(cfg["seed"])
    dut.q_rb_addr.value = 0
    dut.rp_rb_addr.value = 0
    buses = {b: AxiStreamBus.from_prefix(dut, b)
             for b in ("s_axis_obs", "m_axis_action", "m_axis_trace")}
    kw = {"reset": dut.aresetn, "reset_active_level": False}
    source = AxiStreamSource(buses["s_axis_obs"], dut.aclk, **kw)
    actions = AxiStreamSink(buses["m_axis_action"], dut.aclk, **kw)
    records = AxiStreamSink(buses["m_axis_trace"], dut.aclk, **kw)
    taken = AxiStreamMonitor(AxiStreamBus.from_prefix(dut, "s_axis_obs"), dut.aclk, **kw)
    rng = random.Random(cfg["pause_seed"])
    for stream in (source, actions, records):
        stream.set_pause_generator(_pauses(random.Random(rng.random())))
    protocol = _Protocol(dut)
    cocotb.start_soon(protocol.run())
    await ClockCycles(dut.aclk, 5)
    dut.aresetn.value = 1

    widths = {b: len(getattr(dut, f"{b}_tdata")) for b in buses}
    payload = {"m_axis_action": 2, "m_axis_trace": trace_layout(params).size}
    checker = Checker(params, cfg["learner"], cfg["nc"], cfg["seed"],
                      corrupt_step=cfg.get("corrupt_step"))
    sent = []
    finished = []           # the checkers of the runs a reset ended
    mismatch = None
    t0 = time.perf_counter()
    try:
        for t in range(cfg["steps"]):
            word = codec.pack_obs(*checker.obs)
            sent.append(word)
            await source.send(_frame(word, widths["s_axis_obs"] // 8))
            action = _word(await with_timeout(actions.recv(), QUIET_LIMIT * 10, "ns"))
            if action >> payload["m_axis_action"]:
                raise Mismatch(f"step {t}: the action's padding is not 0: {action:#x}")
            checker.act(action)
            while not records.empty():
                _check_record(checker, records.recv_nowait(), payload["m_axis_trace"], codec)
            if protocol.failure:
                raise AssertionError(protocol.failure)
            if t + 1 == cfg.get("reset_after"):
                # aresetn low mid-run: the records still in the core's buffer are dropped,
                # and a new run starts from the same seeds
                dut.aresetn.value = 0
                await ClockCycles(dut.aclk, 3)
                while not records.empty():
                    _check_record(checker, records.recv_nowait(), payload["m_axis_trace"],
                                  codec)
                finished.append(checker)
                steps = cfg["steps"] - (t + 1)     # the new run's records
                checker = Checker(params, cfg["learner"], cfg["nc"], cfg["seed"])
                dut.aresetn.value = 1
        while checker.steps < steps:
            frame = await with_timeout(records.recv(), QUIET_LIMIT * 10, "ns")
            _check_record(checker, frame, payload["m_axis_trace"], codec)
        observed = []
        while not taken.empty():
            observed.append(_word(taken.recv_nowait()))
        if observed != sent:
            raise AssertionError(f"the monitor saw {len(observed)} observations taken, "
                                 f"{len(sent)} were sent (or in another order)")
        if protocol.failure:
            raise AssertionError(protocol.failure)
    except AssertionError as e:         # a Mismatch too
        mismatch = str(e).splitlines()[0]
    wall = time.perf_counter() - t0
    runs = finished + [checker]
    summary = {"steps": sum(c.steps for c in runs), "steps_requested": cfg["steps"],
               "runs": [c.steps for c in runs], "learner": cfg["learner"],
               "nc": cfg["nc"], "seed": cfg["seed"], "pause": PAUSE,
               "mismatches": int(mismatch is not None), "first_mismatch": mismatch,
               "observations_taken": len(sent), "wall_s": round(wall, 2),
               "total_reward": sum(r.reward for c in runs for r in c.hw_records)}
    write_atomic(os.path.join(cfg["out"], "summary.json"), json.dumps(summary, indent=1) + "\n")
    assert mismatch is None, mismatch


def _check_record(checker, frame, bits, codec):
    word = _word(frame)
    if word >> bits:
        raise Mismatch(f"step {checker.steps}: the trace record's padding is not 0")
    checker.record(codec.unpack_trace(word))
