"""Aggregate statistics over training seeds (Agarwal et al., "Deep RL at the edge of the
statistical precipice", NeurIPS 2021, and its ``rliable`` package).

Scores are arranged as a matrix ``(runs, tasks)``: one row per seed, one column per task (a
sweep over one env has one column). :func:`aggregate` gives the mean and the interquartile
mean (IQM: the mean of the middle 50% of all scores, ``scipy.stats.trim_mean(x, 0.25)``) with
95% stratified-bootstrap confidence intervals (percentile method: runs are resampled with
replacement within each task). With ``rliable`` installed its estimators are used
(``rliable.library.get_interval_estimates``, ``rliable.metrics.aggregate_iqm``); otherwise
the same estimators implemented here (tested against rliable and against the normal
approximation of the mean's interval). :func:`performance_profile` gives the fraction of runs
with a score above each threshold, with its bootstrap band.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Aggregate", "aggregate", "iqm", "performance_profile", "stratified_bootstrap_ci"]


def iqm(scores) -> float:
    """Interquartile mean of every entry of ``scores`` (25% trimmed from each end)."""
    from scipy.stats import trim_mean

    return float(trim_mean(np.asarray(scores, dtype=float), proportiontocut=0.25, axis=None))


def _mean(scores) -> float:
    return float(np.mean(scores))


def stratified_bootstrap_ci(scores, func, reps: int = 2000, size: float = 0.95, seed: int = 0):
    """Percentile confidence interval ``(lo, hi)`` of ``func(scores)`` for a ``(runs, tasks)``
    matrix: each bootstrap sample draws ``runs`` rows with replacement independently per
    task column (rliable's ``StratifiedBootstrap`` without task bootstrap)."""
    x = np.asarray(scores, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    runs, tasks = x.shape
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, runs, size=(reps, runs, tasks))
    cols = np.arange(tasks)[None, None, :]
    samples = x[idx, cols]
    vals = np.array([func(s) for s in samples])
    alpha = 100 * (1 - size) / 2
    lo, hi = np.percentile(vals, [alpha, 100 - alpha])
    return float(lo), float(hi)


def _rliable():
    try:
        from rliable import library, metrics
    except Exception:  # noqa: BLE001 - absent, or broken by its pins (arch 7.2 needs pandas < 3)
        return None
    return library, metrics


class Aggregate(dict):
    """``{"n", "mean", "mean_ci", "iqm", "iqm_ci", "estimator"}`` of one metric."""


def aggregate(scores, reps: int = 2000, seed: int = 0, use_rliable: bool | None = None):
    """Mean and IQM of ``scores`` (``(runs,)`` or ``(runs, tasks)``; NaN entries dropped, per
    column) with 95% stratified-bootstrap intervals. ``use_rliable``: None uses rliable when
    installed."""
    x = np.asarray(scores, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    keep = np.isfinite(x).all(axis=1)
    x = x[keep]
    out = Aggregate(n=int(x.shape[0]), estimator="none")
    if x.shape[0] == 0:
        out.update(mean=math.nan, mean_ci=[math.nan, math.nan], iqm=math.nan,
                   iqm_ci=[math.nan, math.nan])
        return out
    lib = _rliable() if use_rliable in (None, True) else None
    if use_rliable and lib is None:
        raise ValueError("rliable is not installed or does not import; install the tune extra: "
                         'pip install -e ".[tune]"')
    if lib is not None and x.shape[0] > 1:
        library, metrics = lib

        def func(s):
            return np.array([metrics.aggregate_mean(s), metrics.aggregate_iqm(s)])

        import warnings

        with warnings.catch_warnings():  # arch's random_state deprecation
            warnings.simplefilter("ignore", FutureWarning)
            point, ci = library.get_interval_estimates(
                {"m": x}, func, reps=reps, random_state=np.random.RandomState(seed)
            )
        out.update(mean=float(point["m"][0]), iqm=float(point["m"][1]),
                   mean_ci=[float(ci["m"][0, 0]), float(ci["m"][1, 0])],
                   iqm_ci=[float(ci["m"][0, 1]), float(ci["m"][1, 1])], estimator="rliable")
        return out
    out.update(
        mean=_mean(x), iqm=iqm(x),
        mean_ci=list(stratified_bootstrap_ci(x, _mean, reps, seed=seed)),
        iqm_ci=list(stratified_bootstrap_ci(x, iqm, reps, seed=seed)),
        estimator="rodsleeve",
    )
    return out


def performance_profile(scores, taus, reps: int = 2000, seed: int = 0, lower_is_better=False):
    """``(profile, lo, hi)`` at each threshold of ``taus``: the fraction of runs with a score
    above tau (``lower_is_better``: at or below tau), and its 95% stratified-bootstrap band.
    NaN scores count as never above (or below) any threshold."""
    x = np.asarray(scores, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    taus = np.asarray(taus, dtype=float)

    def prof(s):
        with np.errstate(invalid="ignore"):
            hit = (s[..., None] <= taus) if lower_is_better else (s[..., None] > taus)
        return hit.reshape(-1, len(taus)).mean(axis=0)

    point = prof(x)
    runs, tasks = x.shape
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, runs, size=(reps, runs, tasks))
    samples = x[idx, np.arange(tasks)[None, None, :]]
    vals = np.array([prof(s) for s in samples])
    lo, hi = np.percentile(vals, [2.5, 97.5], axis=0)
    return point, lo, hi
