"""What moves a claim across maze sets (:mod:`model.studies.mazes_study`): the factors'
effects, from a linear model, and the measured features' correlations.

The factors are drawn independently per set (:mod:`model.mazeset.factors`), so the
coefficients of one least-squares fit of an outcome on every factor's levels (each against
its reference level, the first) are the factors' effects, each with a 95% interval from
the heteroskedasticity-robust (HC1) standard error. An outcome that is 0 or 1 (a claim
holds) makes it a linear probability model: an effect is then a change in the chance
that the claim holds. The features are measured, not drawn, and move together, so they
get correlations only (Pearson's r, Fisher's interval).
"""

import math

import numpy as np

from .sweep import t95

__all__ = ["factor_effects", "correlations"]


def _design(factors, levels):
    """The design matrix (an intercept, then a 0/1 column per level that is not its
    factor's first) and the columns' names ``(factor, level)``."""
    names = [(f, v) for f, vs in levels.items() for v in vs[1:]]
    x = np.array([[1.0] + [float(row[f] == v) for f, v in names] for row in factors])
    return x, names


def _fit(x, y):
    """Least squares of ``y`` on ``x``: the coefficients and their HC1 standard errors
    (NaN when the fit has no degrees of freedom left or a column is constant)."""
    n, k = x.shape
    if n == 0:
        return np.zeros(k), np.full(k, math.nan)
    coef, *_ = np.linalg.lstsq(x, y, rcond=None)
    if n <= k or np.linalg.matrix_rank(x) < k:
        return coef, np.full(k, math.nan)
    bread = np.linalg.inv(x.T @ x)
    resid = y - x @ coef
    meat = (x * resid[:, None] ** 2).T @ x
    cov = bread @ meat @ bread * n / (n - k)
    return coef, np.sqrt(np.diag(cov))


def factor_effects(factors, values, levels):
    """Each outcome's effects of the factors.

    Parameters
    ----------
    factors : list of dict
        Each set's ``{factor: level}``.
    values : dict
        ``{outcome: [value per set]}``; a set whose value is None (a learner that never met
        the mazes the outcome is of) is left out of that outcome's fit.
    levels : dict
        ``{factor: levels}``, the first of each the reference.

    Returns
    -------
    dict
        ``{outcome: {"intercept": float, "constant": bool, "terms": [{"factor", "level",
        "effect", "low", "high"}]}}`` (``low``, ``high`` None where the interval cannot be
        had: too few sets, or an outcome the same in every set, ``constant``, which no
        factor moves as far as these sets show).
    """
    x_all, names = _design(factors, levels)
    out = {}
    for outcome, ys in values.items():
        kept = [i for i, y in enumerate(ys) if y is not None]
        x, ys = x_all[kept], [ys[i] for i in kept]
        t = t95(max(1, len(ys) - x.shape[1]))
        constant = len(set(ys)) <= 1
        coef, se = _fit(x, np.array(ys, dtype=float))
        if constant:
            se = np.full(len(coef), math.nan)
        terms = []
        for (f, v), b, s in zip(names, coef[1:], se[1:]):
            ok = not math.isnan(s)
            terms.append({"factor": f, "level": v, "effect": float(b),
                          "low": float(b - t * s) if ok else None,
                          "high": float(b + t * s) if ok else None})
        out[outcome] = {"intercept": float(coef[0]), "constant": constant, "n": len(ys),
                        "terms": terms}
    return out


def _pearson(a, b):
    """Pearson's r of two lists and its 95% interval (Fisher's z), the pairs with a None
    left out; None for fewer than 4 pairs or a constant list."""
    pairs = [(x, y) for x, y in zip(a, b) if x is not None and y is not None]
    a, b = (np.array([p[i] for p in pairs], dtype=float) for i in (0, 1))
    if len(a) < 4 or a.std() == 0 or b.std() == 0:
        return None
    r = float(np.corrcoef(a, b)[0, 1])
    z, half = math.atanh(max(-0.999999, min(0.999999, r))), 1.959964 / math.sqrt(len(a) - 3)
    return {"r": r, "low": math.tanh(z - half), "high": math.tanh(z + half)}


def correlations(features, values):
    """``{outcome: {feature: {"r", "low", "high"} or None}}`` over the sets."""
    names = list(features[0]) if features else []
    return {outcome: {f: _pearson([row[f] for row in features], ys) for f in names}
            for outcome, ys in values.items()}
