"""The paper's experiments (spec section 3): Fig. 3, Fig. 4, the memory table, the oracle
bound, and a sensitivity sweep over the reconstructed constants. Their runs are spread by
:mod:`model.studies.sweep`."""

import math
import os
import statistics
import sys
import time

from model.learner import Learner
from model.mmrl import MMRL, run_batch
from model.params import LEARNERS, Params, ParamError
from model.run import ALL_LEARNERS, oracle_reward, run
from model.world import check_mazes

from .sweep import (FIG4_NC, FIG4_SEEDS, Progress, check_counts, ci95, engine_run,
                    learner_mode, run_jobs, sweep, trial_runs)

# The sweep's names, used from here by the rest of the project and its users.
__all__ = ["FIG4_NC", "FIG4_SEEDS", "ALL_LEARNERS", "check_counts", "run_jobs", "sweep",
           "trial_runs", "fig3", "fig4", "fig4_from", "oracle_reward", "memory_table", "memory_totals",
           "sensitivity", "ci95", "learner_mode", "mmrl_modules", "mmrl_sensitivity",
           "param_docs", "Progress"]

def fig4(ncs=FIG4_NC, seeds=FIG4_SEEDS, steps=20000, mode="fixed", params=None, workers=None,
         progress=True, learners=ALL_LEARNERS, mazes=None):
    """Total reward in ``steps`` steps against Nc: mean and 95% interval per learner, RPs
    built (mean and 95% interval), the oracle bound and each learner's fraction of it. The
    dictionary is what ``build/figures/fig4.json`` holds; each learner's ``mode`` is the
    arithmetic it ran in (``"float"`` for MMRL whatever ``mode`` is)."""
    res = sweep(tuple(learners) + ("oracle",), ncs, seeds, steps, mode, params, workers,
                progress, mazes)
    return fig4_from(res, learners, ncs, seeds, steps, mode)


def fig4_from(res, learners, ncs, seeds, steps, mode="fixed"):
    """Fig. 4's dictionary from the runs' totals ``res`` (``{(learner, nc): [(reward,
    rps), ...]}`` in seed order, ``"oracle"`` among the learners), however they ran (the
    model's sweep, or the chip's: ``python -m host sweep``)."""
    oracle = [statistics.mean(r for r, _ in res[("oracle", nc)]) for nc in ncs]
    out = {"nc": list(ncs), "seeds": seeds, "steps": steps, "mode": mode, "learners": {},
           "oracle": oracle}
    for l in learners:
        rewards = [[r for r, _ in res[(l, nc)]] for nc in ncs]
        out["learners"][l] = {
            "mode": learner_mode(l, mode),
            "mean": [statistics.mean(v) for v in rewards],
            "ci95": [ci95(v) for v in rewards],
            "rps": [statistics.mean(b for _, b in res[(l, nc)]) for nc in ncs],
            "rps_ci95": [ci95([b for _, b in res[(l, nc)]]) for nc in ncs],
            "oracle_fraction": [statistics.mean(v) / o for v, o in zip(rewards, oracle)],
        }
    out["paired"] = paired_differences(res, learners, ncs)
    return out


#: The differences Fig. 4's paired block holds, where both learners ran: (a, b) is a - b.
PAIRS = (("rp", "q"), ("rp", "ppc"), ("ppc", "q"), ("rp", "mmrl"))


def paired_differences(res, learners, ncs):
    """Seed by seed differences of total reward, ``{"a-b": {"mean": [...], "ci95": [...]}}``
    with one value per Nc: the mean of the per-seed differences and its Student's t
    interval. A seed gives every learner the same maze schedule (common random numbers),
    so the difference of two learners is far less noisy than either alone."""
    out = {}
    for a, b in PAIRS:
        if a in learners and b in learners:
            diffs = [[ra - rb for (ra, _), (rb, _) in zip(res[(a, nc)], res[(b, nc)])]
                     for nc in ncs]
            out[f"{a}-{b}"] = {"mean": [statistics.mean(d) for d in diffs],
                               "ci95": [ci95(d) for d in diffs]}
    return out


def fig3(nc=1000, seed=0, steps=20000, mode="fixed", params=None, learners=ALL_LEARNERS,
         mazes=None):
    """Steps per trial over time and the active maze, for each learner (one seed; MMRL in
    float, see :func:`learner_mode`).

    Returns what ``build/figures/fig3.json`` holds: ``switches``, the ``(step, maze)`` from
    which each maze is active, within the run (the world also draws a maze on the last
    step, for a step that is never taken: it is left out); ``maze_names``; and per learner
    its ``trials`` (``(step, length, success, maze)``), ``total_reward``, ``rps_built``,
    the ``events`` counted and, for the learners that detect changes, ``event_steps``: the
    steps of each event that happened (``{name: [step, ...]}``, the names of
    :data:`model.trace.Event.NAMES`; an event comes with the end of a trial and has
    that trial's step in ``trials``).
    """
    from model.trace import Event
    mazes = check_mazes(mazes, params if params is not None else Params())
    out = {"nc": nc, "seed": seed, "steps": steps, "mode": mode,
           "maze_names": [m.name for m in mazes], "learners": {}}
    for l in learners:
        m = learner_mode(l, mode)
        traced = l in ("ppc", "rp")       # the learners with events
        r = engine_run(l, nc, seed, steps, m, params, mazes, trace=traced)
        out["switches"] = [list(sw) for sw in r.switches if sw[0] < steps]
        info = {"mode": m, "trials": r.trials, "total_reward": r.total_reward,
                "rps_built": r.rps_built, "events": r.events}
        if traced:
            info["event_steps"] = {
                name: [x.step for x in r.records if x.events >> i & 1]
                for i, name in enumerate(Event.NAMES) if r.events[name]}
        out["learners"][l] = info
    return out


def memory_table(params=None, rps=None):
    """Data words and bits each learner holds, counted from its real structures.

    ``rps`` (per learner) is how many RPs count as used; the RP memory is also given as
    allocated (``rp_slots``). MMRL's rows are the sizes of its arrays, at the width they are
    stored in (float64). Returns ``{learner: [(structure, words, bits per word)]}``.
    """
    p = Params() if params is None else params
    rps = rps or {}
    probe = {k: Learner(p, k, "fixed" if _fixed_ok(p) else "float") for k in LEARNERS}
    table = {}
    for k, agent in probe.items():
        rows = [("Q-table", len(agent.q), p.q_width),
                ("LFSR", 1, 31),
                ("previous state and action", 1, p.state_bits + 2)]
        if agent.detect:
            rows += [("R window and fill count", 1, p.rate_window
                      + p.rate_window.bit_length()),
                     ("success run counter", 1, p.success_run.bit_length()),
                     ("visit counters", len(agent.visits), p.visit_bits),
                     ("mode and episode flags", 1, 2 + 2)]
        if agent.use_rp:
            used = rps.get(k, p.rp_slots)
            rows += [("RP memory (allocated)", p.rp_slots * p.n_states, 2),
                     ("RP memory (used)", used * p.n_states, 2),
                     ("RP cursor, count, write slot, tries", 1,
                      2 * p.rp_index_bits + 2 * p.rp_count_bits)]
        table[k] = rows
    m = MMRL(p)
    table["mmrl"] = [
        ("transition predictors", m.pred.size, 8 * m.pred.itemsize),
        ("Q-tables", m.qs.size, 8 * m.qs.itemsize),
        ("responsibilities", m.lam.size, 8 * m.lam.itemsize),
        ("LFSR", 1, 31),
        ("previous state and action", 1, p.state_bits + 2)]
    return table


def _fixed_ok(p):
    try:
        p.check_fixed()
        return True
    except ParamError:
        return False


#: The rows of :func:`memory_table` that count as data words: the learned tables.
DATA_ROWS = ("Q-table", "RP memory (used)", "transition predictors", "Q-tables")


def memory_totals(table):
    """Per learner: the data words (the learned tables, :data:`DATA_ROWS`: Q entries, used
    RP entries, MMRL's predictor and Q entries) and total bits of everything held
    (allocated RP memory, not the 'used' row)."""
    out = {}
    for k, rows in table.items():
        words = sum(w for name, w, _ in rows if name in DATA_ROWS)
        bits = sum(w * b for name, w, b in rows if name != "RP memory (used)")
        out[k] = {"data_words": words, "bits": bits}
    return out


SENSITIVITY = {
    "rate_window": (2, 3, 5),
    "rate_threshold": (0.3, 0.5, 0.9),
    "visit_threshold": (2, 3, 5),
    "success_run": (5, 10, 20),
    "corr_threshold": (0.6, 0.8, 0.9),
}


def sensitivity(ncs=(250, 1000, 5000), seeds=10, steps=20000, mode="fixed", params=None,
                workers=None, progress=True, grid=None, mazes=None):
    """Mean total reward of the RP and PPC learners as one reconstructed constant at a time
    moves away from its default.

    Returns ``{"nc", "seeds", "steps", "sweeps", "q", "defaults", "symbols"}``:
    ``sweeps[name][value]`` is ``{learner: [mean per nc], "ci95": {learner: [95% interval
    per nc]}}``; ``q`` is Q-learning's ``{"mean", "ci95"}`` per nc, the reference (it has no
    detection, so none of these constants moves it); ``defaults[name]`` is the value of
    ``params`` each sweep moves away from; ``symbols[name]`` the paper's symbol
    (:func:`param_docs`).
    """
    base = Params() if params is None else params
    grid = SENSITIVITY if grid is None else grid
    start = time.monotonic()
    runs = (1 + sum(len(v) for v in grid.values()) * 2) * len(ncs) * seeds
    if progress:
        sys.stderr.write(f"sensitivity: {runs} runs ({len(grid)} constants, "
                         f"{sum(len(v) for v in grid.values())} settings x PPC and RP, and "
                         f"Q-learning once; {len(ncs)} Nc x {seeds} seeds, {steps} steps)\n")
    res = sweep(("q",), ncs, seeds, steps, mode, base, workers, False, mazes)
    q = [[r for r, _ in res[("q", nc)]] for nc in ncs]
    out = {}
    for name, values in grid.items():
        out[name] = {}
        for v in values:
            t0 = time.monotonic()
            p = base.replace(**{name: v})
            res = sweep(("ppc", "rp"), ncs, seeds, steps, mode, p, workers, False, mazes)
            rewards = {l: [[r for r, _ in res[(l, nc)]] for nc in ncs] for l in ("ppc", "rp")}
            out[name][v] = {l: [statistics.mean(x) for x in rewards[l]] for l in rewards}
            out[name][v]["ci95"] = {l: [ci95(x) for x in rewards[l]] for l in rewards}
            if progress:
                sys.stderr.write(f"sensitivity: {name}={v} done, {time.monotonic() - t0:.1f} s "
                                 f"({time.monotonic() - start:.1f} s in all)\n")
    symbols = {name: doc[0] for name, doc in param_docs().items() if name in grid and doc[0]}
    return {"nc": list(ncs), "seeds": seeds, "steps": steps, "sweeps": out,
            "q": {"mean": [statistics.mean(x) for x in q], "ci95": [ci95(x) for x in q]},
            "defaults": {name: getattr(base, name) for name in grid}, "symbols": symbols}


def param_docs(keep_together=" "):
    """Each :class:`~model.params.Params` field's symbol in the paper (``"K"``, ``"c_th"``;
    None where it has none) and its description, read from the class's docstring, where
    they are written once: ``{name: (symbol, description)}`` in the order of the fields.

    The spaces inside the docstring's literals (``0 < Rg <= 1``) become ``keep_together``:
    a character a text wrapper does not break at keeps each on one line."""
    import dataclasses
    import re
    docs, names, lines = {}, [], []
    text = Params.__doc__.split("----------", 1)[1]
    for line in text.splitlines() + ["end : end"]:
        head = re.fullmatch(r"    (\w+(?:, \w+)*) : .*", line)
        if head or not line.strip():
            if names and lines:
                desc = re.sub(r"``([^`]*)``|:\w+:`~?([^`]*)`",
                              lambda m: (m[1] or m[2]).replace(" ", keep_together),
                              " ".join(lines))
                symbol = re.match(r"\[([^\]]+)\]\s*", desc)
                for name in names:
                    docs[name] = (symbol[1] if symbol else None,
                                  desc[symbol.end():] if symbol else desc)
                names, lines = [], []
            if head:
                names = head[1].split(", ")
        elif names:
            lines.append(line.strip())
    return {f.name: docs.get(f.name, (None, "")) for f in dataclasses.fields(Params)}


MMRL_SENSITIVITY = {
    "mmrl_rho": (0.5, 0.9, 0.99),
    "mmrl_eta": (0.05, 0.25, 1.0),
    "mmrl_floor": (1e-6, 1e-3, 1e-2),
    "mmrl_init_noise": (0.01, 0.1, 1.0),
    "mmrl_modules": (1, 2, 6, 12),
}


def _modules_job(job, report):
    """A lockstep batch of MMRL runs with their responsibilities by maze; returns each run's
    ``(index, (reward, distinct owners, mazes met, owners' mean responsibility))``."""
    first, pairs, steps, params, mazes = job
    worlds, (lam_sum, count) = run_batch(pairs, steps, params, mazes, by_maze=True)
    report(len(pairs) * steps)
    out = []
    for k, w in enumerate(worlds):
        seen = [m for m in range(count.shape[1]) if count[k, m]]
        mean = {m: lam_sum[k, m] / count[k, m] for m in seen}
        owners = {m: int(mean[m].argmax()) for m in seen}
        out.append((first + k, (w.total_reward, len(set(owners.values())), len(seen),
                                statistics.mean(float(mean[m][owners[m]]) for m in seen))))
    return out


def mmrl_modules(ncs=(250, 1000, 5000), seeds=10, steps=20000, params=None, workers=None,
                 mazes=None):
    """Whether MMRL's modules specialise: per run, each maze's *owner* is the module with the
    largest mean responsibility over the decisions taken in that maze. Per Nc: the mean
    reward, the mean number of distinct owners over the mazes met (1: one module serves
    every maze), the mean number of mazes met, and the owners' mean responsibility."""
    params = Params() if params is None else params
    check_counts(seeds=seeds, steps=steps, workers=workers)
    for nc in ncs:
        check_counts(nc=nc)
    mazes = check_mazes(mazes, params)
    workers = (os.cpu_count() or 1) if workers is None else workers
    out = {"nc": list(ncs), "seeds": seeds, "steps": steps, "modules": params.mmrl_modules,
           "reward": [], "distinct_owners": [], "mazes_met": [], "owner_responsibility": []}
    for nc in ncs:
        pairs = [(nc, s) for s in range(seeds)]
        size = math.ceil(len(pairs) / max(1, workers))
        jobs = [(i, pairs[i:i + size], steps, params, mazes) for i in range(0, len(pairs), size)]
        rows = [r for _, r in sorted(run_jobs(jobs, workers, steps, job=_modules_job))]
        for key, col in zip(("reward", "distinct_owners", "mazes_met",
                             "owner_responsibility"), zip(*rows)):
            out[key].append(statistics.mean(col))
    return out


def mmrl_sensitivity(ncs=(250, 1000, 5000), seeds=10, steps=20000, params=None, workers=None,
                     progress=True, grid=None, mazes=None):
    """Mean total reward of MMRL as one of its constants at a time moves away from its
    default, beside the float Q-learner's. Returns ``{"q": [mean per nc], "sweeps": {name:
    {value: [mean per nc]}}}``."""
    base = Params() if params is None else params
    grid = MMRL_SENSITIVITY if grid is None else grid
    res = sweep(("q",), ncs, seeds, steps, "float", base, workers, False, mazes)
    out = {"nc": list(ncs), "seeds": seeds,
           "q": [statistics.mean(r for r, _ in res[("q", nc)]) for nc in ncs], "sweeps": {}}
    for name, values in grid.items():
        out["sweeps"][name] = {}
        for v in values:
            res = sweep(("mmrl",), ncs, seeds, steps, "float", base.replace(**{name: v}),
                        workers, False, mazes)
            out["sweeps"][name][v] = [statistics.mean(r for r, _ in res[("mmrl", nc)])
                                      for nc in ncs]
            if progress:
                sys.stderr.write(f"mmrl sensitivity: {name}={v} done\n")
    return out


def detection_cost(nc=1000, seeds=20, steps=20000, mode="fixed", params=None, mazes=None):
    """What detecting a change costs the RP system: for every switch to a different maze,
    the steps until the next detection (within the same maze period), and how the steps of
    the run are spent (trying RPs, learning, holding)."""
    from model.learner import TRY
    from model.trace import Event
    check_counts(seeds=seeds)
    latencies, missed, switches = [], 0, 0
    loads = accepts = detects = try_steps = total = 0
    for seed in range(seeds):
        r = engine_run("rp", nc, seed, steps, mode, params, mazes, trace=True)
        recs = r.records
        detect_steps = [x.step for x in recs if x.events & Event.DETECT]
        for (t0, m), (_, prev) in zip(r.switches[1:], r.switches):
            if m == prev or t0 >= steps:      # (a draw on the last step is for no step)
                continue
            switches += 1
            hit = next((t for t in detect_steps if t0 <= t < t0 + nc), None)
            if hit is None:
                missed += 1
            else:
                latencies.append(hit - t0)
        detects += r.events["detect"]
        loads += r.events["load"]
        accepts += r.events["accept"]
        try_steps += sum(1 for x in recs if x.mode == TRY)
        total += len(recs)
    return {
        "nc": nc, "seeds": seeds, "switches_to_another_maze": switches,
        "detected_within_period": switches - missed,
        "latency_median": statistics.median(latencies) if latencies else None,
        "latency_mean": statistics.mean(latencies) if latencies else None,
        "detections": detects, "loads_per_detection": loads / detects if detects else 0,
        "accepted_loads": accepts, "loads": loads,
        "fraction_of_steps_trying_rps": try_steps / total,
    }
