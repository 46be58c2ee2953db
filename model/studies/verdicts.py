"""The verdict rule of the paper's claims (:mod:`model.studies.claims`).

A claim holds if its 95% interval lies entirely on the claimed side of its boundary, is
refuted if it lies entirely on the other side, and is not significant if it contains the
boundary (:func:`verdict`). A claim made "at every Nc" (or "for every maze") is the
conjunction of its parts (:func:`combine`).
"""

import math

__all__ = ["HOLDS", "REFUTED", "NOT_SIGNIFICANT", "VERDICTS", "Z95", "verdict", "combine",
           "interval_part", "wilson"]

HOLDS, REFUTED, NOT_SIGNIFICANT = "holds", "refuted", "not significant"
VERDICTS = (HOLDS, REFUTED, NOT_SIGNIFICANT)

#: Two-sided 95% quantile of the normal distribution (Wilson's interval).
Z95 = 1.959964


def verdict(low, high, bound=0.0, above=True):
    """The verdict on "the quantity is above ``bound``" (below, without ``above``) from its
    95% interval ``[low, high]``.

    Returns
    -------
    str
        ``"holds"`` if the interval lies entirely on the claimed side of ``bound``,
        ``"refuted"`` if entirely on the other side, ``"not significant"`` if it contains
        ``bound`` (an interval that ends exactly on it contains it).
    """
    if low > high:
        raise ValueError(f"interval [{low}, {high}]: low above high")
    if not above:
        low, high, bound = -high, -low, -bound
    if low > bound:
        return HOLDS
    if high < bound:
        return REFUTED
    return NOT_SIGNIFICANT


def combine(verdicts):
    """The verdict on a conjunction ("at every Nc") from its parts' verdicts: ``"holds"``
    if every part holds, ``"refuted"`` if any part is refuted, else ``"not significant"``."""
    verdicts = list(verdicts)
    if not verdicts:
        raise ValueError("a claim needs at least one part")
    for v in verdicts:
        if v not in VERDICTS:
            raise ValueError(f"{v!r} is not a verdict")
    if REFUTED in verdicts:
        return REFUTED
    if all(v == HOLDS for v in verdicts):
        return HOLDS
    return NOT_SIGNIFICANT


def interval_part(mean, half, n, bound=0.0, above=True):
    """One part of a claim on a mean: ``mean`` with 95% half-width ``half`` over ``n``
    seeds, judged against ``bound`` (:func:`verdict`)."""
    low, high = mean - half, mean + half
    return {"mean": mean, "ci95": half, "low": low, "high": high, "n": n,
            "verdict": verdict(low, high, bound, above)}


def wilson(k, n, z=Z95):
    """Wilson's score interval ``(low, high)`` of a proportion, ``k`` of ``n``; ``(0, 1)``
    with no observation."""
    if not 0 <= k <= n:
        raise ValueError(f"{k} of {n}: not a proportion")
    if n == 0:
        return 0.0, 1.0
    p = k / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)
