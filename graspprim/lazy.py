"""Lazy re-exports for subpackage ``__init__`` modules.

Importing a subpackage (which the CLI does for every command's ``--help``) must not pull in torch, SciPy,
open3d or pandas; the public names are resolved from their modules on first access instead.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable


def lazy_exports(package: str, exports: dict[str, str]) -> tuple[tuple[str, ...], Callable, Callable]:
    """``__all__``, ``__getattr__`` and ``__dir__`` for a package whose names live in ``exports``.

    Args:
        package: the package's dotted name (for error messages).
        exports: public name -> dotted module that defines it.
    """
    names = tuple(exports)

    def __getattr__(name: str) -> object:
        if name in exports:
            return getattr(importlib.import_module(exports[name]), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}; available: {', '.join(names)}")

    def __dir__() -> list[str]:
        return sorted(names)

    return names, __getattr__, __dir__
