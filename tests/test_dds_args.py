"""--ros-args, names, parameter files, discovery configuration and QoS mapping (no network)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest
from pacts_ros.dds import config
from pacts_ros.dds.arguments import (
    ParameterOverride,
    RosArgumentError,
    parse_ros_args,
    remove_ros_args,
)
from pacts_ros.dds.exceptions import InvalidNamespaceException, InvalidTopicNameException
from pacts_ros.dds.names import RemapRule, expand_name, normalize_namespace, remap_name
from pacts_ros.dds.parameter import (
    Parameter,
    ParameterFileError,
    load_parameter_file,
    node_pattern_matches,
)
from pacts_ros.dds.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    dds_qos,
    qos_profile_latched,
)


def test_ros_args_sections_are_parsed_in_order(tmp_path):
    params = tmp_path / "p.yaml"
    params.write_text("/**:\n  ros__parameters:\n    a: 1\n")
    argv = ["node", "--flag", "--ros-args", "-p", "seed:=3", "-r", "__node:=pack_red",
            "--params-file", str(params), "-r", "pack_red:/obs:=/observation", "--log-level",
            "debug", "--", "tail", "--ros-args", "-p", "names:=[a, b]"]
    parsed = parse_ros_args(argv)
    assert parsed.parameter_sources == [ParameterOverride("seed", 3), params,
                                        ParameterOverride("names", ["a", "b"])]
    assert parsed.node_name_override("skill_node") == "pack_red"
    assert parsed.remap_rules[1] == RemapRule("/obs", "/observation", node="pack_red")
    assert parsed.log_levels == [("", "debug")]
    assert remove_ros_args(argv) == ["node", "--flag", "tail"]


@pytest.mark.parametrize("argv, problem", [
    (["--ros-args", "-p", "seed"], "must look like"),
    (["--ros-args", "--bogus", "x"], "unknown argument '--bogus'"),
    (["--ros-args", "-p"], "needs a value"),
    (["--ros-args", "--params-file", "/no/such.yaml"], "no such file"),
])
def test_bad_ros_args_are_explained(argv, problem):
    with pytest.raises(RosArgumentError, match=problem):
        parse_ros_args(argv)


def test_names_expand_and_remap_like_rcl():
    assert expand_name("~/enable", "pack_red", "/") == "/pack_red/enable"
    assert expand_name("~/beliefs", "pack_red", "/skills") == "/skills/pack_red/beliefs"
    assert expand_name("observation", "pack_red", "/skills") == "/skills/observation"
    assert expand_name("/observation", "pack_red", "/skills") == "/observation"
    rules = [RemapRule("observation", "/sim/obs"), RemapRule("~/enable", "/x", node="other")]
    assert remap_name("/observation", rules, "pack_red", "/") == "/sim/obs"
    assert remap_name("/pack_red/enable", rules, "pack_red", "/") == "/pack_red/enable"
    assert normalize_namespace("skills/") == "/skills"
    with pytest.raises(InvalidTopicNameException, match="token '1x'"):
        expand_name("1x", "n", "/")
    with pytest.raises(InvalidNamespaceException):
        normalize_namespace("/bad ns")


def test_parameter_files_flatten_and_match_nodes(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text(
        "/**:\n  ros__parameters:\n    threshold: 0.7\n"
        "skills:\n  pack_red:\n    ros__parameters:\n      skill: pack_red\n"
        "      sampler: {steps: 10, kind: ddim}\n"
    )
    entries = load_parameter_file(path)
    assert entries == [("/**", {"threshold": 0.7}),
                       ("/skills/pack_red", {"skill": "pack_red", "sampler.steps": 10,
                                             "sampler.kind": "ddim"})]
    assert node_pattern_matches("/**", "/skills/pack_red")
    assert node_pattern_matches("/skills/pack_*", "/skills/pack_red")
    assert node_pattern_matches("/**/pack_red", "/pack_red")
    assert not node_pattern_matches("/pack_red", "/skills/pack_red")
    bad = tmp_path / "bad.yaml"
    bad.write_text("node:\n  threshold: 1\n")
    with pytest.raises(ParameterFileError, match="not under a 'ros__parameters' key"):
        load_parameter_file(bad)
    mixed = tmp_path / "mixed.yaml"
    mixed.write_text("n:\n  ros__parameters:\n    xs: [1, a]\n")
    with pytest.raises(ParameterFileError, match="'xs'"):
        load_parameter_file(mixed)


def test_parameter_types_follow_rclpy():
    assert Parameter("a", value=3).type_ == Parameter.Type.INTEGER
    assert Parameter("a", value=3.0).type_ == Parameter.Type.DOUBLE
    assert Parameter("a", value=[True]).type_ == Parameter.Type.BOOL_ARRAY
    assert Parameter("a", value=[]).type_ == Parameter.Type.STRING_ARRAY
    message = Parameter("names", value=["a", "b"]).to_parameter_msg()
    assert Parameter.from_parameter_msg(message).value == ["a", "b"]
    with pytest.raises(ValueError, match="not of type DOUBLE"):
        Parameter("a", Parameter.Type.DOUBLE, 1)


def test_cyclone_config_is_loopback_by_default(monkeypatch):
    for name in ("CYCLONEDDS_URI", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS",
                 "ROS_LOCALHOST_ONLY"):
        monkeypatch.delenv(name, raising=False)
    root = ET.fromstring(config.cyclone_config())
    assert root.find("./Domain/General/Interfaces/NetworkInterface").get("address") == \
        "127.0.0.1"
    assert root.find("./Domain/General/AllowMulticast").text == "false"
    assert [p.get("address") for p in root.iter("Peer")] == ["127.0.0.1"]
    assert root.find("./Domain/Discovery/MaxAutoParticipantIndex").text == "32"
    monkeypatch.setenv("ROS_STATIC_PEERS", "10.0.0.5;robot.local")
    root = ET.fromstring(config.cyclone_config())
    assert [p.get("address") for p in root.iter("Peer")] == ["127.0.0.1", "10.0.0.5",
                                                             "robot.local"]
    assert root.find("./Domain/General/Interfaces") is None
    monkeypatch.setenv("CYCLONEDDS_URI", "file:///etc/cyclone.xml")
    assert config.cyclone_config() is None


def test_domain_id_is_read_and_checked(monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "42")
    assert config.domain_id() == 42
    monkeypatch.setenv("ROS_DOMAIN_ID", "300")
    with pytest.raises(ValueError, match="outside 0..232"):
        config.domain_id()
    monkeypatch.setenv("ROS_DOMAIN_ID", "x")
    with pytest.raises(ValueError, match="not an integer"):
        config.domain_id()


def test_qos_profiles_map_to_explicit_cyclone_policies():
    names = {type(p).__name__: p for p in dds_qos(qos_profile_latched, writer=True)}
    assert "Reliability.Reliable" in names and "Durability.TransientLocal" in names
    assert names["History.KeepLast"].depth == 1
    assert names["DataRepresentation"].use_cdrv0_representation
    assert not names["DataRepresentation"].use_xcdrv2_representation
    keep_all = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                          reliability=ReliabilityPolicy.BEST_EFFORT)
    names = {type(p).__name__ for p in dds_qos(keep_all, writer=False, user_data=b"k=v;")}
    assert {"History.KeepAll", "Reliability.BestEffort", "Durability.Volatile",
            "Userdata"} <= names
    best = QoSProfile(depth=5, durability=DurabilityPolicy.BEST_AVAILABLE)
    assert "Durability.Volatile" in {type(p).__name__ for p in dds_qos(best, writer=False)}
    with pytest.raises(ValueError, match="history policy or a depth"):
        QoSProfile()
