"""The ROS 2 type system without ROS: rosbags' Jazzy store plus .msg/.srv files found on disk.

One registry per process resolves a type name to its message class, its CDR codec (rosbags'
generated code, XCDR1 little endian, payload padded to 4 bytes as Cyclone's writers do), its
cyclonedds IdlStruct and its RIHS01 type hash.
"""

from __future__ import annotations

import os
import struct
import threading
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from cyclonedds.idl import IdlStruct
from rosbags.interfaces import Nodetype
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.base import normalize_fieldname
from rosbags.typesys.store import Typestore

from .idl import make_idl_class
from .messages import Message, ServiceType, make_message_class, make_service_class
from .std_services import STANDARD_SERVICES

SERVICE_HEADER = struct.Struct("<Qq")
SERVICE_HEADER_BE = struct.Struct(">Qq")
EMPTY_STRUCT_FIELD = ("structure_needs_at_least_one_member", (Nodetype.BASE, ("uint8", 0)))


class UnknownTypeError(LookupError):
    """A type name that neither rosbags' store nor any interface file defines."""


class DeserializationError(ValueError):
    """Bytes that do not decode as the expected type."""


def split_type_name(name: str, kinds: tuple[str, ...] = ("msg", "srv")) -> tuple[str, str, str]:
    """`pkg/msg/Name` (or `pkg/Name`) -> (pkg, kind, Name); raises ValueError on other shapes."""
    parts = name.strip().strip("/").split("/")
    if len(parts) == 3 and parts[1] in kinds and all(parts):
        return parts[0], parts[1], parts[2]
    if len(parts) == 2 and all(parts):
        return parts[0], "", parts[1]
    raise ValueError(
        f"malformed type name {name!r}: expected 'package/{'|'.join(kinds)}/Name'"
    )


def default_search_roots() -> list[Path]:
    """Directories holding interface packages (<root>/<pkg>/msg/*.msg, <root>/<pkg>/srv/*.srv)."""
    roots = [Path(p) for p in os.environ.get("PACTS_INTERFACES_PATH", "").split(os.pathsep) if p]
    repo_root = Path(__file__).resolve().parents[3]
    if (repo_root / "pacts_interfaces" / "package.xml").is_file():
        roots.append(repo_root)
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            roots.append(Path(prefix) / "share")
    return roots


class _CharAsUint8(Mapping):
    """Field definitions as ROS hashes them: char counts as uint8 (rosbags hashes it as char)."""

    def __init__(self, fielddefs: Mapping[str, Any]) -> None:
        self._fielddefs = fielddefs

    def __getitem__(self, name: str) -> Any:
        consts, fields = self._fielddefs[name][:2]
        return consts, [(n, _char_to_uint8(desc)) for n, desc in fields]

    def __iter__(self) -> Iterator[str]:
        return iter(self._fielddefs)

    def __len__(self) -> int:
        return len(self._fielddefs)


def _char_to_uint8(desc: Any) -> Any:
    kind, args = desc
    if kind == Nodetype.BASE and args[0] == "char":
        return kind, ("uint8", args[1])
    if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        return kind, (_char_to_uint8(args[0]), args[1])
    return desc


class _HashView:
    def __init__(self, fielddefs: Mapping[str, Any]) -> None:
        self.fielddefs = _CharAsUint8(fielddefs)


class Codec:
    """CDR (de)serialisation of one type, optionally behind the 16-byte service header."""

    __slots__ = ("typename", "cls", "_store", "_getsize", "_ser", "_de_le", "_de_be")

    def __init__(self, store: Typestore, typename: str) -> None:
        msgdef = store.get_msgdef(typename)
        self.typename = typename
        self.cls = msgdef.cls
        self._store = store
        self._getsize = msgdef.getsize_cdr
        self._ser = msgdef.serialize_cdr_le
        self._de_le = msgdef.deserialize_cdr_le
        self._de_be = msgdef.deserialize_cdr_be

    def serialize(self, message: Any, header: tuple[int, int] | None = None) -> bytearray:
        if getattr(message, "__msgtype__", None) != self.typename:
            raise TypeError(
                f"expected a {self.typename} message, got {type(message).__module__}."
                f"{type(message).__name__}"
            )
        offset = 20 if header is not None else 4
        size = offset + self._getsize(0, message, self._store)
        data = bytearray((size + 3) & ~3)
        data[1] = 1  # encapsulation CDR_LE, options 0
        if header is not None:
            SERVICE_HEADER.pack_into(data, 4, header[0] & 0xFFFFFFFFFFFFFFFF, header[1])
        self._ser(memoryview(data)[offset:], 0, message, self._store)
        return data

    def deserialize(self, data: bytes | bytearray | memoryview) -> Any:
        return self._decode(data, 4)

    def deserialize_with_header(self, data: bytes | bytearray | memoryview) -> tuple[int, int, Any]:
        if len(data) < 20:
            raise DeserializationError(f"{self.typename}: {len(data)} bytes hold no service header")
        layout = SERVICE_HEADER if data[1] else SERVICE_HEADER_BE
        guid, seq = layout.unpack_from(data, 4)
        return guid, seq, self._decode(data, 20)

    def _decode(self, data: bytes | bytearray | memoryview, offset: int) -> Any:
        if len(data) < offset or data[0] != 0 or data[1] not in (0, 1):
            raise DeserializationError(f"{self.typename}: not an XCDR1 payload")
        # A private writable copy: numpy arrays decoded from it can be modified by callbacks.
        body = memoryview(bytearray(data))[offset:]
        decode = self._de_le if data[1] else self._de_be
        try:
            message, end = decode(body, 0, self.cls, self._store)
        except (SerdeError, struct.error, UnicodeDecodeError, ValueError, IndexError) as exc:
            raise DeserializationError(f"could not decode {self.typename}: {exc}") from exc
        if end + 3 < len(body):  # writers pad the payload to a multiple of 4
            raise DeserializationError(
                f"{self.typename}: {len(body) - end} bytes left over after decoding"
            )
        return message


class TypeRegistry:
    """Resolves ROS type names for this process (classes, codecs, IDL structs, hashes)."""

    def __init__(self, search_roots: list[Path] | None = None) -> None:
        self.store = get_typestore(Stores.ROS2_JAZZY)
        self.search_roots = default_search_roots() if search_roots is None else search_roots
        self._lock = threading.RLock()
        self._classes: dict[str, type[Message]] = {}
        self._services: dict[str, type[ServiceType]] = {}
        self._codecs: dict[str, Codec] = {}
        self._idl: dict[tuple[str, bool], type[IdlStruct]] = {}
        self._hashes: dict[str, str] = {}

    # ---- names -------------------------------------------------------------------------
    def canonical_name(self, name: str, kind: str | None = None) -> str:
        """Full `pkg/kind/Name`; `pkg/Name` is looked up as a message first, then a service."""
        pkg, given_kind, short = split_type_name(name)
        if given_kind:
            if kind and given_kind != kind:
                raise ValueError(f"{name!r} is a {given_kind} type, expected a {kind} type")
            return f"{pkg}/{given_kind}/{short}"
        for candidate in ([kind] if kind else ["msg", "srv"]):
            full = f"{pkg}/{candidate}/{short}"
            if self._is_known(full):
                return full
        raise UnknownTypeError(self._unknown_message(f"{pkg}/{kind or 'msg|srv'}/{short}"))

    def _is_known(self, full: str) -> bool:
        try:
            self._ensure_defined(full)
        except UnknownTypeError:
            return False
        return True

    # ---- public lookups ------------------------------------------------------------------
    def message_class(self, name: str) -> type[Message]:
        pkg, kind, short = split_type_name(name)
        if kind == "srv":
            if not short.endswith(("_Request", "_Response")):
                raise ValueError(f"{name!r} is a service type, not a message type")
            full = f"{pkg}/srv/{short}"
        else:
            full = self.canonical_name(name, "msg")
        with self._lock:
            if full not in self._classes:
                self._ensure_defined(full)
                self._build_class(full)
            return self._classes[full]

    def service_class(self, name: str) -> type[ServiceType]:
        full = self.canonical_name(name, "srv")
        with self._lock:
            if full not in self._services:
                self._ensure_defined(full)
                self._services[full] = make_service_class(
                    full,
                    self.message_class(f"{full}_Request"),
                    self.message_class(f"{full}_Response"),
                )
            return self._services[full]

    def codec(self, typename: str) -> Codec:
        codec = self._codecs.get(typename)
        if codec is None:
            with self._lock:
                self.message_class(typename)  # our class must be in the store before codegen
                codec = self._codecs.setdefault(typename, Codec(self.store, typename))
        return codec

    def idl_class(self, typename: str, *, service_header: bool = False) -> type[IdlStruct]:
        key = (typename, service_header)
        with self._lock:
            if key not in self._idl:
                self._ensure_defined(typename)
                fields = self.store.fielddefs[typename][1]
                self._idl[key] = make_idl_class(
                    typename,
                    fields,
                    lambda sub: self.idl_class(sub),
                    service_header=service_header,
                )
            return self._idl[key]

    def type_hash(self, typename: str) -> str:
        """RIHS01 hash as ROS 2 computes it (rosidl), for endpoint user data."""
        with self._lock:
            if typename not in self._hashes:
                self._ensure_defined(typename)
                view = _HashView(self.store.fielddefs)
                self._hashes[typename] = Typestore.hash_rihs01(view, typename)  # type: ignore[arg-type]
            return self._hashes[typename]

    def message_definition(self, typename: str) -> str:
        """The .msg text (with dependencies) rosbag2 stores in its metadata."""
        self._ensure_defined(typename)
        return self.store.generate_msgdef(typename, ros_version=2)[0]

    # ---- definitions -------------------------------------------------------------------
    def _ensure_defined(self, full: str) -> None:
        with self._lock:
            pkg, kind, short = split_type_name(full)
            if kind == "srv" and not short.endswith(("_Request", "_Response")):
                if f"{full}_Request" not in self.store.fielddefs:
                    self._register_service(full, self._service_text(full))
                return
            if full in self.store.fielddefs:
                return
            if kind == "srv":
                base = full.rsplit("_", 1)[0]
                self._register_service(base, self._service_text(base))
                return
            path = self._find_file(pkg, "msg", short)
            self._register({full: self._parse(path.read_text(), full)})

    def _service_text(self, full: str) -> str:
        if full in STANDARD_SERVICES:
            return STANDARD_SERVICES[full]
        pkg, _, short = split_type_name(full)
        return self._find_file(pkg, "srv", short).read_text()

    def _find_file(self, pkg: str, kind: str, short: str) -> Path:
        for root in self.search_roots:
            candidate = root / pkg / kind / f"{short}.{kind}"
            if candidate.is_file():
                return candidate
        raise UnknownTypeError(self._unknown_message(f"{pkg}/{kind}/{short}"))

    def _unknown_message(self, full: str) -> str:
        roots = ", ".join(str(r) for r in self.search_roots) or "(none)"
        return (
            f"{full!r} is not in rosbags' ROS 2 Jazzy type store, not a standard service, and "
            f"no interface file defines it under {roots}"
        )

    def _register_service(self, full: str, text: str) -> None:
        lines = text.splitlines()
        separators = [i for i, line in enumerate(lines) if line.strip() == "---"]
        if len(separators) != 1:
            raise ValueError(f"{full}: a .srv file needs exactly one '---' line")
        cut = separators[0]
        request = "\n".join(lines[:cut])
        response = "\n".join(lines[cut + 1 :])
        self._register(
            {
                f"{full}_Request": self._parse(request, f"{full}_Request"),
                f"{full}_Response": self._parse(response, f"{full}_Response"),
            }
        )

    def _parse(self, text: str, full: str) -> tuple[list[Any], list[Any]]:
        pkg, kind, short = split_type_name(full)
        # rosbags names parsed types pkg/msg/X; relative names in a .srv mean pkg/msg types too.
        parsed = get_types_from_msg(text, f"{pkg}/msg/{short}")
        consts, fields = parsed[f"{pkg}/msg/{short}"]
        return consts, list(fields) or [EMPTY_STRUCT_FIELD]

    def _register(self, types: dict[str, tuple[list[Any], list[Any]]]) -> None:
        for _, fields in types.values():
            for dependency in _referenced_types(fields):
                self._ensure_defined(dependency)
        self.store.register(types)

    def _build_class(self, full: str) -> None:
        consts, fields = self.store.fielddefs[full][:2]
        normalized = [(normalize_fieldname(name), desc) for name, desc in fields]
        cls = make_message_class(full, consts, normalized, self.message_class)
        self._classes[full] = cls
        self.store.types[full] = cls  # rosbags' decoder then builds our classes


def _referenced_types(fields: list[Any]) -> Iterator[str]:
    for _, (kind, args) in fields:
        if kind == Nodetype.NAME:
            yield args
        elif kind in (Nodetype.ARRAY, Nodetype.SEQUENCE) and args[0][0] == Nodetype.NAME:
            yield args[0][1]


_registry: TypeRegistry | None = None
_registry_lock = threading.Lock()


def registry() -> TypeRegistry:
    """The process-wide registry."""
    global _registry
    with _registry_lock:
        if _registry is None:
            _registry = TypeRegistry()
        return _registry
