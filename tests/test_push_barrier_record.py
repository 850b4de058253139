"""PushBarrier demonstrations written as a LeRobot v3 dataset read back intact: dense
predicate labels, per-frame skill_index with the skill names, the camera video."""

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from pacts_core.cli import main
from pacts_core.data.lerobot import LeRobotDataset
from pacts_core.toolkit.segment import INTERRUPTION_FRAMES
from sim_bridge.envs.push_barrier import PushBarrierEnv
from sim_bridge.experts.push_barrier import (
    CAMERA_KEY,
    SKILLS,
    TASK,
    PushBarrierExpert,
    demonstration,
    record_push_barrier,
    scene_order,
)

import sim_bridge  # noqa: F401  (registers the gymnasium ids)

SEED = 3


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("push_barrier") / "demos"
    assert record_push_barrier(root, episodes=2, seed=SEED, camera=True) == root
    return LeRobotDataset(root)


def test_dataset_meta_and_features(dataset):
    env = PushBarrierEnv()
    assert dataset.num_episodes == 2 and dataset.fps == 10
    assert dataset.info["robot_type"] == "push_barrier"
    assert dataset.features["observation.state"]["names"] == env.state_names
    assert dataset.features["action"]["names"] == env.action_names
    assert dataset.features["observation.predicates"]["names"] == env.predicate_names
    assert dataset.features["skill_index"]["dtype"] == "int64"
    assert dataset.features["skill_index"]["names"] == list(SKILLS)
    assert dataset.features[CAMERA_KEY]["shape"] == [96, 96, 3]
    assert dataset.tasks_of(0) == [TASK]
    lengths = [len(dataset.episode(i)["action"]) for i in range(2)]
    assert sum(lengths) == dataset.num_frames and min(lengths) > 100


def test_episodes_match_a_replay_of_their_seed(dataset):
    """Episode k is attempt k (both succeed): replaying seed SEED + k reproduces it exactly."""
    env = gym.make("PACTS/PushBarrier-v0")
    for k in range(2):
        frames = demonstration(env, PushBarrierExpert(seed=SEED + k), seed=SEED + k,
                               order=scene_order(SEED + k))
        episode = dataset.episode(k)
        np.testing.assert_array_equal(episode["observation.state"], frames["observation.state"])
        np.testing.assert_array_equal(episode["action"], frames["action"])


def test_dense_predicates_and_skill_labels(dataset):
    for k in range(2):
        ep = dataset.episode(k)
        pred = ep["observation.predicates"]
        skill = ep["skill_index"].reshape(-1)
        assert set(np.unique(pred)) <= {0.0, 1.0}
        assert not pred[0].any() and pred[-1].all()  # nothing holds at the start, all at the end
        np.testing.assert_array_equal(pred[:, 0], ep["observation.state"][:, -1])  # barrier flag
        opened = int(np.argmax(pred[:, 0]))
        assert (skill[:opened] == SKILLS.index("open_barrier")).all()
        shown = [SKILLS[i] for i in dict.fromkeys(skill[opened:].tolist())]
        assert sorted(shown) == ["align_l", "align_t", "push_through_l", "push_through_t"]
        for k in range(opened, len(skill) - 1):  # the last frame repeats the one before
            kind, block = SKILLS[skill[k]].rsplit("_", 1)
            through, aligned = 1 + "tl".index(block), 3 + "tl".index(block)
            assert not pred[k, aligned]  # a block still to align
            assert kind == ("align" if pred[k, through] else "push_through"), k
        first_block = SKILLS[skill[opened]][-1]  # done before the other one starts
        other_starts = int(np.argmax([SKILLS[i][-1] != first_block for i in skill[opened:]]))
        assert pred[opened + other_starts, 3 + "tl".index(first_block)] == 1.0


def test_video_frames_are_the_pixel_observations(dataset):
    ep = dataset.episode(0)
    video = dataset.frames(0, CAMERA_KEY)
    assert video.shape == (len(ep["action"]), 96, 96, 3) and video.dtype == np.uint8
    env = PushBarrierEnv(obs_type="pixels_state")
    obs, _ = env.reset(seed=SEED)
    # h264 at crf 23 is lossy: a mean error of a few grey levels, far below the scene's contrast
    assert np.abs(video[0].astype(int) - obs["pixels"].astype(int)).mean() < 4.0
    assert np.abs(video[0].astype(int) - video[-1].astype(int)).mean() > 4.0  # the scene changed


def test_recorder_refuses_bad_arguments(tmp_path):
    (tmp_path / "taken").mkdir()
    with pytest.raises(FileExistsError, match="taken"):
        record_push_barrier(tmp_path / "taken", episodes=1, seed=0, camera=False)
    with pytest.raises(ValueError, match="episodes"):
        record_push_barrier(tmp_path / "new", episodes=0, seed=0, camera=False)
    with pytest.raises(ValueError, match="contact_spacing"):  # a nested field is checked
        record_push_barrier(tmp_path / "new", episodes=1, seed=0, camera=False,
                            expert={"aligner": {"contact_spacing": 0}})
    with pytest.raises(ValueError, match="close_barrier_late"):
        record_push_barrier(tmp_path / "new", episodes=1, seed=0, camera=False,
                            close_barrier_late=1.5)
    with pytest.raises(ValueError, match="close_barrier_early"):
        record_push_barrier(tmp_path / "new", episodes=1, seed=0, camera=False,
                            close_barrier_early=-0.1)


def test_a_barrier_closed_late_shows_in_the_align_frames_and_the_expert_finishes(tmp_path):
    root = record_push_barrier(tmp_path / "late", episodes=1, seed=SEED, camera=False,
                               close_barrier_late=1.0)
    episode = LeRobotDataset(root).episode(0)
    open_flag = episode["observation.predicates"][:, 0]
    state_flag = episode["observation.state"][:, -1]
    np.testing.assert_array_equal(open_flag, state_flag)  # the state's flag is the oracle's
    closed = np.flatnonzero(open_flag == 0)
    pressed = closed[np.flatnonzero(np.diff(closed) > 1)[0]] + 1  # the first closed run ends
    late = closed[closed > pressed]
    assert len(late) > 20 and late[-1] == len(open_flag) - 1  # closed until the very end
    # The expert went on aligning (it never went back to the button), both blocks through.
    assert set(episode["skill_index"][late].ravel().tolist()) <= {SKILLS.index("align_t"),
                                                                  SKILLS.index("align_l")}
    assert episode["observation.predicates"][late][:, 1:3].all()
    assert episode["observation.predicates"][-1, 3:].all()  # and both ended aligned


def test_a_barrier_closed_early_sends_the_expert_back_and_is_cut_as_an_interruption(tmp_path):
    root = record_push_barrier(tmp_path / "early", episodes=1, seed=SEED, camera=False,
                               close_barrier_early=1.0)
    episode = LeRobotDataset(root).episode(0)
    open_flag = episode["observation.predicates"][:, 0]
    skill = episode["skill_index"].ravel()
    opened, closed, reopened = np.flatnonzero(np.diff(open_flag) != 0)[:3] + 1
    assert open_flag[opened] and not open_flag[closed] and open_flag[reopened]
    first = int(skill[opened])
    assert SKILLS[first].startswith("push_through_")
    assert set(skill[opened:closed].tolist()) == {first}  # pushing through when it closed
    assert 5 <= closed - opened <= 61  # 5-60 push_through steps in
    block = SKILLS[first][-1]
    through = episode["observation.predicates"][closed, 1 + "tl".index(block)]
    assert not through  # closed in front of the block
    # The expert turned to the button on the very next action and pressed it again.
    assert set(skill[closed:reopened].tolist()) == {SKILLS.index("open_barrier")}
    assert episode["observation.predicates"][-1, 3:].all()  # and still aligned both blocks

    skills_dir = tmp_path / "skills"
    assert main(["segment", str(root), "--pddl", "pddl/push_barrier", "--from-oracle",
                 "observation.predicates", "--output-dir", str(skills_dir)]) == 0
    attempts = LeRobotDataset(skills_dir / SKILLS[first])
    assert attempts.num_episodes == 2  # the interrupted attempt, then the whole one
    interrupted = attempts.episode(0)
    end = min(closed + INTERRUPTION_FRAMES, reopened)  # the closed frames it keeps, at most 8
    assert interrupted["source.frame_index"].ravel().tolist() == list(range(opened, end))
    assert interrupted["interruption"].ravel().tolist() == (
        [False] * (closed - opened) + [True] * (end - closed)
    )
    assert not attempts.episode(1)["interruption"].any()
    recoveries = LeRobotDataset(skills_dir / "open_barrier")
    assert recoveries.num_episodes == 2  # from the start, and from where it closed
    assert recoveries.episode(1)["source.frame_index"][0] == closed


def test_a_lead_in_hands_its_last_state_to_the_expert_unrecorded():
    """DAgger-style corrections: whatever drives the env first (here a fixed agent motion) is
    not in the frames; the expert's episode starts from the state it left. None drops it."""
    env = gym.make("PACTS/PushBarrier-v0")
    options = {"barrier_open": True, "aligned": ["l"]}

    def drift(env, obs):
        for _ in range(12):
            obs, _, _, _, info = env.step(np.array([300.0, 256.0], np.float32))
        return obs, info

    frames = demonstration(env, PushBarrierExpert(seed=SEED), seed=SEED, order=["t", "l"],
                           reset_options=options, lead_in=drift)
    start, _ = env.reset(seed=SEED, options=options)
    assert frames is not None
    assert not np.allclose(frames["observation.state"][0], start)  # the lead-in moved the agent
    assert set(frames["skill_index"].reshape(-1)) == {SKILLS.index("push_through_t"),
                                                      SKILLS.index("align_t")}
    assert frames["observation.predicates"][-1].all()
    assert demonstration(env, PushBarrierExpert(seed=SEED), seed=SEED, reset_options=options,
                         lead_in=lambda env, obs: None) is None


def block_episodes(root):
    """(predicate names, labels [T, J], skill_index [T], block) of each episode of a one-block
    dataset (a `through` or `transit` start), the block read off its first skill's name."""
    ds = LeRobotDataset(root)
    names = ds.features["observation.predicates"]["names"]
    for episode in range(ds.num_episodes):
        frames = ds.episode(episode)
        skills = frames["skill_index"][:, 0]
        yield names, frames["observation.predicates"], skills, SKILLS[skills[0]][-1]


def test_through_starts_record_alignment_demonstrations(tmp_path):
    """start=through: each episode starts with one block just past the open gap and ends the
    step it is aligned; the toolkit cuts the whole episode as that block's align segment."""
    root = record_push_barrier(tmp_path / "through", episodes=3, seed=50_000, camera=False,
                               start="through")
    for names, labels, skills, block in block_episodes(root):
        through, aligned = names.index(f"(through {block})"), names.index(f"(aligned {block})")
        assert labels[0, names.index("(barrier_open)")] == 1 and labels[0, through] == 1
        assert labels[0, aligned] == 0 and labels[-1, aligned] == 1
        assert labels[:-1, aligned].sum() == 0  # it ends the first step the block is aligned
        assert set(skills) == {SKILLS.index(f"align_{block}")}
    with pytest.raises(ValueError, match="start must be one of"):
        record_push_barrier(tmp_path / "bad", episodes=1, seed=0, camera=False, start="gap")


def test_after_records_the_expert_going_on_and_keep_after_gives_it_to_the_align_skill(tmp_path):
    """after=6: each through episode goes on 6 steps past the step its block is aligned; the
    toolkit's --keep-after 6 then gives the align skill those frames, where its effect holds."""
    root = record_push_barrier(tmp_path / "through", episodes=2, seed=50_000, camera=False,
                               start="through", after=6)
    for names, labels, _, block in block_episodes(root):
        aligned = np.flatnonzero(labels[:, names.index(f"(aligned {block})")])
        assert aligned[0] == len(labels) - 1 - 6
    skills_dir = tmp_path / "skills"
    assert main(["segment", str(root), "--pddl", "pddl/push_barrier", "--from-oracle",
                 "observation.predicates", "--output-dir", str(skills_dir),
                 "--keep-after", "6"]) == 0
    for skill_root in skills_dir.iterdir():
        ds = LeRobotDataset(skill_root)
        names = ds.features["observation.predicates"]["names"]
        for episode in range(ds.num_episodes):
            labels = ds.episode(episode)["observation.predicates"]
            assert labels[-7:, names.index(f"(aligned {skill_root.name[-1]})")].all()
    with pytest.raises(ValueError, match="after needs a through or transit start"):
        record_push_barrier(tmp_path / "bad", episodes=1, seed=0, camera=False, after=3)


def test_through_closed_starts_alignment_with_the_barrier_closed(tmp_path):
    """through_closed=1: every alignment demonstration starts with the barrier closed (as a
    closing mid-plan leaves it) and the block is still aligned with it closed."""
    root = record_push_barrier(tmp_path / "closed", episodes=2, seed=50_000, camera=False,
                               start="through", through_closed=1.0)
    for names, labels, skills, block in block_episodes(root):
        assert not labels[:, names.index("(barrier_open)")].any()
        assert labels[-1, names.index(f"(aligned {block})")] == 1
        assert set(skills) == {SKILLS.index(f"align_{block}")}
    with pytest.raises(ValueError, match="through_closed needs start=through"):
        record_push_barrier(tmp_path / "bad", episodes=1, seed=0, camera=False,
                            start="transit", through_closed=0.5)


def test_transit_align_starts_go_on_from_the_transit_to_the_alignment(tmp_path):
    """start=transit_align: the transit evaluation's starts, the episode ending once the block
    is aligned, so its align segment begins where the transit left the agent."""
    root = record_push_barrier(tmp_path / "ta", episodes=2, seed=90_000, camera=False,
                               start="transit_align")
    for names, labels, skills, block in block_episodes(root):
        assert labels[0, names.index(f"(through {block})")] == 0
        assert labels[-1, names.index(f"(aligned {block})")] == 1
        assert SKILLS[skills[0]] == f"push_through_{block}"
        assert SKILLS[skills[-1]] == f"align_{block}"


def test_transit_starts_record_transit_demonstrations(tmp_path):
    """start=transit: each episode starts where the transit skill's evaluation starts (the
    barrier open, the block on the start side) and ends the step the block is through; the
    toolkit cuts the whole episode as that block's push_through segment."""
    root = record_push_barrier(tmp_path / "transit", episodes=3, seed=60_000, camera=False,
                               start="transit")
    for names, labels, skills, block in block_episodes(root):
        through = names.index(f"(through {block})")
        assert labels[0, names.index("(barrier_open)")] == 1
        assert labels[:-1, through].sum() == 0 and labels[-1, through] == 1
        assert set(skills) == {SKILLS.index(f"push_through_{block}")}


# The checks of lerobot-doctor that read the format; the others judge the data's quality for
# training (frozen actions, constant features, episode length), which segments need not meet.
FORMAT_CHECKS = ("Metadata & Format Compliance", "Temporal Consistency", "Video Integrity",
                 "Feature Consistency")


def doctor(root) -> dict[str, str]:
    """lerobot-doctor's verdict per check on the dataset at `root` (an independent reader)."""
    done = subprocess.run([str(Path(sys.executable).with_name("lerobot-doctor")), "check",
                           str(root), "--json"], capture_output=True, text=True, timeout=300)
    assert done.stdout, done.stderr
    report = json.loads(done.stdout)
    return {check["name"]: check["severity"] for check in report["checks"]}


def test_lerobot_doctor_reads_the_recording_and_its_segments_as_valid_v3(dataset, tmp_path):
    verdicts = doctor(dataset.root)
    assert {name: verdicts[name] for name in FORMAT_CHECKS} == dict.fromkeys(FORMAT_CHECKS, "PASS")
    skills_dir = tmp_path / "skills"
    assert main(["segment", str(dataset.root), "--pddl", "pddl/push_barrier", "--from-oracle",
                 "observation.predicates", "--output-dir", str(skills_dir)]) == 0
    for skill in SKILLS:
        verdicts = doctor(skills_dir / skill)
        assert {name: verdicts[name] for name in FORMAT_CHECKS} == dict.fromkeys(
            FORMAT_CHECKS, "PASS"), skill


def test_an_unknown_until_atom_is_refused_by_name():
    env = gym.make("PACTS/PushBarrier-v0")
    with pytest.raises(ValueError, match=r"unknown atom '\(aligned x\)'"):
        demonstration(env, PushBarrierExpert(seed=SEED), seed=SEED, until="(aligned x)")
