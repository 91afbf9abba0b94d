#!/usr/bin/env bash
# Build src/idiotypic_interfaces (rosidl messages) and install it into the venv given as $1,
# and src/vendor/tf2_msgs when the venv has no tf2_msgs (see src/vendor/README.md).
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

build_package() {  # $1 = package source folder, $2 = its build folder
  local src="$1" build="$2"
  # A build directory configured by another generator cannot be reused.
  if [ -f "$build/CMakeCache.txt" ] && ! grep -q "CMAKE_HOME_DIRECTORY:INTERNAL=$(pwd)/$src" "$build/CMakeCache.txt"; then
    rm -rf "$build"
  fi
  cmake -S "$src" -B "$build" "${GEN[@]}" \
    -DCMAKE_PREFIX_PATH="$VENV" \
    -DCMAKE_INSTALL_PREFIX="$VENV" \
    -DPython3_EXECUTABLE="$PY" \
    -DPython3_FIND_STRATEGY=LOCATION \
    -DPYTHON_EXECUTABLE="$PY" \
    -DCMAKE_BUILD_TYPE=Release \
    -DBUILD_TESTING=OFF >"$build.configure.log" 2>&1 || { cat "$build.configure.log" >&2; exit 1; }
  cmake --build "$build" -j "$(nproc)"
  cmake --install "$build" >/dev/null
}

build_package "$SRC" "$BUILD"

# tf2_msgs (TFMessage only, src/vendor) unless the environment has the real package.
VENDORED_TF2="$VENV/share/tf2_msgs/msg/TFMessage.msg"
if [ -f "$VENDORED_TF2" ] && grep -q "src/vendor/README.md" "$VENV/share/tf2_msgs/package.xml" \
   || ! env -u _ROS_WHEELS_BOOTSTRAP_COMPLETE -u LD_LIBRARY_PATH "$PY" -c 'import tf2_msgs.msg' 2>/dev/null; then
  build_package src/vendor/tf2_msgs build/tf2_msgs
  env -u _ROS_WHEELS_BOOTSTRAP_COMPLETE -u LD_LIBRARY_PATH "$PY" -c \
    'from tf2_msgs.msg import TFMessage; TFMessage()' \
    || { echo "build_interfaces: installed, but tf2_msgs does not import" >&2; exit 1; }
  echo "build_interfaces: tf2_msgs (TFMessage, src/vendor) installed into $VENV"
fi

# Check in a fresh interpreter (going through the wheel bootstrapper as users do).
env -u _ROS_WHEELS_BOOTSTRAP_COMPLETE -u LD_LIBRARY_PATH "$PY" -c \
  'from idiotypic_interfaces.msg import Antigens, ArbiterState, Blob, BlobArray, RunStatus; ArbiterState()' \
  || { echo "build_interfaces: installed, but idiotypic_interfaces does not import" >&2; exit 1; }
test -f "$VENV/share/idiotypic_interfaces/msg/ArbiterState.msg"
echo "build_interfaces: idiotypic_interfaces installed into $VENV"
