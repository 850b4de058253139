#!/usr/bin/env bash
# Sets up the environment, then runs the composed cube-packing demo over the ROS graph.
# Outputs: outputs/demo/cube_packing/{run.rrd,bag/,summary.json,launch.log}
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL=${MUJOCO_GL:-egl} OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
exec .venv/bin/python -P -m pacts_ros.demo "$@"
