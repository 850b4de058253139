#!/usr/bin/env bash
# The single-policy table on PushBarrier: bash scripts/push_barrier_table.sh [--smoke | --gpu]
# [--report-only] (scripts/policy_table.sh says what it does; configs/push_barrier/settings.env
# holds the budgets).
exec bash "$(dirname "$0")/policy_table.sh" push_barrier "$@"
