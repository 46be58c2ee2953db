"""Fig. 4 on a many-learner chip: ``python -m host --port PORT sweep`` (``docs/board.md``,
"Many learners").

The sweep's runs (each learner x Nc x seed) go to the chip in batches of its slots: one
``RESET``, a ``SLOT_CONFIG`` per run, ``START``, ``SWEEP_STATUS`` until every run is done,
a ``SLOT_READ`` per run. The totals make the same ``fig4.json`` as ``python -m model
fig4`` (:func:`model.studies.experiments.fig4_from`), in the chip's world: the hardware
maze world (:class:`hdl.world.reference.WorldReference`), whose maze draws are its own, so
the rewards are not the Python world's; the oracle walks the same world. With ``check``,
every run's totals are compared with the golden model's run of the same closed loop
(:func:`golden_totals`).
"""

import time

from hdl.core.controller import LEARNER_CODES
from hdl.link import framing as lf
from hdl.world.reference import WorldReference, world_seed_state
from model.lfsr import seed_state
from model.run import oracle_walk
from model.studies.experiments import fig4_from
from model.trace import Event, FIELD_NAMES

from .link import LinkError

__all__ = ["TOTALS", "FRAME_BYTES", "golden_totals", "configure_batch", "wait_for_batch",
           "run_batches", "sweep_bytes", "fig4_data", "compare"]

#: A frame's bytes besides its payload: SYNC, CODE, LEN and the CRC's two.
FRAME_BYTES = 5

#: The totals a slot reports and the golden model's run gives.
TOTALS = ("steps", "reward", "trials", "rps_built", "mode", "n_rps")

_COL = {name: FIELD_NAMES.index(name) for name in ("reward", "end", "mode", "n_rps",
                                                   "events")}


def golden_totals(params, learner, nc, seed, steps, mazes=None):
    """What a slot's run of ``learner`` at ``nc`` and ``seed`` must count: the golden model
    (:func:`model.engine.compiled.trace_array`, fixed point) stepping the hardware's maze
    world."""
    from model.engine.compiled import trace_array
    rec, _ = trace_array(params, learner, seed, steps,
                         WorldReference(nc, seed, params.trial_limit, mazes))
    return {"steps": len(rec), "reward": int(rec[:, _COL["reward"]].sum()),
            "trials": int(rec[:, _COL["end"]].sum()),
            "rps_built": int(((rec[:, _COL["events"]] & Event.ADD) != 0).sum()),
            "mode": int(rec[-1, _COL["mode"]]), "n_rps": int(rec[-1, _COL["n_rps"]])}


def configure_batch(link, batch, steps):
    """A new batch on the chip: ``RESET``, then slot ``i`` configured for ``batch[i]``
    (``(learner, nc, seed)``), ``steps`` steps."""
    link.reset()
    for slot, (learner, nc, seed) in enumerate(batch):
        link.slot_config(slot, LEARNER_CODES[learner], seed_state(seed),
                         world_seed_state(seed), nc, steps)


def wait_for_batch(link, runs, poll_s=0.05, timeout_s=600.0, label="the batch"):
    """``SWEEP_STATUS`` until ``runs`` slots are done; returns the last status.
    :class:`LinkError` after ``timeout_s``."""
    t = time.monotonic()
    while True:
        status = link.sweep_status()
        if status["done"] >= runs:
            return status
        if time.monotonic() - t > timeout_s:
            raise LinkError(f"{label}: {status['done']} of {runs} runs done after "
                            f"{timeout_s:g} s")
        time.sleep(poll_s)


def run_batches(link, runs, steps, report=print, poll_s=0.05, timeout_s=600.0):
    """Run ``runs`` (``(learner, nc, seed)``) on the chip behind ``link`` (checked: its
    ``slots``), ``steps`` steps each, a batch of ``link.slots`` at a time. Returns
    ``({run: totals}, figures)``: the figures are the batches, the chip's clocks and the
    wall seconds spent on the link and waiting for the chip."""
    slots = link.slots
    results, clocks, t0 = {}, 0, time.monotonic()
    batches = [runs[i:i + slots] for i in range(0, len(runs), slots)]
    wait_s = 0.0
    for b, batch in enumerate(batches):
        configure_batch(link, batch, steps)
        link.start()
        t = time.monotonic()
        status = wait_for_batch(link, len(batch), poll_s, timeout_s, f"batch {b + 1}")
        wait_s += time.monotonic() - t
        clocks += status["clocks"]
        for slot, run in enumerate(batch):
            results[run] = link.slot_read(slot)
        report(f"batch {b + 1} of {len(batches)}: {len(batch)} runs, {status['clocks']:,} "
               f"clocks; {time.monotonic() - t0:.0f} s")
    link.reset()
    return results, {"batches": len(batches), "clocks": clocks,
                     "wall_s": round(time.monotonic() - t0, 2), "wait_s": round(wait_s, 2)}


def sweep_bytes(params, runs, batches):
    """The bytes both ways of a sweep of ``runs`` in ``batches`` on the link (requests and
    answers, one ``SWEEP_STATUS`` a batch: a board done before the first poll), from the
    framing's lengths: what bounds the sweep's time on a board."""
    C = lf.Cmd

    def both(cmd):
        return 2 * FRAME_BYTES + lf.REQUEST_LEN[cmd] + lf.response_len(cmd, params, True)
    return (runs * (both(C.SLOT_CONFIG) + both(C.SLOT_READ))
            + batches * (both(C.RESET) + both(C.START) + both(C.SWEEP_STATUS)))


def fig4_data(params, results, learners, ncs, seeds, steps, mazes=None):
    """Fig. 4's dictionary (``fig4.json``) of the chip's totals, the oracle of the same
    world beside them."""
    res = {(l, nc): [(results[(l, nc, s)]["reward"], results[(l, nc, s)]["rps_built"])
                     for s in range(seeds)] for l in learners for nc in ncs}
    for nc in ncs:
        res[("oracle", nc)] = [
            (oracle_walk(WorldReference(nc, s, params.trial_limit, mazes), steps), 0)
            for s in range(seeds)]
    data = fig4_from(res, learners, ncs, seeds, steps, "fixed")
    data["world"] = "the hardware maze world (hdl.world.reference.WorldReference)"
    return data


def compare(params, results, steps, mazes=None):
    """Every run's totals against :func:`golden_totals`: ``{"runs", "mismatches",
    "first": [text, ...]}``."""
    bad = []
    for (learner, nc, seed), got in results.items():
        want = golden_totals(params, learner, nc, seed, steps, mazes)
        for key in TOTALS:
            if got[key] != want[key]:
                bad.append(f"{learner} Nc={nc} seed {seed}: {key} = {got[key]}, expected "
                           f"{want[key]}")
                break
        if not got["done"]:
            bad.append(f"{learner} Nc={nc} seed {seed}: the slot did not finish")
    return {"runs": len(results), "mismatches": len(bad), "first": bad[:10]}
