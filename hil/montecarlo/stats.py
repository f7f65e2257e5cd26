"""Interval estimates of a campaign: Wilson score intervals for a pass rate, Newcombe's
interval for the difference of two paired pass rates, a t interval for a paired mean
difference, and the Spearman ranking of drawn parameters against a failure. Pure functions
on arrays (scipy for the t quantile and the rank correlation)."""

from __future__ import annotations

import math
import warnings

import numpy as np

Z95 = 1.959963984540054


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float, float]:
    """(p, lo, hi): k successes in n trials, Wilson's score interval (Wilson 1927)."""
    if n <= 0:
        return math.nan, 0.0, 1.0
    p = k / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    # the interval holds p; rounding must not put p outside it (k = 0: centre - half ~ 1e-17)
    return p, min(p, max(0.0, centre - half)), max(p, min(1.0, centre + half))


def paired_rate_difference(base: np.ndarray, alt: np.ndarray,
                           z: float = Z95) -> tuple[float, float, float]:
    """(d, lo, hi) of d = P(alt passes) - P(base passes) from paired booleans: Newcombe's
    (1998) hybrid score interval, method 10 (Wilson intervals of the marginals and the phi
    correlation of the pairs)."""
    base, alt = np.asarray(base, bool), np.asarray(alt, bool)
    n = len(base)
    if n == 0:
        return math.nan, -1.0, 1.0
    a = int(np.sum(base & alt))
    b = int(np.sum(base & ~alt))
    c = int(np.sum(~base & alt))
    d = n - a - b - c
    p1, l1, u1 = wilson(a + b, n, z)
    p2, l2, u2 = wilson(a + c, n, z)
    den = (a + b) * (c + d) * (a + c) * (b + d)
    phi = (a * d - b * c) / math.sqrt(den) if den > 0 else 0.0
    diff = p2 - p1
    lo = math.sqrt(max(0.0, (p2 - l2) ** 2 - 2 * phi * (p2 - l2) * (u1 - p1) + (u1 - p1) ** 2))
    hi = math.sqrt(max(0.0, (u2 - p2) ** 2 - 2 * phi * (u2 - p2) * (p1 - l1) + (p1 - l1) ** 2))
    return diff, max(-1.0, diff - lo), min(1.0, diff + hi)


def paired_mean_difference(base: np.ndarray, alt: np.ndarray) -> tuple[float, float, float]:
    """(mean of alt - base, lo, hi): a 95 % t interval over the finite pairs."""
    from scipy import stats

    dif = np.asarray(alt, float) - np.asarray(base, float)
    dif = dif[np.isfinite(dif)]
    n = len(dif)
    if n == 0:
        return math.nan, math.nan, math.nan
    m = float(np.mean(dif))
    if n == 1:
        return m, -math.inf, math.inf
    h = float(stats.t.ppf(0.975, n - 1) * np.std(dif, ddof=1) / math.sqrt(n))
    return m, m - h, m + h


def spearman_ranking(draws: dict[str, np.ndarray], failed: np.ndarray,
                     ) -> list[tuple[str, float, float]]:
    """[(name, rho, p)] of every drawn parameter that varies, by |Spearman rho| against the
    failure indicator (1 = failed), largest first; empty when nothing or everything failed."""
    from scipy import stats

    failed = np.asarray(failed, float)
    if failed.min(initial=0.0) == failed.max(initial=0.0):
        return []
    out = []
    for name, x in draws.items():
        x = np.asarray(x, float)
        if len(x) != len(failed) or not np.all(np.isfinite(x)) or np.ptp(x) == 0.0:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a constant rank vector: no rho, skipped below
            res = stats.spearmanr(x, failed)
        rho, p = float(res.statistic), float(res.pvalue)
        if math.isfinite(rho):
            out.append((name, rho, p))
    return sorted(out, key=lambda t: -abs(t[1]))
