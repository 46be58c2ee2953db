"""The dependence between the LFSR's draws (:func:`characterise`), exactly and measured.

Every draw bit is a linear function of the LFSR's 31 state bits, so the joint distribution
of any two draws is uniform on a subspace, which is enumerated: exact over the full period
(:func:`exact_pairs`, :func:`exact_triples`). Beside it, frequencies measured over a long
stream of the LFSR and of a strong generator (:func:`measured`).
"""

import numpy as np

from model.lfsr import TAP, WIDTH, Lfsr, seed_state
from model.params import Params

from .sources import SOURCES, make_source

__all__ = ["STREAM", "SHOWN_LAGS", "symbolic_draws", "exact_pairs", "exact_triples",
           "measured", "characterise"]

#: Draws in the measured streams of :func:`characterise`.
STREAM = 1_000_000

#: Lags the characterisation is shown for in the Markdown (the JSON has every lag).
SHOWN_LAGS = (3, 4, 5, 7)


def _stream(name, seed, n, k):
    """``n`` draws of ``k`` bits from the source ``name`` of ``seed``, as an int64 array."""
    src = Lfsr(seed_state(seed)) if name == "lfsr" else make_source(name, seed)
    draw = src.draw
    return np.array([draw(k) for _ in range(n)], dtype=np.int64)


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
