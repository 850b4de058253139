"""`pacts annotate` without a browser: the session's edits, saves, undo and export, and the
server's errors. The browser itself is driven in test_annotate_browser.py."""

import logging
import socket
import time
from io import BytesIO

import numpy as np
import pytest
import yaml
from pacts_core.data.lerobot import LeRobotDataset
from pacts_core.toolkit.annotate.frames import FrameSheets, sheet_layout
from pacts_core.toolkit.annotate.server import create_app
from pacts_core.toolkit.annotate.session import AnnotationSession, true_runs
from pacts_core.toolkit.annotation import AnnotationError, load_annotation
from pacts_core.toolkit.labels import annotation_from_oracle, dense_labels, oracle_labels
from pacts_core.toolkit.predicates import GroundDomain
from pacts_core.toolkit.segment import find_segments, label_episodes
from pacts_core.toolkit.skills import skills_from_mapping
from pacts_core.toolkit.synthetic import write_cube_packing_demo, write_pddl
from PIL import Image
from starlette.testclient import TestClient

CAMERA = "observation.images.camera"


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    base = tmp_path_factory.mktemp("annotate")
    folder = write_pddl(base / "pddl")
    domain = GroundDomain(folder / "domain.pddl", folder / "problem.pddl")
    write_cube_packing_demo(base / "demo", episodes=3, seed=5, scale=3, image_size=32)
    return domain, base / "demo"


@pytest.fixture
def session(data, tmp_path):
    domain, demo = data
    return AnnotationSession(demo, domain, tmp_path / "keyframes.yaml", output_dir=tmp_path / "out")


def _finished(session, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    while session.export_progress.state == "running" and time.monotonic() < deadline:
        time.sleep(0.05)
    return session.export_progress


def test_true_runs_are_half_open_spans():
    column = np.array([0, 1, 1, 0, 1, 0, 0, 1], dtype=bool)
    assert true_runs(column) == [[1, 3], [4, 5], [7, 8]]
    assert true_runs(np.zeros(4, dtype=bool)) == []


def test_an_edit_is_saved_at_once_and_read_by_the_label_loader(session, data):
    domain, _ = data
    view = session.set_atom(0, 12, "(packed  red)", True)  # spacing is canonicalised
    assert view["keyframes"] == [{"frame": 12, "set": {"(packed red)": True}}]
    assert view["labels"][domain.index("(packed red)")] == [[12, view["length"]]]
    saved = load_annotation(session.keyframes_path, domain)
    assert saved.domain == "cube_packing"
    assert saved.episodes[0][0].frame == 12 and saved.episodes[0][0].values == {
        "(packed red)": True
    }
    labels = label_episodes(session.ds, domain, saved).labels[0]
    assert not labels[:12, domain.index("(packed red)")].any()
    assert labels[12:, domain.index("(packed red)")].all()


def test_edits_at_one_frame_share_its_keyframe_and_removal_empties_it(session):
    session.set_atom(1, 4, "(holding red)", True)
    view = session.set_atom(1, 4, "(gripper_empty)", False)
    assert view["keyframes"] == [
        {"frame": 4, "set": {"(holding red)": True, "(gripper_empty)": False}}
    ]
    session.set_atom(1, 4, "(holding red)", None)
    view = session.set_atom(1, 4, "(gripper_empty)", None)
    assert view["keyframes"] == [] and view["state"] == "unlabelled"
    assert 1 not in load_annotation(session.keyframes_path, session.domain).episodes


def test_undo_walks_back_every_kind_of_edit(session):
    session.set_atom(0, 3, "(holding red)", True)
    session.set_atom(0, 9, "(holding red)", False)
    session.set_checked(0, True)
    assert session.episode_state(0) == "checked"
    assert session.undo() == 0 and session.episode_state(0) == "labelled"
    assert session.undo() == 0
    assert [k.frame for k in session.annotation.episodes[0]] == [3]
    assert session.undo() == 0 and session.episode_state(0) == "unlabelled"
    assert session.undo() is None
    assert load_annotation(session.keyframes_path, session.domain).episodes == {}


def test_an_edit_after_checking_clears_the_check(session):
    session.set_atom(2, 0, "(gripper_empty)", True)
    session.set_checked(2, True)
    session.set_atom(2, 5, "(holding blue)", True)
    assert session.episode_state(2) == "labelled"
    with pytest.raises(AnnotationError, match="no keyframes to check"):
        session.set_checked(0, True)


def test_reopening_resumes_keyframes_and_checks(session, data, tmp_path):
    domain, demo = data
    session.set_atom(0, 7, "(holding green)", True)
    session.set_checked(0, True)
    reopened = AnnotationSession(demo, domain, session.keyframes_path)
    assert reopened.episode_state(0) == "checked"
    assert reopened.episode_view(0)["keyframes"] == [{"frame": 7, "set": {"(holding green)": True}}]
    assert "checked:\n- 0" in session.keyframes_path.read_text()


def test_the_oracle_suggestion_fills_back_to_the_oracle(session, data):
    domain, _ = data
    view = session.take_oracle(1)
    oracle = oracle_labels(session.ds, 1, domain)
    labels = dense_labels(session.annotation.episodes[1], view["length"], domain)
    np.testing.assert_array_equal(labels, oracle)
    assert view["oracle"] == view["labels"]
    changes = [int(f) + 1 for f in np.flatnonzero((oracle[1:] != oracle[:-1]).any(axis=1))]
    assert view["changes"] == sorted(set(changes) | {k["frame"] for k in view["keyframes"]})


def test_segments_are_the_ones_pacts_segment_cuts(session, data):
    domain, _ = data
    view = session.take_oracle(0)
    labels = dense_labels(session.annotation.episodes[0], view["length"], domain)
    skills = skills_from_mapping(domain.ground_actions(), domain)
    expected = find_segments(labels, 0, skills, domain)
    assert [(s["skill"], s["start"], s["end"]) for s in view["segments"]] == [
        (s.skill, s.start, s.end) for s in expected
    ]
    assert len(view["segments"]) == 4


def test_overlapping_segments_are_reported_not_raised(session):
    session.set_atom(0, 10, "(packed red)", True)
    view = session.set_atom(0, 10, "(packed green)", True)
    assert view["segments"] == []
    assert "both complete at frame 10" in view["segment_error"]


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda s: s.set_atom(0, 5, "(packed purple)", True), "unknown predicate"),
        (lambda s: s.set_atom(0, 100000, "(packed red)", True), "frame out of range"),
        (lambda s: s.set_atom(0, -1, "(packed red)", True), "frame out of range"),
        (lambda s: s.set_atom(0, 5, "(packed red)", "yes"), "true, false or null"),
        (lambda s: s.set_atom(7, 5, "(packed red)", True), "episode 7 does not exist"),
        (lambda s: s.episode_view(-1), "episode -1 does not exist"),
    ],
)
def test_bad_edits_are_named_and_change_nothing(session, call, message):
    session.set_atom(0, 2, "(holding red)", True)
    before = session.keyframes_path.read_text()
    with pytest.raises(AnnotationError, match=message):
        call(session)
    assert session.keyframes_path.read_text() == before


def test_a_keyframe_file_for_another_domain_is_refused_and_kept(data, tmp_path):
    domain, demo = data
    path = tmp_path / "keyframes.yaml"
    text = (
        "version: 1\ndomain: push_barrier\n"
        "episodes:\n  0:\n  - frame: 0\n    set: {(barrier_open): true}\n"
    )
    path.write_text(text)
    with pytest.raises(AnnotationError, match="made for PDDL domain 'push_barrier'"):
        AnnotationSession(demo, domain, path)
    path.write_text(text.replace("domain: push_barrier\n", ""))  # hand-written: atoms tell
    with pytest.raises(AnnotationError, match="unknown predicate"):
        AnnotationSession(demo, domain, path)
    assert "(barrier_open)" in path.read_text()


def test_a_keyframe_beyond_the_episode_in_the_file_is_refused(data, tmp_path):
    domain, demo = data
    path = tmp_path / "keyframes.yaml"
    path.write_text(
        "version: 1\nepisodes:\n  0:\n  - frame: 99999\n    set: {(packed red): true}\n"
    )
    with pytest.raises(AnnotationError, match="out of range"):
        AnnotationSession(demo, domain, path)


def test_a_folder_that_is_not_lerobot_v3_is_named(data, tmp_path):
    domain, _ = data
    with pytest.raises(ValueError, match="is not a LeRobot dataset"):
        AnnotationSession(tmp_path, domain, tmp_path / "k.yaml")


def test_export_writes_the_skill_datasets_with_progress(session, data):
    domain, _ = data
    session.take_oracle(0)
    session.take_oracle(2)
    session.start_export()
    progress = _finished(session)
    assert progress.state == "done", progress.message
    assert progress.done == progress.total == 2
    skill = LeRobotDataset(session.output_dir / "pack_red")
    assert skill.num_episodes == 2  # one segment of pack_red in each labelled episode
    session.start_export()  # again: the toolkit never overwrites, and says so
    again = _finished(session)
    assert again.state == "failed" and "already exists" in again.message


def test_sheets_hold_every_frame_in_a_grid(data):
    domain, demo = data
    ds = LeRobotDataset(demo)
    sheets = FrameSheets(ds)
    layout = sheets.layout(0, CAMERA)
    assert layout.per_sheet * layout.sheets >= ds.episodes["length"].iloc[0]
    image = np.asarray(Image.open(BytesIO(sheets.sheet(0, CAMERA, 0))))
    frames = ds.frames(0, CAMERA)
    first = image[: layout.height, : layout.width].astype(int)
    # JPEG at quality 85 over decoded h264: a few grey levels on average.
    assert np.abs(first - frames[0].astype(int)).mean() < 8
    wide = sheet_layout([480, 1280, 3], 2000)
    assert wide.width == 480 and wide.height == 180 and wide.columns * wide.width <= 2048
    with pytest.raises(IndexError, match="sheet 99"):
        sheets.sheet(0, CAMERA, 99)
    with pytest.raises(KeyError, match="not a video feature"):
        sheets.layout(0, "observation.state")


PAGE = "http://127.0.0.1:8000"  # where the page is served from: a loopback Host and Origin


def page_client(app) -> TestClient:
    """A client as the page is one: loopback Host, its own Origin on every request."""
    return TestClient(app, base_url=PAGE, headers={"Origin": PAGE})


def test_server_errors_are_json_on_the_page_and_in_the_log(session, caplog):
    client = page_client(create_app(session))
    assert client.get("/api/session").json()["domain"] == "cube_packing"
    with caplog.at_level(logging.WARNING, logger="pacts.annotate"):
        response = client.post(
            "/api/episodes/0/atoms", json={"frame": 3, "atom": "(packed purple)", "value": True}
        )
    assert response.status_code == 400 and "unknown predicate" in response.json()["error"]
    assert "unknown predicate" in caplog.text
    assert client.post("/api/episodes/0/atoms", content=b"{",
                       headers={"Content-Type": "application/json"}).json()["error"] == (
        "request body is not JSON"
    )
    assert (
        "lacks ['value']"
        in client.post("/api/episodes/0/atoms", json={"frame": 3, "atom": "(packed red)"}).json()[
            "error"
        ]
    )
    assert client.get("/api/episodes/9").status_code == 400
    bad_key = client.get("/api/episodes/0/video/observation.state/sheet/0.jpg")
    assert bad_key.status_code == 400 and "not a video feature" in bad_key.json()["error"]
    sheet = client.get(f"/api/episodes/0/video/{CAMERA}/sheet/0.jpg")
    assert sheet.headers["content-type"] == "image/jpeg"
    assert client.post("/api/undo", json={}).json() == {"episode": None}


@pytest.mark.parametrize("base, headers, body, problem", [
    ("http://evil.example:8000", {"Origin": "http://evil.example:8000"}, {},
     "Host 'evil.example:8000' is not"),  # DNS rebinding: a foreign name resolving to us
    (PAGE, {"Origin": "http://evil.example"}, {}, "must come from this page"),
    (PAGE, {}, {}, "must come from this page"),  # no Origin: not the page's fetch
    (PAGE, {"Origin": PAGE}, None, "must carry a JSON body"),  # a form post, no preflight
])
def test_foreign_hosts_and_cross_site_posts_are_refused_and_change_nothing(
        session, base, headers, body, problem):
    client = TestClient(create_app(session), base_url=base)
    before = session.keyframes_path.read_bytes() if session.keyframes_path.exists() else None
    edit = {"frame": 3, "atom": "(packed red)", "value": True}
    as_sent = (lambda fields: {"json": fields}) if body is not None else (
        lambda fields: {"data": {k: str(v) for k, v in fields.items()}})
    response = client.post("/api/episodes/0/atoms", headers=headers, **as_sent(edit))
    assert response.status_code == 403 and problem in response.json()["error"]
    assert client.post("/api/export", headers=headers, **as_sent({})).status_code == 403
    after = session.keyframes_path.read_bytes() if session.keyframes_path.exists() else None
    assert after == before and session.export_progress.state == "idle"
    if base != PAGE:
        assert client.get("/api/session").status_code == 403


def test_a_startup_error_is_what_every_request_answers(caplog):
    client = page_client(create_app(None, "demo is not a LeRobot dataset: info.json is missing"))
    response = client.get("/api/session")
    assert response.status_code == 409
    assert "not a LeRobot dataset" in response.json()["error"]
    assert client.get("/").status_code == 200  # the page loads and shows the error


def test_the_server_accepts_connections_once_it_prints_its_url(data, tmp_path):
    """Clients connect as soon as the URL is printed (CI's browser once came too early)."""
    from browser_testing import AnnotateServer

    domain, demo = data
    pddl = domain.domain_path.parent
    with AnnotateServer(demo, "--pddl", pddl, "--keyframes", tmp_path / "k.yaml") as server:
        port = int(server.url.rstrip("/").rsplit(":", 1)[1])
        socket.create_connection(("127.0.0.1", port), timeout=5).close()


def test_the_cli_annotation_matches_the_oracle_file_format(session, data, tmp_path):
    """Keyframes saved by the page and by `pacts label --keyframes-out` are one format."""
    domain, _ = data
    session.take_oracle(0)
    page = yaml.safe_load(session.keyframes_path.read_text())
    oracle = annotation_from_oracle(session.ds, domain)
    assert page["domain"] == oracle.domain
    assert page["episodes"][0] == [
        {"frame": k.frame, "set": dict(k.values)} for k in oracle.episodes[0]
    ]
