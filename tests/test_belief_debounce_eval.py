"""scripts/eval_belief_debounce.py: its run counting on made-up readings, and one real episode
of the shipped push_through_l with the barrier closed."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "scripts" / "eval_belief_debounce.py"


def script():
    spec = importlib.util.spec_from_file_location("eval_belief_debounce", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_false_runs_count_only_readings_the_oracle_holds_true():
    m = script()
    believed = np.array([1, 0, 0, 1, 0, 0, 0, 0, 1], bool)
    truth = np.array([1, 1, 1, 1, 1, 1, 1, 0, 1], bool)  # the 8th reading is really false
    assert m.runs_false_while_true(believed, truth) == [2, 3]
    assert m.runs_false_while_true(np.zeros(3, bool), np.ones(3, bool)) == [3]  # to the end
    flags = np.array([1, 0, 1, 1, 1], bool)
    assert m.first_run_end(flags, 1) == 0 and m.first_run_end(flags, 3) == 4
    assert m.first_run_end(flags, 4) is None


def test_one_episode_of_the_shipped_transit_skill_reports_its_closing(tmp_path):
    out = tmp_path / "d.json"
    result = subprocess.run(
        [sys.executable, "-P", str(SCRIPT), str(REPO / "models" / "push_barrier"), "--seeds",
         "1", "--skills", "push_through_l", "--json", str(out)],
        capture_output=True, text=True, cwd=REPO, timeout=600)
    assert result.returncode == 0, result.stderr
    row = json.loads(out.read_text())["skills"]["push_through_l"]
    assert row["closings_landed"] == 1 and row["execute_steps"] == 8
    seen = row["closing_seen_after_steps_median"]
    assert seen[0] is not None and seen[0] >= 1  # 1 reading: the first after the closing
    assert len(row["false_alarms_per_episode"]["(barrier_open)"]) == 10
