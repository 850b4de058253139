"""pacts_ros.dds against raw cyclonedds-python, in the same run, across two processes:

- 1 KB one-way latency (ping-pong, half the round trip), our layer vs raw DataWriter/DataReader
- 1 KB throughput, reliable + keep_all, lossless (receiver counts every message)
- std_srvs/Trigger round trip, our client/service vs a raw request/reply with the same header

    .venv/bin/python benchmarks/bench_dds.py [--pings 500] [--messages 20000] [--calls 200]

Targets: our latency <= 1.5x raw; >= 20k msg/s for 1 KB, reliable keep_all.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time

import numpy as np
from tqdm import tqdm

PAYLOAD = "x" * 1000  # std_msgs/String of ~1 KB on the wire
READY, DONE = "BENCH READY", "BENCH DONE"


# ---- raw cyclonedds-python (its own serializer, DataWriter.write / DataReader.take) ---------
def raw_setup():
    from cyclonedds.core import (
        InstanceState,
        Policy,
        Qos,
        ReadCondition,
        SampleState,
        ViewState,
        WaitSet,
    )
    from cyclonedds.domain import Domain, DomainParticipant
    from cyclonedds.idl import make_idl_struct
    from cyclonedds.idl import types as t
    from cyclonedds.internal import dds_infinity
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from pacts_ros.dds import config

    domain_id = config.domain_id()
    domain = Domain(domain_id, config.cyclone_config())
    participant = DomainParticipant(domain_id)
    string_type = make_idl_struct("RawString", "std_msgs::msg::dds_::String_", {"data": str})
    header = {"guid": t.uint64, "seq": t.int64}
    request_type = make_idl_struct("RawTriggerRequest", "std_srvs::srv::dds_::Trigger_Request_",
                                   {**header, "structure_needs_at_least_one_member": t.uint8})
    reply_type = make_idl_struct("RawTriggerReply", "std_srvs::srv::dds_::Trigger_Response_",
                                 {**header, "success": bool, "message": str})

    def qos(keep_all=False):
        return Qos(Policy.Reliability.Reliable(max_blocking_time=dds_infinity),
                   Policy.Durability.Volatile,
                   Policy.History.KeepAll if keep_all else Policy.History.KeepLast(10),
                   Policy.DataRepresentation(use_cdrv0_representation=True))

    def endpoint(kind, name, idl, keep_all=False):
        topic = Topic(participant, name, idl, qos=qos(keep_all))
        if kind == "w":
            return DataWriter(participant, topic, qos(keep_all))
        return DataReader(participant, topic, qos(keep_all))

    def waitset_for(reader):
        waitset = WaitSet(participant)
        waitset.attach(ReadCondition(reader, SampleState.Any | ViewState.Any | InstanceState.Any))
        return waitset

    return {"domain": domain, "participant": participant, "String": string_type,
            "Request": request_type, "Reply": reply_type, "endpoint": endpoint,
            "waitset_for": waitset_for}


# ---- children -------------------------------------------------------------------------------
def child_ours(mode: str) -> None:
    from pacts_ros.dds.context import Context
    from pacts_ros.dds.executors import SingleThreadedExecutor
    from pacts_ros.dds.node import Node
    from pacts_ros.dds.qos import HistoryPolicy, QoSProfile
    from pacts_ros.interfaces import msg_type

    context = Context()
    context.init([])
    node = Node("bench_child", context=context, start_parameter_services=False)
    String = msg_type("std_msgs/msg/String")
    state = {"count": 0, "first": 0.0, "last": 0.0}
    if mode == "echo":
        pong = node.create_publisher(String, "/bench/pong", 10)
        node.create_subscription(String, "/bench/ping", pong.publish, 10)
    elif mode == "sink":
        def count(_message):
            now = time.perf_counter()
            state["first"] = state["first"] or now
            state["last"] = now
            state["count"] += 1
        node.create_subscription(String, "/bench/flood", count,
                                 QoSProfile(history=HistoryPolicy.KEEP_ALL))
    else:
        Trigger = msg_type("std_srvs/srv/Trigger")

        def answer(_request, response):
            response.success, response.message = True, "ok"
            return response
        node.create_service(Trigger, "/bench/trigger", answer)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin)  # as rclpy.spin(node) would
    spinner.start()
    print(READY, flush=True)
    sys.stdin.readline()  # the parent closes stdin when done
    _drain(lambda: time.sleep(0.05), state)
    executor.shutdown()
    spinner.join()
    print(DONE + " " + json.dumps(state), flush=True)
    context.shutdown()


def child_raw(mode: str) -> None:
    from cyclonedds._clayer import ddspy_take
    from cyclonedds.core import InstanceState, SampleState, ViewState

    raw = raw_setup()
    any_state = SampleState.Any | ViewState.Any | InstanceState.Any
    state = {"count": 0, "first": 0.0, "last": 0.0}
    if mode == "echo":
        reader = raw["endpoint"]("r", "rt/bench/raw_ping", raw["String"])
        writer = raw["endpoint"]("w", "rt/bench/raw_pong", raw["String"])
        waitset = raw["waitset_for"](reader)

        def step():
            waitset.wait(50_000_000)
            for sample in reader.take(N=64):
                writer.write(sample)
    elif mode == "sink":
        reader = raw["endpoint"]("r", "rt/bench/flood", raw["String"], keep_all=True)
        waitset = raw["waitset_for"](reader)

        def step():
            waitset.wait(50_000_000)
            for data, _info in ddspy_take(reader._ref, any_state, 256):
                raw["String"].deserialize(data)  # decode as a subscriber would
                now = time.perf_counter()
                state["first"] = state["first"] or now
                state["last"] = now
                state["count"] += 1
    else:
        reader = raw["endpoint"]("r", "rq/bench/raw_triggerRequest", raw["Request"])
        writer = raw["endpoint"]("w", "rr/bench/raw_triggerReply", raw["Reply"])
        waitset = raw["waitset_for"](reader)

        def step():
            waitset.wait(50_000_000)
            for request in reader.take(N=64):
                writer.write(raw["Reply"](guid=request.guid, seq=request.seq, success=True,
                                          message="ok"))
    print(READY, flush=True)
    _serve(step, state)


def _serve(step, state) -> None:
    """Run until stdin closes, drain what is still queued, then report what a sink counted."""
    import select

    while True:
        step()
        if select.select([sys.stdin], [], [], 0)[0] and not sys.stdin.readline():
            break
    _drain(step, state)
    print(DONE + " " + json.dumps(state), flush=True)


def _drain(step, state) -> None:
    """Keep stepping until the count stops growing (each step takes up to 50 ms)."""
    idle, count = 0, state["count"]
    while idle < 5:
        step()
        idle, count = (idle + 1, count) if state["count"] == count else (0, state["count"])


# ---- parent side ----------------------------------------------------------------------------
class Child:
    def __init__(self, layer: str, mode: str) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-P", __file__, "--child", layer, mode], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline()
        if READY not in line:
            raise RuntimeError(f"benchmark child {layer}/{mode} failed to start: {line!r}")

    def finish(self) -> dict:
        self.proc.stdin.close()
        for line in self.proc.stdout:
            if line.startswith(DONE):
                self.proc.wait(10)
                return json.loads(line[len(DONE):])
        raise RuntimeError("benchmark child ended without a report")


def ours_parent():
    from pacts_ros.dds.context import Context
    from pacts_ros.dds.executors import SingleThreadedExecutor
    from pacts_ros.dds.node import Node
    from pacts_ros.interfaces import msg_type

    context = Context()
    context.init([])
    node = Node("bench_parent", context=context, start_parameter_services=False)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    return context, node, executor, msg_type


def wait(predicate, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise TimeoutError("benchmark peers never matched")
        time.sleep(0.01)


BLOCKS = 10  # ours and raw alternate in blocks, so both see the same load on shared cores


def latency(pings: int, raw) -> tuple[np.ndarray, np.ndarray]:
    ours_child, raw_child = Child("ours", "echo"), Child("raw", "echo")
    context, node, executor, msg_type = ours_parent()
    String = msg_type("std_msgs/msg/String")
    got = []
    node.create_subscription(String, "/bench/pong", got.append, 10)
    ping = node.create_publisher(String, "/bench/ping", 10)
    writer = raw["endpoint"]("w", "rt/bench/raw_ping", raw["String"])
    reader = raw["endpoint"]("r", "rt/bench/raw_pong", raw["String"])
    waitset = raw["waitset_for"](reader)
    wait(lambda: ping.get_subscription_count() and node.count_publishers("/bench/pong")
         and writer.get_publication_matched_status().current_count
         and reader.get_subscription_matched_status().current_count)
    ours_message, raw_message = String(data=PAYLOAD), raw["String"](data=PAYLOAD)

    def ours_once() -> float:
        got.clear()
        start = time.perf_counter_ns()
        ping.publish(ours_message)
        while not got:
            executor.spin_once(timeout_sec=1.0)
        return (time.perf_counter_ns() - start) / 2e3

    def raw_once() -> float:
        start = time.perf_counter_ns()
        writer.write(raw_message)
        while not reader.take(N=1):
            waitset.wait(1_000_000_000)
        return (time.perf_counter_ns() - start) / 2e3

    ours, raws = _alternate(ours_once, raw_once, pings, "1 KB ping-pong")
    context.shutdown()
    ours_child.finish()
    raw_child.finish()
    return ours, raws


def _alternate(ours_once, raw_once, count: int, label: str) -> tuple[np.ndarray, np.ndarray]:
    """Warm both up, then run them in alternating blocks; samples in microseconds."""
    for _ in range(20):
        ours_once()
        raw_once()
    ours, raws = [], []
    block = max(1, count // BLOCKS)
    with tqdm(total=2 * block * BLOCKS, desc=label, leave=False) as progress:
        for index in range(BLOCKS):
            order = (ours_once, raw_once) if index % 2 == 0 else (raw_once, ours_once)
            for function in order:
                sink = ours if function is ours_once else raws
                for _ in range(block):
                    sink.append(function())
                progress.update(block)
    return np.array(ours), np.array(raws)


def throughput_ours(messages: int) -> tuple[float, int]:
    from pacts_ros.dds.qos import HistoryPolicy, QoSProfile

    child = Child("ours", "sink")
    context, node, _executor, msg_type = ours_parent()
    String = msg_type("std_msgs/msg/String")
    flood = node.create_publisher(String, "/bench/flood",
                                  QoSProfile(history=HistoryPolicy.KEEP_ALL))
    wait(lambda: flood.get_subscription_count())
    message = String(data=PAYLOAD)
    for _ in tqdm(range(messages), desc="throughput, pacts_ros.dds", leave=False):
        flood.publish(message)
    flood.wait_for_all_acked()
    context.shutdown()
    report = child.finish()
    return report["count"] / max(report["last"] - report["first"], 1e-9), report["count"]


def throughput_raw(messages: int, raw) -> tuple[float, int]:
    child = Child("raw", "sink")
    writer = raw["endpoint"]("w", "rt/bench/flood", raw["String"], keep_all=True)
    wait(lambda: writer.get_publication_matched_status().current_count)
    message = raw["String"](data=PAYLOAD)
    for _ in tqdm(range(messages), desc="throughput, raw cyclonedds", leave=False):
        writer.write(message)
    writer.wait_for_acks(10_000_000_000)
    report = child.finish()
    return report["count"] / max(report["last"] - report["first"], 1e-9), report["count"]


def trigger(calls: int, raw) -> tuple[np.ndarray, np.ndarray]:
    ours_child, raw_child = Child("ours", "trigger"), Child("raw", "trigger")
    context, node, executor, msg_type = ours_parent()
    Trigger = msg_type("std_srvs/srv/Trigger")
    client = node.create_client(Trigger, "/bench/trigger")
    writer = raw["endpoint"]("w", "rq/bench/raw_triggerRequest", raw["Request"])
    reader = raw["endpoint"]("r", "rr/bench/raw_triggerReply", raw["Reply"])
    waitset = raw["waitset_for"](reader)
    wait(lambda: client.service_is_ready()
         and writer.get_publication_matched_status().current_count
         and reader.get_subscription_matched_status().current_count)
    time.sleep(0.2)  # the raw server's reply writer must have matched our reader too
    guid = writer.instance_handle & 0xFFFFFFFFFFFFFFFF
    request = Trigger.Request()
    sequence = [0]

    def ours_once() -> float:
        start = time.perf_counter_ns()
        future = client.call_async(request)
        executor.spin_until_future_complete(future, timeout_sec=5.0)
        if not future.done():
            raise TimeoutError("a Trigger call got no reply")
        return (time.perf_counter_ns() - start) / 1e3

    def raw_once() -> float:
        sequence[0] += 1
        start = time.perf_counter_ns()
        writer.write(raw["Request"](guid=guid, seq=sequence[0],
                                    structure_needs_at_least_one_member=0))
        answered = False
        while not answered:
            waitset.wait(1_000_000_000)
            answered = any(r.seq == sequence[0] for r in reader.take(N=8))
        return (time.perf_counter_ns() - start) / 1e3

    ours, raws = _alternate(ours_once, raw_once, calls, "Trigger round trips")
    context.shutdown()
    ours_child.finish()
    raw_child.finish()
    return ours, raws


def describe(samples: np.ndarray) -> str:
    return (f"median {np.median(samples):7.1f} us   p90 {np.percentile(samples, 90):7.1f} us   "
            f"p99 {np.percentile(samples, 99):7.1f} us")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pings", type=int, default=500)
    parser.add_argument("--messages", type=int, default=20000)
    parser.add_argument("--calls", type=int, default=200)
    parser.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        (child_ours if args.child[0] == "ours" else child_raw)(args.child[1])
        return
    os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 60))
    raw = raw_setup()
    ours_latency, raw_latency = latency(args.pings, raw)
    ours_rate, ours_count = throughput_ours(args.messages)
    raw_rate, raw_count = throughput_raw(args.messages, raw)
    ours_trigger, raw_trigger = trigger(args.calls, raw)
    print(f"1 KB one-way latency over {args.pings} ping-pongs (two processes, loopback)")
    print(f"  pacts_ros.dds   {describe(ours_latency)}")
    print(f"  raw cyclonedds  {describe(raw_latency)}")
    ratio = np.median(ours_latency) / np.median(raw_latency)
    print(f"  ratio of medians {ratio:.2f} (target <= 1.5)")
    print(f"1 KB throughput, reliable keep_all, {args.messages} messages")
    print(f"  pacts_ros.dds   {ours_rate:9.0f} msg/s, {ours_count}/{args.messages} received")
    print(f"  raw cyclonedds  {raw_rate:9.0f} msg/s, {raw_count}/{args.messages} received")
    print(f"  target >= 20000 msg/s lossless: {'met' if ours_rate >= 20000 and ours_count == args.messages else 'MISSED'}")  # noqa: E501
    print(f"std_srvs/Trigger round trip over {args.calls} calls")
    print(f"  pacts_ros.dds   {describe(ours_trigger)}")
    print(f"  raw cyclonedds  {describe(raw_trigger)}")


if __name__ == "__main__":
    main()
