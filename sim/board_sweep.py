"""The many-learner board checked without a board: ``python -m sim.board_sim --design multi``
(``make board-sim DESIGN=multi``).

The many-learner build's logic (:class:`hdl.link.sweep_link.SweepLink`: the host link in
front of ``lanes`` lanes of ``learners`` learners) under Verilator on a pty, as
:mod:`sim.board_sim` runs the single builds, and the host's sweep
(:func:`host.sweep.run_batches`) against it: Fig. 4's runs in batches of the slots, every
slot's totals compared with the golden model's (:func:`host.sweep.golden_totals`). Before
the sweep, bad frames (the framing's and the many-learner commands' values outside the
contract, the single builds' commands, a batch's commands while it runs) must each be
refused with their NAK and change nothing; one batch streams a slot's records, compared
record by record with the golden model's.
"""

import time

from hdl.link import framing as lf
from host.codec import encode, slot_config_payload, start_payload
from host.link import Link, open_port
from host.sweep import (compare, configure_batch, fig4_data, golden_totals, run_batches,
                        sweep_bytes, wait_for_batch)
from model.studies.experiments import FIG4_NC

from .board_faults import bad_frames, expected_naks, inject, line_faults
from .native_build import MAKE_VARS
from .tracefile import golden_records

__all__ = ["LANES", "LEARNERS", "CLOCK_HZ", "BAUD", "sweep_bad_frames", "run_sweep"]

#: The simulated many-learner board: lanes of learners (32 slots).
LANES, LEARNERS = 2, 16

#: A ULX3S's clock and the link's rate, for the link's share of a real board's time.
CLOCK_HZ, BAUD = 25e6, 115200


def _cfg(slot, learner=1, seed=5, wseed=6, nc=7, steps=9):
    return encode(lf.Cmd.SLOT_CONFIG, slot_config_payload(slot, learner, seed, wseed, nc,
                                                          steps))


def sweep_bad_frames(slots, framing_frames):
    """The bad frames of the many-learner build while no batch runs: ``(name, items,
    the NAKs' reasons)`` as :func:`sim.board_faults.inject` takes them, after
    ``framing_frames`` (the framing's bad frames and the line faults)."""
    V, U = lf.Nak.VALUE, lf.Nak.UNSUPPORTED
    return framing_frames + [(name, [frame], [reason]) for name, frame, reason in [
        ("slot outside the chip", _cfg(slots), V),
        ("slot 0xFFFF", _cfg(0xFFFF), V),
        ("learner 3", _cfg(0, learner=3), V),
        ("seed 0", _cfg(0, seed=0), V),
        ("seed past 31 bits", _cfg(0, seed=1 << 31), V),
        ("world seed 0", _cfg(0, wseed=0), V),
        ("world seed past 31 bits", _cfg(0, wseed=0xFFFFFFFF), V),
        ("Nc 0", _cfg(0, nc=0), V),
        ("0 steps", _cfg(0, steps=0), V),
        ("START with no slot configured", encode(lf.Cmd.START, start_payload()), V),
        ("START flags beyond bit 0", encode(lf.Cmd.START, bytes([2, 0, 0])), V),
        ("START tracing a slot outside", encode(lf.Cmd.START, start_payload(slots)), V),
        ("SLOT_READ outside", encode(lf.Cmd.SLOT_READ, slots.to_bytes(2, "little")), V),
        ("CONFIG (the single builds')", encode(lf.Cmd.CONFIG, bytes(13)), U),
        ("RUN", encode(lf.Cmd.RUN, bytes([1, 0, 0, 0, 0])), U),
        ("STEP", encode(lf.Cmd.STEP, bytes(2)), U),
        ("READ_Q", encode(lf.Cmd.READ_Q, bytes(1)), U),
        ("STATUS", encode(lf.Cmd.STATUS), U),
    ]]


def _running_batch(link, params, steps, counts, mismatches, mazes):
    """A batch of one run, with a batch's commands refused while it runs (RUNNING), then
    its totals against the model's."""
    learner, nc, seed = "rp", 100, 3
    configure_batch(link, [(learner, nc, seed)], steps)
    link.start()
    for name, frame in (("SLOT_CONFIG while running", _cfg(1)),
                        ("START while running", encode(lf.Cmd.START, start_payload()))):
        if not inject(link, [frame], [lf.Nak.RUNNING], counts, link.sweep_status,
                      moving=("done",)):
            mismatches.append(f"bad frame '{name}' not refused as expected")
    wait_for_batch(link, 1)
    got = link.slot_read(0)
    want = golden_totals(params, learner, nc, seed, steps, mazes)
    if any(got[k] != want[k] for k in want):
        mismatches.append(f"the running batch's run: {got}, expected {want}")


def _traced_batch(link, params, steps, counts, mismatches, mazes):
    """A batch of three runs, the middle one's records streamed: each against the model's
    record. Returns the records compared."""
    runs = [("q", 200, 1), ("rp", 100, 2), ("ppc", 500, 4)]
    configure_batch(link, runs, steps)
    if not inject(link, [encode(lf.Cmd.START, start_payload(len(runs)))], [lf.Nak.VALUE],
                  counts, link.sweep_status):
        mismatches.append("bad frame 'START tracing a slot not configured' not refused as "
                          "expected")
    link.start(trace_slot=1)
    got = link.records(steps)
    want, _ = golden_records(params, "rp", 100, 2, steps, mazes)
    for i, (g, w) in enumerate(zip(got, want)):
        if tuple(g) != tuple(int(v) for v in w):
            mismatches.append(f"the streamed slot's record {i} differs from the model's")
            break
    wait_for_batch(link, len(runs))
    for slot in range(len(runs)):
        if link.slot_read(slot)["steps"] != steps:
            mismatches.append(f"traced batch: slot {slot} did not count {steps} steps")
    return len(got)


def run_sweep(binary, params, learners=("q", "ppc", "rp"), ncs=FIG4_NC, seeds=20,
              steps=20000, report=print, mazes=None, framing_frames=()):
    """The sweep on the simulated many-learner board ``binary``; returns its figures and
    the fig4 data."""
    from .board_sim import SimBoard
    t0 = time.monotonic()
    counts = {"injected": 0, "rejected": 0}
    mismatches = []
    with SimBoard(binary) as sim:
        link = Link(open_port(sim.pty), params, timeout=20)
        try:
            link.check()
            link.reset()
            for name, items, reasons in sweep_bad_frames(link.slots, list(framing_frames)):
                if not inject(link, items, reasons, counts, link.sweep_status):
                    mismatches.append(f"bad frame '{name}' not refused as expected")
            report(f"  {counts['rejected']} of {counts['injected']} bad frames refused")
            _running_batch(link, params, min(steps, 500), counts, mismatches, mazes)
            traced = _traced_batch(link, params, min(steps, 300), counts, mismatches, mazes)
            report(f"  a batch's commands refused while it runs; {traced} streamed records "
                   f"compared; {len(mismatches)} mismatches")
            runs = [(l, nc, s) for l in learners for nc in ncs for s in range(seeds)]
            results, figures = run_batches(link, runs, steps,
                                           report=lambda m: report(f"  {m}"))
        finally:
            link.close()
    check = compare(params, results, steps, mazes)
    mismatches += check["first"] if check["mismatches"] else []
    chip_s = figures["clocks"] / CLOCK_HZ
    rep = sim.report or {}
    link_s = 10 * sweep_bytes(params, len(runs), figures["batches"]) / BAUD
    return {"slots": link.slots, "runs": len(runs), "steps_per_run": steps,
            "run_mismatches": check["mismatches"], "mismatches": len(mismatches),
            "mismatch_text": mismatches[:10], "bad_frames_injected": counts["injected"],
            "bad_frames_rejected": counts["rejected"], "streamed_records": traced,
            "batches": figures["batches"], "chip_clocks": figures["clocks"],
            "sim_clocks": rep.get("clocks"),
            # all that crossed the simulated line: the faults, the streamed slot, the polls
            "bytes": [rep.get("bytes_in"), rep.get("bytes_out")],
            # the sweep's own frames (sweep_bytes) at the board's rate, beside the chip's clocks
            "on_a_board": {"clock_hz": CLOCK_HZ, "baud": BAUD, "chip_s": round(chip_s, 4),
                           "link_s": round(link_s, 2),
                           "link_share": round(link_s / (link_s + chip_s), 4)},
            "wall_s": round(time.monotonic() - t0, 1)}, \
        fig4_data(params, results, list(learners), list(ncs), seeds, steps, mazes)


def build_multi(params, root, mazes=None, log=None, lanes=LANES, learners=LEARNERS,
                make_vars=MAKE_VARS):
    """The simulated many-learner board, by default its model in C++ at -O1 (a sweep runs
    millions of clocks)."""
    from .board_sim import build
    return build(params, True, root=root, mazes=mazes, log=log, make_vars=make_vars,
                 many=(learners, lanes))


def run_multi(out="build/board-sim-multi", learners=("q", "ppc", "rp"), ncs=FIG4_NC,
              seeds=20, steps=20000, params=None, report=print, mazes=None, build_root=None,
              lanes=LANES, slots_per_lane=LEARNERS, make_vars=MAKE_VARS):
    """Build (or reuse) the simulated many-learner board (``lanes`` of ``slots_per_lane``
    learners), run the sweep on it, write ``OUT/summary.json`` and ``OUT/fig4.json``
    (atomically, with a manifest); returns the summary."""
    import json
    import os

    from model.output import manifest, write_atomic
    from model.params import Params

    params = Params() if params is None else params
    binary = build_multi(params, build_root or out, mazes, report, lanes, slots_per_lane,
                         make_vars)
    report(f"multi: {len(learners) * len(ncs) * seeds} runs of {steps:,} steps on "
           f"{lanes} lane{'s' if lanes > 1 else ''} of {slots_per_lane} learners")
    framing = [(name, [frame], [reason]) for name, frame, reason
               in bad_frames(True, params.n_states)
               if reason not in (lf.Nak.VALUE, lf.Nak.UNSUPPORTED)]
    framing += [(name, items, expected_naks(items)) for name, items in line_faults()]
    summary, fig4 = run_sweep(binary, params, learners, ncs, seeds, steps, report, mazes,
                              framing)
    made_by = manifest(params, learners=list(learners), nc=list(ncs), seeds=seeds)
    summary["manifest"] = made_by
    write_atomic(os.path.join(out, "fig4.json"),
                 json.dumps({**fig4, "manifest": made_by}, indent=1) + "\n")
    write_atomic(os.path.join(out, "summary.json"), json.dumps(summary, indent=2))
    return summary
