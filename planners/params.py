"""Validated parameter dataclasses shared by every planner (JSON in, clear errors out).

Each planner declares a frozen dataclass deriving from :class:`PlannerParams` and checks its fields in
``__post_init__`` with :func:`check_range` / :func:`check_choice`, so that the CLI and the later HTTP
service get the same message naming the bad field and its allowed range.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, TypeVar

from graspprim.planners.errors import PlannerParamsError

P = TypeVar("P", bound="PlannerParams")


def check_range(
    name: str, value: float, low: float | None = None, high: float | None = None, *, low_open: bool = False
) -> float:
    """Return ``value`` as float if it lies in the allowed range, else raise naming ``name``.

    Args:
        name: field name used in the message.
        value: the value to check.
        low: lower bound (inclusive unless ``low_open``), or None.
        high: upper bound (inclusive), or None.
        low_open: exclude ``low`` itself.

    Raises:
        PlannerParamsError: ``value`` is not a finite number inside the range.
    """
    lo_txt = "-inf" if low is None else f"{low:g}"
    hi_txt = "inf" if high is None else f"{high:g}"
    allowed = f"{'(' if low_open or low is None else '['}{lo_txt}, {hi_txt}{']' if high is not None else ')'}"
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise PlannerParamsError(f"{name} must be a number in {allowed}, got {value!r}") from None
    if not math.isfinite(v):
        raise PlannerParamsError(f"{name} must be a finite number in {allowed}, got {value!r}")
    if low is not None and (v < low or (low_open and v == low)):
        raise PlannerParamsError(f"{name} must lie in {allowed}, got {v:g}")
    if high is not None and v > high:
        raise PlannerParamsError(f"{name} must lie in {allowed}, got {v:g}")
    return v


def check_int(name: str, value: Any, low: int, high: int) -> int:
    """Return ``value`` as int if it is an integer in ``[low, high]``, else raise naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int | float) or int(value) != value:
        raise PlannerParamsError(f"{name} must be an integer in [{low}, {high}], got {value!r}")
    if not low <= int(value) <= high:
        raise PlannerParamsError(f"{name} must be an integer in [{low}, {high}], got {value!r}")
    return int(value)


def check_choice(name: str, value: Any, choices: tuple) -> Any:
    """Return ``value`` if it is one of ``choices``, else raise listing them."""
    if value not in choices:
        raise PlannerParamsError(f"{name} must be one of {list(choices)}, got {value!r}")
    return value


@dataclasses.dataclass(frozen=True)
class PlannerParams:
    """Base class of planner parameters; subclasses validate in ``__post_init__``."""

    @classmethod
    def from_dict(cls: type[P], data: dict[str, Any] | None) -> P:
        """Build the params from a JSON-like dict, rejecting unknown keys.

        Raises:
            PlannerParamsError: an unknown key, or a value out of range.
        """
        data = dict(data or {})
        names = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(data) - set(names))
        if unknown:
            raise PlannerParamsError(f"{cls.__name__}: unknown field(s) {unknown}; allowed fields: {names}")
        try:
            return cls(**data)
        except TypeError as exc:  # e.g. a tuple field given a scalar
            raise PlannerParamsError(f"{cls.__name__}: {exc}") from None

    def to_dict(self) -> dict[str, Any]:
        """The fields as a JSON-serialisable dict."""
        return dataclasses.asdict(self)
