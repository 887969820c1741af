"""Strict JSON number types of the HTTP contract: a boolean is never a number, a number is never a boolean.

JSON Schema (and so OpenAPI 3.1 and every client generated from it) calls ``1.0`` an integer, and Pydantic's
lax mode turns ``true`` into ``1`` and ``"62.5"`` into ``62.5``. A robot controller with a bug must meet a 422
naming the field, not a silent decision, so every number the service reads is one of these types:

* :data:`FiniteFloat` -- a JSON number (integer or not), finite; booleans and strings refused.
* :func:`json_int` -- an integer as JSON Schema means it: ``3`` and ``3.0`` are both accepted (as ``int`` 3);
  ``3.5``, booleans and strings refused. The schema shows ``{"type": "integer"}`` with the bounds.
* :data:`Bit` -- ``json_int(0, 1)``: a switch reading; ``0``, ``1``, ``0.0`` and ``1.0`` are accepted.
* :data:`StrictBool` -- ``true`` / ``false`` only (never ``0`` / ``1``).

They validate in pydantic-core; only a float given for an integer (``2.0``) calls one Python check. A model
that also sets ``ConfigDict(strict=True)`` (as :class:`graspprim.service.schemas.Group` does) keeps the rule
for any field added later with a plain ``float`` / ``bool`` annotation.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import AfterValidator, Field, Strict, WithJsonSchema
from pydantic_core import PydanticCustomError

__all__ = ["Bit", "FiniteFloat", "StrictBool", "finite_float", "json_int"]

#: A finite JSON number (``62`` or ``62.5``); ``true``, ``"62.5"``, ``NaN`` and ``Infinity`` refused.
FiniteFloat = Annotated[float, Strict(), Field(allow_inf_nan=False)]
#: ``true`` or ``false``; ``0``, ``1`` and strings refused.
StrictBool = Annotated[bool, Strict()]


def finite_float(ge: float | None = None, le: float | None = None, gt: float | None = None,
                 description: str | None = None) -> Any:
    """:data:`FiniteFloat` with bounds (``ge`` / ``gt`` below, ``le`` above), shown in the OpenAPI schema."""
    return Annotated[float, Strict(), Field(allow_inf_nan=False, ge=ge, le=le, gt=gt, description=description)]


def _integral(value: float) -> int:
    # exact: pydantic's multiple_of has a tolerance, so 2.6e-42 would pass as 0
    if not value.is_integer():
        raise PydanticCustomError("int_from_float", "Input should be a valid integer, got a number with a "
                                                    "fractional part")
    return int(value)


def json_int(ge: int | None = None, le: int | None = None, description: str | None = None) -> Any:
    """An integer field with optional bounds that accepts what JSON Schema calls an integer.

    ``3`` and ``3.0`` validate to ``int`` 3; ``3.5`` and ``2.6e-42`` fail ("a fractional part"), booleans and
    strings with "should be a valid integer". The OpenAPI schema is ``{"type": "integer", "minimum": ge,
    "maximum": le}``.
    """
    schema: dict[str, Any] = {"type": "integer"}
    if ge is not None:
        schema["minimum"] = ge
    if le is not None:
        schema["maximum"] = le
    if description:
        schema["description"] = description
    exact = Annotated[int, Strict(), Field(ge=ge, le=le)]
    integral_float = Annotated[float, Strict(), Field(ge=ge, le=le, allow_inf_nan=False), AfterValidator(_integral)]
    return Annotated[exact | integral_float, WithJsonSchema(schema)]


#: One switch reading: 0 or 1 (``0.0`` / ``1.0`` accepted, as JSON Schema counts them as integers).
Bit = json_int(0, 1)
