"""The learner's random source examined (issue 13): does the LFSR's 8-bit draw change
anything?

The core draws ``k = Params.random_bits`` [8] bits per step from a 31-bit Fibonacci LFSR
(:mod:`model.lfsr`, ``s[n] = s[n-31] XOR s[n-28]``). Drawn 8 bits at a time the draws are
far from independent: 8 is a power of two, so the stream also obeys
``s[n] = s[n-248] XOR s[n-224]`` (the recurrence squared three times) and every draw is the
XOR of the draws 28 and 31 before it, ``w[t] = w[t-28] XOR w[t-31]``, bit for bit; shorter
lags carry linear relations too (draw ``t``'s exploration bits are an XOR of bits of draw
``t-4``). This module measures what that does, in two parts:

- :func:`characterise`: the dependence itself, exactly over the LFSR's full period (every
  draw bit is a linear function of the 31 state bits, so the joint distribution of any two
  draws is uniform on a subspace, which is enumerated), beside frequencies measured over a
  long stream of the LFSR and of a strong generator.
- :func:`study`: paired runs of every learner with the LFSR and with a strong generator
  (:class:`Pcg64Source`, numpy's PCG64) with the same seeds, hence the same maze schedules:
  per learner and Nc the mean of the seed-by-seed differences of total reward (strong minus
  LFSR) and its Student's t 95% interval, and the same for the RPs built.

``python -m model.random_source`` runs both and writes ``random_source.json`` (with a
manifest) and ``random_source.md``; ``--help`` lists its options.
"""

import argparse
import datetime
import json
import math
import os
import statistics
import sys
import time

import numpy as np

from .cli import Parser, natural, positive
from .experiments import FIG4_NC, Progress, check_counts, ci95, run_jobs
from .lfsr import TAP, WIDTH, Lfsr, seed_state
from .mmrl import run_batch
from .output import OutputError, check_writable, manifest, write_atomic
from .params import Params, ParamError
from .run import ALL_LEARNERS, SOFTWARE_LEARNERS, run

__all__ = ["Pcg64Source", "SOURCES", "make_source", "symbolic_draws", "characterise",
           "study", "main"]

#: The sources compared: the core's LFSR and the strong generator.
SOURCES = ("lfsr", "pcg64")

#: Draws in the measured streams of :func:`characterise`.
STREAM = 1_000_000

#: Lags the characterisation is shown for in the Markdown (the JSON has every lag).
SHOWN_LAGS = (3, 4, 5, 7)


class Pcg64Source:
    """A strong random source: numpy's PCG64, seeded from a run's seed.

    Each draw takes the next 64-bit output and returns its top ``k`` bits, so draw ``t`` is
    output ``t`` whatever the widths drawn before it. The seed goes in through a
    :class:`numpy.random.SeedSequence` of ``[SALT, seed]``: a stream of its own, apart from
    ``numpy.random.default_rng(seed)`` (which gives MMRL its initial noise) and from the
    world's ``random.Random(seed)``.

    Parameters
    ----------
    seed : int
        The run's seed, 0 or more.
    block : int
        Outputs fetched from numpy at a time (one call per draw would cost more than the
        learner's step).
    """

    SALT = 0x52534E44

    def __init__(self, seed, block=1024):
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise ValueError(f"seed={seed!r}: must be an integer, 0 or more")
        self._gen = np.random.PCG64(np.random.SeedSequence([self.SALT, seed]))
        self._block = block
        self._buf = []

    def draw(self, k):
        """The next ``k`` random bits (1 to 64) as an int."""
        if not 1 <= k <= 64:
            raise ValueError(f"a PCG64 draw takes 1 to 64 bits, not {k}")
        buf = self._buf
        if not buf:
            # reversed, so that pop() takes them in order
            buf = self._buf = self._gen.random_raw(self._block)[::-1].tolist()
        return buf.pop() >> (64 - k)


def make_source(name, seed):
    """The random source ``name`` (one of :data:`SOURCES`) of the run ``seed``, as the
    learners take it: None for ``"lfsr"`` (the learner's own LFSR from the seed), a
    :class:`Pcg64Source` for ``"pcg64"``."""
    if name == "lfsr":
        return None
    if name == "pcg64":
        return Pcg64Source(seed)
    raise ParamError(f"random source {name!r}: must be one of {', '.join(SOURCES)}")


def _stream(name, seed, n, k):
    """``n`` draws of ``k`` bits from the source ``name`` of ``seed``, as an int64 array."""
    src = Lfsr(seed_state(seed)) if name == "lfsr" else make_source(name, seed)
    draw = src.draw
    return np.array([draw(k) for _ in range(n)], dtype=np.int64)


# -- the dependence, exactly -----------------------------------------------------------------

def symbolic_draws(n, k):
    """The LFSR's first ``n`` draws of ``k`` bits from an unknown state, as linear functions
    of that state: element ``[t][b]`` is a mask of the 31 state bits whose XOR is bit ``b``
    of draw ``t`` (the same shifts and XORs as :meth:`model.lfsr.Lfsr.draw`)."""
    reg = [1 << i for i in range(WIDTH)]
    out = []
    for _ in range(n):
        new = [reg[WIDTH - k + b] ^ reg[TAP - k + b] for b in range(k)]
        reg = new + reg[:WIDTH - k]
        out.append(new)
    return out


def _rank(masks):
    """The rank over GF(2) of a set of bit masks."""
    basis = []
    for m in masks:
        for b in basis:
            m = min(m, m ^ b)
        if m:
            basis.append(m)
    return len(basis)


def _span(masks):
    """Every value of the bit vector whose bit ``i`` is the XOR of the state bits in
    ``masks[i]``, once each (an array, 0 first): as the state runs over all ``2**31`` values
    each is taken ``2**(31 - rank)`` times."""
    span = np.zeros(1, dtype=np.int64)
    for j in range(WIDTH):
        col = sum(((m >> j) & 1) << i for i, m in enumerate(masks))
        if not (span == col).any():
            span = np.concatenate([span, span ^ col])
    return span


def _fields(w, eps_count):
    """A draw's explore decision, random action and tie offset, as
    :func:`model.learner.select_action` reads them."""
    return (w >> 4) < eps_count, w & 3, (w >> 2) & 3


def _pair_stats(w0, w1, weight, eps_count):
    """The statistics of two draws ``w0`` (earlier) and ``w1`` with joint probabilities
    ``weight`` (arrays of one length; ``weight`` sums to 1)."""
    e0, r0, o0 = _fields(w0, eps_count)
    e1, r1, o1 = _fields(w1, eps_count)

    def p(mask):
        return float(weight[mask].sum())

    both = e0 & e1
    # d: the random action when exploring, 4 when greedy; a: the action in a row of ties
    d0, d1 = np.where(e0, r0, 4), np.where(e1, r1, 4)
    a0, a1 = np.where(e0, r0, o0), np.where(e1, r1, o1)

    def tv(x0, x1, n):
        joint = np.bincount(x0 * n + x1, weights=weight, minlength=n * n).reshape(n, n)
        indep = np.outer(joint.sum(axis=1), joint.sum(axis=0))
        return float(np.abs(joint - indep).sum() / 2)

    pb = p(both)
    return {
        "explore_given_explore": p(both) / p(e0) if p(e0) else None,
        "explore_given_greedy": p(~e0 & e1) / p(~e0) if p(~e0) else None,
        "same_action_given_both": p(both & (r0 == r1)) / pb if pb else None,
        "earlier_up_given_both": p(both & (r0 == 0)) / pb if pb else None,
        "action_pairs_given_both": int(len(np.unique((r0 * 4 + r1)[both & (weight > 0)]))),
        "tv_decision": tv(d0, d1, 5),
        "tv_tied_row": tv(a0, a1, 4),
    }


def _independent(eps):
    """What each statistic of :func:`_pair_stats` is for independent draws, exploring with
    probability ``eps``."""
    return {"explore_given_explore": eps, "explore_given_greedy": eps,
            "same_action_given_both": 0.25, "earlier_up_given_both": 0.25,
            "action_pairs_given_both": 16, "tv_decision": 0.0, "tv_tied_row": 0.0}


def exact_pairs(lags, params=None):
    """The statistics of draws ``t - lag`` and ``t``, exact over the LFSR's full period
    (the all-zero state, which the LFSR never holds, left out), ``{lag: {...}}``:
    ``explore_given_explore`` P(explore at t | explore at t-lag), ``explore_given_greedy``,
    ``same_action_given_both`` P(same random action | both explore),
    ``earlier_up_given_both`` P(the earlier's random action is 0, up | both explore),
    ``action_pairs_given_both`` how many of the 16 pairs of random actions can occur when
    both explore, ``tv_decision`` the total variation distance of the joint of the two
    decisions (random action, or greedy) from independence, ``tv_tied_row`` the same for
    the actions taken in a row of ties, and ``rank`` the rank of the two draws' bits
    (``2k`` for draws with no linear relation)."""
    p = Params() if params is None else params
    k, eps = p.random_bits, p.epsilon_count
    words = symbolic_draws(max(lags) + 1, k)
    out = {}
    for lag in lags:
        masks = words[0] + words[lag]
        span = _span(masks)
        rank = len(span).bit_length() - 1
        weight = np.full(len(span), float(2 ** (WIDTH - rank)))
        weight[0] -= 1                  # the zero state
        weight /= 2 ** WIDTH - 1
        out[lag] = {**_pair_stats(span & ((1 << k) - 1), span >> k, weight, eps),
                    "rank": rank}
    return out


def exact_triples(window, params=None):
    """The triples of draws ``t - b < t - a < t`` (``b < window``) whose explore decisions
    are not independent, exact over the period: ``[(a, b, P(explore at t | explore at
    t-a and t-b)), ...]``. Explore is then a linear condition only where
    ``epsilon_count`` is a power of two (the top bits of ``u`` zero); otherwise None."""
    p = Params() if params is None else params
    k, eps = p.random_bits, p.epsilon_count
    if eps < 1 or eps & (eps - 1):
        return None
    zero_bits = p.eps_bits - (eps.bit_length() - 1)     # explore: these top bits all 0
    words = symbolic_draws(window, k)
    forms = [w[k - zero_bits:] for w in words]
    out = []
    for b in range(2, window):
        for a in range(1, b):
            pair = _rank(forms[b - a] + forms[b])
            triple = _rank(forms[0] + forms[b - a] + forms[b])
            if triple < 3 * zero_bits:
                out.append((a, b, 2.0 ** (pair - triple)))
    return out


def measured(name, lags, triples, n=STREAM, seed=0, params=None):
    """The statistics of :func:`exact_pairs` (all but ``rank``) and the triples'
    conditional explore frequencies (``{"a,b": P}``), measured over ``n`` draws of the
    source ``name`` from ``seed``."""
    p = Params() if params is None else params
    w = _stream(name, seed, n, p.random_bits)
    eps = p.epsilon_count
    pairs = {}
    for lag in lags:
        weight = np.full(n - lag, 1.0 / (n - lag))
        pairs[lag] = _pair_stats(w[:-lag], w[lag:], weight, eps)
    e = (w >> 4) < eps
    trip = {}
    for a, b in triples:
        given = e[b - a:n - a] & e[:n - b]
        trip[f"{a},{b}"] = float((given & e[b:]).sum() / given.sum()) if given.any() else None
    return {"draws": n, "seed": seed, "pairs": pairs, "triples": trip}


def characterise(params=None, lags=range(1, 33), window=32, n=STREAM):
    """The dependence between draws: :func:`exact_pairs` for ``lags``,
    :func:`exact_triples` within ``window`` draws, and :func:`measured` over ``n`` draws of
    each source (for the lags of :data:`SHOWN_LAGS` among ``lags`` and the triples found).
    Also whether every 8-bit-aligned draw is the XOR of the draws 28 and 31 before it
    (``xor_28_31``, checked on the measured LFSR stream)."""
    p = Params() if params is None else params
    lags = list(lags)
    pairs = exact_pairs(lags, p)
    triples = exact_triples(window, p)
    shown = [lag for lag in SHOWN_LAGS if lag in lags]
    tri = [(a, b) for a, b, _ in triples or []]
    meas = {name: measured(name, shown, tri, n, 0, p) for name in SOURCES}
    w = _stream("lfsr", 0, max(n, 64), p.random_bits)
    return {
        "random_bits": p.random_bits, "epsilon_count": p.epsilon_count,
        "epsilon": p.epsilon_count / (1 << p.eps_bits),
        "independent": _independent(p.epsilon_count / (1 << p.eps_bits)),
        "exact": {str(lag): v for lag, v in pairs.items()},
        "triples": None if triples is None else
        [{"a": a, "b": b, "explore_given_both": v} for a, b, v in triples],
        "measured": {name: {**m, "pairs": {str(lag): v for lag, v in m["pairs"].items()}}
                     for name, m in meas.items()},
        "xor_28_31": bool((w[31:] == w[3:-28] ^ w[:-31]).all()),
    }


# -- the effect on learning ------------------------------------------------------------------

def _job(job, report):
    """One run of a table learner, or a lockstep batch of MMRL runs (``mmrl_batch``), with
    the source named; returns ``[((learner, nc, seed, source), reward, rps), ...]`` and
    tells ``report`` the run-steps done (:func:`model.experiments.run_jobs`)."""
    if job[0] == "mmrl_batch":
        _, pairs, steps, params, name = job
        sources = None if name == "lfsr" else [make_source(name, s) for _, s in pairs]
        worlds = run_batch(pairs, steps, params, sources=sources)
        report(len(pairs) * steps)
        return [(("mmrl", nc, s, name), w.total_reward, 0) for (nc, s), w in zip(pairs, worlds)]
    learner, nc, seed, steps, mode, params, name = job
    r = run(learner, nc, seed, steps, mode, params, source=make_source(name, seed))
    report(steps)
    return [((learner, nc, seed, name), r.total_reward, r.rps_built)]


#: MMRL runs per lockstep batch at most (about 0.1 s a run from 100 on, against 2.4 s alone).
MMRL_BATCH = 100

#: A run that collects less reward than this is counted as caught in a trap (stale values
#: that keep the greedy policy circling; at 20,000 steps a run that learns collects 300 and
#: more).
TRAPPED = 100


def study(learners=ALL_LEARNERS, ncs=FIG4_NC, seeds=20, steps=20000, mode="fixed",
          params=None, workers=None, progress=True, strong="pcg64", first_seed=0):
    """Paired runs, the LFSR against the strong source ``strong``, of every learner at every
    Nc with the ``seeds`` seeds from ``first_seed`` on.

    The table learners run in ``mode`` (one :func:`model.run.run` each), MMRL in float (in
    lockstep batches, :func:`model.mmrl.run_batch`, whose runs are :func:`~model.run.run`'s).
    Runs are spread over ``workers`` processes (default: every core; fork context).
    ``progress`` reports on standard error (:class:`model.experiments.Progress`).

    Returns
    -------
    dict
        ``nc``, ``seeds``, ``first_seed``, ``steps``, ``mode``, ``sources``
        (``["lfsr", strong]``) and ``learners``: per learner its ``mode``, ``reward`` and
        ``rps`` (per source, one list of per-seed values per Nc), ``mean`` (per source, per
        Nc), ``diff`` and ``rps_diff``: ``mean`` and ``ci95`` per Nc of the per-seed
        differences (``strong`` minus LFSR) and ``significant`` (the interval excludes 0),
        ``trapped`` (per source, per Nc: the runs under :data:`TRAPPED` reward) and
        ``trapped_alone`` (per Nc: the seeds trapped with the LFSR only, with ``strong``
        only).
    """
    p = Params() if params is None else params
    if mode == "fixed":
        p.check_fixed()
    check_counts(seeds=seeds, steps=steps, workers=workers)
    if not isinstance(first_seed, int) or isinstance(first_seed, bool) or first_seed < 0:
        raise ParamError(f"first_seed={first_seed!r}: must be an integer, 0 or more")
    seed_list = range(first_seed, first_seed + seeds)
    for nc in ncs:
        check_counts(nc=nc)
    for l in learners:
        if l not in ALL_LEARNERS:
            raise ParamError(f"learner {l!r}: must be one of {', '.join(ALL_LEARNERS)}")
    if strong == "lfsr" or strong not in SOURCES:
        raise ParamError(f"strong source {strong!r}: must be one of "
                         f"{', '.join(s for s in SOURCES if s != 'lfsr')}")
    workers = (os.cpu_count() or 1) if workers is None else workers
    names = ("lfsr", strong)
    modes = {l: "float" if l in SOFTWARE_LEARNERS else mode for l in learners}
    # MMRL's batches first (the longest jobs), then one job per table learner's run
    jobs = []
    if "mmrl" in learners:
        pairs = [(nc, s) for nc in ncs for s in seed_list]
        size = min(MMRL_BATCH, math.ceil(len(pairs) / workers))
        jobs += [("mmrl_batch", pairs[i:i + size], steps, p, name)
                 for name in names for i in range(0, len(pairs), size)]
    jobs += [(l, nc, s, steps, modes[l], p, name) for l in learners if l != "mmrl"
             for nc in ncs for s in seed_list for name in names]
    total = 2 * len(learners) * len(ncs) * seeds
    bar = None
    if progress:
        bar = Progress("random_source", total, intro=(
            f"{total} runs ({', '.join(learners)}; {len(ncs)} Nc x {seeds} seeds x "
            f"{' and '.join(names)}, {steps} steps) on {workers} "
            f"process{'es' if workers > 1 else ''}"))
    out = {key: (reward, rps)
           for key, reward, rps in run_jobs(jobs, workers, steps, bar, job=_job)}

    res = {"nc": list(ncs), "seeds": seeds, "first_seed": first_seed, "steps": steps,
           "mode": mode, "sources": list(names), "learners": {}}
    for l in learners:
        reward = {n: [[out[(l, nc, s, n)][0] for s in seed_list] for nc in ncs]
                  for n in names}
        rps = {n: [[out[(l, nc, s, n)][1] for s in seed_list] for nc in ncs]
               for n in names}
        res["learners"][l] = {
            "mode": modes[l], "reward": reward, "rps": rps,
            "mean": {n: [statistics.mean(v) for v in reward[n]] for n in names},
            "diff": _paired(reward[strong], reward["lfsr"]),
            "rps_diff": _paired(rps[strong], rps["lfsr"]),
            "trapped": {n: [sum(r < TRAPPED for r in v) for v in reward[n]] for n in names},
            "trapped_alone": [[sum(a < TRAPPED <= b for a, b in zip(u, v)),
                               sum(b < TRAPPED <= a for a, b in zip(u, v))]
                              for u, v in zip(reward["lfsr"], reward[strong])],
        }
    return res


def _paired(a, b):
    """Per Nc, the mean of the per-seed differences ``a - b``, its 95% interval and
    whether the interval excludes 0."""
    diffs = [[x - y for x, y in zip(u, v)] for u, v in zip(a, b)]
    mean = [statistics.mean(d) for d in diffs]
    half = [ci95(d) for d in diffs]
    return {"mean": mean, "ci95": half,
            "significant": [abs(m) > h for m, h in zip(mean, half)]}


# -- outputs -----------------------------------------------------------------------------

SHORT = {"q": "Q-learning", "ppc": "PPC", "rp": "RP system", "mmrl": "MMRL"}


def _cell(mean, half, sig, digits=0):
    mean = mean if round(mean, digits) else 0.0         # no "-0"
    text = f"{mean:+.{digits}f} ± {half:.{digits}f}"
    return f"**{text}**" if sig else text


def paired_rows(res, bold=True):
    """The paired table: a header and one row per learner (reward) and per learner with RPs
    (RPs built), each cell ``mean ± interval`` (bold where significant if ``bold``)."""
    header = ["strong − LFSR"] + [str(nc) for nc in res["nc"]]
    rows = []
    for l, v in res["learners"].items():
        d = v["diff"]
        rows.append([f"{SHORT.get(l, l)} ({v['mode']}), reward"] +
                    [_cell(m, h, s and bold) for m, h, s in
                     zip(d["mean"], d["ci95"], d["significant"])])
    for l, v in res["learners"].items():
        if any(any(x) for n in res["sources"] for x in v["rps"][n]):
            d = v["rps_diff"]
            rows.append([f"{SHORT.get(l, l)}, RPs built"] +
                        [_cell(m, h, s and bold, 2) for m, h, s in
                         zip(d["mean"], d["ci95"], d["significant"])])
    return header, rows


def _verdict(res):
    """A sentence: how many of the paired intervals exclude 0, and which."""
    cells = [(l, nc, what) for l, v in res["learners"].items()
             for what in ("diff", "rps_diff") for i, nc in enumerate(res["nc"])
             if v[what]["significant"][i]]
    n = sum(len(res["nc"]) for _ in res["learners"]) * 2
    if not cells:
        return (f"None of the {n} paired intervals (reward and RPs built, every learner "
                f"and Nc) excludes 0.")
    which = ", ".join(f"{SHORT.get(l, l)} {'RPs' if w == 'rps_diff' else 'reward'} at "
                      f"Nc = {nc}" for l, nc, w in cells)
    return (f"{len(cells)} of the {n} paired intervals exclude 0 ({which}); at 95% about "
            f"{n * 0.05:.1f} would by chance.")


def _fmt(x, digits=4):
    return "—" if x is None else (f"{x}" if isinstance(x, int) else f"{x:.{digits}f}")


def markdown(data):
    """``random_source.md``: the characterisation and the paired table, short."""
    c, res, run_ = data["characterisation"], data["study"], data["run"]
    ind = c["independent"]
    n, eps = c["measured"]["lfsr"]["draws"], c["epsilon"]
    lines = [
        "# The random source: the LFSR's 8-bit draw against PCG64", "",
        f"{run_['date']}; `{data['manifest']['command']}`; {run_['workers']} "
        f"worker{'s' if run_['workers'] > 1 else ''}, "
        f"{run_['elapsed_s']:.0f} s; load average (1 min) {run_['load_before'][0]:.2f} "
        f"before, {run_['load_after'][0]:.2f} after, {run_['cpus']} CPUs.", "",
        f"## The draws ({c['random_bits']} bits, epsilon = {c['epsilon']:g})", "",
        f"Every draw is the XOR of the draws 28 and 31 before it: "
        f"{'yes' if c['xor_28_31'] else 'no'}.", "",
        "Draws t − lag and t: exact over the LFSR's period; measured over "
        f"{n:,} draws of each source (the measured frequencies' standard errors, for "
        f"independent draws: {math.sqrt((1 - eps) / n):.4f} for the explore frequency, "
        f"{math.sqrt(0.1875 / n) / eps:.4f} for the action frequencies given both "
        "explore).", "",
    ]
    # no "|" in the labels: it would split a Markdown table's cell
    stats = [("explore_given_explore", "P(explore at t, given explore at t − lag)"),
             ("same_action_given_both", "P(same random action, given both explore)"),
             ("earlier_up_given_both", "P(the earlier's random action is up, given both "
              "explore)"),
             ("action_pairs_given_both", "random-action pairs possible when both explore"),
             ("tv_decision", "the two decisions' distance from independence (total "
              "variation)")]
    shown = [str(lag) for lag in SHOWN_LAGS if str(lag) in c["exact"]]
    header = ["statistic", "independent"] + [f"lag {lag}: exact / LFSR / PCG64"
                                            for lag in shown]
    lines += ["| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    for key, label in stats:
        cells = [label, _fmt(ind[key])]
        for lag in shown:
            ex = c["exact"][lag][key]
            ms = [c["measured"][n]["pairs"].get(lag, {}).get(key) for n in SOURCES]
            cells.append(" / ".join([_fmt(ex)] + [_fmt(m) for m in ms]) if key in (
                "explore_given_explore", "same_action_given_both", "earlier_up_given_both")
                else _fmt(ex))
        lines.append("| " + " | ".join(cells) + " |")
    dep = [lag for lag, v in c["exact"].items() if v["rank"] < 2 * c["random_bits"]]
    lines += ["", f"Lags (1 to {max(int(x) for x in c['exact'])}) whose two draws carry a "
              f"linear relation: {', '.join(dep) or 'none'}."]
    if c["triples"]:
        lines += ["", f"Triples of draws t − b, t − a, t whose explore decisions are not "
                  f"independent (b < {max(t['b'] for t in c['triples']) + 1}): "
                  "P(explore at t | explore at both others), exact / LFSR / PCG64 "
                  f"(independent: {ind['explore_given_explore']:.4f}):", ""]
        for t in c["triples"]:
            key = f"{t['a']},{t['b']}"
            ms = [c["measured"][n]["triples"].get(key) for n in SOURCES]
            lines.append(f"- a = {t['a']}, b = {t['b']}: {_fmt(t['explore_given_both'])} / "
                         + " / ".join(_fmt(m) for m in ms))
    header, rows = paired_rows(res)
    last = res["first_seed"] + res["seeds"] - 1
    lines += ["", f"## Paired runs ({res['seeds']} seeds, {res['first_seed']} to {last}, "
              f"{res['steps']:,} steps)", "",
              "Per learner and Nc, mean ± 95% interval (Student's t) of the seed-by-seed "
              "difference, PCG64 minus LFSR, of total reward (and of RPs built); bold where "
              "the interval excludes 0. A seed gives both runs the same maze schedule.", "",
              "| " + " | ".join(header) + " |", "|---" + "|---:" * (len(header) - 1) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    lines += ["", _verdict(res), "",
              f"Runs under {TRAPPED} reward (caught in a trap), LFSR / PCG64, and in "
              "brackets the seeds trapped with one source only (LFSR only / PCG64 only):", "",
              "| trapped runs | " + " | ".join(str(nc) for nc in res["nc"]) + " |",
              "|---" + "|---:" * len(res["nc"]) + "|"]
    for l, v in res["learners"].items():
        t = v["trapped"]
        lines.append(f"| {SHORT.get(l, l)} | " + " | ".join(
            f"{a} / {b} ({x} / {y})" for a, b, (x, y) in
            zip(t["lfsr"], t[res["sources"][1]], v["trapped_alone"])) + " |")
    lines.append("")
    return "\n".join(lines)


def _print_summary(data, out=None):
    """The characterisation's main figures and the paired table, on ``out`` (standard
    output)."""
    out = sys.stdout if out is None else out
    c = data["characterisation"]
    print(f"draws of {c['random_bits']} bits: w[t] = w[t-28] ^ w[t-31] for every draw: "
          f"{'yes' if c['xor_28_31'] else 'no'}", file=out)
    for lag in SHOWN_LAGS:
        v = c["exact"].get(str(lag))
        if v:
            print(f"lag {lag}: P(explore | explore) {v['explore_given_explore']:.4f}, "
                  f"P(same action | both explore) {v['same_action_given_both']:.4f}, "
                  f"P(earlier up | both explore) {v['earlier_up_given_both']:.4f}", file=out)
    header, rows = paired_rows(data["study"], bold=False)
    widths = [max(len(r[i]) for r in [header] + rows) for i in range(len(header))]
    for r in [header] + rows:
        print("  ".join(f"{x:<{w}}" if i == 0 else f"{x:>{w}}"
                        for i, (x, w) in enumerate(zip(r, widths))).rstrip(), file=out)
    print(_verdict(data["study"]), file=out)


def _seeds(text):
    value = positive(text)
    if value < 2:
        raise argparse.ArgumentTypeError(f"{text!r}: an interval needs at least 2 seeds")
    return value


def _learners(text):
    names = [x for x in text.split(",") if x]
    bad = [x for x in names if x not in ALL_LEARNERS]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"{text!r}: give a comma-separated list of "
                                         f"{', '.join(ALL_LEARNERS)}")
    return names


def build_parser():
    ncs = " ".join(str(n) for n in FIG4_NC)
    p = Parser(prog="python -m model.random_source", description=(
        "The learner's random source examined: how the LFSR's draws depend on each other "
        "(exact and measured), then paired runs of every learner with the LFSR and with "
        "PCG64 (same seeds, same maze schedules): the mean difference of total reward and "
        "of RPs built, with its 95% interval. Writes random_source.json and "
        "random_source.md into --out."))
    p.add_argument("--seeds", type=_seeds, default=20, help="seeds per learner and Nc [20]")
    p.add_argument("--first-seed", type=natural, default=0,
                   help="the first seed; the runs take --seeds seeds from it [0]")
    p.add_argument("--steps", type=positive, default=20000, help="steps of each run [20000]")
    p.add_argument("--nc", type=positive, nargs="+", default=list(FIG4_NC),
                   help=f"the Nc to run [{ncs}]")
    p.add_argument("--learners", type=_learners, default=list(ALL_LEARNERS),
                   help=f"comma-separated [{','.join(ALL_LEARNERS)}]")
    p.add_argument("--workers", type=positive, default=None,
                   help="processes [every core]")
    p.add_argument("--out", default=os.path.join("build", "figures"),
                   help="output folder [build/figures]")
    return p


def main(argv=None):
    """The command line; returns the exit code (2 for bad input, with one ``error:`` line)."""
    args = build_parser().parse_args(argv)
    try:
        check_writable(args.out, folder=True)
        params = Params()
        start, load_before = time.monotonic(), os.getloadavg()
        date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        c = characterise(params)
        res = study(args.learners, args.nc, args.seeds, args.steps, "fixed", params,
                    args.workers, first_seed=args.first_seed)
        workers = args.workers or os.cpu_count() or 1
        data = {"characterisation": c, "study": res,
                "run": {"date": date, "elapsed_s": time.monotonic() - start,
                        "workers": workers, "cpus": os.cpu_count(),
                        "load_before": list(load_before), "load_after": list(os.getloadavg())},
                "manifest": manifest(params)}
        paths = [os.path.join(args.out, f) for f in ("random_source.json", "random_source.md")]
        write_atomic(paths[0], json.dumps(data, indent=1) + "\n")
        write_atomic(paths[1], markdown(data))
        _print_summary(data)
        print(f"wrote {paths[0]} and {paths[1]}")
    except (ParamError, OutputError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"error: {e.filename or 'output'}: {e.strerror}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
