"""Errors of the dataset package; all derive from :class:`graspprim.errors.GraspPrimError`."""

from __future__ import annotations

from pathlib import Path

from graspprim.errors import GraspPrimError

__all__ = ["DatasetError", "DatasetFormatError", "EpisodeRecordError"]


class DatasetError(GraspPrimError):
    """Root of every error the dataset package raises on purpose."""


class EpisodeRecordError(DatasetError, ValueError):
    """An :class:`~graspprim.dataset.schema.EpisodeRecord` handed to the writer breaks the schema.

    The message names the episode, the feature and what was expected versus what arrived.
    """


class DatasetFormatError(DatasetError):
    """A dataset on disk is missing a file or column, has a wrong dtype, or cannot be parsed.

    Attributes:
        path: The offending file (or folder), or ``None`` when not tied to one file.
        column: The offending column or key, or ``None`` when the whole file is bad.
    """

    def __init__(self, message: str, *, path: Path | str | None = None, column: str | None = None) -> None:
        self.path = Path(path) if path is not None else None
        self.column = column
        where = f"{self.path}" if self.path is not None else "dataset"
        if column is not None:
            where += f", column '{column}'"
        super().__init__(f"{where}: {message}")
