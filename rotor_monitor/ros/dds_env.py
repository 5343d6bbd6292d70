"""The DDS environment of the project's own processes: shared memory for data, sockets on 127.0.0.1 only.

The demo, the tests and the benchmarks start their ROS processes with ``with_dds_env(os.environ)``;
``scripts/env.sh`` exports the same variables for the shell. The installed node does not apply it by
itself: outside this project the DDS configuration is the ROS user's choice (see the README).

Why these variables (Fast DDS 2.14, rmw_fastrtps of Jazzy):

- ``FASTRTPS_DEFAULT_PROFILES_FILE`` selects ``config/fastdds_loopback.xml`` (Fast DDS 2.x reads this
  name; 3.x reads ``FASTDDS_DEFAULT_PROFILES_FILE``). ``SKIP_DEFAULT_XML_FILE=1`` stops Fast DDS from
  also loading a ``DEFAULT_FASTRTPS_PROFILES.xml`` from the current folder.
- ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT`` leaves the transports to the profile. LOCALHOST
  would make rmw_fastrtps add its own shared-memory and UDPv4 transports, the latter bound to 0.0.0.0.
- ``FASTDDS_BUILTIN_TRANSPORTS=SHM`` only matters if the profile cannot be loaded: then Fast DDS runs
  on shared memory alone and opens no socket at all (checked in test/ros/test_loopback_only.py).
- ``ROS_LOCALHOST_ONLY`` is removed (rcl turns ``1`` into LOCALHOST, see above), and so is
  ``ROS_DISCOVERY_SERVER`` (it would point discovery at a server's address).
"""

from __future__ import annotations

from collections.abc import Mapping, MutableMapping
from pathlib import Path

PROFILE_NAME = "fastdds_loopback.xml"
PROFILE_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"
REMOVED_VARIABLES = ("ROS_LOCALHOST_ONLY", "ROS_DISCOVERY_SERVER")


def loopback_profile_path() -> Path:
    """Absolute path of the shipped profile: config/ of the source tree, else share/rotor_monitor/config."""
    here = Path(__file__).resolve().parent
    candidates = [here.parents[1] / "config" / PROFILE_NAME]
    try:  # installed: share/rotor_monitor/config
        from ament_index_python.packages import get_package_share_directory

        candidates.append(Path(get_package_share_directory("rotor_monitor")) / "config" / PROFILE_NAME)
    except Exception:  # noqa: S110 - ament index absent or package not installed
        pass
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    return candidates[0]


def dds_env(profile: Path | None = None) -> dict[str, str]:
    """The variables to set (profile: the shipped one unless given)."""
    return {
        "FASTDDS_BUILTIN_TRANSPORTS": "SHM",
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT",
        PROFILE_VARIABLE: str(Path(profile).resolve() if profile else loopback_profile_path()),
        "SKIP_DEFAULT_XML_FILE": "1",
    }


def with_dds_env(base: Mapping[str, str], profile: Path | None = None) -> dict[str, str]:
    """``base`` (e.g. ``os.environ``) with the project's DDS variables set and the conflicting ones removed."""
    env = dict(base)
    set_dds_env(env, profile)
    return env


def set_dds_env(environ: MutableMapping[str, str], profile: Path | None = None) -> None:
    """Set the DDS variables in ``environ`` (``os.environ`` before ``rclpy.init``: this process's own
    participant) and remove the conflicting ones."""
    environ.update(dds_env(profile))
    for name in REMOVED_VARIABLES:
        environ.pop(name, None)
