"""ROS 2 YAML launch files, read the way `ros2 launch` reads them, and a supervisor that runs
their processes.

Supported: `launch:` list of `arg` (name, default), `let`, `node` (pkg, exec, name, namespace,
param [{name, value} | {from: file}], remap [{from, to}], args, output, respawn,
respawn_delay, on_exit: shutdown), `executable` (cmd, name, output, env), `include` (file, arg),
`group` (scoped, children) with `push-ros-namespace`, `node_container` with `composable_node`
entries (several nodes in one process), `if`/`unless` on every action, and the
substitutions $(var x), $(env X [default]), $(find-pkg-share pkg), $(find-pkg-prefix pkg),
$(dirname), $(filename).

Supervision: each process runs in a session of its own; SIGINT/SIGTERM to the launcher sends
SIGINT to every child, escalating to SIGTERM and then SIGKILL after `sigterm_timeout_s`. A child
that exits on its own with a non-zero code is reported (and the launch exits 1); the others keep
running unless it has `on_exit: shutdown`.
"""

from __future__ import annotations

import os
import re
import shlex
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import yaml
from ament_index_python.packages import PackageNotFoundError, get_package_share_directory


class LaunchError(ValueError):
    """A launch file that cannot be run, with the reason and where."""


@dataclass
class ProcessSpec:
    """One process a launch file asks for."""

    label: str
    cmd: list[str]
    output: str = "screen"  # screen | log | both
    env: dict[str, str] = field(default_factory=dict)
    cwd: str | None = None
    respawn: bool = False
    respawn_delay_s: float = 0.0
    shutdown_on_exit: bool = False


# ---- locating packages and files -----------------------------------------------------------
def package_share(package: str) -> Path:
    """The share directory of a package, from the ament index (AMENT_PREFIX_PATH), as ROS 2."""
    try:
        return Path(get_package_share_directory(package))
    except PackageNotFoundError:
        prefixes = os.environ.get("AMENT_PREFIX_PATH", "(unset)")
        raise LaunchError(f"package {package!r} not found in the ament index "
                          f"(AMENT_PREFIX_PATH={prefixes})") from None


def find_launch_file(package: str, filename: str) -> Path:
    share = package_share(package)
    for candidate in (share / "launch" / filename, share / filename):
        if candidate.is_file():
            return candidate
    raise LaunchError(f"package {package!r} has no launch file {filename!r} under {share}")


# ---- substitutions ---------------------------------------------------------------------------
_SUBSTITUTION = re.compile(r"\$\(([^()]*)\)")


@dataclass
class Scope:
    """Launch configurations visible to an action, plus the file being read."""

    variables: dict[str, str]
    file: Path
    namespace: str = ""

    def child(self, file: Path | None = None) -> Scope:
        return Scope(dict(self.variables), file or self.file, self.namespace)


def substitute(value: Any, scope: Scope) -> Any:
    """Resolve $(...) in strings, innermost first; other values pass through."""
    if isinstance(value, list):
        return [substitute(item, scope) for item in value]
    if isinstance(value, dict):
        return {key: substitute(item, scope) for key, item in value.items()}
    if not isinstance(value, str):
        return value
    text = value
    while True:
        match = _SUBSTITUTION.search(text)
        if match is None:
            return text
        text = text[: match.start()] + _evaluate(match.group(1), scope) + text[match.end():]


def _evaluate(expression: str, scope: Scope) -> str:
    parts = expression.split()
    if not parts:
        raise LaunchError(f"{scope.file}: empty substitution $()")
    kind, args = parts[0], parts[1:]
    if kind == "var" and len(args) == 1:
        if args[0] not in scope.variables:
            raise LaunchError(f"{scope.file}: launch argument {args[0]!r} is not set; pass "
                              f"{args[0]}:=<value> or declare it with a default")
        return scope.variables[args[0]]
    if kind in ("env", "optenv") and len(args) in (1, 2):
        default = args[1] if len(args) == 2 else ("" if kind == "optenv" else None)
        if args[0] in os.environ:
            return os.environ[args[0]]
        if default is None:
            raise LaunchError(f"{scope.file}: environment variable {args[0]!r} is not set")
        return default
    if kind == "find-pkg-share" and len(args) == 1:
        return str(package_share(args[0]))
    if kind == "find-pkg-prefix" and len(args) == 1:
        return str(package_share(args[0]).parents[1])
    if kind == "dirname" and not args:
        return str(scope.file.parent)
    if kind == "filename" and not args:
        return str(scope.file)
    raise LaunchError(
        f"{scope.file}: unsupported substitution $({expression}); supported: var, env, optenv, "
        "find-pkg-share, find-pkg-prefix, dirname, filename"
    )


# ---- parsing -------------------------------------------------------------------------------
class LaunchFile:
    """Turns a launch file (and its includes) into ProcessSpecs."""

    def __init__(self, path: Path, arguments: dict[str, str], *, python: str = sys.executable,
                 param_dir: Path | None = None) -> None:
        self.path = Path(path)
        self.arguments = dict(arguments)
        self.python = python
        self._param_dir = param_dir
        self.processes: list[ProcessSpec] = []

    def parse(self) -> list[ProcessSpec]:
        scope = Scope(dict(self.arguments), self.path.resolve())
        self._read(self.path, scope, self.arguments)
        return self.processes

    def _read(self, path: Path, scope: Scope, given: dict[str, str]) -> None:
        try:
            document = yaml.safe_load(Path(path).read_text())
        except (OSError, yaml.YAMLError) as exc:
            raise LaunchError(f"cannot read launch file {path}: {exc}") from exc
        if not isinstance(document, dict) or not isinstance(document.get("launch"), list):
            raise LaunchError(f"{path}: a YAML launch file is a mapping with a 'launch:' list")
        self._actions(document["launch"], scope, given)

    def _actions(self, actions: list[Any], scope: Scope, given: dict[str, str]) -> None:
        for index, entry in enumerate(actions):
            if not isinstance(entry, dict) or len(entry) != 1:
                raise LaunchError(f"{scope.file}: launch entry {index} must be a one-key mapping"
                                  " such as '- node: {...}'")
            kind, body = next(iter(entry.items()))
            body = body or {}
            if not isinstance(body, dict):
                raise LaunchError(f"{scope.file}: '{kind}' (entry {index}) takes a mapping")
            if not self._condition_holds(body, scope):
                continue
            handler = {
                "arg": self._arg, "let": self._let, "node": self._node,
                "executable": self._executable, "include": self._include, "group": self._group,
                "push-ros-namespace": self._push_namespace,
                "push_ros_namespace": self._push_namespace,
                "set_env": self._set_env, "set-env": self._set_env,
                "node_container": self._node_container,
            }.get(kind)
            if handler is None:
                raise LaunchError(f"{scope.file}: unsupported launch action {kind!r}")
            handler(body, scope, given)

    def _condition_holds(self, body: dict[str, Any], scope: Scope) -> bool:
        for key, wanted in (("if", True), ("unless", False)):
            if key in body:
                text = str(substitute(body[key], scope)).strip().lower()
                if text not in ("true", "false", "1", "0"):
                    raise LaunchError(f"{scope.file}: '{key}: {body[key]}' is not a boolean")
                if (text in ("true", "1")) != wanted:
                    return False
        return True

    def _arg(self, body: dict[str, Any], scope: Scope, given: dict[str, str]) -> None:
        name = _required(body, "name", "arg", scope)
        if name in given:
            scope.variables[name] = given[name]
        elif "default" in body:
            scope.variables[name] = str(substitute(body["default"], scope))
        else:
            raise LaunchError(f"{scope.file}: launch argument {name!r} has no default; pass "
                              f"{name}:=<value>")

    def _let(self, body: dict[str, Any], scope: Scope, _given: dict[str, str]) -> None:
        name = _required(body, "name", "let", scope)
        scope.variables[name] = str(substitute(_required(body, "value", "let", scope), scope))

    def _set_env(self, body: dict[str, Any], scope: Scope, _given: dict[str, str]) -> None:
        name = _required(body, "name", "set_env", scope)
        os.environ[name] = str(substitute(_required(body, "value", "set_env", scope), scope))

    def _push_namespace(self, body: dict[str, Any], scope: Scope, _given: dict[str, str]) -> None:
        namespace = str(substitute(_required(body, "namespace", "push-ros-namespace", scope),
                                   scope)).strip("/")
        scope.namespace = f"{scope.namespace}/{namespace}" if namespace else scope.namespace

    def _group(self, body: dict[str, Any], scope: Scope, given: dict[str, str]) -> None:
        scoped = str(body.get("scoped", True)).lower() in ("true", "1")
        inner = scope.child() if scoped else scope
        self._actions(body.get("children") or [], inner, given)

    def _include(self, body: dict[str, Any], scope: Scope, _given: dict[str, str]) -> None:
        target = Path(str(substitute(_required(body, "file", "include", scope), scope)))
        if not target.is_absolute():
            target = scope.file.parent / target
        passed = {str(a["name"]): str(substitute(a.get("value", ""), scope))
                  for a in body.get("arg") or []}
        inner = scope.child(target.resolve())
        self._read(target, inner, {**scope.variables, **passed})

    def _label(self, base: str) -> str:
        return f"{base}-{len(self.processes) + 1}"  # ros2 launch numbers processes in order

    def _executable(self, body: dict[str, Any], scope: Scope, _given: dict[str, str]) -> None:
        cmd = shlex.split(str(substitute(_required(body, "cmd", "executable", scope), scope)))
        if body.get("args"):
            cmd += shlex.split(str(substitute(body["args"], scope)))
        env = {str(e["name"]): str(substitute(e["value"], scope)) for e in body.get("env") or []}
        label = str(substitute(body.get("name") or Path(cmd[0]).name, scope))
        self.processes.append(self._spec(label, cmd, body, scope, env))

    def _node(self, body: dict[str, Any], scope: Scope, _given: dict[str, str]) -> None:
        package = str(substitute(_required(body, "pkg", "node", scope), scope))
        executable = str(substitute(_required(body, "exec", "node", scope), scope))
        # -P: a launch started from the repository root must not import its source dirs
        cmd = [self.python, "-P", "-m", "ros2_verbs.cli", "run", package, executable]
        if body.get("args"):
            cmd += shlex.split(str(substitute(body["args"], scope)))
        ros_args = self._ros_args(body, scope)
        if ros_args:
            cmd += ["--ros-args", *ros_args]
        label = str(substitute(body.get("name") or executable, scope))
        self.processes.append(self._spec(label, cmd, body, scope, {}))

    def _ros_args(self, body: dict[str, Any], scope: Scope) -> list[str]:
        """--ros-args of a node: name, namespace, parameters, remaps, extra ros_args."""
        ros_args: list[str] = []
        if "name" in body:
            ros_args += ["-r", f"__node:={substitute(body['name'], scope)}"]
        namespace = "/".join(p for p in (scope.namespace.strip("/"),
                                         str(substitute(body.get("namespace", body.get("ns", "")),
                                                        scope)).strip("/")) if p)
        if namespace:
            ros_args += ["-r", f"__ns:=/{namespace}"]
        ros_args += self._parameters(body.get("param") or [], scope)
        for rule in body.get("remap") or []:
            source = substitute(_required(rule, "from", "remap", scope), scope)
            target = substitute(_required(rule, "to", "remap", scope), scope)
            ros_args += ["-r", f"{source}:={target}"]
        if body.get("ros_args"):
            ros_args += shlex.split(str(substitute(body["ros_args"], scope)))
        return ros_args

    def _node_container(self, body: dict[str, Any], scope: Scope, _given: dict[str, str]) -> None:
        """launch_ros's node_container: one process (pkg/exec, e.g. pacts_ros
        component_container) holding every `composable_node` {pkg, plugin, name, namespace,
        param, remap}, each with node arguments of its own."""
        package = str(substitute(_required(body, "pkg", "node_container", scope), scope))
        executable = str(substitute(_required(body, "exec", "node_container", scope), scope))
        cmd = [self.python, "-P", "-m", "ros2_verbs.cli", "run", package, executable]
        for index, node in enumerate(body.get("composable_node") or []):
            if not isinstance(node, dict):
                raise LaunchError(f"{scope.file}: composable_node {index} must be a mapping")
            plugin = str(substitute(_required(node, "pkg", "composable_node", scope), scope)) + \
                "::" + str(substitute(_required(node, "plugin", "composable_node", scope), scope))
            node_args = ["--ros-args", *self._ros_args(node, scope)]
            cmd += ["--load", plugin, shlex.join(node_args)]
        own = self._ros_args(body, scope)
        if own:
            cmd += ["--ros-args", *own]
        label = str(substitute(body.get("name") or executable, scope))
        self.processes.append(self._spec(label, cmd, body, scope, {}))

    def _spec(self, base: str, cmd: list[str], body: dict[str, Any], scope: Scope,
              env: dict[str, str]) -> ProcessSpec:
        output = str(substitute(body.get("output", "screen"), scope))
        if output not in ("screen", "log", "both"):
            raise LaunchError(f"{scope.file}: output must be screen, log or both, not {output!r}")
        on_exit = str(substitute(body.get("on_exit", ""), scope))
        if on_exit not in ("", "shutdown"):
            raise LaunchError(f"{scope.file}: on_exit supports only 'shutdown', not {on_exit!r}")
        return ProcessSpec(
            label=self._label(base), cmd=cmd, output=output, env=env,
            cwd=str(substitute(body["cwd"], scope)) if body.get("cwd") else None,
            respawn=str(substitute(body.get("respawn", False), scope)).lower() in ("true", "1"),
            respawn_delay_s=float(substitute(body.get("respawn_delay", 0.0), scope)),
            shutdown_on_exit=on_exit == "shutdown",
        )

    def _parameters(self, entries: list[Any], scope: Scope) -> list[str]:
        """--params-file arguments in declaration order (inline values become temp files)."""
        args: list[str] = []
        inline: dict[str, Any] = {}
        for entry in entries:
            if not isinstance(entry, dict):
                raise LaunchError(f"{scope.file}: each param is {{name, value}} or {{from}}")
            if "from" in entry:
                if inline:
                    args += ["--params-file", self._write_params(inline)]
                    inline = {}
                path = Path(str(substitute(entry["from"], scope)))
                if not path.is_file():
                    raise LaunchError(f"{scope.file}: parameter file {path} does not exist")
                args += ["--params-file", str(path)]
            else:
                name = str(substitute(_required(entry, "name", "param", scope), scope))
                inline[name] = _parameter_value(entry.get("value"), scope)
        if inline:
            args += ["--params-file", self._write_params(inline)]
        return args

    def _write_params(self, values: dict[str, Any]) -> str:
        # Beside the launch's logs (as the record of what ran), never left in the system tmp.
        directory = self._param_dir = self._param_dir or default_log_dir() / "params"
        directory.mkdir(parents=True, exist_ok=True)
        path = directory / f"params_{len(list(directory.iterdir()))}.yaml"
        path.write_text(yaml.safe_dump({"/**": {"ros__parameters": values}}))
        return str(path)


def _parameter_value(raw: Any, scope: Scope) -> Any:
    """Strings that held substitutions are read as YAML (launch_ros does the same)."""
    value = substitute(raw, scope)
    if isinstance(raw, str) and raw != value:
        try:
            return yaml.safe_load(value)
        except yaml.YAMLError:
            return value
    return value


def _required(body: dict[str, Any], key: str, action: str, scope: Scope) -> Any:
    if key not in body:
        raise LaunchError(f"{scope.file}: '{action}' needs '{key}'")
    return body[key]


# ---- supervision ---------------------------------------------------------------------------
class _Running:
    def __init__(self, spec: ProcessSpec, process: subprocess.Popen[bytes]) -> None:
        self.spec = spec
        self.process = process
        self.stopping = False


class Supervisor:
    """Starts the processes, forwards their output, reports exits, stops them on a signal."""

    def __init__(self, specs: list[ProcessSpec], *, sigterm_timeout_s: float = 5.0,
                 log_dir: Path | None = None, out: IO[str] | None = None) -> None:
        self.specs = specs
        self.sigterm_timeout_s = sigterm_timeout_s
        self.log_dir = log_dir
        self.out = out or sys.stdout
        self._stop = threading.Event()
        self._print_lock = threading.Lock()
        self._running: list[_Running] = []
        self._forwarders: list[threading.Thread] = []
        self.failures: list[str] = []

    def say(self, level: str, source: str, text: str) -> None:
        with self._print_lock:
            self.out.write(f"[{level}] [{source}]: {text}\n")
            self.out.flush()

    def request_stop(self, *_signal: Any) -> None:
        self._stop.set()

    def run(self) -> int:
        previous = {s: signal.signal(s, self.request_stop) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            for spec in self.specs:
                self._start(spec)
            self._watch()
        finally:
            for number, handler in previous.items():
                signal.signal(number, handler)
            self._shutdown()
        return 1 if self.failures else 0

    def _start(self, spec: ProcessSpec) -> None:
        env = {**os.environ, "PYTHONUNBUFFERED": "1", **spec.env}
        process = subprocess.Popen(
            spec.cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            env=env, cwd=spec.cwd, start_new_session=True,
        )
        running = _Running(spec, process)
        self._running.append(running)
        self.say("INFO", spec.label, f"process started with pid [{process.pid}]")
        forwarder = threading.Thread(target=self._forward, args=(running,), daemon=True)
        forwarder.start()
        self._forwarders.append(forwarder)

    def _forward(self, running: _Running) -> None:
        log = None
        if running.spec.output in ("log", "both"):
            assert self.log_dir is not None
            self.log_dir.mkdir(parents=True, exist_ok=True)
            log = open(self.log_dir / f"{running.spec.label}.log", "a")  # noqa: SIM115
        assert running.process.stdout is not None
        for raw in running.process.stdout:
            line = raw.decode("utf-8", "replace").rstrip("\n")
            if running.spec.output in ("screen", "both"):
                with self._print_lock:
                    self.out.write(f"[{running.spec.label}] {line}\n")
                    self.out.flush()
            if log is not None:
                log.write(line + "\n")
                log.flush()
        if log is not None:
            log.close()

    def _watch(self) -> None:
        while not self._stop.is_set():
            alive = False
            for running in list(self._running):
                code = running.process.poll()
                if code is None:
                    alive = True
                    continue
                self._running.remove(running)
                self._report_exit(running, code)
                if running.spec.shutdown_on_exit:
                    self.say("INFO", "launch", f"{running.spec.label} exited: shutting down")
                    return
                if running.spec.respawn:
                    time.sleep(running.spec.respawn_delay_s)
                    self._start(running.spec)
                    alive = True
            if not alive:
                return
            self._stop.wait(0.1)
        self.say("WARNING", "launch", "user interrupted with ctrl-c (SIGINT)")

    def _report_exit(self, running: _Running, code: int) -> None:
        pid = running.process.pid
        if code == 0:
            self.say("INFO", running.spec.label, f"process has finished cleanly [pid {pid}]")
            return
        if running.stopping:
            self.say("WARNING", running.spec.label,
                     f"process exited with code {code} after being asked to stop [pid {pid}]")
            return
        command = " ".join(shlex.quote(c) for c in running.spec.cmd)
        self.say("ERROR", running.spec.label,
                 f"process has died [pid {pid}, exit code {code}, cmd '{command}'].")
        self.failures.append(running.spec.label)

    def _shutdown(self) -> None:
        for running in self._running:
            running.stopping = True
            _signal_group(running.process, signal.SIGINT)
        for escalation in (signal.SIGTERM, signal.SIGKILL):
            deadline = time.monotonic() + self.sigterm_timeout_s
            while any(r.process.poll() is None for r in self._running) and \
                    time.monotonic() < deadline:
                time.sleep(0.05)
            for running in self._running:
                if running.process.poll() is None:
                    self.say("ERROR", "launch",
                             f"process[{running.spec.label}] failed to terminate "
                             f"{self.sigterm_timeout_s:g} seconds after receiving the last "
                             f"signal, escalating to {escalation.name}")
                    if escalation == signal.SIGKILL:
                        self.failures.append(running.spec.label)
                    _signal_group(running.process, escalation)
        for running in self._running:
            self._report_exit(running, running.process.wait())
        self._running.clear()
        for forwarder in self._forwarders:
            forwarder.join(timeout=2.0)  # let the last lines of output through


def _signal_group(process: subprocess.Popen[bytes], number: int) -> None:
    try:
        os.killpg(process.pid, number)
    except ProcessLookupError:
        pass


def default_log_dir() -> Path:
    base = Path(os.environ.get("ROS_LOG_DIR") or Path.home() / ".ros" / "log")
    return base / time.strftime(f"%Y-%m-%d-%H-%M-%S-launch-{os.getpid()}")
