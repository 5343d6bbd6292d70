# Sourced by the project's commands: keep every DDS participant on this machine.
# Fast DDS loads config/fastdds_loopback.xml: data over shared memory, discovery over UDP on 127.0.0.1,
# no socket bound to any other address. SYSTEM_DEFAULT leaves the transports to that profile (LOCALHOST
# would make rmw_fastrtps add a UDP transport bound to 0.0.0.0); FASTDDS_BUILTIN_TRANSPORTS=SHM applies
# only if the profile cannot be loaded (then no socket at all). Same as rotor_monitor/ros/dds_env.py.
_rotor_monitor_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export FASTRTPS_DEFAULT_PROFILES_FILE="$_rotor_monitor_root/config/fastdds_loopback.xml"
unset _rotor_monitor_root
[ -f "$FASTRTPS_DEFAULT_PROFILES_FILE" ] || echo "env.sh: no $FASTRTPS_DEFAULT_PROFILES_FILE (source it from bash)" >&2
export SKIP_DEFAULT_XML_FILE=1
export FASTDDS_BUILTIN_TRANSPORTS=SHM
export ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT
unset ROS_LOCALHOST_ONLY ROS_DISCOVERY_SERVER
export PYTHONDONTWRITEBYTECODE=1
export MPLBACKEND=Agg
# One BLAS thread: 48 x 48 eigenproblems gain nothing from more, and lose milliseconds to a busy core.
export OPENBLAS_NUM_THREADS=1
