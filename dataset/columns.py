"""Arrow column types of LeRobot v3.0 features and conversions between numpy arrays and Arrow columns.

LeRobot (through Hugging Face ``datasets``) stores a shape-``(1,)`` feature as a scalar column and a
shape-``(k,)`` feature as ``fixed_size_list<element: dtype>[k]``; the same types are written here so that
``datasets`` needs no cast and the files match those LeRobot's own writer produces.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pyarrow as pa

__all__ = ["arrow_type", "array_from_column", "column_from_array", "hf_schema_metadata"]

_ARROW_SCALARS = {"float32": pa.float32(), "float64": pa.float64(), "int64": pa.int64(), "int32": pa.int32(),
                  "bool": pa.bool_()}


def arrow_type(spec: dict[str, Any]) -> pa.DataType:
    """Arrow type of one feature spec (``{"dtype", "shape", "names"}``), as LeRobot stores it."""
    scalar = _ARROW_SCALARS[spec["dtype"]]
    shape = list(spec["shape"])
    if shape == [1]:
        return scalar
    if len(shape) != 1:
        raise NotImplementedError(f"only 1-D features are supported, got shape {shape}")
    return pa.list_(pa.field("element", scalar), shape[0])


def column_from_array(values: np.ndarray, spec: dict[str, Any]) -> pa.Array:
    """Arrow column from an array of shape ``(n, width)`` (or ``(n,)`` for width 1) in the declared dtype."""
    typ = arrow_type(spec)
    values = np.asarray(values, dtype=np.dtype(spec["dtype"]))
    if not pa.types.is_fixed_size_list(typ):
        return pa.array(values.reshape(-1), type=typ)
    flat = pa.array(np.ascontiguousarray(values).reshape(-1), type=typ.value_type)
    return pa.FixedSizeListArray.from_arrays(flat, type=typ)


def array_from_column(column: pa.ChunkedArray | pa.Array, spec: dict[str, Any]) -> np.ndarray:
    """Numpy array of shape ``(n, width)`` from an Arrow column of :func:`arrow_type`."""
    width = int(spec["shape"][0])
    if isinstance(column, pa.ChunkedArray):
        column = column.combine_chunks()
    dtype = np.dtype(spec["dtype"])
    if pa.types.is_fixed_size_list(column.type):
        flat = column.flatten().to_numpy(zero_copy_only=False)
    else:
        flat = column.to_numpy(zero_copy_only=False)
    return np.asarray(flat, dtype=dtype).reshape(-1, width)


def _hf_feature(spec: dict[str, Any]) -> dict[str, Any]:
    value = {"dtype": spec["dtype"], "_type": "Value"}
    if list(spec["shape"]) == [1]:
        return value
    return {"feature": value, "length": int(spec["shape"][0]), "_type": "List"}


def hf_schema_metadata(features: dict[str, dict[str, Any]]) -> dict[bytes, bytes]:
    """The ``huggingface`` schema metadata ``datasets`` writes, minus its random fingerprint (deterministic)."""
    info = {"info": {"features": {name: _hf_feature(spec) for name, spec in features.items()}}}
    return {b"huggingface": json.dumps(info).encode("utf-8")}
