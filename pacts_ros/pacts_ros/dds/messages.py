"""Python classes for ROS message types, built at run time from rosbags field definitions.

A class takes field keyword arguments (every field has a default, as in rclpy), checks and
converts what it is given on every assignment, and stores primitive arrays as numpy arrays
(the layout rosbags' CDR codec reads and writes without copies). Positional construction is
the codec's fast path: it passes every field, already typed, in definition order.
"""

from __future__ import annotations

import operator
from collections.abc import Callable
from typing import Any

import numpy as np
from rosbags.interfaces import Nodetype

INT_RANGES: dict[str, tuple[int, int]] = {
    "int8": (-(2**7), 2**7 - 1),
    "uint8": (0, 2**8 - 1),
    "byte": (0, 2**8 - 1),
    "char": (0, 2**8 - 1),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint64": (0, 2**64 - 1),
}
FLOAT_TYPES = {"float32", "float64"}
# rosbags stores byte and char arrays as uint8 and bool arrays as numpy bool_.
NUMPY_DTYPES: dict[str, np.dtype] = {
    **{name: np.dtype("uint8" if name in ("byte", "char") else name) for name in INT_RANGES},
    "float32": np.dtype("float32"),
    "float64": np.dtype("float64"),
    "bool": np.dtype("bool"),
}
# How rclpy's get_fields_and_field_types() spells primitive types.
RCLPY_TYPE_NAMES = {"float32": "float", "float64": "double", "bool": "boolean", "byte": "octet"}


class MessageFieldError(TypeError):
    """A value that does not fit the field it is assigned to."""


class Message:
    """Base of every generated message class."""

    __slots__ = ()
    __msgtype__: str = ""
    _fields: tuple[str, ...] = ()
    _field_set: frozenset[str] = frozenset()
    _defaults: tuple[Callable[[], Any], ...] = ()
    _coercers: dict[str, Callable[[Any], Any]] = {}
    _ros_types: dict[str, str] = {}
    _nested: dict[str, type[Message]] = {}  # field -> class of the message(s) it holds

    def __init__(self, *values: Any, **fields: Any) -> None:
        if values:
            if fields or len(values) != len(self._fields):
                raise TypeError(
                    f"{self.__msgtype__}: pass fields as keyword arguments "
                    f"({', '.join(self._fields)})"
                )
            for name, value in zip(self._fields, values, strict=True):
                object.__setattr__(self, name, value)
            return
        unknown = fields.keys() - self._field_set
        if unknown:
            raise TypeError(
                f"{self.__msgtype__} has no field {', '.join(map(repr, sorted(unknown)))}; "
                f"its fields are {', '.join(self._fields) or '(none)'}"
            )
        for name, make_default in zip(self._fields, self._defaults, strict=True):
            if name in fields:
                setattr(self, name, fields[name])
            else:
                object.__setattr__(self, name, make_default())

    def __setattr__(self, name: str, value: Any) -> None:
        coerce = self._coercers.get(name)
        if coerce is None:
            raise AttributeError(f"{self.__msgtype__} has no field {name!r}")
        object.__setattr__(self, name, coerce(value))

    def __eq__(self, other: object) -> bool:
        if getattr(other, "__msgtype__", None) != self.__msgtype__:
            return NotImplemented
        return all(
            _values_equal(getattr(self, name), getattr(other, name)) for name in self._fields
        )

    __hash__ = None  # mutable, like rclpy messages

    def __repr__(self) -> str:
        pkg, kind, name = self.__msgtype__.split("/")
        body = ", ".join(f"{field}={getattr(self, field)!r}" for field in self._fields
                         if field != "structure_needs_at_least_one_member")
        return f"{pkg}.{kind}.{name}({body})"

    @classmethod
    def get_fields_and_field_types(cls) -> dict[str, str]:
        return dict(cls._ros_types)


def _values_equal(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.array_equal(np.asarray(a), np.asarray(b)))
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(map(_values_equal, a, b))
    return bool(a == b)


def make_message_class(
    typename: str,
    consts: list[tuple[str, str, Any]],
    fields: list[tuple[str, Any]],
    nested_class: Callable[[str], type[Message]],
) -> type[Message]:
    """Build the class of `typename` from its rosbags constants and field descriptors."""
    names = tuple(name for name, _ in fields)
    defaults, coercers, ros_types, nested = [], {}, {}, {}
    for name, desc in fields:
        kind, args = desc
        if kind == Nodetype.NAME:
            nested[name] = nested_class(args)
        elif kind in (Nodetype.ARRAY, Nodetype.SEQUENCE) and args[0][0] == Nodetype.NAME:
            nested[name] = nested_class(args[0][1])
        where = f"field {name!r} of {typename}"
        default, coerce, ros_type = _field_support(desc, where, nested_class)
        defaults.append(default)
        coercers[name] = coerce
        ros_types[name] = ros_type
    namespace: dict[str, Any] = {
        "__slots__": names,
        "__msgtype__": typename,
        "__module__": typename.rsplit("/", 1)[0].replace("/", "."),
        "_fields": names,
        "_field_set": frozenset(names),
        "_defaults": tuple(defaults),
        "_coercers": coercers,
        "_ros_types": ros_types,
        "_nested": nested,
    }
    for const_name, _const_type, value in consts:
        namespace[const_name] = value
    return type(typename.rsplit("/", 1)[1], (Message,), namespace)


def _field_support(
    desc: tuple[Any, Any], where: str, nested_class: Callable[[str], type[Message]]
) -> tuple[Callable[[], Any], Callable[[Any], Any], str]:
    """(default factory, coercer, rclpy type name) for one rosbags field descriptor."""
    kind, args = desc
    if kind == Nodetype.BASE:
        return _scalar_support(args[0], args[1], where)
    if kind == Nodetype.NAME:
        cls = nested_class(args)
        return cls, _nested_coercer(cls, where), _short_type_name(args)
    (sub_kind, sub_args), bound = args
    fixed = kind == Nodetype.ARRAY
    if sub_kind == Nodetype.NAME:
        cls = nested_class(sub_args)
        item = _nested_coercer(cls, where)
        ros_type = _short_type_name(sub_args)
        default = (lambda: [cls() for _ in range(bound)]) if fixed else list
        return default, _list_coercer(item, fixed, bound, where), _seq_name(ros_type, fixed, bound)
    base, string_bound = sub_args
    if base == "string":
        _, item, ros_type = _scalar_support(base, string_bound, where)
        default = (lambda: [""] * bound) if fixed else list
        return default, _list_coercer(item, fixed, bound, where), _seq_name(ros_type, fixed, bound)
    dtype = NUMPY_DTYPES[base]
    default = (lambda: np.zeros(bound, dtype)) if fixed else (lambda: np.zeros(0, dtype))
    ros_type = _seq_name(RCLPY_TYPE_NAMES.get(base, base), fixed, bound)
    return default, _array_coercer(base, dtype, fixed, bound, where), ros_type


def _short_type_name(typename: str) -> str:
    pkg, _, name = typename.split("/")
    return f"{pkg}/{name}"


def _seq_name(item: str, fixed: bool, bound: int) -> str:
    if fixed:
        return f"{item}[{bound}]"
    return f"sequence<{item}, {bound}>" if bound else f"sequence<{item}>"


def _scalar_support(
    base: str, bound: int, where: str
) -> tuple[Callable[[], Any], Callable[[Any], Any], str]:
    if base == "string":
        def coerce_string(value: Any) -> str:
            if not isinstance(value, str):
                raise MessageFieldError(f"{where} takes a str, got {type(value).__name__}")
            if bound and len(value) > bound:
                raise MessageFieldError(f"{where} holds at most {bound} characters")
            return value
        return str, coerce_string, f"string<={bound}" if bound else "string"
    if base == "bool":
        def coerce_bool(value: Any) -> bool:
            if isinstance(value, bool | np.bool_) or (isinstance(value, int) and value in (0, 1)):
                return bool(value)
            raise MessageFieldError(f"{where} takes a bool, got {value!r}")
        return bool, coerce_bool, "boolean"
    if base in FLOAT_TYPES:
        def coerce_float(value: Any) -> float:
            if isinstance(value, bool) or not isinstance(value, int | float | np.number):
                raise MessageFieldError(f"{where} takes a number, got {value!r}")
            return float(value)
        return float, coerce_float, RCLPY_TYPE_NAMES[base]
    low, high = INT_RANGES[base]

    def coerce_int(value: Any) -> int:
        if isinstance(value, bytes) and len(value) == 1:  # rclpy spells byte constants b'\x01'
            value = value[0]
        try:
            number = operator.index(value)
        except TypeError:
            raise MessageFieldError(f"{where} takes an integer, got {value!r}") from None
        if not low <= number <= high:
            raise MessageFieldError(f"{where}: {number} is out of range for {base}")
        return number
    return int, coerce_int, RCLPY_TYPE_NAMES.get(base, base)


def _nested_coercer(cls: type[Message], where: str) -> Callable[[Any], Any]:
    def coerce_nested(value: Any) -> Any:
        if getattr(value, "__msgtype__", None) != cls.__msgtype__:
            raise MessageFieldError(
                f"{where} takes a {cls.__msgtype__}, got {type(value).__name__}"
            )
        return value
    return coerce_nested


def _list_coercer(
    item: Callable[[Any], Any], fixed: bool, bound: int, where: str
) -> Callable[[Any], Any]:
    def coerce_list(value: Any) -> list[Any]:
        if isinstance(value, str | bytes) or not hasattr(value, "__iter__"):
            raise MessageFieldError(f"{where} takes a sequence, got {type(value).__name__}")
        items = [item(element) for element in value]
        _check_length(len(items), fixed, bound, where)
        return items
    return coerce_list


def _array_coercer(
    base: str, dtype: np.dtype, fixed: bool, bound: int, where: str
) -> Callable[[Any], Any]:
    integral = base in INT_RANGES

    def coerce_array(value: Any) -> np.ndarray:
        if isinstance(value, bytes | bytearray) and dtype == np.uint8:
            array = np.frombuffer(value, np.uint8)
        else:
            array = np.asarray(value)
        if array.ndim != 1:
            raise MessageFieldError(
                f"{where} takes a 1-D sequence, got shape {array.shape} (flatten it row-major)"
            )
        if array.size and not _castable(array.dtype, base, integral):
            raise MessageFieldError(f"{where} takes {base} values, got {array.dtype} values")
        if array.dtype != dtype or not array.flags.c_contiguous:
            array = np.ascontiguousarray(array, dtype=dtype)
        _check_length(len(array), fixed, bound, where)
        return array
    return coerce_array


def _castable(source: np.dtype, base: str, integral: bool) -> bool:
    if base == "bool":
        return source.kind == "b" or source.kind in "iu"
    if integral:
        return source.kind in "biu"
    return source.kind in "biuf"


def _check_length(length: int, fixed: bool, bound: int, where: str) -> None:
    if fixed and length != bound:
        raise MessageFieldError(f"{where} holds exactly {bound} elements, got {length}")
    if not fixed and bound and length > bound:
        raise MessageFieldError(f"{where} holds at most {bound} elements, got {length}")


class ServiceType:
    """Base of generated service classes: `.Request` and `.Response` are message classes."""

    __srvtype__: str = ""
    Request: type[Message]
    Response: type[Message]


def make_service_class(
    typename: str, request: type[Message], response: type[Message]
) -> type[ServiceType]:
    namespace = {
        "__srvtype__": typename,
        "__module__": typename.rsplit("/", 1)[0].replace("/", "."),
        "Request": request,
        "Response": response,
    }
    return type(typename.rsplit("/", 1)[1], (ServiceType,), namespace)
