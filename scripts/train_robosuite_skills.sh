#!/usr/bin/env bash
# Reproduces the shipped robosuite PickPlace skills: demonstrations -> toolkit segmentation ->
# one PACTS model per object -> float16 export into models/robosuite_pick_place/ -> evaluation.
#   bash scripts/train_robosuite_skills.sh [work_dir] [steps] [episodes] [objects] [representation]
# representation: absolute (the shipped skills) or offset_delta (each skill's object seen from
# the hand, delta hand targets, the gripper command absolute; models/.../MODEL_CARD.md).
# The demonstrations handle the four objects in random order (the expert's default is tallest
# first, which never leaves a short object's skill a scene with tall ones still to move).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
W=${1:-runs/robosuite}
STEPS=${2:-12000}
EPISODES=${3:-120}
OBJECTS=${4:-milk bread cereal can}
REPRESENTATION=${5:-absolute}
export MUJOCO_GL=${MUJOCO_GL:-egl} OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
P=.venv/bin/pacts
[ -d "$W/pick_place_demos" ] || $P record-demos --env robosuite_pick_place \
  --out "$W/pick_place_demos" --episodes "$EPISODES" --seed 50000 --expert-arg order=random
[ -d "$W/pick_place_skills" ] || $P segment "$W/pick_place_demos" --pddl pddl/robosuite_pick_place \
  --from-oracle --output-dir "$W/pick_place_skills" --min-hold 2
for o in $OBJECTS; do
  case $REPRESENTATION in
    absolute) representation="representation={}" ;;
    offset_delta) representation="representation={action: {kind: delta, reference: [eef_x, eef_y, eef_z, eef_yaw, null]}, observation: [{kind: offset, origin: [eef_x, eef_y, eef_z], to: [${o}_x, ${o}_y, ${o}_z]}]}" ;;
    *) echo "representation must be absolute or offset_delta, got $REPRESENTATION" >&2; exit 2 ;;
  esac
  $P train --config configs/robosuite/pick_place_skill.yaml --set \
    dataset="$W/pick_place_skills/pick_place_$o" output="$W/runs/pick_place_$o" \
    skill="pick_place_$o" train.steps="$STEPS" "$representation"
  $P export "$W/runs/pick_place_$o/last" "models/robosuite_pick_place/pick_place_$o"
done
.venv/bin/python -P scripts/eval_skills.py --env robosuite_pick_place models/robosuite_pick_place \
  --seeds 20 --json models/robosuite_pick_place/eval.json
