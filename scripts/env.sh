# Sourced by the project's commands: keep every DDS participant on this machine.
# With SHM only, Fast DDS opens no UDP socket; LOCALHOST keeps any discovery unicast on 127.0.0.1.
export FASTDDS_BUILTIN_TRANSPORTS=SHM
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export PYTHONDONTWRITEBYTECODE=1
export MPLBACKEND=Agg
# One BLAS thread: 48 x 48 eigenproblems gain nothing from more, and lose milliseconds to a busy core.
export OPENBLAS_NUM_THREADS=1
