#!/usr/bin/env bash
# The PushBarrier skills' recipe: demonstrations -> toolkit segmentation -> one PACTS model per
# skill -> float16 export into models/push_barrier/. The shipped align skills were trained in
# stages to this recipe (models/push_barrier/MODEL_CARD.md); this runs it in one go.
#   bash scripts/train_push_skills.sh [work_dir] [align_steps] [open_steps]
# The demonstrations close the barrier late in half the episodes (both blocks through) and in
# front of the block being aligned in half (the expert presses the button again), so the align
# skills see a closed barrier and their beliefs can follow it (docs/push_barrier.md).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
W=${1:-runs/push_barrier}
ALIGN_STEPS=${2:-32000}
OPEN_STEPS=${3:-1500}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
P=.venv/bin/pacts
[ -d "$W/demos" ] || $P record-demos --env push_barrier --out "$W/demos" --episodes 300 --seed 2000 \
  --recorder-arg close_barrier_late=0.5 --recorder-arg close_barrier_early=0.5
[ -d "$W/skills" ] || $P segment "$W/demos" --pddl pddl/push_barrier --from-oracle observation.predicates \
  --output-dir "$W/skills" --min-hold 1  # a demo ends the step both blocks are aligned
for skill in open_barrier align_t align_l; do
  steps=$ALIGN_STEPS
  [ "$skill" = open_barrier ] && steps=$OPEN_STEPS
  $P train --config configs/push_barrier/skill.yaml \
    --set dataset="$W/skills/$skill" output="$W/runs/$skill" skill="$skill" train.steps="$steps"
  $P export "$W/runs/$skill/last" "models/push_barrier/$skill"
done
