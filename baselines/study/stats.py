"""The statistics of the comparison, on plain arrays: no database, no plotting.

=====================================  ==============================================
question                               method
=====================================  ==============================================
framework A vs B on one robot          two-sided Mann–Whitney U over repetitions
                                       (``scipy.stats.mannwhitneyu``); the p-values of a
                                       table Holm-corrected together (:func:`holm`)
all frameworks over robots             Friedman test over the per-robot efficacies
                                       (``scipy.stats.friedmanchisquare``), then mean
                                       ranks (1 = best) and the Nemenyi critical
                                       difference (:func:`nemenyi_critical_difference`)
aggregate performance                  interquartile mean of min-max normalised scores
                                       with stratified bootstrap 95% intervals, as
                                       rliable does it (:func:`iqm_interval`)
probability of improvement P(X > Y)    per robot the Mann–Whitney probability
                                       U / (n m), averaged over robots, with the same
                                       bootstrap (:func:`probability_of_improvement`)
efficiency                             first evaluation at which a mean best-so-far curve
                                       reaches a level (:func:`evaluations_to_reach`)
=====================================  ==============================================

Normalised score (:func:`normalise`): per robot, ``(x - lo) / (hi - lo)`` with ``lo`` and
``hi`` the lowest and highest final best fitness of any run of any framework on that
robot, so every robot spans [0, 1] and weighs the same; a robot whose runs all score the
same gets 0. Stratified bootstrap: each resample draws, for every robot and framework
independently, as many repetitions as there are, with replacement; the interval is the
2.5 and 97.5 percentiles of the statistic over the resamples.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import stats

__all__ = [
    "best_so_far",
    "evaluations_to_reach",
    "friedman",
    "holm",
    "iqm",
    "iqm_interval",
    "mann_whitney",
    "mann_whitney_rows",
    "mean_ranks",
    "nemenyi_critical_difference",
    "normalise",
    "probability_of_improvement",
]


def best_so_far(fitness: np.ndarray) -> np.ndarray:
    """The running maximum along the last axis (evaluations)."""
    return np.maximum.accumulate(np.asarray(fitness, dtype=float), axis=-1)


def holm(pvalues: Sequence[float] | np.ndarray) -> np.ndarray:
    """Holm–Bonferroni adjusted p-values, in the order given; on a 2-D array, each row is
    its own family."""
    p = np.asarray(pvalues, dtype=float)
    m = p.shape[-1]
    order = np.argsort(p, axis=-1)
    ranked = np.take_along_axis(p, order, axis=-1)
    adjusted = np.minimum(1.0, np.maximum.accumulate((m - np.arange(m)) * ranked, axis=-1))
    out = np.empty_like(p)
    np.put_along_axis(out, order, adjusted, axis=-1)
    return out


def mann_whitney(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Mann–Whitney U of ``x`` and its two-sided p-value (U = nm/2, p = 1 if all are equal)."""
    u, p = mann_whitney_rows(np.asarray(x, float)[None], np.asarray(y, float)[None])
    return float(u[0]), float(p[0])


def mann_whitney_rows(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`mann_whitney` of each row of x (k, n) against the same row of y (k, m).

    ``scipy.stats.mannwhitneyu`` picks its method once for a whole batch (asymptotic if
    any row has ties), so the rows with ties and those without go to it apart: each row
    gets the p a call on that row alone gives (exact for small samples without ties).
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    pooled = np.sort(np.concatenate([x, y], axis=1), axis=1)
    tied = (np.diff(pooled, axis=1) == 0).any(axis=1)
    equal = pooled[:, 0] == pooled[:, -1]
    u = np.full(len(x), x.shape[1] * y.shape[1] / 2.0)
    p = np.ones(len(x))
    for rows in (~tied, tied & ~equal):
        if rows.any():
            result = stats.mannwhitneyu(x[rows], y[rows], alternative="two-sided", axis=1)
            u[rows], p[rows] = result.statistic, result.pvalue
    return u, p


def mean_ranks(scores: np.ndarray) -> np.ndarray:
    """Mean rank of each column over the rows of (blocks, treatments); 1 = highest score."""
    return stats.rankdata(-np.asarray(scores, float), axis=1).mean(axis=0)


def nemenyi_critical_difference(k: int, n: int, alpha: float = 0.05) -> float:
    """Demšar's Nemenyi critical difference of mean ranks: k treatments, n blocks."""
    q = stats.studentized_range.ppf(1 - alpha, k, np.inf) / np.sqrt(2)
    return float(q * np.sqrt(k * (k + 1) / (6.0 * n)))


def friedman(scores: np.ndarray) -> tuple[float, float]:
    """Friedman's chi-square and p over (blocks, treatments); needs 3+ treatments, 2+ blocks."""
    scores = np.asarray(scores, float)
    result = stats.friedmanchisquare(*scores.T)
    return float(result.statistic), float(result.pvalue)


def iqm(scores: np.ndarray, axis: int = -1) -> np.ndarray:
    """Interquartile mean: the mean of the middle 50% (``trim_mean(x, 0.25)``)."""
    return stats.trim_mean(scores, 0.25, axis=axis)


def normalise(final: dict[str, list[np.ndarray]]) -> dict[str, list[np.ndarray]]:
    """Per-robot min-max normalisation across frameworks (module docstring).

    Args:
        final: framework -> one array of final best fitness per robot (same robot order).
    """
    robots = len(next(iter(final.values())))
    out: dict[str, list[np.ndarray]] = {name: [] for name in final}
    for r in range(robots):
        pooled = np.concatenate([final[name][r] for name in final])
        lo, span = pooled.min(), np.ptp(pooled)
        for name in final:
            values = np.asarray(final[name][r], float)
            out[name].append((values - lo) / span if span > 0 else np.zeros_like(values))
    return out


def _resample(strata: list[np.ndarray], n_boot: int, rng: np.random.Generator) -> list[np.ndarray]:
    """(n_boot, n_r) resamples of each stratum, drawn with replacement."""
    return [s[rng.integers(0, len(s), size=(n_boot, len(s)))] for s in strata]


def iqm_interval(
    strata: list[np.ndarray], n_boot: int = 2000, rng: np.random.Generator | None = None
) -> tuple[float, float, float]:
    """IQM of the pooled strata (one per robot) and its stratified bootstrap 95% interval."""
    rng = rng or np.random.default_rng(0)
    point = float(iqm(np.concatenate(strata)))
    boot = iqm(np.concatenate(_resample(strata, n_boot, rng), axis=1), axis=1)
    low, high = np.percentile(boot, [2.5, 97.5])
    return point, float(low), float(high)


def _prob_greater(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X > Y) + P(X = Y) / 2 over the last axes of x (..., n) and y (..., m): U / (n m)."""
    diff = x[..., :, None] - y[..., None, :]
    return (diff > 0).mean(axis=(-2, -1)) + 0.5 * (diff == 0).mean(axis=(-2, -1))


def probability_of_improvement(
    x: list[np.ndarray],
    y: list[np.ndarray],
    n_boot: int = 2000,
    rng: np.random.Generator | None = None,
) -> tuple[float, float, float]:
    """P(X > Y) averaged over robots, with its stratified bootstrap 95% interval.

    Args:
        x, y: one array per robot (same order) of the two frameworks' scores.
    """
    rng = rng or np.random.default_rng(0)
    point = float(np.mean([_prob_greater(a, b) for a, b in zip(x, y)]))
    bx, by = _resample(x, n_boot, rng), _resample(y, n_boot, rng)
    boot = np.mean([_prob_greater(a, b) for a, b in zip(bx, by)], axis=0)
    low, high = np.percentile(boot, [2.5, 97.5])
    return point, float(low), float(high)


def evaluations_to_reach(curve: np.ndarray, level: float) -> int | None:
    """The first evaluation (counted from 1) at which ``curve`` reaches ``level``, or None."""
    hits = np.flatnonzero(np.asarray(curve) >= level)
    return int(hits[0]) + 1 if hits.size else None
