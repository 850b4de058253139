"""Sparse keyframes -> dense labels against the oracle, and malformed annotations."""

import numpy as np
import pytest
import yaml
from pacts_core.data.lerobot import LeRobotDataset
from pacts_core.toolkit.annotation import (
    Annotation,
    AnnotationError,
    Keyframe,
    annotation_from_data,
    load_annotation,
    save_annotation,
)
from pacts_core.toolkit.labels import (
    annotation_from_oracle,
    dense_labels,
    label_agreement,
    oracle_labels,
)
from pacts_core.toolkit.predicates import GroundDomain
from pacts_core.toolkit.synthetic import write_cube_packing_demo, write_pddl

JITTER = 2  # frames an annotator's keyframe may sit off the true transition in these tests


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    base = tmp_path_factory.mktemp("labels")
    folder = write_pddl(base / "pddl")
    domain = GroundDomain(folder / "domain.pddl", folder / "problem.pddl")
    write_cube_packing_demo(base / "demo", episodes=4, seed=3, scale=3)
    return domain, LeRobotDataset(base / "demo")


def test_oracle_keyframes_fill_back_to_the_oracle_exactly(setup):
    domain, ds = setup
    annotation = annotation_from_oracle(ds, domain)
    for episode, keyframes in annotation.episodes.items():
        oracle = oracle_labels(ds, episode, domain)
        length = ds.episodes["length"].iloc[episode]
        np.testing.assert_array_equal(dense_labels(keyframes, length, domain), oracle)
        # Sparse: one keyframe at 0 plus one per change (3 changes per cube), not one per frame.
        assert len(keyframes) == 1 + 4 * 3
    assert oracle_labels(ds, 0, domain).shape == (ds.episodes["length"].iloc[0], 9)


def test_jittered_keyframes_match_within_the_tolerance(setup, tmp_path):
    domain, ds = setup
    rng = np.random.default_rng(7)
    exact = annotation_from_oracle(ds, domain)
    jittered = Annotation(
        episodes={
            e: [kfs[0]]
            + [
                Keyframe(k.frame + int(rng.integers(-JITTER, JITTER + 1)), k.values)
                for k in kfs[1:]
            ]
            for e, kfs in exact.episodes.items()
        }
    )
    path = tmp_path / "keyframes.yaml"
    save_annotation(jittered, path, "annotated by a test")
    loaded = load_annotation(path, domain)  # the YAML format round-trips
    assert loaded.episodes == jittered.episodes
    differing = 0
    for episode, keyframes in loaded.episodes.items():
        oracle = oracle_labels(ds, episode, domain)
        labels = dense_labels(keyframes, len(oracle), domain)
        agreement = label_agreement(labels, oracle, domain, tolerance=JITTER)
        assert agreement.ok, agreement.outside_tolerance
        differing += agreement.mismatched_steps
        # With no tolerance the same jitter must show up as errors: the check can fail.
        assert label_agreement(labels, oracle, domain, 0).ok == (agreement.mismatched_steps == 0)
    assert differing > 0  # the jitter really moved some transitions


def test_agreement_flags_a_wrong_label_away_from_transitions(setup):
    domain, ds = setup
    oracle = oracle_labels(ds, 1, domain)
    labels = oracle.copy()
    labels[0, domain.index("(packed yellow)")] = True  # frame 0: far from any yellow transition
    agreement = label_agreement(labels, oracle, domain, tolerance=JITTER)
    assert agreement.outside_tolerance == [(0, "(packed yellow)")]


def test_initial_state_comes_from_the_problem(setup):
    domain, _ = setup
    labels = dense_labels([Keyframe(3, {"(holding red)": True})], 5, domain)
    assert labels[:, domain.index("(gripper_empty)")].all()  # never set: problem init, true
    np.testing.assert_array_equal(labels[:, domain.index("(holding red)")], [0, 0, 0, 1, 1])


def annotation_yaml(episodes) -> dict:
    return {"version": 1, "episodes": episodes}


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (
            annotation_yaml({0: [{"frame": 4, "set": {"(packed purple)": True}}]}),
            r"episode 0, frame 4: unknown predicate '\(packed purple\)'",
        ),
        (
            annotation_yaml({0: [{"frame": 4, "set": {"(packed red)": "yes"}}]}),
            r"episode 0, frame 4: \(packed red\) must be true or false",
        ),
        (
            annotation_yaml(
                {2: [{"frame": 5, "set": {"(packed red)": True}}, {"frame": 5, "set": {}}]}
            ),
            r"episode 2, frame 5: 'set' must map",
        ),
        (
            annotation_yaml(
                {
                    2: [
                        {"frame": 5, "set": {"(packed red)": True}},
                        {"frame": 5, "set": {"(packed red)": False}},
                    ]
                }
            ),
            r"episode 2 lists frame\(s\) \[5\] more than once",
        ),
        (annotation_yaml({0: [{"frame": -1, "set": {"(packed red)": True}}]}), "integer >= 0"),
        (annotation_yaml({0: [{"at": 3}]}), "each keyframe is"),
        (annotation_yaml({"first": [{"frame": 3, "set": {}}]}), "'first' is not an integer"),
        ({"version": 2, "episodes": {}}, "version 2, expected 1"),
    ],
)
def test_malformed_annotations_are_named(setup, data, message):
    domain, _ = setup
    with pytest.raises(AnnotationError, match=message):
        annotation_from_data(data, domain, "notes.yaml")


def test_keyframe_out_of_range_is_named(setup):
    domain, ds = setup
    length = int(ds.episodes["length"].iloc[1])
    annotation = annotation_from_data(
        annotation_yaml({1: [{"frame": length, "set": {"(packed red)": True}}]}), domain, "a"
    )
    with pytest.raises(
        AnnotationError, match=rf"episode 1: keyframe\(s\) at frame \[{length}\] out of range"
    ):
        annotation.check_dataset(list(ds.episodes["length"]))
    annotation = annotation_from_data(
        annotation_yaml({9: [{"frame": 0, "set": {"(packed red)": True}}]}), domain, "a"
    )
    with pytest.raises(AnnotationError, match="episode 9 is annotated but the dataset has 4"):
        annotation.check_dataset(list(ds.episodes["length"]))


def test_bad_yaml_and_missing_oracle_feature(setup, tmp_path):
    domain, ds = setup
    path = tmp_path / "broken.yaml"
    path.write_text("version: 1\nepisodes: {0: [frame: 1\n")
    with pytest.raises(AnnotationError, match="broken.yaml: not valid YAML"):
        load_annotation(path, domain)
    with pytest.raises(AnnotationError, match="no feature 'observation.oracle'"):
        annotation_from_oracle(ds, domain, "observation.oracle")
    with pytest.raises(AnnotationError, match="must list one ground atom name per column"):
        annotation_from_oracle(ds, domain, "timestamp")
    path.write_text(yaml.safe_dump(annotation_yaml({0: [{"frame": 0, "set": {"(x)": True}}]})))
    with pytest.raises(AnnotationError, match=r"unknown predicate '\(x\)'"):
        load_annotation(path, domain)
