# Sourced by the project's commands: keep every DDS participant on this machine.
# With SHM only, Fast DDS opens no UDP socket; LOCALHOST keeps any discovery unicast on 127.0.0.1.
export FASTDDS_BUILTIN_TRANSPORTS=SHM
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export PYTHONDONTWRITEBYTECODE=1
export MPLBACKEND=Agg
