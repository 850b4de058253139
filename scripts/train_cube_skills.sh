#!/usr/bin/env bash
# Reproduces the shipped cube-packing skills: demonstrations -> toolkit segmentation ->
# one PACTS model per skill -> float16 export into models/cube_packing/ -> evaluation alone.
#   bash scripts/train_cube_skills.sh [work_dir] [steps] [episodes] [skills] [start_noise_xy]
# Defaults reproduce the shipped skills: 600 episodes, 10000 steps, start noise 0.03 m.
# start_noise_xy (m) widens the demonstrations' cube starts beyond the env's +-1.5 cm, so the
# skills also see cubes an earlier skill knocked aside (models/cube_packing/MODEL_CARD.md).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
W=${1:-runs/cube_packing}
STEPS=${2:-10000}
EPISODES=${3:-600}
SKILLS=${4:-red green blue yellow}
NOISE=${5:-0.03}
export MUJOCO_GL=${MUJOCO_GL:-egl} OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
P=.venv/bin/pacts
[ -d "$W/demos" ] || $P record-demos --env cube_packing --out "$W/demos" --episodes "$EPISODES" --seed 50000 \
  --env-arg start_noise_xy="$NOISE"
[ -d "$W/skills" ] || $P segment "$W/demos" --pddl pddl/cube_packing --from-oracle \
  --output-dir "$W/skills" --min-hold 2
for c in $SKILLS; do
  $P train --config configs/cube_packing/pack_skill.yaml \
    --set dataset="$W/skills/pack_$c" output="$W/runs/pack_$c" skill="pack_$c" train.steps="$STEPS"
  $P export "$W/runs/pack_$c/last" "models/cube_packing/pack_$c"
done
.venv/bin/python -P scripts/eval_skills.py --env cube_packing models/cube_packing --seeds 20 \
  --json models/cube_packing/eval.json
