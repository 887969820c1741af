"""Boundary checks of an :class:`EpisodeRecord` before anything is written: keys, dtypes, shapes, ranges."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from graspprim.dataset.errors import EpisodeRecordError
from graspprim.dataset.schema import (
    EPISODE_FEATURES,
    GEOMETRY_KEYS,
    MOTOR_LOAD_FEATURE,
    N_ANGLE_BINS,
    REQUIRED_META_KEYS,
    EpisodeRecord,
)

__all__ = ["check_episode_record", "first_out_of_range"]

# Bookkeeping keys a caller may pass along; they must agree with what the writer computes and are dropped.
_TOLERATED = ("timestamp", "frame_index", "episode_index")


def _check_array(ep: int, name: str, value: Any, n: int | None) -> np.ndarray:
    spec = EPISODE_FEATURES[name]
    width = spec["shape"][0]
    arr = np.asarray(value)
    want = np.dtype(spec["dtype"])
    if arr.dtype != want:
        ok = want.kind == "i" and arr.dtype.kind in "biu" and np.can_cast(arr.dtype, want, "safe")
        if not ok:
            raise EpisodeRecordError(
                f"episode {ep}: feature '{name}' has dtype {arr.dtype}, expected {want} (cast it explicitly)")
        arr = arr.astype(want)
    if width == 1 and arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[1] != width or arr.shape[0] == 0:
        raise EpisodeRecordError(
            f"episode {ep}: feature '{name}' has shape {arr.shape}, expected (n_frames, {width}) with n_frames >= 1")
    if n is not None and arr.shape[0] != n:
        raise EpisodeRecordError(
            f"episode {ep}: feature '{name}' has {arr.shape[0]} frames, 'observation.state' has {n}")
    if want.kind == "f" and not name.startswith("privileged."):
        nan_ok = name == MOTOR_LOAD_FEATURE  # NaN in every frame: no load sensor (checked with the ranges)
        if not (np.isfinite(arr) | (nan_ok & np.isnan(arr))).all():
            raise EpisodeRecordError(f"episode {ep}: feature '{name}' holds NaN or inf (only privileged.* may, "
                                     f"and {MOTOR_LOAD_FEATURE} NaN in every frame)")
    return np.ascontiguousarray(arr)


def first_out_of_range(cols: dict[str, np.ndarray]) -> tuple[str, str, Any, int] | None:
    """The first value outside the schema's ranges, shared by the writer's checks and the reader's.

    Args:
        cols: ``observation.state`` (``(n, >= 18)``, columns in ``STATE_NAMES`` order), ``observation.angle_bin``,
            ``label.stop``, ``label.outcome`` (each ``(n, 1)`` or ``(n,)``).

    Returns:
        ``(what, allowed, value, row)`` naming the entry (e.g. ``"observation.state[M]"``), the allowed values,
        the first bad value and its row, or ``None`` when every value is in range.
    """
    state = cols["observation.state"]
    checks = [
        ("observation.state[M]", state[:, 0], lambda v: np.isin(v, (1.0, 2.0, 3.0)), "in {1, 2, 3}"),
        ("observation.state[T0..T7, P0..P7]", state[:, 1:17], lambda v: np.isin(v, (0.0, 1.0)), "in {0, 1}"),
        ("observation.state[A_deg]", state[:, 17], lambda v: (v >= 0.0) & (v <= 180.0), "in [0, 180] deg"),
        ("observation.angle_bin", cols["observation.angle_bin"], lambda v: (v >= 0) & (v < N_ANGLE_BINS),
         f"in 0..{N_ANGLE_BINS - 1}"),
        ("label.stop", cols["label.stop"], lambda v: np.isin(v, (0, 1)), "in {0, 1}"),
        ("label.outcome", cols["label.outcome"], lambda v: np.isin(v, (0, 1, 2)), "in {0, 1, 2}"),
    ]
    for label, values, good, what in checks:
        bad = ~good(values)
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            return label, what, values[bad].ravel()[0].item(), row
    return None


def _check_ranges(ep: int, cols: dict[str, np.ndarray]) -> None:
    bad = first_out_of_range(cols)
    if bad is not None:
        label, what, value, _ = bad
        raise EpisodeRecordError(f"episode {ep}: {label} must be {what}, got {value!r}")
    load = cols.get(MOTOR_LOAD_FEATURE)
    if load is not None and np.isnan(load).any() and not np.isnan(load).all():
        raise EpisodeRecordError(f"episode {ep}: {MOTOR_LOAD_FEATURE} holds NaN in some frames only; it is either "
                                 "a reading in every frame or NaN in every frame (a hand without a load sensor)")


def _check_meta(ep: int, task: Any, meta: Any) -> dict[str, Any]:
    if not isinstance(task, str) or not task:
        raise EpisodeRecordError(f"episode {ep}: task must be a non-empty string, got {task!r}")
    if not isinstance(meta, dict):
        raise EpisodeRecordError(f"episode {ep}: meta must be a dict, got {type(meta).__name__}")
    missing = [k for k in REQUIRED_META_KEYS if k not in meta]
    if missing:
        raise EpisodeRecordError(f"episode {ep}: meta lacks {missing}; required keys are {list(REQUIRED_META_KEYS)}")
    for key in ("object", "category", "primitive"):
        if not isinstance(meta[key], str) or not meta[key]:
            raise EpisodeRecordError(f"episode {ep}: meta['{key}'] must be a non-empty string, got {meta[key]!r}")
    if not isinstance(meta["seed"], int | np.integer) or isinstance(meta["seed"], bool):
        raise EpisodeRecordError(f"episode {ep}: meta['seed'] must be an int, got {meta['seed']!r}")
    if not isinstance(meta["draw"], dict):
        raise EpisodeRecordError(f"episode {ep}: meta['draw'] must be a dict, got {type(meta['draw']).__name__}")
    geometry = meta.get("geometry") or {}
    if not isinstance(geometry, dict):
        raise EpisodeRecordError(f"episode {ep}: meta['geometry'] must be a dict of floats or absent")
    unknown = sorted(set(geometry) - set(GEOMETRY_KEYS))
    if unknown:
        raise EpisodeRecordError(
            f"episode {ep}: meta['geometry'] has unknown keys {unknown}; valid: {list(GEOMETRY_KEYS)}")
    for key, value in geometry.items():
        if not isinstance(value, int | float | np.floating | np.integer) or isinstance(value, bool):
            raise EpisodeRecordError(f"episode {ep}: meta['geometry']['{key}'] must be a float, got {value!r}")
    try:
        clean = json.loads(json.dumps(meta, sort_keys=True, allow_nan=False, default=_json_default))
    except (TypeError, ValueError) as exc:
        raise EpisodeRecordError(f"episode {ep}: meta is not JSON-serialisable: {exc}") from exc
    return clean


def _json_default(value: Any) -> Any:
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating) and math.isfinite(float(value)):
        return float(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} {value!r} is not JSON-serialisable")


def check_episode_record(record: EpisodeRecord, fps: int) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Validate a record and return its arrays in canonical form plus its JSON-clean meta.

    Args:
        record: The episode to check.
        fps: Frame rate of the dataset (Hz); a given ``timestamp`` must equal ``frame_index / fps``.

    Returns:
        ``(columns, meta)``: feature name -> C-contiguous array of shape ``(n_frames, width)`` with the
        declared dtype, for every key of :data:`EPISODE_FEATURES`; and ``meta`` round-tripped through JSON.

    Raises:
        EpisodeRecordError: naming the episode and the feature (or meta key) that is wrong.
    """
    ep = record.episode_index
    if not isinstance(ep, int | np.integer) or isinstance(ep, bool) or ep < 0:
        raise EpisodeRecordError(f"episode_index must be an int >= 0, got {ep!r}")
    ep = int(ep)
    frames = record.frames
    if not isinstance(frames, dict):
        raise EpisodeRecordError(f"episode {ep}: frames must be a dict of arrays")
    unknown = sorted(set(frames) - set(EPISODE_FEATURES) - set(_TOLERATED))
    missing = sorted(set(EPISODE_FEATURES) - set(frames))
    if unknown or missing:
        raise EpisodeRecordError(
            f"episode {ep}: frames features mismatch; missing {missing}, unexpected {unknown}; "
            f"expected exactly {sorted(EPISODE_FEATURES)}")
    cols: dict[str, np.ndarray] = {}
    n_seen: int | None = None
    for name in EPISODE_FEATURES:
        cols[name] = _check_array(ep, name, frames[name], n_seen)
        n_seen = cols[name].shape[0]
    n = int(cols["observation.state"].shape[0])
    _check_ranges(ep, cols)
    expected = {
        "frame_index": np.arange(n),
        "timestamp": (np.arange(n) / fps).astype(np.float32),
        "episode_index": np.full(n, ep),
    }
    for key in _TOLERATED:
        if key in frames and not np.array_equal(np.asarray(frames[key]).reshape(-1), expected[key]):
            raise EpisodeRecordError(
                f"episode {ep}: '{key}' given in frames disagrees with the writer's (frame_index / fps at {fps} Hz)")
    meta = _check_meta(ep, record.task, record.meta)
    return cols, meta
