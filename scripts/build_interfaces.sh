#!/usr/bin/env bash
# Build src/idiotypic_interfaces (rosidl messages) and install it into the venv given as $1.
# The ROS pip wheels carry the build tools (ament_cmake, rosidl generators); we only need a
# C/C++ compiler and CMake from the system.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="$(cd "${1:-.venv}" && pwd)"
PY="$VENV/bin/python"
SRC=src/idiotypic_interfaces
BUILD=build/idiotypic_interfaces

test -x "$PY" || { echo "build_interfaces: no interpreter at $PY" >&2; exit 2; }
command -v cmake >/dev/null || { echo "build_interfaces: cmake not found (apt-get install cmake)" >&2; exit 2; }

# The wheels' generators (rosidl, ament) run as Python scripts: put the venv first on PATH
# and skip the wheel bootstrapper's re-exec inside the build (it only sets LD_LIBRARY_PATH).
export PATH="$VENV/bin:$PATH"
SITE="$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
export LD_LIBRARY_PATH="$VENV/lib:$(ls -d "$SITE"/ros_*.libs 2>/dev/null | tr '\n' ':')${LD_LIBRARY_PATH:-}"
export AMENT_PREFIX_PATH="$VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export CMAKE_PREFIX_PATH="$VENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"

mkdir -p build
GEN=()
command -v ninja >/dev/null && GEN=(-G Ninja)
# A build directory configured by another generator cannot be reused.
if [ -f "$BUILD/CMakeCache.txt" ] && ! grep -q "CMAKE_HOME_DIRECTORY:INTERNAL=$(pwd)/$SRC" "$BUILD/CMakeCache.txt"; then
  rm -rf "$BUILD"
fi

cmake -S "$SRC" -B "$BUILD" "${GEN[@]}" \
  -DCMAKE_PREFIX_PATH="$VENV" \
  -DCMAKE_INSTALL_PREFIX="$VENV" \
  -DPython3_EXECUTABLE="$PY" \
  -DPython3_FIND_STRATEGY=LOCATION \
  -DPYTHON_EXECUTABLE="$PY" \
  -DCMAKE_BUILD_TYPE=Release \
  -DBUILD_TESTING=OFF >"$BUILD.configure.log" 2>&1 || { cat "$BUILD.configure.log" >&2; exit 1; }
cmake --build "$BUILD" -j "$(nproc)"
cmake --install "$BUILD" >/dev/null

# Check in a fresh interpreter (going through the wheel bootstrapper as users do).
env -u _ROS_WHEELS_BOOTSTRAP_COMPLETE -u LD_LIBRARY_PATH "$PY" -c \
  'from idiotypic_interfaces.msg import Antigens, ArbiterState, Blob, BlobArray, RunStatus; ArbiterState()' \
  || { echo "build_interfaces: installed, but idiotypic_interfaces does not import" >&2; exit 1; }
test -f "$VENV/share/idiotypic_interfaces/msg/ArbiterState.msg"
echo "build_interfaces: idiotypic_interfaces installed into $VENV"
