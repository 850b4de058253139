"""scripts/record_corrections.py with the shipped align_t: the expert's episode starts where the
learned skill's lead-in left the scene (a `through` start), and open_barrier is refused."""

import subprocess
import sys
from pathlib import Path

import numpy as np
from pacts_core.data.lerobot import LeRobotDataset

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "scripts" / "record_corrections.py"
MODELS = REPO / "models" / "push_barrier"


def run(*args):
    return subprocess.run([sys.executable, "-P", str(SCRIPT), *map(str, args)],
                          capture_output=True, text=True, cwd=REPO, timeout=600)


def test_corrections_start_from_the_lead_ins_state(tmp_path):
    import gymnasium as gym
    import sim_bridge.envs  # noqa: F401
    from sim_bridge.envs.push_barrier import through_start_options
    from sim_bridge.experts.push_barrier import SKILLS

    out = tmp_path / "corrections"
    result = run(MODELS / "align_t", "--out", out, "--episodes", "1", "--seed", "30001",
                 "--lead-in", "24", "24")
    assert result.returncode == 0, result.stderr
    ds = LeRobotDataset(out)
    assert ds.num_episodes == 1
    episode = ds.episode(0)
    env = gym.make("PACTS/PushBarrier-v0")
    reset_state, _ = env.reset(seed=30001, options=through_start_options("t", 30001))
    first = episode["observation.state"][0]
    assert np.linalg.norm(first[:2] - reset_state[:2]) > 5.0  # 24 steps of the skill moved it
    assert set(episode["skill_index"].reshape(-1)) == {SKILLS.index("align_t")}
    labels = episode["observation.predicates"]
    aligned = ds.features["observation.predicates"]["names"].index("(aligned t)")
    assert labels[-1, aligned] == 1 and labels[:-1, aligned].sum() == 0  # ends once aligned


def test_open_barrier_is_refused(tmp_path):
    result = run(MODELS / "open_barrier", "--out", tmp_path / "x", "--episodes", "1")
    assert result.returncode == 2 and "corrections need one of" in result.stderr
    assert not (tmp_path / "x").exists()


def test_a_closing_in_the_lead_in_hands_the_expert_a_closed_barrier(tmp_path):
    from sim_bridge.experts.push_barrier import SKILLS

    out = tmp_path / "corrections"
    result = run(MODELS / "push_through_t", "--out", out, "--episodes", "1", "--seed", "30001",
                 "--lead-in", "30", "30", "--close-in-lead-in", "1.0")
    assert result.returncode == 0, result.stderr
    ds = LeRobotDataset(out)
    episode = ds.episode(0)
    names = ds.features["observation.predicates"]["names"]
    labels = episode["observation.predicates"]
    assert labels[0, names.index("(barrier_open)")] == 0  # closed when the expert took over
    skills = [SKILLS[i] for i in episode["skill_index"].reshape(-1)]
    assert skills[0] == "open_barrier" and skills[-1] == "push_through_t"
    assert labels[-1, names.index("(through t)")] == 1


def test_a_closing_is_refused_for_align(tmp_path):
    result = run(MODELS / "align_t", "--out", tmp_path / "x", "--episodes", "1",
                 "--close-in-lead-in", "0.5")
    assert result.returncode == 2 and "push_through" in result.stderr


def test_after_keeps_the_expert_going_past_the_effect(tmp_path):
    out = tmp_path / "corrections"  # seed 30003: the L not aligned, so the task goes on
    result = run(MODELS / "align_t", "--out", out, "--episodes", "1", "--seed", "30003",
                 "--lead-in", "24", "24", "--after", "5")
    assert result.returncode == 0, result.stderr
    ds = LeRobotDataset(out)
    labels = ds.episode(0)["observation.predicates"]
    aligned = ds.features["observation.predicates"]["names"].index("(aligned t)")
    first = int(np.argmax(labels[:, aligned]))
    assert labels[first, aligned] == 1
    assert len(labels) - 1 - first == 5  # the step it first holds, then 5 more frames


def test_a_negative_after_is_refused(tmp_path):
    result = run(MODELS / "align_t", "--out", tmp_path / "x", "--episodes", "1", "--after", "-1")
    assert result.returncode == 2 and "--after" in result.stderr
