#!/usr/bin/env bash
# The single-policy table of one task (state observations), end to end:
#   1. record scripted-expert demonstrations      (pacts record-demos)
#   2. train PACTS, action-only and multi-task for each setting (objective x backbone), and
#      one predicate-only model shared by every setting  (pacts train, configs/TASK/)
#   3. evaluate each row over seeded rollouts      (pacts eval run)
#   4. write docs/results/TASK.md and its PNGs     (pacts eval report)
# configs/TASK/settings.env says the task's env, settings and budgets.
#
# usage: bash scripts/policy_table.sh TASK [--smoke | --gpu] [--report-only]
#   TASK           push_barrier (scripts/push_barrier_table.sh) or robosuite_stack
#   --smoke        tiny budgets, everything under runs/TASK_table_smoke (a minute or two)
#   --gpu          Diffusion Policy scale where a GPU is lent: UNet (256, 512, 1024), 200
#                  demonstrations, 20 000 steps at batch 256, train.device=auto, under
#                  runs/TASK_table_gpu (its report beside it, not in docs/)
#   --report-only  rebuild the report from the results already under the work folder
# Finished stages are skipped when their outputs exist: delete the work folder
# (runs/TASK_table) to start over. JOBS (default 2) trainings run at once.
set -euo pipefail
cd "$(dirname "$0")/.."

TASK=${1:?usage: $0 TASK [--smoke | --gpu] [--report-only]}
shift
[ -f "configs/$TASK/settings.env" ] || { echo "no configs/$TASK/settings.env" >&2; exit 2; }
SMOKE=0
GPU=0
REPORT_ONLY=0
for arg in "$@"; do
  case "$arg" in
    --smoke) SMOKE=1 ;;
    --gpu) GPU=1 ;;
    --report-only) REPORT_ONLY=1 ;;
    *) echo "usage: $0 TASK [--smoke | --gpu] [--report-only]" >&2; exit 2 ;;
  esac
done

PACTS=.venv/bin/pacts
# One intra-op thread per process: two cores shared by several processes run far slower
# with more (measured: a matmul 15x slower with 2 threads under load).
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
JOBS=${JOBS:-2}
source "configs/$TASK/settings.env"  # ENV_NAME ENV_ID TITLE SETTINGS DEMOS TRAIN_STEPS ...

DEVICE=cpu
if [ "$SMOKE" = 1 ]; then
  WORK=runs/${TASK}_table_smoke
  DEMOS=2 TRAIN_STEPS=20 BATCH=16 SEEDS=2 MAX_STEPS=48
  REPORT="$WORK/report/$TASK.md"
elif [ "$GPU" = 1 ]; then
  WORK=runs/${TASK}_table_gpu
  DEMOS=200 TRAIN_STEPS=20000 BATCH=256 SEEDS=7 DEVICE=auto
  BACKBONE_unet='{kind: unet, down_dims: [256, 512, 1024], kernel_size: 5, n_groups: 8, diffusion_step_embed_dim: 128}'
  BACKBONE_transformer='{kind: transformer, n_layer: 8, n_head: 4, n_emb: 256}'
  REPORT="$WORK/report/$TASK.md"
else
  WORK=runs/${TASK}_table
  REPORT=docs/results/$TASK.md
fi
mkdir -p "$WORK/logs" "$WORK/results"
TIMES="$WORK/stage_seconds.txt"

stage() {  # stage NAME COMMAND...: runs it and appends its wall time to $TIMES
  local name=$1 start=$SECONDS
  shift
  echo "== $name"
  "$@"
  echo "$name $((SECONDS - start))" >> "$TIMES"
}

record() {
  [ -d "$WORK/demos" ] && return 0
  "$PACTS" record-demos --env "$ENV_NAME" --out "$WORK/demos" --episodes "$DEMOS" --seed 0
}

train_one() {  # train_one SETTING APPROACH
  local setting=$1 approach=$2 out="$WORK/runs/$1/$2"
  [ -f "$out/done" ] && return 0
  local sets=("dataset=$WORK/demos" "output=$out" "train.steps=$TRAIN_STEPS"
              "train.batch_size=$BATCH" "train.checkpoint_every=$TRAIN_STEPS"
              "train.device=$DEVICE")
  if [ "$setting" != shared ]; then
    local objective=${setting%_*} backbone=${setting#*_}
    local b="BACKBONE_$backbone" o="OBJECTIVE_$objective"
    sets+=("policy.backbone=${!b}" "policy.objective=${!o}")
  fi
  rm -rf "$out"
  if "$PACTS" train --config "configs/$TASK/$approach.yaml" --set "${sets[@]}" \
      > "$WORK/logs/train_${setting}_${approach}.log" 2>&1; then
    touch "$out/done"
    echo "trained $setting $approach"
  else
    echo "training $setting $approach failed: see $WORK/logs/train_${setting}_${approach}.log" >&2
    return 1
  fi
}
export -f train_one
export PACTS TASK WORK TRAIN_STEPS BATCH DEVICE BACKBONE_unet BACKBONE_transformer OBJECTIVE_ddpm OBJECTIVE_cfm

train_all() {
  { echo shared predicate_only
    for s in $SETTINGS; do for a in pacts action_only multitask; do echo "$s $a"; done; done
  } | xargs -P "$JOBS" -n 2 bash -c 'train_one "$@"' _
}

eval_all() {  # every row not yet evaluated, in one worker pool
  local rows=() s
  add_row() { [ -f "$WORK/results/$1.json" ] || rows+=(--row "$@"); }
  for s in $SETTINGS; do
    add_row "${s}_pacts" "$WORK/runs/$s/pacts/last"
    add_row "${s}_pair" "$WORK/runs/$s/action_only/last" "$WORK/runs/shared/predicate_only/last"
    add_row "${s}_multitask" "$WORK/runs/$s/multitask/last"
  done
  [ ${#rows[@]} -eq 0 ] && return 0
  "$PACTS" eval run "${rows[@]}" --out-dir "$WORK/results" --env "$ENV_ID" \
    --env-module sim_bridge.envs --max-steps "$MAX_STEPS" --seeds "$SEEDS" --workers 2
}

budget_note() {  # the measured wall time of every stage, as a Markdown note for the report
  {
    echo "### Measured wall time of this run"
    echo
    echo "$DEMOS demonstrations; every model trained $TRAIN_STEPS steps at batch $BATCH, $JOBS"
    echo "trainings at once, one torch thread each; rollouts in 2 worker processes."
    echo
    echo "| stage | wall s |"
    echo "|---|---|"
    # a stage resumed over several invocations counts the sum of its parts
    awk '!($1 in t) { order[n++] = $1 } { t[$1] += $2 }
         END { for (i = 0; i < n; i++) printf "| %s | %d |\n", order[i], t[order[i]] }' "$TIMES"
  } > "$WORK/budget.md"
}

report() {  # every number in it comes from this run: no hand-written notes are appended
  budget_note
  "$PACTS" eval report --results "$WORK/results" --out "$REPORT" \
    --title "$TITLE: the single-policy table" \
    --command "$COMMAND" --notes "$WORK/budget.md"
}

if [ "$REPORT_ONLY" = 0 ]; then
  stage record_demos record
  stage train train_all
  stage evaluate eval_all
fi
report
