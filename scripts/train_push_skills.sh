#!/usr/bin/env bash
# The PushBarrier skills' recipe: demonstrations -> toolkit segmentation -> one PACTS model per
# skill (open_barrier, push_through_t/l, align_t/l) -> float16 export into models/push_barrier/.
#   bash scripts/train_push_skills.sh [work_dir] [align_steps] [transit_steps] [open_steps]
# Whole-scene demonstrations close the barrier late in half the episodes (both blocks through)
# and in front of the block in transit in half (the expert presses the button again), so the
# skills see a closed barrier and their beliefs can follow it; alignment demonstrations from
# `through` starts add the hard phase cheaply, transit demonstrations from `transit` starts (the
# transit skills' evaluation starts) the transit phase (docs/push_barrier.md).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
W=${1:-runs/push_barrier}
ALIGN_STEPS=${2:-14000}
TRANSIT_STEPS=${3:-60000}
OPEN_STEPS=${4:-1500}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
P=.venv/bin/pacts
[ -d "$W/demos" ] || $P record-demos --env push_barrier --out "$W/demos" --episodes 300 --seed 2000 \
  --recorder-arg close_barrier_late=0.5 --recorder-arg close_barrier_early=0.5
[ -d "$W/through" ] || $P record-demos --env push_barrier --out "$W/through" --episodes 1000 \
  --seed 50000 --recorder-arg start=through
[ -d "$W/transit" ] || $P record-demos --env push_barrier --out "$W/transit" --episodes 2400 \
  --seed 60000 --recorder-arg start=transit
for d in demos through transit; do  # a demo ends the step its last block is aligned
  [ -d "$W/${d}_skills" ] || $P segment "$W/$d" --pddl pddl/push_barrier \
    --from-oracle observation.predicates --output-dir "$W/${d}_skills" --min-hold 1
done
frame() {  # the goal frame of block $1 (PushBarrierLayout.goal_poses)
  local y=120.0; [ "$1" = l ] && y=400.0
  echo "representation={action: {kind: delta, reference: [agent_x, agent_y]}, observation: [{kind: goal_frame, block: $1, goal: [400.0, $y, 0.0]}]}"
}
train() {  # skill config steps dataset
  $P train --config "configs/push_barrier/$2" --set dataset="$4" output="$W/runs/$1" skill="$1" \
    train.steps="$3" "${@:5}"
  $P export "$W/runs/$1/last" "models/push_barrier/$1"
}
train open_barrier skill.yaml "$OPEN_STEPS" "$W/demos_skills/open_barrier"
for b in t l; do
  train "push_through_$b" transit_skill_mlp.yaml "$TRANSIT_STEPS" \
    "[$W/transit_skills/push_through_$b, $W/demos_skills/push_through_$b]" "$(frame $b)"
  train "align_$b" align_skill_mlp.yaml "$ALIGN_STEPS" \
    "[$W/through_skills/align_$b, $W/demos_skills/align_$b]" "$(frame $b)"
done
