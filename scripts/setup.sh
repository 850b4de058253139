#!/usr/bin/env bash
# Creates .venv (if missing) and installs the pinned dependencies and the three packages.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
stamp=.venv/.pacts-installed
if [ ! -f "$stamp" ] || [ requirements.txt -nt "$stamp" ] || [ -n "$(find pacts_core sim_bridge pacts_ros -name setup.py -newer "$stamp")" ]; then
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -r requirements.txt
  # "compat" editables are plain path entries, so the repo-root folders of the same names
  # (pacts_core/, pacts_ros/, sim_bridge/) never shadow the packages when run from the root.
  .venv/bin/python -m pip install -q --no-deps --config-settings editable_mode=compat \
    -e ./pacts_core -e ./sim_bridge -e ./pacts_ros
  touch "$stamp"
fi
