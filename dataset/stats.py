"""Feature statistics in LeRobot's layout (min, max, mean, std, count, q01…q99), computed exactly and
deterministically with numpy (same input -> same bits; no histograms, no random sampling), per episode, and
merged over episodes by :class:`StatsAccumulator` for ``meta/stats.json``.

NaN values (e.g. ``privileged.trial_slip_m`` where the oracle ran no trial) are left out of every statistic
except ``count``, which counts frames as LeRobot does; a statistic with no finite input is NaN (``null`` in
``meta/stats.json``).
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pyarrow as pa

__all__ = ["QUANTILES", "STAT_KEYS", "StatsAccumulator", "constant_stats", "episode_stats_columns", "feature_stats",
           "range_stats", "stats_from_json", "stats_to_json"]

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


class StatsAccumulator:
    """``meta/stats.json`` merged episode by episode, so consolidation never re-reads consolidated frames.

    Per feature and dimension it keeps the frame count, the finite-value count ``n``, the running mean and the
    sum of squared deviations ``m2`` (Chan et al.'s pairwise update), ``min``/``max`` and the ``n``-weighted sum
    of the per-episode quantiles. Episodes are merged one at a time in index order, so the bits of the result
    depend only on the episodes, never on how often :meth:`DatasetWriter.consolidate` ran; :meth:`to_json` /
    :meth:`from_json` round-trip the state exactly (float64 ``repr``).

    Relative to the exact statistics over all frames (:func:`feature_stats`): ``min``, ``max`` and ``count``
    are identical; ``mean`` and ``std`` agree to float64 rounding (tested to 1e-9 relative); the quantiles are
    the finite-count-weighted mean of the exact per-episode quantiles — the rule of LeRobot's own
    ``aggregate_stats`` — not the quantiles of the pooled frames (exact pooled quantiles need every frame).

    Args:
        features: The feature spec (name -> ``{"dtype", "shape", ...}``); integer features keep integer
            ``min``/``max``.
    """

    def __init__(self, features: dict[str, dict[str, Any]]) -> None:
        self.features = features
        self.state: dict[str, dict[str, Any]] = {}

    def add(self, values: dict[str, np.ndarray], episode: dict[str, dict[str, np.ndarray]]) -> None:
        """Merge one episode.

        Args:
            values: Feature name -> the episode's frames, shape ``(n_frames, width)``.
            episode: Feature name -> its exact per-episode statistics (:func:`feature_stats` layout).
        """
        for name in self.features:
            x = np.asarray(values[name], dtype=np.float64)
            finite = ~np.isnan(x)
            n_e = finite.sum(axis=0).astype(np.int64)
            with warnings.catch_warnings(), np.errstate(invalid="ignore", divide="ignore"):
                warnings.simplefilter("ignore", RuntimeWarning)
                mean_e = np.where(n_e > 0, np.nansum(x, axis=0) / np.maximum(n_e, 1), 0.0)
                m2_e = np.nansum((x - mean_e) ** 2, axis=0)
            q_e = np.stack([np.asarray(episode[name][key], dtype=np.float64) for key in _Q_KEYS])
            q_e = np.where(n_e > 0, q_e, 0.0)
            s = self.state.get(name)
            if s is None:
                self.state[name] = {"count": int(x.shape[0]), "n": n_e, "mean": mean_e, "m2": m2_e,
                                    "min": np.asarray(episode[name]["min"]), "max": np.asarray(episode[name]["max"]),
                                    "qsum": q_e * n_e}
                continue
            total = s["n"] + n_e
            with np.errstate(invalid="ignore", divide="ignore"):
                weight = np.where(total > 0, n_e / np.maximum(total, 1), 0.0)
                delta = mean_e - s["mean"]
                s["m2"] = np.where(n_e > 0, s["m2"] + m2_e + delta * delta * s["n"] * weight, s["m2"])
                s["mean"] = np.where(n_e > 0, s["mean"] + delta * weight, s["mean"])
            s["n"], s["count"] = total, s["count"] + int(x.shape[0])
            s["qsum"] = s["qsum"] + q_e * n_e
            lo, hi = np.asarray(episode[name]["min"]), np.asarray(episode[name]["max"])
            if np.dtype(self.features[name]["dtype"]).kind in "iub":
                s["min"], s["max"] = np.minimum(s["min"], lo), np.maximum(s["max"], hi)
            else:
                s["min"], s["max"] = np.fmin(s["min"], lo), np.fmax(s["max"], hi)

    def stats(self) -> dict[str, dict[str, np.ndarray]]:
        """The merged statistics in :func:`feature_stats`' layout (NaN where a dimension had no finite value)."""
        out: dict[str, dict[str, np.ndarray]] = {}
        for name, s in self.state.items():
            integer = np.dtype(self.features[name]["dtype"]).kind in "iub"
            has = s["n"] > 0
            with np.errstate(invalid="ignore", divide="ignore"):
                per = {"min": s["min"].astype(np.int64) if integer else np.where(has, s["min"], np.nan),
                       "max": s["max"].astype(np.int64) if integer else np.where(has, s["max"], np.nan),
                       "mean": np.where(has, s["mean"], np.nan),
                       "std": np.where(has, np.sqrt(s["m2"] / np.maximum(s["n"], 1)), np.nan),
                       "count": np.array([s["count"]], dtype=np.int64)}
                for i, key in enumerate(_Q_KEYS):
                    per[key] = np.where(has, s["qsum"][i] / np.maximum(s["n"], 1), np.nan)
            out[name] = {key: per[key] for key in STAT_KEYS}
        return out

    def to_json(self) -> dict[str, Any]:
        """The exact state as plain lists (float64 written by ``repr``, NaN as ``NaN``)."""
        return {name: {key: (value if key == "count" else np.asarray(value).tolist()) for key, value in s.items()}
                for name, s in self.state.items()}

    @classmethod
    def from_json(cls, data: dict[str, Any], features: dict[str, dict[str, Any]]) -> StatsAccumulator:
        """Inverse of :meth:`to_json`."""
        acc = cls(features)
        for name, s in data.items():
            integer = np.dtype(features[name]["dtype"]).kind in "iub"
            acc.state[name] = {
                "count": int(s["count"]), "n": np.asarray(s["n"], dtype=np.int64),
                "mean": np.asarray(s["mean"], dtype=np.float64), "m2": np.asarray(s["m2"], dtype=np.float64),
                "min": np.asarray(s["min"], dtype=np.int64 if integer else np.float64),
                "max": np.asarray(s["max"], dtype=np.int64 if integer else np.float64),
                "qsum": np.asarray(s["qsum"], dtype=np.float64).reshape(len(_Q_KEYS), -1)}
        return acc
