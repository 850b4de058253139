#!/usr/bin/env bash
# Creates .venv (if missing), installs the pinned dependencies (ROS 2 Jazzy from the package
# index among them), builds pacts_interfaces with rosidl into the venv, and registers the three
# Python packages in the venv's ament index the way colcon would. Each stage is cached.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
ROOT=$PWD
VENV=$ROOT/.venv
[ -x .venv/bin/python ] || "$PY" -m venv .venv
SITE=$(.venv/bin/python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
# What a ROS setup.bash would export: the venv is the ament prefix (no activation needed).
echo 'import os, sys; os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)' > "$SITE/pacts_ament_prefix.pth"
export AMENT_PREFIX_PATH=$VENV

stamp=.venv/.pacts-installed
if [ ! -f "$stamp" ] || [ requirements.txt -nt "$stamp" ] || [ -n "$(find pacts_core sim_bridge pacts_ros ros2_verbs -name setup.py -newer "$stamp")" ]; then
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -r requirements.txt
  # "compat" editables are plain path entries, so the repo-root folders of the same names
  # (pacts_core/, pacts_ros/, sim_bridge/) never shadow the packages when run from the root.
  .venv/bin/python -m pip install -q --no-deps --config-settings editable_mode=compat \
    -e ./pacts_core -e ./sim_bridge -e ./pacts_ros -e ./ros2_verbs
  touch "$stamp"
fi

ifstamp=.venv/.pacts-interfaces
# Rebuilt when an interface file changes, or the wheels it builds against (requirements.txt).
if [ ! -f "$ifstamp" ] || [ requirements.txt -nt "$ifstamp" ] \
    || [ -n "$(find pacts_interfaces -newer "$ifstamp" -type f)" ]; then
  echo "building pacts_interfaces with rosidl (about a minute on 2 cores)..."
  build=build/pacts_interfaces
  rm -rf "$build" && mkdir -p "$build"
  (cd "$build" && PATH="$VENV/bin:$PATH" cmake "$ROOT/pacts_interfaces" \
      -DCMAKE_INSTALL_PREFIX="$VENV" -DCMAKE_PREFIX_PATH="$VENV;$SITE" \
      -DPython3_EXECUTABLE="$VENV/bin/python" -DBUILD_TESTING=OFF > cmake.log 2>&1 \
    && PATH="$VENV/bin:$PATH" make -j"$(nproc)" install > make.log 2>&1) \
    || { echo "pacts_interfaces build failed; see $build/cmake.log and $build/make.log" >&2; exit 1; }
  touch "$ifstamp"
fi

.venv/bin/python -P scripts/ament_register.py pacts_core sim_bridge pacts_ros ros2_verbs
