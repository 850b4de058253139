"""ROS 2 YAML launch files: what they turn into, and a supervised run across real processes."""

from __future__ import annotations

import argparse
import re
import signal
import sys
import textwrap
import time

import pytest
import rclpy
import yaml
from pacts_ros.nodes.component_container import find_component, parse_loads
from pacts_ros.nodes.planner_node import parse_skills, step_order
from pacts_ros.nodes.skill_node import EXECUTE_STEPS, SAMPLE_AHEAD_STEPS
from pacts_ros.nodes.skill_runner import check_sample_ahead
from pacts_ros.paths import shared_file
from pacts_ros.spin import BackgroundSpin
from rclpy.executors import SingleThreadedExecutor
from ros2_verbs.interfaces import msg_type
from ros2_verbs.launcher import LaunchError, LaunchFile, package_share
from ros_testing import FAKE_PACKAGE, Process, make_fake_package, use_test_domain, wait_until

from ros2_verbs import cli


def write(path, text):
    path.write_text(textwrap.dedent(text))
    return path


def test_launch_file_becomes_ros_args(tmp_path, monkeypatch):
    monkeypatch.setenv("PACTS_TEST_ROBOT", "sim")
    params = write(tmp_path / "skills.yaml", "/**:\n  ros__parameters:\n    threshold: 0.6\n")
    write(tmp_path / "inner.yaml", """
        launch:
        - arg: {name: inner_name, default: inner}
        - executable: {cmd: "echo $(var inner_name) $(var env)", name: echo}
    """)
    main = write(tmp_path / "main.yaml", f"""
        launch:
        - arg: {{name: env, default: cube_packing}}
        - arg: {{name: skill}}
        - let: {{name: node_name, value: "$(var skill)"}}
        - node:
            pkg: pacts_ros
            exec: skill_node
            name: $(var node_name)
            namespace: skills
            param:
            - {{name: skill, value: $(var skill)}}
            - {{name: steps, value: "$(var steps_default)"}}
            - {{from: {params}}}
            - {{name: robot, value: $(env PACTS_TEST_ROBOT)}}
            remap:
            - {{from: /observation, to: /sim/observation}}
        - node: {{pkg: sim_bridge, exec: sim_bridge_node, if: "false"}}
        - include:
            file: $(dirname)/inner.yaml
            arg:
            - {{name: inner_name, value: included}}
    """)
    processes = LaunchFile(main, {"skill": "pack_red", "steps_default": "10"},
                           param_dir=tmp_path).parse()
    assert [p.label for p in processes] == ["pack_red-1", "echo-2"]
    command = processes[0].cmd
    assert command[:6] == [sys.executable, "-P", "-m", "ros2_verbs.cli", "run", "pacts_ros"]
    ros_args = command[command.index("--ros-args") + 1:]
    assert ros_args[:4] == ["-r", "__node:=pack_red", "-r", "__ns:=/skills"]
    files = [ros_args[i + 1] for i, a in enumerate(ros_args) if a == "--params-file"]
    assert files[1] == str(params)
    assert yaml.safe_load(open(files[0])) == {"/**": {"ros__parameters": {"skill": "pack_red",
                                                                          "steps": 10}}}
    assert yaml.safe_load(open(files[2]))["/**"]["ros__parameters"] == {"robot": "sim"}
    assert ros_args[-2:] == ["-r", "/observation:=/sim/observation"]
    assert processes[1].cmd == ["echo", "included", "cube_packing"]


@pytest.mark.parametrize("body, problem", [
    ("- arg: {name: skill}\n- node: {pkg: a, exec: b, name: $(var skill)}",
     "launch argument 'skill' has no default"),
    ("- node: {pkg: a, exec: b, name: $(var nope)}", "launch argument 'nope' is not set"),
    ("- timer: {period: 1}", "unsupported launch action 'timer'"),
    ("- node: {pkg: a, exec: b, name: $(eval 1+1)}", "unsupported substitution $(eval 1+1)"),
    ("- node: {exec: b}", "'node' needs 'pkg'"),
    ("- node: {pkg: a, exec: b, output: printer}", "output must be screen, log or both"),
])
def test_bad_launch_files_are_explained(tmp_path, body, problem):
    path = write(tmp_path / "bad.yaml", "launch:\n" + body + "\n")
    with pytest.raises(LaunchError, match=problem.replace("(", r"\(").replace(")", r"\)")
                       .replace("$", r"\$").replace("+", r"\+")):
        LaunchFile(path, {}).parse()


def test_packages_and_print_mode(tmp_path, capsys):
    assert (package_share("pacts_ros") / "package.xml").is_file()  # from the ament index
    assert (package_share("pacts_ros") / "launch" / "cube_packing.launch.yaml").is_file()
    path = write(tmp_path / "one.yaml", "launch:\n- node: {pkg: pacts_ros, exec: planner_node}\n")
    assert cli.main(["launch", str(path), "--print"]) == 0
    assert "planner_node-1:" in capsys.readouterr().out
    assert cli.main(["launch", "pacts_ros", "missing.yaml"]) == 1
    assert "has no launch file 'missing.yaml'" in capsys.readouterr().err


def test_supervised_launch_reports_a_crash_and_stops_everyone_on_sigint(tmp_path):
    use_test_domain()
    env = make_fake_package(tmp_path)
    path = write(tmp_path / "demo.yaml", f"""
        launch:
        - arg: {{name: greeting, default: hello}}
        - node:
            pkg: {FAKE_PACKAGE}
            exec: talker
            name: speaker
            namespace: demo
            param: [{{name: greeting, value: $(var greeting)}}]
            remap: [{{from: chatter, to: /greetings}}]
        - node: {{pkg: {FAKE_PACKAGE}, exec: crasher}}
        - node: {{pkg: {FAKE_PACKAGE}, exec: stubborn}}
    """)
    context = rclpy.Context()
    rclpy.init(context=context)
    listener = rclpy.create_node("launch_listener", context=context)
    heard = []
    listener.create_subscription(msg_type("std_msgs/msg/String"), "/greetings",
                                 lambda m: heard.append(m.data), 10)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(listener)
    spinner = BackgroundSpin(executor)
    launch = Process([sys.executable, "-P", "-m", "ros2_verbs.cli", "launch", str(path),
                      "greeting:=bonjour", "--sigterm-timeout", "1"], env=env)
    try:
        launch.wait_for_line("[speaker-1] node /demo/speaker greeting=bonjour", timeout=60)
        launch.wait_for_line("[ERROR] [crasher-2]: process has died", timeout=30)
        launch.wait_for_line("[stubborn-3] stubborn up", timeout=30)
        assert wait_until(lambda: heard, 15)  # remapped topic, parameter from the launch arg
        assert heard[0] == "bonjour"
        launch.proc.send_signal(signal.SIGINT)
        code = launch.proc.wait(30)
    finally:
        if launch.proc.poll() is None:
            launch.proc.kill()
        spinner.stop()
        context.try_shutdown()
    output = "\n".join(launch.stdout)
    assert code == 1  # the crash is a failure of the launch
    assert "exit code 3" in output and "[crasher-2] about to fail" in output
    assert "[speaker-1] talker stopped cleanly" in output
    assert "[INFO] [speaker-1]: process has finished cleanly" in output
    assert "failed to terminate 1 seconds after receiving the last signal, escalating to " \
           "SIGTERM" in output
    assert "[WARNING] [stubborn-3]: process exited with code -15 after being asked to stop" \
        in output


def launched_parameters(process) -> dict:
    args = process.cmd[process.cmd.index("--ros-args") + 1:]
    merged = {}
    for i, arg in enumerate(args):
        if arg == "--params-file":
            merged.update(yaml.safe_load(open(args[i + 1]))["/**"]["ros__parameters"])
    return merged


@pytest.mark.parametrize("launch,skills,planner", [
    ("cube_packing.launch.yaml", ["pack_red", "pack_green", "pack_blue", "pack_yellow"],
     {"home_service": "/sim_bridge/home", "step_pause_s": 2.0}),
    ("push_barrier.launch.yaml", ["open_barrier", "push_through_t", "push_through_l", "align_t",
                                  "align_l"],
     {"domain": "pddl/push_barrier/domain.pddl", "home_service": ""}),
    ("robosuite_pick_place.launch.yaml",
     ["pick_place_milk", "pick_place_bread", "pick_place_cereal", "pick_place_can"],
     {"skills": "config/robosuite_pick_place_skills.yaml", "debounce": 2}),
])
def test_shipped_launch_files_run_their_skills_on_shipped_checkpoints(tmp_path, launch, skills,
                                                                     planner):
    processes = LaunchFile(package_share("pacts_ros") / "launch" / launch, {},
                           param_dir=tmp_path).parse()
    params = {p.label.rsplit("-", 1)[0]: launched_parameters(p) for p in processes}
    assert list(params) == [*skills, "sim_bridge", "lifecycle_manager", "planner"]
    assert params["lifecycle_manager"]["node_names"] == skills  # brought up in this order
    respawned = {p.label.rsplit("-", 1)[0] for p in processes if p.respawn}
    assert respawned == {*skills, "planner"}
    assert params["sim_bridge"]["env"] == launch.split(".")[0]
    assert planner.items() <= params["planner"].items()
    for skill in skills:
        assert params[skill]["skill"] == skill
        assert (shared_file(params[skill]["checkpoint"]) / "model.safetensors").is_file()
        # the skill node's configure refuses a sample-ahead not below execute_steps
        execute = params[skill].get("execute_steps", EXECUTE_STEPS)
        check_sample_ahead(params[skill].get("sample_ahead_steps", SAMPLE_AHEAD_STEPS), execute)


def test_robosuite_skills_file_ranks_the_objects_tallest_first(tmp_path):
    launch = package_share("pacts_ros") / "launch" / "robosuite_pick_place.launch.yaml"
    processes = LaunchFile(launch, {}, param_dir=tmp_path).parse()
    planner = [p for p in processes if p.label.startswith("planner")][0]
    skills = parse_skills(launched_parameters(planner)["skills"])
    assert step_order(skills) == ("pick_place_cereal", "pick_place_milk", "pick_place_can",
                                  "pick_place_bread")
    assert step_order(parse_skills('{a: "(pack red)"}')) == ()
    with pytest.raises(ValueError, match="skill 'a': 'order' must be an integer, got 'first'"):
        parse_skills('{a: {action: "(pack red)", order: first}}')


@pytest.mark.parametrize("launch", ["cube_packing.launch.yaml", "push_barrier.launch.yaml",
                                    "robosuite_pick_place.launch.yaml"])
def test_container_launch_holds_the_same_nodes_as_components(tmp_path, launch):
    share = package_share("pacts_ros") / "launch" / launch
    separate = LaunchFile(share, {}, param_dir=tmp_path / "a").parse()
    containers = LaunchFile(share, {"container": "true"}, param_dir=tmp_path / "b").parse()
    assert [p.label for p in containers] == ["skill_container-1", "stack_container-2"]
    components = {}
    for process in containers:
        assert process.cmd[4:7] == ["run", "pacts_ros", "component_container"]
        loads, own = parse_loads(process.cmd[7:])
        assert own == ["--ros-args", "-r", f"__node:={process.label.rsplit('-', 1)[0]}"]
        for plugin, node_args in loads:
            find_component(plugin)  # every plugin resolves to a class
            name = node_args[node_args.index("-r") + 1].removeprefix("__node:=")
            components[name] = (plugin, launched_parameters(argparse.Namespace(cmd=node_args)))
    assert {n: params for n, (_, params) in components.items()} == \
        {p.label.rsplit("-", 1)[0]: launched_parameters(p) for p in separate}
    assert components["planner"][0] == "pacts_ros::PlannerNode"
    assert components["sim_bridge"][0] == "pacts_ros::SimBridgeNode"


@pytest.mark.parametrize("plugin, problem", [
    ("SkillNode", "expected '<package>::<Class>'"),
    ("no_such_pkg::X", "package 'no_such_pkg' is not installed"),
    ("pacts_ros::Nope", "pacts_ros offers: pacts_ros::LifecycleManager, pacts_ros::PlannerNode, "
                        "pacts_ros::SimBridgeNode, pacts_ros::SkillNode"),
])
def test_unknown_components_are_named(plugin, problem):
    with pytest.raises(ValueError, match=re.escape(problem)):
        find_component(plugin)


def test_a_component_whose_callback_raises_ends_its_container_and_the_launcher_names_it(
        tmp_path):
    use_test_domain()
    env = make_fake_package(tmp_path)
    path = write(tmp_path / "container.yaml", f"""
        launch:
        - node_container:
            pkg: pacts_ros
            exec: component_container
            name: box
            composable_node:
            - {{pkg: {FAKE_PACKAGE}, plugin: Raiser, name: raiser}}
            - {{pkg: {FAKE_PACKAGE}, plugin: QuietTalker, name: quiet_talker}}
    """)
    launch = Process([sys.executable, "-P", "-m", "ros2_verbs.cli", "launch", str(path)],
                     env=env)
    try:
        code = launch.proc.wait(60)
    finally:
        if launch.proc.poll() is None:
            launch.proc.kill()
    time.sleep(0.2)  # the drain threads
    output = "\n".join(launch.stdout)
    assert code == 1, output
    assert "[box-1] [ERROR] [/raiser]: a callback raised; the process ends:" in output
    assert "RuntimeError: raiser broke on purpose" in output
    assert "[ERROR] [box-1]: process has died" in output and "exit code 1" in output
