"""cyclonedds IdlStruct classes for ROS types: they give each DDS topic its ROS type name.

Samples travel as bytes that rosbags' codec writes; these structs register the type with
Cyclone (name + XTypes information) and serve as an independent serializer in tests.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import cyclonedds.idl.types as idl_types
from cyclonedds.idl import IdlStruct, make_idl_struct
from rosbags.interfaces import Nodetype
from rosbags.typesys.base import normalize_fieldname

# ROS 2 maps char to uint8 and byte to octet in its generated IDL.
IDL_BASE_TYPES: dict[str, Any] = {
    "bool": bool,
    "byte": idl_types.byte,
    "char": idl_types.uint8,
    "int8": idl_types.int8,
    "uint8": idl_types.uint8,
    "int16": idl_types.int16,
    "uint16": idl_types.uint16,
    "int32": idl_types.int32,
    "uint32": idl_types.uint32,
    "int64": idl_types.int64,
    "uint64": idl_types.uint64,
    "float32": idl_types.float32,
    "float64": idl_types.float64,
}
# The two leading members rmw_cyclonedds puts in every request and reply (ros2-wire.md).
SERVICE_HEADER_FIELDS = {
    "cdds_request_header_guid": idl_types.uint64,
    "cdds_request_header_seq": idl_types.int64,
}


def dds_type_name(typename: str) -> str:
    """`pkg/msg/Name` -> `pkg::msg::dds_::Name_` (also for `pkg/srv/Name_Request`)."""
    pkg, kind, name = typename.split("/")
    return f"{pkg}::{kind}::dds_::{name}_"


def ros_type_name(dds_name: str) -> str | None:
    """Inverse of dds_type_name; None for a DDS type that does not follow the ROS scheme."""
    parts = dds_name.split("::")
    if len(parts) != 4 or parts[2] != "dds_" or not parts[3].endswith("_"):
        return None
    return f"{parts[0]}/{parts[1]}/{parts[3][:-1]}"


def make_idl_class(
    typename: str,
    fields: list[tuple[str, Any]],
    nested: Callable[[str], type[IdlStruct]],
    *,
    service_header: bool = False,
) -> type[IdlStruct]:
    """The IdlStruct of one ROS type; `nested` gives the struct of a referenced type."""
    members: dict[str, Any] = dict(SERVICE_HEADER_FIELDS) if service_header else {}
    for name, desc in fields:
        members[normalize_fieldname(name)] = _idl_type(desc, nested)
    class_name = typename.replace("/", "__") + ("__wire" if service_header else "")
    return make_idl_struct(class_name, dds_type_name(typename), members)


def _idl_type(desc: tuple[Any, Any], nested: Callable[[str], type[IdlStruct]]) -> Any:
    kind, args = desc
    if kind == Nodetype.BASE:
        base, bound = args
        if base == "string":
            return idl_types.bounded_str[bound] if bound else str
        return IDL_BASE_TYPES[base]
    if kind == Nodetype.NAME:
        return nested(args)
    sub, bound = args
    item = _idl_type(sub, nested)
    if kind == Nodetype.ARRAY:
        return idl_types.array[item, bound]
    return idl_types.sequence[item, bound] if bound else idl_types.sequence[item]
