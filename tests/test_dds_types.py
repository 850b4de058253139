"""Message classes, CDR bytes and type hashes of pacts_ros.dds against independent references:
rosbags' own classes and serializer, and cyclonedds-python's serializer."""

from __future__ import annotations

import numpy as np
import pytest
from dds_testing import rosbags_store, sample_messages, to_idl, to_rosbags, unpadded_equal
from pacts_ros.dds.messages import MessageFieldError
from pacts_ros.dds.typesupport import DeserializationError, UnknownTypeError, registry
from pacts_ros.interfaces import (
    MessageValidationError,
    UnknownInterfaceError,
    action_chunk_array,
    beliefs_array,
    msg_type,
    validate_message,
)
from rosbags.typesys import get_types_from_msg


@pytest.mark.parametrize("typename", sorted(sample_messages(msg_type)))
def test_cdr_bytes_equal_rosbags_and_cyclonedds(typename):
    store = rosbags_store()
    message = sample_messages(msg_type)[typename]
    ours = bytes(registry().codec(typename).serialize(message))
    assert ours[:4] == b"\x00\x01\x00\x00"  # XCDR1 little endian, no options
    reference = bytes(store.serialize_cdr(to_rosbags(message, store), typename))
    assert unpadded_equal(ours, reference)
    assert unpadded_equal(ours, to_idl(message).serialize())
    decoded = registry().codec(typename).deserialize(ours)
    assert decoded == message
    assert type(decoded) is type(message)


def test_service_payloads_carry_the_request_header():
    SetGoal = msg_type("pacts_interfaces/srv/SetGoal")
    request = SetGoal.Request(goal="(packed red)")
    codec = registry().codec("pacts_interfaces/srv/SetGoal_Request")
    data = bytes(codec.serialize(request, header=(0xFEDCBA9876543210, 42)))
    store = rosbags_store()
    store.register(get_types_from_msg("string goal", "pacts_interfaces/msg/SetGoal_Request"))
    body = bytes(store.serialize_cdr(store.types["pacts_interfaces/msg/SetGoal_Request"](
        goal="(packed red)"), "pacts_interfaces/msg/SetGoal_Request"))
    # encapsulation, guid (u64 LE), seq (i64 LE), then the request exactly as a message
    assert data[:4] == b"\x00\x01\x00\x00"
    assert data[4:12] == (0xFEDCBA9876543210).to_bytes(8, "little")
    assert data[12:20] == (42).to_bytes(8, "little")
    assert unpadded_equal(data[20:], body[4:])
    idl = registry().idl_class("pacts_interfaces/srv/SetGoal_Request", service_header=True)
    wire = idl(cdds_request_header_guid=0xFEDCBA9876543210, cdds_request_header_seq=42,
               goal="(packed red)").serialize()
    assert unpadded_equal(data, wire)
    guid, seq, decoded = codec.deserialize_with_header(data)
    assert (guid, seq, decoded) == (0xFEDCBA9876543210, 42, request)


def test_type_hashes_match_ros():
    # Values computed by ROS 2 Jazzy's rosidl (ros2-wire.md).
    known = {
        "std_msgs/msg/String":
            "df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
        "std_srvs/srv/Trigger_Request":
            "d010825374ce8918e72bfd826c82603e60f45419e932ea976f807b74a863a199",
        "std_srvs/srv/Trigger_Response":
            "2d946c21e2fc3f1e9ca6986a8191d85fcc70097a8bb7771a053564bc47009cdf",
        "rmw_dds_common/msg/ParticipantEntitiesInfo":
            "91a0593bacdcc50ea9bdcf849a938b128412cc1ea821245c663bcd26f83c295e",
    }
    for typename, digest in known.items():
        assert registry().type_hash(typename) == f"RIHS01_{digest}"


def test_dds_names_of_types():
    assert registry().idl_class("std_msgs/msg/String").__idl_typename__ == \
        "std_msgs::msg::dds_::String_"
    assert registry().idl_class("std_srvs/srv/Trigger_Request",
                                service_header=True).__idl_typename__ == \
        "std_srvs::srv::dds_::Trigger_Request_"


def test_empty_request_has_the_placeholder_byte():
    data = bytes(registry().codec("std_srvs/srv/Trigger_Request").serialize(
        msg_type("std_srvs/srv/Trigger").Request(), header=(1, 2)))
    assert len(data) == 24 and data[20] == 0  # 4 + 16 header + uint8, padded to 4


def test_classes_take_defaults_kwargs_lists_and_numpy():
    Observation = msg_type("pacts_interfaces/msg/Observation")
    empty = Observation()
    assert empty.state.dtype == np.float32 and len(empty.state) == 0
    assert empty.header.stamp.sec == 0 and empty.state_names == []
    from_list = Observation(state=[1, 2.5], state_names=["x", "y"])
    from_numpy = Observation(state=np.array([1.0, 2.5]), state_names=("x", "y"))
    assert from_list == from_numpy
    assert from_numpy.state.dtype == np.float32
    chunk = msg_type("pacts_interfaces/msg/ActionChunk")(horizon=2, action_dim=2,
                                                        actions=np.arange(4, dtype=np.float64))
    chunk.actions = [0.5, 1.5, 2.5, 3.5]  # assignment converts too
    assert chunk.actions.dtype == np.float32
    assert msg_type("pacts_interfaces/msg/PlanStatus").SUCCEEDED == 3
    Trigger = msg_type("std_srvs/srv/Trigger")
    assert Trigger.Response(success=True).message == ""
    assert repr(Trigger.Request()) == "std_srvs.srv.Trigger_Request()"


def test_bad_fields_are_named_in_the_error():
    Observation = msg_type("pacts_interfaces/msg/Observation")
    with pytest.raises(TypeError, match="has no field 'stat'"):
        Observation(stat=[1.0])
    with pytest.raises(MessageFieldError, match="field 'state_names'.*takes a str"):
        Observation(state_names=[1, 2])
    with pytest.raises(MessageFieldError, match="1-D"):
        Observation(state=np.zeros((2, 3)))
    with pytest.raises(MessageFieldError, match="out of range for uint32"):
        msg_type("pacts_interfaces/msg/ActionChunk")(horizon=-1)
    with pytest.raises(MessageFieldError, match="takes a std_msgs/msg/Header"):
        Observation(header="now")
    with pytest.raises(AttributeError, match="no field 'nope'"):
        Observation().nope = 1


def test_unknown_and_malformed_type_names():
    with pytest.raises(UnknownInterfaceError, match="foo/msg/Bar"):
        msg_type("foo/msg/Bar")
    with pytest.raises(UnknownTypeError):
        registry().service_class("std_srvs/srv/DoesNotExist")
    with pytest.raises(ValueError, match="malformed type name"):
        msg_type("std_msgs/msg/String/extra")
    assert msg_type("std_msgs/String") is msg_type("std_msgs/msg/String")
    assert msg_type("std_srvs/Trigger") is msg_type("std_srvs/srv/Trigger")


def test_truncated_bytes_fail_to_decode():
    data = bytes(registry().codec("pacts_interfaces/msg/Observation").serialize(
        sample_messages(msg_type)["pacts_interfaces/msg/Observation"]))
    with pytest.raises(DeserializationError, match="pacts_interfaces/msg/Observation"):
        registry().codec("pacts_interfaces/msg/Observation").deserialize(data[:40])
    with pytest.raises(DeserializationError, match="not an XCDR1 payload"):
        registry().codec("std_msgs/msg/String").deserialize(b"\x01\x02")


def test_validation_helper_rejects_inconsistent_sizes():
    ActionChunk = msg_type("pacts_interfaces/msg/ActionChunk")
    good = ActionChunk(skill="pack_red", horizon=2, action_dim=3, actions=np.arange(6.0),
                       execute_steps=1)
    validate_message(good)
    assert action_chunk_array(good).shape == (2, 3)
    bad = ActionChunk(skill="pack_red", horizon=16, action_dim=4, actions=np.zeros(60))
    with pytest.raises(MessageValidationError,
                       match=r"horizon \(16\) x action_dim \(4\) = 64, but actions holds 60"):
        validate_message(bad)
    with pytest.raises(MessageValidationError, match="execute_steps"):
        validate_message(ActionChunk(horizon=1, action_dim=1, actions=[0.0], execute_steps=2))
    Beliefs = msg_type("pacts_interfaces/msg/PredicateBeliefs")
    beliefs = Beliefs(names=["a", "b"], horizon=2, beliefs=[0.1, 0.2, 0.3, 0.4],
                      next_state=[False, False])
    assert beliefs_array(beliefs).shape == (2, 2)
    with pytest.raises(MessageValidationError, match=r"in \[0, 1\]"):
        validate_message(Beliefs(names=["a"], horizon=1, beliefs=[1.5], next_state=[True]))
    with pytest.raises(MessageValidationError, match="3 values for 2 names"):
        validate_message(msg_type("pacts_interfaces/msg/PredicateState")(
            names=["a", "b"], values=[True, False, True]))
