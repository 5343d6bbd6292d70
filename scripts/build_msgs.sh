#!/usr/bin/env bash
# Build the rotor_monitor_msgs interface package (msg_schemas/rotor_monitor_msgs) into a venv that
# holds ROS 2 Jazzy from PyPI wheels, with plain cmake (no colcon, no sourced ROS set-up).
# Usage: bash scripts/build_msgs.sh VENV     (called by scripts/setup.sh when msg_schemas/ changes)
# The venv is the ROS prefix: afterwards `VENV/bin/python -c "from rotor_monitor_msgs.msg import RotorState"`
# works with no extra environment. Build folder: build/msgs in the repository (gitignored).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv=$(cd "${1:?usage: build_msgs.sh VENV}" && pwd)
py="$venv/bin/python"
src="$root/msg_schemas/rotor_monitor_msgs"
build="$root/build/msgs"
jobs=$(nproc 2>/dev/null || echo 2)

# The wheels' exported CMake files hard-code the wheel build box's Python and numpy include
# folders; point them at this venv's (idempotent: once rewritten the old path is gone).
py_include=$("$py" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
np_include=$("$py" -c 'import numpy; print(numpy.get_include())')
old_py_include=/opt/python/cp311-cp311/include/python3.11
old_np_include=/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include
{ grep -l -e "$old_py_include" -e "$old_np_include" "$venv"/share/*/cmake/*.cmake 2>/dev/null || true; } |
  while IFS= read -r file; do
    sed -i -e "s|$old_np_include|$np_include|g" -e "s|$old_py_include|$py_include|g" "$file"
  done

export AMENT_PREFIX_PATH="$venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export PATH="$venv/bin:$PATH"
export CMAKE_PREFIX_PATH="$venv"

mkdir -p "$build"
cmake -S "$src" -B "$build" \
  -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$venv" \
  -DCMAKE_INSTALL_PREFIX="$venv" \
  -DPython3_EXECUTABLE="$py" \
  -DPython3_FIND_STRATEGY=LOCATION \
  -DBUILD_TESTING=OFF >"$build.configure.log" 2>&1 ||
  { cat "$build.configure.log" >&2; echo "build_msgs: cmake configure failed" >&2; exit 1; }
cmake --build "$build" --parallel "$jobs" >"$build.build.log" 2>&1 ||
  { tail -n 60 "$build.build.log" >&2; echo "build_msgs: build failed (log: $build.build.log)" >&2; exit 1; }
cmake --install "$build" >"$build.install.log" 2>&1 ||
  { tail -n 40 "$build.install.log" >&2; echo "build_msgs: install failed" >&2; exit 1; }

"$py" -c "from rotor_monitor_msgs.msg import RotorState, Alert, CampbellDiagram" ||
  { echo "build_msgs: built, but the Python types do not import from $py" >&2; exit 1; }
echo "build_msgs: rotor_monitor_msgs installed into $venv" >&2
