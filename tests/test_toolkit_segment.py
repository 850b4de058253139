"""Segmentation into per-skill datasets: boundaries, contents, errors and the CLI."""

import hashlib

import numpy as np
import pytest
import yaml
from pacts_core.cli import main
from pacts_core.data.lerobot import LeRobotDataset, LeRobotWriter, VideoEncoding
from pacts_core.toolkit.annotation import AnnotationError, Keyframe
from pacts_core.toolkit.labels import annotation_from_oracle, dense_labels, oracle_labels
from pacts_core.toolkit.predicates import GroundDomain
from pacts_core.toolkit.segment import (
    Segment,
    find_segments,
    label_episodes,
    write_labelled_dataset,
    write_skill_datasets,
)
from pacts_core.toolkit.skills import skills_from_mapping
from pacts_core.toolkit.synthetic import COLORS, write_cube_packing_demo, write_pddl

SKILLS = {f"pack_{c}": f"(pack {c})" for c in COLORS}


def tree_digest(root) -> str:
    digest = hashlib.sha256()
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        digest.update(str(path.relative_to(root)).encode() + path.read_bytes())
    return digest.hexdigest()


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    base = tmp_path_factory.mktemp("segment")
    pddl = write_pddl(base / "pddl")
    domain = GroundDomain(pddl / "domain.pddl", pddl / "problem.pddl")
    truth = write_cube_packing_demo(base / "demo", episodes=3, seed=11, scale=2)
    return base, domain, LeRobotDataset(base / "demo"), truth


def test_segments_start_and_end_where_the_oracle_says(setup):
    _, domain, ds, truth = setup
    skills = skills_from_mapping(SKILLS, domain)
    labelling = label_episodes(ds, domain, annotation_from_oracle(ds, domain), skills)
    for episode, expected in enumerate(truth):
        segments = labelling.segments[episode]
        assert [s.skill for s in segments] == [f"pack_{c}" for c in expected.order]
        ends = [expected.completions[s.skill] for s in segments]
        assert [s.end for s in segments] == ends
        assert [s.start for s in segments] == [0, *ends[:-1]]  # back-filled to previous end
        oracle = oracle_labels(ds, episode, domain)
        for segment in segments:
            color = segment.skill.removeprefix("pack_")
            packed = oracle[:, domain.index(f"(packed {color})")]
            assert packed[segment.end] and not packed[segment.end - 1]


def test_skill_datasets_hold_the_segments(setup):
    base, domain, ds, truth = setup
    before = tree_digest(base / "demo")
    skills = skills_from_mapping(SKILLS, domain)
    labelling = label_episodes(ds, domain, annotation_from_oracle(ds, domain), skills)
    roots = write_skill_datasets(ds, domain, labelling, base / "skills", skills=list(skills))
    assert sorted(roots) == sorted(SKILLS)
    for skill, root in roots.items():
        out = LeRobotDataset(root)
        assert out.num_episodes == len(truth)  # every demo packs every cube once
        assert out.features["observation.predicates"]["names"] == domain.atoms
        for i in range(out.num_episodes):
            assert out.tasks_of(i) == [skill]
            got = out.episode(i)
            source = int(got["source.episode_index"][0, 0])
            frames = got["source.frame_index"][:, 0]
            segment = next(s for s in labelling.segments[source] if s.skill == skill)
            np.testing.assert_array_equal(frames, np.arange(segment.start, segment.end + 1))
            full = ds.episode(source)
            for key in ("observation.state", "action", "observation.oracle_predicates"):
                np.testing.assert_array_equal(got[key], full[key][frames])
            np.testing.assert_array_equal(
                got["observation.predicates"], oracle_labels(ds, source, domain)[frames]
            )
            effects = skills[skill]
            last = got["observation.predicates"][-1]
            assert all(last[domain.index(a)] == 1 for a in effects.add)
            assert all(last[domain.index(a)] == 0 for a in effects.delete)
    assert tree_digest(base / "demo") == before  # the input is never modified


def test_keep_after_extends_each_segment_past_its_end_within_the_episode(setup):
    base, domain, ds, truth = setup
    skills = skills_from_mapping(SKILLS, domain)
    labelling = label_episodes(ds, domain, annotation_from_oracle(ds, domain), skills)
    roots = write_skill_datasets(ds, domain, labelling, base / "skills_keep", skills=list(skills),
                                 keep_after=5)
    for skill, root in roots.items():
        out = LeRobotDataset(root)
        for i in range(out.num_episodes):
            got = out.episode(i)
            source = int(got["source.episode_index"][0, 0])
            segment = next(s for s in labelling.segments[source] if s.skill == skill)
            stop = min(segment.end + 1 + 5, ds.episode(source)["action"].shape[0])
            np.testing.assert_array_equal(got["source.frame_index"][:, 0],
                                          np.arange(segment.start, stop))
            # the kept frames are past the skill's end: its cube stays packed in every one
            tail = got["observation.predicates"][segment.end - segment.start:]
            assert len(tail) > 1
            assert tail[:, domain.index(f"(packed {skill.removeprefix('pack_')})")].all()
            # ... and marked, so that training gives their actions (the next skill's) no loss
            np.testing.assert_array_equal(got["after_end"][:, 0],
                                          got["source.frame_index"][:, 0] > segment.end)
    with pytest.raises(ValueError, match="keep_after must be >= 0"):
        write_skill_datasets(ds, domain, labelling, base / "skills_bad", skills=list(skills),
                             keep_after=-1)


def test_labelled_copy_has_labels_and_skill_index(setup):
    base, domain, ds, truth = setup
    skills = skills_from_mapping(SKILLS, domain)
    labelling = label_episodes(ds, domain, annotation_from_oracle(ds, domain), skills)
    root = write_labelled_dataset(ds, domain, labelling, base / "labelled", skills=list(skills))
    out = LeRobotDataset(root)
    assert out.num_frames == ds.num_frames and out.tasks_of(0) == ["pack all cubes"]
    index = out.episode(0)["skill_index"][:, 0]
    first = truth[0].order[0]
    end = truth[0].completions[f"pack_{first}"]
    assert set(index[:end]) == {list(SKILLS).index(f"pack_{first}")}
    assert index[-1] == -1  # the idle tail after the last pack belongs to no skill


def test_min_hold_ignores_a_flicker(setup):
    _, domain, _, _ = setup
    skills = skills_from_mapping({"pack_red": "(pack red)"}, domain)
    keyframes = [
        Keyframe(4, {"(packed red)": True}),
        Keyframe(5, {"(packed red)": False}),
        Keyframe(9, {"(packed red)": True}),
    ]
    labels = dense_labels(keyframes, 15, domain)
    assert find_segments(labels, 0, skills, domain)[0].end == 4
    assert find_segments(labels, 0, skills, domain, min_hold=3) == [
        Segment(skill="pack_red", episode=0, start=0, end=9)
    ]


def test_overlapping_segments_are_named(setup):
    _, domain, _, _ = setup
    skills = skills_from_mapping({"pack_red": "(pack red)", "pack_blue": "(pack blue)"}, domain)
    labels = dense_labels([Keyframe(6, {"(packed red)": True, "(packed blue)": True})], 10, domain)
    with pytest.raises(
        AnnotationError,
        match="episode 4: skills 'pack_red' and 'pack_blue' both complete at frame 6",
    ):
        find_segments(labels, 4, skills, domain)


def test_dataset_without_actions_is_named(setup, tmp_path):
    _, domain, _, _ = setup
    names = domain.atoms
    features = {"observation.oracle_predicates": {"dtype": "float32", "shape": [9], "names": names}}
    with LeRobotWriter(tmp_path / "ds", fps=10, robot_type="t", features=features) as w:
        w.add_frames({"observation.oracle_predicates": np.zeros((5, 9))}, task="a")
        w.save_episode()
    ds = LeRobotDataset(tmp_path / "ds")
    skills = skills_from_mapping(SKILLS, domain)
    labelling = label_episodes(ds, domain, annotation_from_oracle(ds, domain), skills)
    with pytest.raises(AnnotationError, match="has no feature 'action', needed in every skill"):
        write_skill_datasets(ds, domain, labelling, tmp_path / "out", skills=list(skills))


def test_video_frames_follow_their_segments(tmp_path):
    pddl = write_pddl(tmp_path / "pddl")
    domain = GroundDomain(pddl / "domain.pddl", pddl / "problem.pddl")
    write_cube_packing_demo(
        tmp_path / "demo", episodes=1, seed=5, image_size=16, video=VideoEncoding(crf=0)
    )
    ds = LeRobotDataset(tmp_path / "demo")
    skills = skills_from_mapping(SKILLS, domain)
    labelling = label_episodes(ds, domain, annotation_from_oracle(ds, domain), skills)
    roots = write_skill_datasets(
        ds, domain, labelling, tmp_path / "skills", skills=list(skills), video=VideoEncoding(crf=0)
    )
    source = ds.frames(0, "observation.images.camera").astype(np.int16)
    for root in roots.values():
        out = LeRobotDataset(root)
        frames = out.episode(0)["source.frame_index"][:, 0]
        got = out.frames(0, "observation.images.camera").astype(np.int16)
        error = np.abs(got - source[frames]).mean(axis=(1, 2, 3))
        # A second lossless encode only repeats the 4:2:0 round trip (~1 level on these
        # gradients); the neighbouring frame is >10 levels away.
        assert error.max() < 3.0, error
        assert np.abs(got[1:] - source[frames[:-1]]).mean() > 10


def test_cli_segment_and_label(setup, tmp_path, capsys):
    base, _, _, truth = setup
    keyframes = tmp_path / "keyframes.yaml"
    code = main(
        [
            "label",
            str(base / "demo"),
            "--pddl",
            str(base / "pddl"),
            "--from-oracle",
            "--keyframes-out",
            str(keyframes),
            "--check-oracle",
        ]
    )
    assert code == 0
    assert "0/" in capsys.readouterr().out
    code = main(
        [
            "segment",
            str(base / "demo"),
            "--pddl",
            str(base / "pddl"),
            "--annotations",
            str(keyframes),
            "--output-dir",
            str(tmp_path / "skills"),
        ]
    )
    assert code == 0
    assert f"pack_red: {len(truth)} segment(s)" in capsys.readouterr().out
    assert LeRobotDataset(tmp_path / "skills" / "pack_red").num_episodes == len(truth)
    keyframes.write_text(keyframes.read_text().replace("(packed red)", "(packed pink)", 1))
    code = main(
        [
            "segment",
            str(base / "demo"),
            "--pddl",
            str(base / "pddl"),
            "--annotations",
            str(keyframes),
            "--output-dir",
            str(tmp_path / "again"),
        ]
    )
    assert code == 2
    assert "unknown predicate '(packed pink)'" in capsys.readouterr().err
    assert not (tmp_path / "again").exists()


def test_relabelling_a_labelled_copy_replaces_its_labels(setup, tmp_path):
    base, domain, ds, _ = setup
    skills = skills_from_mapping(SKILLS, domain)
    labelling = label_episodes(ds, domain, annotation_from_oracle(ds, domain), skills)
    first = LeRobotDataset(
        write_labelled_dataset(ds, domain, labelling, tmp_path / "one", skills=list(skills))
    )
    relabelled = label_episodes(first, domain, annotation_from_oracle(first, domain), skills)
    second = LeRobotDataset(
        write_labelled_dataset(first, domain, relabelled, tmp_path / "two", skills=list(skills))
    )
    assert list(second.features) == list(first.features)  # replaced, not duplicated
    for key in ("observation.predicates", "skill_index", "source.frame_index", "action"):
        np.testing.assert_array_equal(second.episode(2)[key], first.episode(2)[key])


def test_cli_check_oracle_fails_on_shifted_keyframes(setup, tmp_path, capsys):
    base, _, _, _ = setup
    keyframes = tmp_path / "keyframes.yaml"
    args = ["label", str(base / "demo"), "--pddl", str(base / "pddl")]
    assert main([*args, "--from-oracle", "--keyframes-out", str(keyframes)]) == 0
    data = yaml.safe_load(keyframes.read_text())
    first_change, following = data["episodes"][0][1], data["episodes"][0][2]
    first_change["frame"] += 3  # 3 frames late: one frame beyond a 2-frame tolerance
    assert first_change["frame"] < following["frame"]  # (phases are >= 4 frames at scale 2)
    keyframes.write_text(yaml.safe_dump(data))
    code = main([*args, "--annotations", str(keyframes), "--check-oracle", "--tolerance", "2"])
    assert code == 1
    assert "errors beyond +-2 frames" in capsys.readouterr().out
    assert main(args + ["--annotations", str(keyframes)]) == 2
    assert "nothing to do" in capsys.readouterr().err


@pytest.fixture(scope="module")
def push_domain():
    return GroundDomain("pddl/push_barrier/domain.pddl", "pddl/push_barrier/problem.pddl")


def push_labels(domain, length, changes):
    """Dense labels from {atom: [(frame, value), ...]}, from the problem's initial state."""
    keyframes = {}
    for atom, points in changes.items():
        for frame, value in points:
            keyframes.setdefault(frame, {})[atom] = value
    return dense_labels([Keyframe(f, v) for f, v in sorted(keyframes.items())], length, domain)


def test_a_barrier_closed_in_front_of_the_block_cuts_an_interrupted_attempt(push_domain):
    skills = skills_from_mapping(push_domain.ground_actions(), push_domain)
    # opened at 3, closed at 7 with the T still on the start side, opened again at 10,
    # the T through at 13 and aligned at 14.
    labels = push_labels(push_domain, 16, {"(barrier_open)": [(3, True), (7, False), (10, True)],
                                           "(through t)": [(13, True)],
                                           "(aligned t)": [(14, True)]})
    # The attempt keeps the closed frames 7-9, up to the one before the barrier is open again.
    assert find_segments(labels, 0, skills, push_domain) == [
        Segment("open_barrier", 0, 0, 3),
        Segment("push_through_t", 0, 3, 9, interruption=7),
        Segment("open_barrier", 0, 7, 10),
        Segment("push_through_t", 0, 10, 13),
        Segment("align_t", 0, 13, 14),
    ]
    # Keeping only the first 2 closed frames ends the attempt at frame 8.
    assert find_segments(labels, 0, skills, push_domain, interruption_frames=2)[1] == Segment(
        "push_through_t", 0, 3, 8, interruption=7
    )
    with pytest.raises(ValueError, match="interruption_frames must be >= 1"):
        find_segments(labels, 0, skills, push_domain, interruption_frames=0)


def test_a_barrier_closed_behind_the_block_leaves_the_segment_whole(push_domain):
    skills = skills_from_mapping(push_domain.ground_actions(), push_domain)
    labels = push_labels(push_domain, 16, {"(barrier_open)": [(3, True), (9, False)],
                                           "(through t)": [(8, True)],
                                           "(aligned t)": [(14, True)]})
    assert find_segments(labels, 0, skills, push_domain) == [
        Segment("open_barrier", 0, 0, 3), Segment("push_through_t", 0, 3, 8),
        Segment("align_t", 0, 8, 14),
    ]


def test_a_skill_breaking_its_own_precondition_is_not_an_interruption(setup):
    _, domain, _, _ = setup
    skills = skills_from_mapping(SKILLS, domain)
    # pack_blue first; pack_red then grasps red (gripper_empty false) and releases it packed.
    labels = dense_labels([
        Keyframe(0, {"(gripper_empty)": True}),
        Keyframe(2, {"(gripper_empty)": False, "(holding blue)": True}),
        Keyframe(5, {"(gripper_empty)": True, "(holding blue)": False, "(packed blue)": True}),
        Keyframe(7, {"(gripper_empty)": False, "(holding red)": True}),
        Keyframe(11, {"(gripper_empty)": True, "(holding red)": False, "(packed red)": True}),
    ], 14, domain)
    assert find_segments(labels, 0, skills, domain) == [
        Segment("pack_blue", 0, 0, 5), Segment("pack_red", 0, 5, 11)
    ]
