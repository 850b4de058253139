#!/usr/bin/env bash
# The PushBarrier skills' recipe: demonstrations -> toolkit segmentation -> one PACTS model per
# skill (open_barrier, push_through_t/l, align_t/l) -> float16 export into models/push_barrier/.
#   bash scripts/train_push_skills.sh [work_dir] [align_steps] [transit_steps] [open_steps]
# Whole-scene demonstrations close the barrier late in half the episodes (both blocks through)
# and in front of the block in transit in half (the expert presses the button again), so the
# skills see a closed barrier and their beliefs can follow it; alignment demonstrations from
# `through` starts add the hard phase cheaply, transit demonstrations from `transit` starts (the
# transit skills' evaluation starts) the transit phase (docs/push_barrier.md). Each transit skill
# then gets one DAgger round: corrections from its 30 000-step checkpoint's states and a
# 10 000-step fine-tune on them and its data; the T a second one whose lead-ins close the
# barrier in half the episodes (models/push_barrier/MODEL_CARD.md).
# align_t and align_l are this recipe's (PACTS with beliefs_follow_actions and a belief
# encoder, 20 000 + 10 000 steps, the goal frame with its `fine` channels, on alignment demonstrations
# that go on 12 steps past alignment, segmented keeping those frames: their actions get no loss,
# their beliefs do; then 10 000 steps more with alignments that start with the barrier closed;
# then a DAgger round of 800 corrections; models/push_barrier/MODEL_CARD.md).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
W=${1:-runs/push_barrier}
ALIGN_STEPS=${2:-20000}
TRANSIT_STEPS=${3:-60000}
OPEN_STEPS=${4:-1500}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
P=.venv/bin/pacts
[ -d "$W/demos" ] || $P record-demos --env push_barrier --out "$W/demos" --episodes 300 --seed 2000 \
  --recorder-arg close_barrier_late=0.5 --recorder-arg close_barrier_early=0.5
[ -d "$W/through_after" ] || $P record-demos --env push_barrier --out "$W/through_after" \
  --episodes 2000 --seed 50000 --recorder-arg start=through --recorder-arg after=12
[ -d "$W/through_closed" ] || $P record-demos --env push_barrier --out "$W/through_closed" \
  --episodes 1500 --seed 80000 --recorder-arg start=through --recorder-arg after=12 \
  --recorder-arg through_closed=1.0
[ -d "$W/transit" ] || $P record-demos --env push_barrier --out "$W/transit" --episodes 2400 \
  --seed 60000 --recorder-arg start=transit
for d in demos transit; do  # a demo ends the step its last block is aligned
  [ -d "$W/${d}_skills" ] || $P segment "$W/$d" --pddl pddl/push_barrier \
    --from-oracle observation.predicates --output-dir "$W/${d}_skills" --min-hold 1
done
for d in demos through_after through_closed; do  # align data: 12 frames past each segment's end
  [ -d "$W/${d}_keep12_skills" ] || $P segment "$W/$d" --pddl pddl/push_barrier \
    --from-oracle observation.predicates --output-dir "$W/${d}_keep12_skills" --min-hold 1 \
    --keep-after 12
done
frame() {  # the goal frame of block $1 (PushBarrierLayout.goal_poses); $2: more of its fields
  local y=120.0; [ "$1" = l ] && y=400.0
  echo "representation={action: {kind: delta, reference: [agent_x, agent_y]}, observation: [{kind: goal_frame, block: $1, goal: [400.0, $y, 0.0]${2:-}}]}"
}
train() {  # skill config steps dataset [--set overrides]
  $P train --config "configs/push_barrier/$2" --set dataset="$4" output="$W/runs/$1" skill="$1" \
    train.steps="$3" "${@:5}"
  $P export "$W/runs/$1/last" "models/push_barrier/$1"
}
correct() {  # round skill config lead-in-checkpoint init dataset frame after [recorder args]: a
  # DAgger round (corrections from the lead-in checkpoint's states, the expert going on `after`
  # steps past the effect, those frames kept by the segmenter), then a 10 000-step fine-tune
  local c="$W/corr$1_$2" keep=()
  [ "$8" -gt 0 ] && keep=(--keep-after "$8")
  [ -d "$c" ] || .venv/bin/python -P scripts/record_corrections.py "$4" --out "$c" \
    --lead-in 20 300 --after "$8" "${@:9}"
  [ -d "${c}_skills" ] || $P segment "$c" --pddl pddl/push_barrier \
    --from-oracle observation.predicates --output-dir "${c}_skills" --min-hold 1 "${keep[@]}"
  $P train --config "configs/push_barrier/$3" --set dataset="[$6, ${c}_skills/$2]" \
    output="$W/runs/$2_dagger$1" skill="$2" train.steps=10000 train.lr=3e-4 init="$5" "$7"
  $P export "$W/runs/$2_dagger$1/last" "models/push_barrier/$2"
}
train open_barrier skill.yaml "$OPEN_STEPS" "$W/demos_skills/open_barrier"
for b in t l; do
  data="$W/transit_skills/push_through_$b, $W/demos_skills/push_through_$b"
  train "push_through_$b" transit_skill_mlp.yaml "$TRANSIT_STEPS" "[$data]" "$(frame $b)"
  correct 1 "push_through_$b" transit_skill_mlp.yaml \
    "$W/runs/push_through_$b/checkpoints/step_0030000" "$W/runs/push_through_$b/last" "$data" \
    "$(frame $b)" 0 --episodes 400 --seed 30000
  # the T's second round, from the first round's states, half its lead-ins ending in a closing
  # (the T through in 29 / 40 and 19 / 20 against 27 / 40 and 15 / 20; for the L within noise)
  [ "$b" = t ] && correct 2 push_through_t transit_skill_mlp.yaml \
    "$W/runs/push_through_t_dagger1/last" "$W/runs/push_through_t_dagger1/last" "$data" \
    "$(frame $b)" 0 --episodes 500 --seed 31000 --close-in-lead-in 0.5
  data="$W/through_after_keep12_skills/align_$b, $W/demos_keep12_skills/align_$b"
  train "align_$b" align_skill_mlp.yaml "$ALIGN_STEPS" "[$data]" "$(frame $b ", fine: [4.0, 0.05]")"
  # 10 000 more steps at lr 3e-4 from those weights (18 / 40 against 10 / 40 for the T)
  $P train --config configs/push_barrier/align_skill_mlp.yaml --set dataset="[$data]" \
    output="$W/runs/align_${b}_more" skill="align_$b" train.steps=10000 train.lr=3e-4 \
    init="$W/runs/align_$b/last" "$(frame $b ", fine: [4.0, 0.05]")"
  # 10 000 more with alignments from a closed barrier too (the T: 24 / 40 from closed starts
  # against 9 / 40; a closing during a plan leaves the align skill there)
  $P train --config configs/push_barrier/align_skill_mlp.yaml \
    --set dataset="[$data, $W/through_closed_keep12_skills/align_$b]" \
    output="$W/runs/align_${b}_closed" skill="align_$b" train.steps=10000 train.lr=3e-4 \
    init="$W/runs/align_${b}_more/last" "$(frame $b ", fine: [4.0, 0.05]")"
  # a DAgger round: 800 corrections from that skill's states, run as the launch file runs it (2
  # actions per chunk), the expert going on 12 steps past alignment (T 28 / 40 against 17, L 38
  # against 30)
  corr_seed=32000; [ "$b" = l ] && corr_seed=33000
  correct 1 "align_$b" align_skill_mlp.yaml "$W/runs/align_${b}_closed/last" \
    "$W/runs/align_${b}_closed/last" "$data, $W/through_closed_keep12_skills/align_$b" \
    "$(frame $b ", fine: [4.0, 0.05]")" 12 --episodes 800 --seed "$corr_seed" --execute-steps 2
done
