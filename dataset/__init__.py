"""The data contract: the frame schema, a native LeRobot v3.0 writer and reader, groups and splits.

The CLI (``graspprim.dataset.cli``) and the synthetic episode maker (``graspprim.dataset.synthetic``) are
not re-exported: import them from their modules.
"""

from graspprim.dataset.errors import DatasetError, DatasetFormatError, EpisodeRecordError
from graspprim.dataset.groups import groups_view
from graspprim.dataset.reader import load_episodes, load_frames, read_info
from graspprim.dataset.schema import EPISODE_FEATURES, FEATURES, STATE_NAMES, EpisodeRecord
from graspprim.dataset.splits import split_by_episode, split_by_object
from graspprim.dataset.writer import ConsolidationReport, DatasetWriter

__all__ = [
    "EPISODE_FEATURES",
    "FEATURES",
    "STATE_NAMES",
    "ConsolidationReport",
    "DatasetError",
    "DatasetFormatError",
    "DatasetWriter",
    "EpisodeRecord",
    "EpisodeRecordError",
    "groups_view",
    "load_episodes",
    "load_frames",
    "read_info",
    "split_by_episode",
    "split_by_object",
]
