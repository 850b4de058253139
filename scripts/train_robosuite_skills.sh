#!/usr/bin/env bash
# Reproduces the shipped robosuite PickPlace skills: demonstrations -> toolkit segmentation ->
# one PACTS model per object (configs/robosuite/pick_place_skill.yaml: CFM + UNet) -> float16
# export into models/robosuite_pick_place/ -> evaluation alone over 20 starts.
#   bash scripts/train_robosuite_skills.sh [work_dir] [steps] [episodes] [objects] [representation]
# episodes: per recording; three recordings (seeds 50000, 60000, 70000) are trained on together.
# representation: shipped (the shipped skills: absolute coordinates; cereal and bread add
# their box's heading, can trains on, resumed to twice the steps, and each is then fine-tuned
# for 3/8 of the steps on segments that keep 12 frames past their end, then bread and can
# once more with the expert's demonstrations of that object alone from a full start bin
# added; milk, bread and can last of all with DAgger-style corrections from their own
# drift), absolute (all four plain, steps as given) or offset_delta (each skill's object seen
# from the hand, delta hand targets, the gripper command absolute); the levers' numbers are in
# models/.../MODEL_CARD.md.
# The demonstrations handle the four objects in random order (the expert's default is tallest
# first, which never leaves a short object's skill a scene with tall ones still to move).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
W=${1:-runs/robosuite}
STEPS=${2:-8000}
EPISODES=${3:-120}
OBJECTS=${4:-milk bread cereal can}
REPRESENTATION=${5:-shipped}
SEEDS="50000 60000 70000"
# the objects whose skills gained from demonstrations of them alone in a full start bin (milk's
# and cereal's did not: MODEL_CARD.md), and the seed of each recording
declare -A CLUTTER_SEED=([bread]=80000 [can]=90000)
# the objects whose skills gained from DAgger-style corrections of their own drift, and the
# seed of each one's first recording (the second is 130000 for all)
declare -A CORRECTIONS_SEED=([milk]=110000 [bread]=120000 [can]=110000)
export MUJOCO_GL=${MUJOCO_GL:-egl} OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
P=.venv/bin/pacts
# fine_tune OBJECT RUN_NAME DATASETS REPRESENTATION [STEPS]: from the exported skill (default
# 3/8 of the steps), lr 3e-4, then exported over it
fine_tune() {
  $P train --config configs/robosuite/pick_place_skill.yaml --set "dataset=[$3]" \
    output="$W/runs/$2" skill="pick_place_$1" "$4" \
    init="models/robosuite_pick_place/pick_place_$1" train.steps="${5:-$((3 * STEPS / 8))}" \
    train.lr=3.0e-4 train.warmup_steps=100
  $P export "$W/runs/$2/last" "models/robosuite_pick_place/pick_place_$1"
}
for seed in $SEEDS; do  # two recorders at a time (one per core)
  [ -d "$W/demos_$seed" ] || $P record-demos --env robosuite_pick_place --out "$W/demos_$seed" \
    --episodes "$EPISODES" --seed "$seed" --expert-arg order=random &
  if [ "$seed" = 60000 ]; then wait; fi
done
wait
if [ "$REPRESENTATION" = shipped ]; then
  # each object alone from a full start bin (the tall ones still standing around a short one):
  # the scene a composed goal's first skill meets, a quarter of the random-order episodes
  i=0
  for o in $OBJECTS; do
    [ -n "${CLUTTER_SEED[$o]:-}" ] || continue
    [ -d "$W/clutter_$o" ] || $P record-demos --env robosuite_pick_place --out "$W/clutter_$o" \
      --episodes 100 --seed "${CLUTTER_SEED[$o]}" --recorder-arg "handle=[$o]" &
    i=$((i + 1)); if [ $((i % 2)) = 0 ]; then wait; fi
  done
  wait
  for o in $OBJECTS; do
    [ -n "${CLUTTER_SEED[$o]:-}" ] || continue
    [ -d "$W/clutter_keep12_$o" ] || $P segment "$W/clutter_$o" --pddl pddl/robosuite_pick_place \
      --from-oracle --output-dir "$W/clutter_keep12_$o" --min-hold 2 --keep-after 12
  done
fi
for seed in $SEEDS; do
  [ -d "$W/skills_$seed" ] || $P segment "$W/demos_$seed" --pddl pddl/robosuite_pick_place \
    --from-oracle --output-dir "$W/skills_$seed" --min-hold 2
  # the same segments and the 12 frames after each (the hand rising from the released object)
  [ -d "$W/skills_keep12_$seed" ] || $P segment "$W/demos_$seed" --pddl pddl/robosuite_pick_place \
    --from-oracle --output-dir "$W/skills_keep12_$seed" --min-hold 2 --keep-after 12
done
for o in $OBJECTS; do
  case $REPRESENTATION in
    shipped | absolute) representation="representation={}" ;;
    offset_delta) representation="representation={action: {kind: delta, reference: [eef_x, eef_y, eef_z, eef_yaw, null]}, observation: [{kind: offset, origin: [eef_x, eef_y, eef_z], to: [${o}_x, ${o}_y, ${o}_z]}]}" ;;
    *) echo "representation must be shipped, absolute or offset_delta, got $REPRESENTATION" >&2; exit 2 ;;
  esac
  if [ "$REPRESENTATION" = shipped ] && { [ "$o" = cereal ] || [ "$o" = bread ]; }; then
    # a box's grasp yaw repeats every pi
    representation="representation={observation: [{kind: heading, quaternion: [${o}_qw, ${o}_qx, ${o}_qy, ${o}_qz], symmetry: 2}]}"
  fi
  datasets=$(for seed in $SEEDS; do printf '%s, ' "$W/skills_$seed/pick_place_$o"; done)
  run=(--config configs/robosuite/pick_place_skill.yaml --set "dataset=[${datasets%, }]"
       output="$W/runs/pick_place_$o" skill="pick_place_$o" "$representation")
  $P train "${run[@]}" train.steps="$STEPS"
  if [ "$REPRESENTATION" = shipped ] && [ "$o" = can ]; then  # a warm restart: a new schedule
    $P train "${run[@]}" train.steps=$((2 * STEPS)) --resume
  fi
  $P export "$W/runs/pick_place_$o/last" "models/robosuite_pick_place/pick_place_$o"
  if [ "$REPRESENTATION" = shipped ]; then
    # fine-tuned on the segments with their kept frames: beliefs that hold once the object is in
    kept=$(for seed in $SEEDS; do printf '%s, ' "$W/skills_keep12_$seed/pick_place_$o"; done)
    fine_tune "$o" "pick_place_${o}_keep12" "${kept%, }" "$representation"
    if [ -n "${CLUTTER_SEED[$o]:-}" ]; then
      # once more, with the object's own full-start-bin demonstrations among those segments
      fine_tune "$o" "pick_place_${o}_clutter" "${kept}$W/clutter_keep12_$o/pick_place_$o" \
        "$representation"
    fi
    if [ -n "${CORRECTIONS_SEED[$o]:-}" ]; then
      # the expert takes over where the skill's hand drifts off its object (two recordings, as
      # shipped), then 3/4 of the steps on those, the first recording's segments (the shipped
      # skills saw its first 80 episodes) and for can its full-start-bin demonstrations
      corrected=""
      for c in "${CORRECTIONS_SEED[$o]}:150" 130000:50; do
        [ -d "$W/corrections_${o}_${c%:*}" ] || .venv/bin/python -P \
          scripts/record_robosuite_corrections.py "models/robosuite_pick_place/pick_place_$o" \
          --out "$W/corrections_${o}_${c%:*}" --episodes "${c#*:}" --seed "${c%:*}" --drift 0.025
        [ -d "$W/corrections_keep12_${o}_${c%:*}" ] || $P segment "$W/corrections_${o}_${c%:*}" \
          --pddl pddl/robosuite_pick_place --from-oracle \
          --output-dir "$W/corrections_keep12_${o}_${c%:*}" --min-hold 2 --keep-after 12
        corrected="$corrected, $W/corrections_keep12_${o}_${c%:*}/pick_place_$o"
      done
      clutter=""
      [ "$o" != can ] || clutter=", $W/clutter_keep12_can/pick_place_can"
      fine_tune "$o" "pick_place_${o}_corrections" \
        "$W/skills_keep12_50000/pick_place_$o$clutter$corrected" "$representation" $((3 * STEPS / 4))
    fi
  fi
done
.venv/bin/python -P scripts/eval_skills.py --env robosuite_pick_place models/robosuite_pick_place \
  --seeds 20 --json models/robosuite_pick_place/eval.json
# the same starts, beliefs scored over the 10 steps after completion (what the planner reads)
.venv/bin/python -P scripts/eval_skills.py --env robosuite_pick_place models/robosuite_pick_place \
  --seeds 20 --hold 10 --json models/robosuite_pick_place/eval_hold10.json
