"""rosbag2 ``metadata.yaml`` (version 9, storage mcap) and the QoS YAML rosbag2 stores per topic.

Written by the recorder at session start, at each split, periodically and on close, and by
``bag repair`` from what the MCAP files hold, so that every bag directory has a current one.
"""

from __future__ import annotations

import copy
import functools
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

METADATA_FILE = "metadata.yaml"
ROSBAG2_VERSION = 9
ROS_DISTRO = "jazzy"

# rmw's "infinite" durations as rosbag2 writes them.
_INFINITE = {"sec": 9223372036, "nsec": 854775807}


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag: what metadata.yaml and the MCAP channel record say about it."""

    name: str
    msgtype: str  # pkg/msg/Name
    type_hash: str = ""  # RIHS01_...
    offered_qos: str = ""  # rosbag2's offered_qos_profiles YAML string (list of profiles)
    serialization_format: str = "cdr"


@dataclass(frozen=True)
class FileInfo:
    """One storage file of a bag (path relative to the bag directory)."""

    path: str
    start_ns: int
    end_ns: int
    message_count: int


def qos_profile_yaml(
    *,
    history: str = "keep_last",
    depth: int = 10,
    reliability: str = "reliable",
    durability: str = "volatile",
    liveliness: str = "automatic",
) -> str:
    """One offered QoS profile as rosbag2 (Jazzy) stores it in channel metadata: a YAML list string.

    Deadline, lifespan and liveliness lease duration are rmw's "infinite" defaults.
    """
    profile = {
        "history": history,
        "depth": int(depth),
        "reliability": reliability,
        "durability": durability,
        "deadline": dict(_INFINITE),
        "lifespan": dict(_INFINITE),
        "liveliness": liveliness,
        "liveliness_lease_duration": dict(_INFINITE),
        "avoid_ros_namespace_conventions": False,
    }
    return yaml.safe_dump([profile], sort_keys=False, default_flow_style=False).strip()


#: libyaml's emitter with PyYAML's safe representer when PyYAML has it (the same text, several
#: times faster); the pure-Python one otherwise.
_SAFE_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def _safe_load(text: str) -> object:
    """yaml.safe_load, by libyaml's parser when PyYAML has it (the same safe constructor, ~10x faster)."""
    if hasattr(yaml, "CSafeLoader"):
        return yaml.load(text, Loader=yaml.CSafeLoader)
    return yaml.safe_load(text)  # pragma: no cover - PyYAML built without libyaml


def parse_qos_yaml(text: str) -> list[dict]:
    """The list of QoS profiles in an offered_qos_profiles string ([] when empty or unreadable)."""
    return copy.deepcopy(_qos_profiles(text))


@functools.lru_cache(maxsize=256)
def _qos_profiles(text: str) -> list[dict]:
    """parse_qos_yaml, parsed once per text: the recorder renders the same few topics every second
    (not to be changed by callers; parse_qos_yaml hands out copies)."""
    if not text or not text.strip():
        return []
    try:
        value = _safe_load(text)
    except (yaml.YAMLError, RecursionError, ValueError):
        return []
    return [p for p in value if isinstance(p, dict)] if isinstance(value, list) else []


def render_metadata(
    topics: Sequence[tuple[TopicInfo, int]],
    files: Sequence[FileInfo],
    *,
    custom_data: dict[str, str] | None = None,
    compression_format: str = "",
    compression_mode: str = "",
) -> str:
    """The text of a rosbag2 version 9 ``metadata.yaml`` for an MCAP bag.

    topics: (topic, message count) pairs; files in order. Times in ns; a bag without messages has
    starting time 0 and duration 0.
    """
    counted = [f for f in files if f.message_count > 0]
    start = min((f.start_ns for f in counted), default=0)
    end = max((f.end_ns for f in counted), default=0)
    info = {
        "version": ROSBAG2_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": max(0, end - start)},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(f.message_count for f in files),
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.msgtype,
                    "serialization_format": t.serialization_format,
                    "offered_qos_profiles": _qos_profiles(t.offered_qos),
                    "type_description_hash": t.type_hash,
                },
                "message_count": int(count),
            }
            for t, count in topics
        ],
        "compression_format": compression_format,
        "compression_mode": compression_mode,
        "relative_file_paths": [f.path for f in files],
        "files": [
            {
                "path": f.path,
                "starting_time": {"nanoseconds_since_epoch": f.start_ns if f.message_count else 0},
                "duration": {"nanoseconds": max(0, f.end_ns - f.start_ns) if f.message_count else 0},
                "message_count": f.message_count,
            }
            for f in files
        ],
        "custom_data": dict(custom_data) if custom_data else None,
        "ros_distro": ROS_DISTRO,
    }
    return yaml.dump(
        {"rosbag2_bagfile_information": info}, Dumper=_SAFE_DUMPER, sort_keys=False, default_flow_style=False
    )


def write_metadata(bag_dir: Path, text: str) -> None:
    """Replace ``bag_dir/metadata.yaml`` atomically (write a temporary file, then rename)."""
    target = Path(bag_dir) / METADATA_FILE
    tmp = target.with_name(METADATA_FILE + ".tmp")
    with open(tmp, "w", encoding="utf-8") as handle:
        handle.write(text)
        handle.flush()
    os.replace(tmp, target)


def read_metadata(bag_dir: Path) -> dict | None:
    """The ``rosbag2_bagfile_information`` mapping of a bag directory, or None if absent/unreadable."""
    path = Path(bag_dir) / METADATA_FILE
    try:
        text = path.read_text(encoding="utf-8")
        data = _safe_load(text)
    except (OSError, UnicodeDecodeError, yaml.YAMLError, RecursionError, ValueError):  # hostile or torn
        return None
    if not isinstance(data, dict) or not isinstance(data.get("rosbag2_bagfile_information"), dict):
        return None
    return data["rosbag2_bagfile_information"]
