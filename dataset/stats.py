"""Feature statistics in LeRobot's layout (min, max, mean, std, count, q01…q99), computed exactly and
deterministically with numpy (same input -> same bits; no histograms, no random sampling).

NaN values (e.g. ``privileged.trial_slip_m`` where the oracle ran no trial) are left out of every statistic
except ``count``, which counts frames as LeRobot does; a statistic with no finite input is NaN (``null`` in
``meta/stats.json``).
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pyarrow as pa

__all__ = ["QUANTILES", "STAT_KEYS", "constant_stats", "episode_stats_columns", "feature_stats", "range_stats",
           "stats_from_json", "stats_to_json"]

QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)  # LeRobot's DEFAULT_QUANTILES
_Q_KEYS = [f"q{int(round(q * 100)):02d}" for q in QUANTILES]
STAT_KEYS = ("min", "max", "mean", "std", "count", *_Q_KEYS)


def feature_stats(values: np.ndarray, dtype: str) -> dict[str, np.ndarray]:
    """Statistics of one feature over frames.

    Args:
        values: Shape ``(n_frames, width)``, in the feature's dtype.
        dtype: The feature's dtype string; integer features keep integer ``min``/``max``.

    Returns:
        Stat name -> array of shape ``(width,)`` (``count``: shape ``(1,)``, int64); the others float64.
    """
    x = np.asarray(values, dtype=np.float64)
    n, width = x.shape
    out: dict[str, np.ndarray] = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns give NaN, on purpose
        lo, hi = np.nanmin(x, axis=0), np.nanmax(x, axis=0)
        if np.dtype(dtype).kind in "iub":
            out["min"], out["max"] = np.asarray(values).min(axis=0).astype(np.int64), np.asarray(values).max(
                axis=0).astype(np.int64)
        else:
            out["min"], out["max"] = lo, hi
        out["mean"] = np.nanmean(x, axis=0)
        out["std"] = np.nanstd(x, axis=0)
        out["count"] = np.array([n], dtype=np.int64)
        qs = _quantiles(x)
    for key, row in zip(_Q_KEYS, qs, strict=True):
        out[key] = np.asarray(row, dtype=np.float64)
    return {key: out[key] for key in STAT_KEYS}


def _quantiles(x: np.ndarray) -> np.ndarray:
    """Exact (linear) quantiles per column, ignoring NaN; shape ``(len(QUANTILES), width)``."""
    nan = np.isnan(x)
    if not nan.any():
        return np.quantile(x, QUANTILES, axis=0)  # vectorised; np.nanquantile loops in Python per column
    out = np.full((len(QUANTILES), x.shape[1]), np.nan)
    for j in range(x.shape[1]):
        finite = x[~nan[:, j], j]
        if finite.size:
            out[:, j] = np.quantile(finite, QUANTILES)
    return out


def range_stats(start: int, n: int) -> dict[str, np.ndarray]:
    """Statistics of the int64 column ``start, start+1, …, start+n-1`` in closed form (LeRobot's ``index``)."""
    out = {"min": np.array([start], np.int64), "max": np.array([start + n - 1], np.int64),
           "mean": np.array([start + (n - 1) / 2.0]), "std": np.array([np.sqrt((n * n - 1) / 12.0)]),
           "count": np.array([n], np.int64)}
    for key, q in zip(_Q_KEYS, QUANTILES, strict=True):
        out[key] = np.array([start + q * (n - 1)])  # linear interpolation on consecutive integers
    return {key: out[key] for key in STAT_KEYS}


def constant_stats(value: int, n: int) -> dict[str, np.ndarray]:
    """Statistics of an int64 column holding ``value`` in all ``n`` frames (LeRobot's ``task_index``)."""
    out = {"min": np.array([value], np.int64), "max": np.array([value], np.int64), "mean": np.array([float(value)]),
           "std": np.array([0.0]), "count": np.array([n], np.int64)}
    out.update({key: np.array([float(value)]) for key in _Q_KEYS})
    return {key: out[key] for key in STAT_KEYS}


def stats_from_json(data: dict[str, dict[str, list[Any]]], features: dict[str, dict[str, Any]]
                    ) -> dict[str, dict[str, np.ndarray]]:
    """Inverse of :func:`stats_to_json` (integer ``min``/``max``/``count`` come back as int64)."""
    out: dict[str, dict[str, np.ndarray]] = {}
    for name, per in data.items():
        integer = np.dtype(features[name]["dtype"]).kind in "iub"
        out[name] = {key: np.asarray(per[key], dtype=np.int64 if key == "count" or (integer and key in ("min", "max"))
                                     else np.float64) for key in STAT_KEYS}
    return out


def stats_to_json(stats: dict[str, dict[str, np.ndarray]]) -> dict[str, dict[str, list[Any]]]:
    """Plain lists for ``meta/stats.json`` (NaN becomes ``null`` when written)."""
    return {name: {key: value.tolist() for key, value in per.items()} for name, per in stats.items()}


def episode_stats_columns(per_episode: list[dict[str, dict[str, np.ndarray]]],
                          features: dict[str, dict[str, Any]]) -> dict[str, pa.Array]:
    """The ``stats/<feature>/<stat>`` columns of ``meta/episodes`` (one row per episode, list-typed like LeRobot's).

    Args:
        per_episode: One ``feature -> stat -> array`` dict per episode, in row order.
        features: The feature spec, giving the column order and the integer features.

    Returns:
        Column name -> Arrow array (``list<element: int64>`` for count and integer min/max, else
        ``list<element: double>``).
    """
    columns: dict[str, pa.Array] = {}
    for name, spec in features.items():
        integer = np.dtype(spec["dtype"]).kind in "iub"
        for key in STAT_KEYS:
            is_int = key == "count" or (integer and key in ("min", "max"))
            typ = pa.list_(pa.field("element", pa.int64() if is_int else pa.float64()))
            columns[f"stats/{name}/{key}"] = pa.array([ep[name][key].tolist() for ep in per_episode], type=typ)
    return columns
