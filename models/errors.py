"""Errors of the models package; all derive from :class:`graspprim.errors.GraspPrimError`."""

from __future__ import annotations

from graspprim.errors import GraspPrimError

__all__ = ["ArtifactError", "DatasetColumnsError", "ModelsError"]


class ModelsError(GraspPrimError):
    """Root of every error the models package raises on purpose (unknown model name, bad input shape...)."""


class DatasetColumnsError(ModelsError, ValueError):
    """A training table lacks a column, has a wrong dtype or value range, or cannot be learnt from (no positives).

    The message names the column (or the problem) and what was expected.
    """


class ArtifactError(ModelsError):
    """A model artifact folder cannot be trusted or read: pickle file, missing or unknown card, untrusted types in
    the skops file, or tree node arrays that fail validation after loading."""
