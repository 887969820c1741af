"""Errors of model export; all derive from :class:`ExportError` (a :class:`graspprim.models.errors.ModelsError`)."""

from __future__ import annotations

from graspprim.models.errors import ModelsError

__all__ = ["ExportError", "NotExportableError", "ToolchainError", "VerificationError"]


class ExportError(ModelsError):
    """Root of every error ``graspprim export`` raises on purpose."""


class NotExportableError(ExportError):
    """The model cannot be written in the asked format (the temporal GRU in C, a primitive chooser...); the
    message says why and which models can."""


class ToolchainError(ExportError):
    """The C compiler is missing or fails on the generated source (the message carries its output)."""


class VerificationError(ExportError):
    """The exported model disagrees with the Python model on some rows (the message gives the first ones)."""
