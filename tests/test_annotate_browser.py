"""The annotation page in a real headless chromium, on a recorded cube-packing dataset: step,
set a keyframe, save, label; reload; start from the oracle and correct one transition."""

import http.client
import subprocess
import sys
from urllib.parse import urlparse

import numpy as np
import pytest
from browser_testing import ROOT, AnnotateServer, chromium, open_page, wait_for
from pacts_core.cli import main as pacts
from pacts_core.data.lerobot import LeRobotDataset
from pacts_core.toolkit.annotation import load_annotation
from pacts_core.toolkit.labels import dense_labels, label_agreement, oracle_labels
from pacts_core.toolkit.predicates import GroundDomain
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

PDDL = ROOT / "pddl" / "cube_packing"
CAMERA = "observation.images.camera"
TOLERANCE = 2  # pacts label --check-oracle's default jitter


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    root = tmp_path_factory.mktemp("annotate_browser") / "demos"
    argv = ["record-demos", "--env", "cube_packing", "--out", str(root), "--episodes", "1"]
    assert pacts([*argv, "--seed", "11", "--camera"]) == 0
    return root


@pytest.fixture(scope="module")
def domain():
    return GroundDomain(PDDL / "domain.pddl", PDDL / "problem.pddl")


@pytest.fixture(scope="module")
def driver():
    browser = chromium()
    yield browser
    browser.quit()


def body(driver):
    return driver.find_element(By.TAG_NAME, "body")


def go_to(driver, frame: int) -> None:
    body(driver).send_keys("g")
    field = driver.find_element(By.ID, "frame-input")
    field.send_keys(Keys.CONTROL, "a")
    field.send_keys(str(frame), Keys.ENTER)
    assert field.get_attribute("value") == str(frame)


def press(driver, atom: str, key: str) -> None:
    """Select the atom's row and press a key; wait until the server has saved the change."""
    driver.find_element(By.CSS_SELECTOR, f'.atom[data-atom="{atom}"]').click()
    driver.execute_script("document.getElementById('status').textContent = ''")
    body(driver).send_keys(key)
    wait_for(lambda: driver.find_element(By.ID, "status").text.startswith("saved"), what="save")


def test_set_a_keyframe_save_label_and_reload(recorded, domain, driver, tmp_path):
    keyframes = tmp_path / "keyframes.yaml"
    ds = LeRobotDataset(recorded)
    with AnnotateServer(recorded, "--pddl", PDDL, "--keyframes", keyframes) as server:
        assert open_page(driver, server.url) == "1"
        for _ in range(5):
            body(driver).send_keys(Keys.ARROW_RIGHT)
        assert driver.find_element(By.ID, "frame-input").get_attribute("value") == "5"
        frame = 40
        go_to(driver, frame)
        # The canvas shows frame 40 of the video, not a neighbour.
        shown = np.array(
            driver.execute_script(
                "const c = document.getElementById('frame');"
                "return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data);"
            ),
            dtype=np.int16,
        ).reshape(96, 96, 4)[..., :3]
        frames = ds.frames(0, CAMERA).astype(np.int16)
        errors = [np.abs(shown - f).mean() for f in frames]
        assert int(np.argmin(errors)) == frame and errors[frame] < 8, errors[frame]
        press(driver, "(packed red)", "t")
        saved = load_annotation(keyframes, domain)
        assert [(k.frame, k.values) for k in saved.episodes[0]] == [(frame, {"(packed red)": True})]
        labelled = tmp_path / "labelled"
        assert (
            pacts(
                ["label", str(recorded), "--pddl", str(PDDL), "--annotations", str(keyframes)]
                + ["--output", str(labelled)]
            )
            == 0
        )
        labels = LeRobotDataset(labelled).column("observation.predicates") > 0.5
        column = labels[:, domain.index("(packed red)")]
        assert not column[:frame].any() and column[frame:].all()

        driver.refresh()
        assert open_page(driver, server.url) == "1"
        items = [li.text for li in driver.find_elements(By.CSS_SELECTOR, "#keyframe-list li")]
        assert items == [f"{frame}: (packed red)=true"]
        state = driver.find_element(By.CSS_SELECTOR, '#episodes li[data-episode="0"] .state')
        assert state.text == "labelled"
        # Requests for files outside the page's own are refused, however the path is spelled.
        address = urlparse(server.url)
        for path in ("/static/../server.py", "/static/%2e%2e/server.py", "/../pyproject.toml"):
            connection = http.client.HTTPConnection(address.hostname, address.port, timeout=5)
            connection.request("GET", path)
            assert connection.getresponse().status == 404, path
            connection.close()
    assert server.process.returncode == 0  # Ctrl-C stops it cleanly


def test_oracle_suggestions_with_one_correction(recorded, domain, driver, tmp_path):
    keyframes = tmp_path / "keyframes.yaml"
    ds = LeRobotDataset(recorded)
    oracle = oracle_labels(ds, 0, domain)
    red = domain.index("(packed red)")
    packed_at = int(np.flatnonzero(oracle[:, red])[0])
    late = 10
    exported = tmp_path / "skills"
    with AnnotateServer(
        recorded, "--pddl", PDDL, "--keyframes", keyframes, "--output-dir", exported
    ) as server:
        assert open_page(driver, server.url) == "1"
        driver.execute_script("document.getElementById('status').textContent = ''")
        body(driver).send_keys("o")
        wait_for(lambda: driver.find_element(By.ID, "status").text.startswith("saved"))
        go_to(driver, packed_at)
        press(driver, "(packed red)", "x")  # the oracle's keyframe of (packed red) is removed
        go_to(driver, packed_at + late)
        press(driver, "(packed red)", "t")  # and set 10 frames later, as a person might
        driver.find_element(By.ID, "export").click()
        message = wait_for(
            lambda: (
                (text := driver.find_element(By.ID, "export-message").text).startswith(
                    ("done", "failed")
                )
                and text
            ),
            timeout_s=60,
            what="the export",
        )
        assert message == "done: wrote 4 dataset(s)", message
    for color in ("red", "green", "blue", "yellow"):
        assert LeRobotDataset(exported / f"pack_{color}").num_episodes == 1
    annotation = load_annotation(keyframes, domain)
    labels = dense_labels(annotation.episodes[0], len(oracle), domain)
    agreement = label_agreement(labels, oracle, domain, TOLERANCE)
    expected = [(f, "(packed red)") for f in range(packed_at + TOLERANCE, packed_at + late)]
    assert agreement.outside_tolerance == expected
    check = subprocess.run(
        [sys.executable, "-P", "-m", "pacts_core.cli", "label", str(recorded)]
        + ["--pddl", str(PDDL), "--annotations", str(keyframes), "--check-oracle"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert check.returncode == 1, check.stderr
    assert f"{late - TOLERANCE} errors beyond +-{TOLERANCE} frames" in check.stdout
    assert f"({packed_at + TOLERANCE}, '(packed red)')" in check.stdout


def test_a_bad_keyframe_file_is_shown_on_the_page_and_kept(recorded, driver, tmp_path):
    keyframes = tmp_path / "keyframes.yaml"
    text = "version: 1\nepisodes:\n  0:\n  - frame: 3\n    set: {(aligned t): true}\n"
    keyframes.write_text(text)
    with AnnotateServer(recorded, "--pddl", PDDL, "--keyframes", keyframes) as server:
        assert open_page(driver, server.url) == "error"
        banner = driver.find_element(By.ID, "error")
        assert "unknown predicate '(aligned t)'" in banner.text
    assert keyframes.read_text() == text
    assert "unknown predicate" in "".join(server.output)
