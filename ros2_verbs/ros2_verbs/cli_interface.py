"""`pacts-ros interface show|list|package`: the .msg/.srv/.action texts installed under
share/<package>/<kind>/ (found through ament_index_python), shown as ros2 interface shows them:
comments of the top level kept, nested types expanded one tab deeper."""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import Any

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
from ament_index_python.resources import get_resource, get_resources

from .cli_common import CliError

KINDS = ("msg", "srv", "action")
PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
              "int32", "uint32", "int64", "uint64", "string", "wstring"}
SEPARATOR = "---"


def register(verbs: Any) -> None:
    parser = verbs.add_parser("interface", help="show information about ROS interfaces")
    commands = parser.add_subparsers(dest="command", required=True)

    show = commands.add_parser("show", help="output the interface definition")
    comments = show.add_mutually_exclusive_group()
    comments.add_argument("--all-comments", action="store_true",
                          help="show all comments, including for nested interface definitions")
    comments.add_argument("--no-comments", action="store_true",
                          help="show no comments or whitespace")
    show.add_argument("type", help="an interface (e.g. 'std_msgs/msg/String'); '-' reads it "
                      "from stdin")
    show.set_defaults(func=show_interface)

    listing = commands.add_parser("list", help="list all interface types available")
    for kind, flag in (("msg", "--only-msgs"), ("srv", "--only-srvs"),
                       ("action", "--only-actions")):
        listing.add_argument(f"-{kind[0]}", flag, dest=f"only_{kind}", action="store_true",
                             help=f"print only the {kind} types")
    listing.set_defaults(func=list_interfaces)

    package = commands.add_parser("package", help="output a list of available interface "
                                  "types within one package")
    package.add_argument("package_name")
    package.set_defaults(func=package_interfaces)


def interfaces_of(package: str) -> list[str]:
    """pkg/kind/Name of every interface a package registered in the ament index."""
    try:
        content, _prefix = get_resource("rosidl_interfaces", package)
    except LookupError:
        raise CliError(f"Unknown package '{package}'") from None
    found = set()
    for line in content.splitlines():
        path = Path(line.split(";")[0].strip())
        if path.parent.name in KINDS and path.suffix in (".idl", ".msg", ".srv", ".action"):
            found.add(f"{package}/{path.parent.name}/{path.stem}")
    return sorted(found)


def interface_path(name: str) -> Path:
    parts = name.strip("/").split("/")
    if len(parts) == 2:  # pkg/Name: a message, else a service, else an action
        candidates = [f"{parts[0]}/{kind}/{parts[1]}" for kind in KINDS]
    elif len(parts) == 3 and parts[1] in KINDS:
        candidates = [name.strip("/")]
    else:
        raise CliError(f"Invalid name '{name}'. Expected three parts separated by '/'")
    try:
        share = Path(get_package_share_directory(parts[0]))
    except PackageNotFoundError:
        raise CliError(f"Unknown package '{parts[0]}'") from None
    for candidate in candidates:
        _pkg, kind, type_name = candidate.split("/")
        path = share / kind / f"{type_name}.{kind}"
        if path.is_file():
            return path
    raise CliError(f"Could not find the interface '{name}' (no {candidates[0].split('/')[-1]}"
                   f".{'|'.join(KINDS) if len(parts) == 2 else parts[1]} in {share})")


def _strip_comment(line: str) -> tuple[str, bool]:
    """The line without its comment, and whether it had one ('#' inside quotes is text)."""
    quote = None
    for i, char in enumerate(line):
        if quote:
            quote = None if char == quote else quote
        elif char in "'\"":
            quote = char
        elif char == "#":
            return line[:i].rstrip(), True
    return line, False


def _nested_type(code: str, package: str) -> str | None:
    """pkg/msg/Name of the field type on a definition line, if it is a message."""
    if not code or code == SEPARATOR:
        return None
    field_type = code.split()[0]
    if "=" in code.split(None, 1)[-1].split("#")[0] and field_type in PRIMITIVES:
        return None  # a constant
    base = re.sub(r"\[.*\]$", "", field_type)
    base = re.sub(r"<=\d+$", "", base)
    if base in PRIMITIVES:
        return None
    pkg, _, name = base.rpartition("/")
    return f"{pkg or package}/msg/{name}"


def _show(name: str, show_comments: bool, nested_comments: bool, indent: int) -> None:
    path = interface_path(name)
    package = path.parent.parent.name
    for raw in path.read_text().splitlines():
        raw = raw.rstrip()
        code, had_comment = _strip_comment(raw)
        text = raw
        if not show_comments:
            if not code.strip():
                continue  # a comment line or whitespace
            text = code.rstrip() if had_comment else raw
        print(f"{indent * chr(9)}{text}" if text else "")
        nested = _nested_type(code.strip(), package)
        if nested:
            _show(nested, nested_comments, nested_comments, indent + 1)


def show_interface(args: argparse.Namespace, _extra: list[str]) -> int:
    name = args.type
    if name == "-":
        name = sys.stdin.readline().strip()
    if not name:
        raise CliError("the passed value is empty")
    _show(name, show_comments=args.all_comments or not args.no_comments,
          nested_comments=args.all_comments, indent=0)
    return 0


def list_interfaces(args: argparse.Namespace, _extra: list[str]) -> int:
    wanted = [k for k in KINDS if getattr(args, f"only_{k}")] or list(KINDS)
    every = [i for package in sorted(get_resources("rosidl_interfaces"))
             for i in interfaces_of(package)]
    titles = {"msg": "Messages", "srv": "Services", "action": "Actions"}
    for kind in wanted:
        print(f"{titles[kind]}:")
        for name in every:
            if name.split("/")[1] == kind:
                print(f"    {name}")
    return 0


def package_interfaces(args: argparse.Namespace, _extra: list[str]) -> int:
    for name in interfaces_of(args.package_name):
        print(name)
    return 0
