"""Bad input on the command line, as a new user gives it: every `pacts` and `pacts-ros` verb
answers with one line on stderr that names the problem and a non-zero exit, and writes nothing
(no traceback; PACTS_DEBUG=1 would show it)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "configs" / "cube_packing" / "pack_skill.yaml"
# The line of the domain's `(define`, the parenthesis left open when the last one is cut.
DEFINE_LINE = next(i for i, line in enumerate(
    (REPO / "pddl" / "cube_packing" / "domain.pddl").read_text().splitlines(), 1)
    if line.lstrip().startswith("(define"))


def broken_pddl(root: Path) -> Path:
    """The cube-packing domain with its last parenthesis missing."""
    folder = root / "pddl"
    shutil.copytree(REPO / "pddl" / "cube_packing", folder)
    domain = folder / "domain.pddl"
    text = domain.read_text().rstrip()
    assert text.endswith(")")
    domain.write_text(text[:-1] + "\n")
    return folder


CASES = {
    "train on a folder that is no dataset": (
        ["pacts", "train", "--config", str(CONFIG), "--set", "dataset=notds", "output=out"],
        "pacts train: error: notds is not a LeRobot dataset: notds/meta/info.json is missing"),
    "train with a misspelt config key": (
        ["pacts", "train", "--config", str(CONFIG), "--set", "train.stepz=3", "dataset=notds",
         "output=out"],
        "pacts train: error: unknown train keys ['stepz']; expected ['batch_size', 'betas', "
        "'checkpoint_every', 'device', 'ema_decay', 'grad_clip', 'lr', 'seed', 'steps', "),
    "export of a missing checkpoint": (
        ["pacts", "export", "runs/none/last", "out"],
        "pacts export: error: no checkpoint at runs/none/last (expected a directory with "
        "config.json)"),
    "segment with a domain missing its last parenthesis": (
        ["pacts", "segment", "notds", "--pddl", "pddl", "--from-oracle", "--output-dir", "out"],
        "pacts segment: error: domain pddl/domain.pddl is missing 1 closing ')' (the '(' at "
        f"line {DEFINE_LINE} is never closed)"),
    "record-demos with an option the env does not take": (
        ["pacts", "record-demos", "--env", "cube_packing", "--out", "out", "--episodes", "1",
         "--env-arg", "nope=1"],
        "unexpected keyword argument 'nope'"),
    "a launch file with an unknown action": (
        ["pacts-ros", "launch", "bad.launch.yaml"],
        "bad.launch.yaml: unsupported launch action 'nod'"),
    "a message type that does not exist": (
        ["pacts-ros", "topic", "pub", "-1", "/x", "std_msgs/msg/Strin", "{data: hi}"],
        "pacts-ros topic: error: unknown message type: unknown type 'std_msgs/msg/Strin'"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_input_gets_one_line_a_non_zero_exit_and_writes_nothing(tmp_path, case):
    command, expected = CASES[case]
    (tmp_path / "notds").mkdir()
    broken_pddl(tmp_path)
    (tmp_path / "bad.launch.yaml").write_text("launch:\n- nod: {pkg: x}\n")
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    env = {k: v for k, v in os.environ.items() if k != "PACTS_DEBUG"}
    tool = "pacts_core.cli" if command[0] == "pacts" else "ros2_verbs.cli"
    result = subprocess.run([sys.executable, "-P", "-m", tool, *command[1:]], cwd=tmp_path,
                            capture_output=True, text=True, timeout=120, env=env)
    lines = result.stderr.strip().splitlines()
    assert result.returncode != 0
    assert len(lines) == 1 and expected in lines[0], result.stderr
    assert "Traceback" not in result.stderr
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before


def test_the_debug_variable_shows_the_traceback(tmp_path):
    result = subprocess.run([sys.executable, "-P", "-m", "pacts_core.cli", "export",
                             "runs/none/last", "out"], cwd=tmp_path, capture_output=True,
                            text=True, timeout=60, env={**os.environ, "PACTS_DEBUG": "1"})
    assert result.returncode == 1 and "Traceback" in result.stderr
    assert "CheckpointError: no checkpoint at runs/none/last" in result.stderr
