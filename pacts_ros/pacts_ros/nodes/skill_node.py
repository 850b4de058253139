"""skill_node: one learned PACTS skill on the ROS graph, a managed (lifecycle) node.

    ros2 run pacts_ros skill_node --ros-args -r __node:=pack_red \
        -p skill:=pack_red -p checkpoint:=models/cube_packing/pack_red
    ros2 lifecycle set /pack_red configure   # loads and warms up the model
    ros2 lifecycle set /pack_red activate    # opens ~/enable

The lifecycle manager (lifecycle_manager node, started by the launch files) makes those two
transitions. Enabled, the skill samples only while the planner's lease names it
(/planner/lease, renewed by the planner's heartbeat): silent for `lease_s`, the skill stops
(disables itself) and the robot holds.
"""

import threading
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from pacts_core.inference import load_policy
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image
from std_msgs.msg import Header
from std_srvs.srv import SetBool

from pacts_interfaces.msg import ActionChunk, Lease, Observation, PredicateBeliefs
from pacts_ros.nodes.skill_runner import (
    SkillRunner,
    check_execute_steps,
    check_sample_ahead,
    check_state_names,
)
from pacts_ros.params import THRESHOLD_BOUNDS, apply_changes, declare
from pacts_ros.paths import shared_file
from pacts_ros.spin import spin_nodes

LIVE = ("sampler_steps", "belief_samples", "execute_steps", "sample_ahead_steps", "threshold",
        "lease_s")
# Skills of one container compile one after another rather than thrash two cores together.
_COMPILE_LOCK = threading.Lock()
EXECUTE_STEPS = 8  # execute_steps' default
SAMPLE_AHEAD_STEPS = 2  # sample_ahead_steps' default: 100 ms at 20 Hz covers a traced sample


class SkillNode(LifecycleNode):
    def __init__(self, **node_options):
        super().__init__("skill", **node_options)
        self.skill = declare(self, "skill", self.get_name(), "skill name (as in the planner's "
                             "skills map)", read_only=True)
        self.checkpoint = declare(self, "checkpoint", "", "exported skill folder",
                                  read_only=True)
        declare(self, "sampler_steps", 0, "denoising steps per sample (0: the checkpoint's)",
                bounds=(0, 1000))
        declare(self, "belief_samples", 1, "joint samples per decision, drawn in one batch: "
                "the beliefs published are their mean, the actions the first's", bounds=(1, 256))
        declare(self, "execute_steps", EXECUTE_STEPS,
                "actions of each chunk executed before the next sample", bounds=(1, 1024))
        declare(self, "sample_ahead_steps", SAMPLE_AHEAD_STEPS,
                "observations before a chunk's rows run out to sample the next",
                bounds=(0, 1024))
        self.threshold = declare(self, "threshold", 0.5, "a belief >= threshold is published "
                                 "as true in next_state", bounds=THRESHOLD_BOUNDS)
        self.lease_s = declare(self, "lease_s", 1.0, "an enabled skill stops when the "
                               "planner's lease naming it is older than this", bounds=(0.1, 60.0))
        self.device = declare(self, "device", "cpu", "torch device", read_only=True)
        if not self.checkpoint:
            raise ValueError(f"skill_node {self.get_name()}: parameter 'checkpoint' is required")
        self.runner: SkillRunner | None = None
        self.compiled = False
        self.compiler: threading.Thread | None = None
        self.image: np.ndarray | None = None
        self.lease_at = -1e9  # when the planner last named this skill the holder
        self.enabled_at = 0.0
        self.enable_service = None
        self.camera_sub = None
        self.action_pub = self.create_publisher(ActionChunk, "/action", 10)
        self.beliefs_pub = self.create_publisher(PredicateBeliefs, "~/beliefs", 10)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        # Depth 1: a node that falls behind acts on the freshest state, never on a backlog.
        self.create_subscription(Observation, "/observation", self.on_observation, 1)
        self.create_subscription(Lease, "/planner/lease", self.on_lease, 10)
        self.create_timer(0.1, self.check_lease)
        self.create_timer(1.0, self.publish_diagnostics)
        self.add_on_set_parameters_callback(
            lambda params: apply_changes(params, LIVE, self.reconfigure))
        self.latencies: list[float] = []
        self.sample_times: list[float] = []

    # ----- lifecycle ------------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Load the checkpoint and warm it up; a bad one fails the transition with its reason."""
        try:
            self.runner = load_runner(self.checkpoint, self.device,
                                      self.get_parameter("sampler_steps").value,
                                      self.get_parameter("belief_samples").value,
                                      self.get_parameter("execute_steps").value,
                                      self.get_parameter("sample_ahead_steps").value)
        except Exception as exc:  # rclpy would turn it into a silent ERROR transition
            self.get_logger().error(f"{self.skill}: cannot load {self.checkpoint}: {exc}")
            return TransitionCallbackReturn.FAILURE
        if self.runner.needs_images:
            self.camera_sub = self.create_subscription(Image, "/camera/image_raw", self.on_image,
                                                       qos_profile_sensor_data)
        # Serving starts on the eager model; the TorchScript one (about 2x faster) replaces it
        # once traced and warmed up, so bring-up does not wait for tracing.
        self.compiler = threading.Thread(target=self.compile_policy, daemon=True)
        self.compiler.start()
        policy = self.runner.policy
        self.get_logger().info(
            f"skill {self.skill} from {self.checkpoint}: horizon {policy.horizon}, "
            f"{len(policy.predicate_names)} predicates, execute {self.runner.execute_steps}"
            f"{', camera ' + str(policy.image_shape) if self.runner.needs_images else ''}")
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.enable_service = self.create_service(SetBool, "~/enable", self.on_enable)
        self.get_logger().info(f"{self.skill} active")
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.runner.enable(False)  # no more chunks: the robot holds its last command
        if self.enable_service is not None:
            self.destroy_service(self.enable_service)
            self.enable_service = None
        self.get_logger().info(f"{self.skill} inactive")
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        if self.compiler is not None:
            self.compiler.join(timeout=30.0)  # tracing holds the model until it is done
        if self.camera_sub is not None:
            self.destroy_subscription(self.camera_sub)
            self.camera_sub = None
        self.runner, self.compiled, self.image = None, False, None
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        if self.runner is not None:
            self.runner.enable(False)
        return TransitionCallbackReturn.SUCCESS

    def compile_policy(self) -> None:
        start = time.perf_counter()
        runner = self.runner
        try:
            with _COMPILE_LOCK:
                runner.policy.compile("trace", warm_up=2)
        except Exception as exc:  # the eager model keeps serving; say why it stays slower
            self.get_logger().warn(f"{self.skill}: backbone not traced, sampling stays eager: "
                                   f"{exc!r}")
            return
        self.compiled = runner is self.runner
        self.get_logger().info(f"{self.skill}: backbone traced in "
                               f"{time.perf_counter() - start:.1f} s")

    def reconfigure(self, changes: dict) -> None:
        """Live parameters, checked as a whole before any takes effect (also before configure,
        when they are read at the next configure)."""
        if self.runner is not None:
            execute_steps = changes.get("execute_steps", self.runner.execute_steps)
            sample_ahead = changes.get("sample_ahead_steps", self.runner.sample_ahead)
            check_execute_steps(execute_steps, self.runner.policy.horizon)
            check_sample_ahead(sample_ahead, execute_steps)
            self.runner.execute_steps, self.runner.sample_ahead = execute_steps, sample_ahead
            if changes.get("sampler_steps", 0) > 0:
                self.runner.policy.set_sampler_steps(changes["sampler_steps"])
            if "belief_samples" in changes:
                self.runner.policy.set_belief_samples(changes["belief_samples"])
        self.threshold = changes.get("threshold", self.threshold)
        self.lease_s = changes.get("lease_s", self.lease_s)

    # ----- callbacks ------------------------------------------------------------------------
    def on_image(self, msg) -> None:
        if msg.encoding != "rgb8" or msg.step != msg.width * 3:
            self.get_logger().error(f"{self.skill}: camera image must be packed rgb8, got "
                                    f"{msg.encoding} (step {msg.step}, width {msg.width})")
            return
        self.image = np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.width, 3)

    def on_enable(self, request, response):
        self.runner.enable(bool(request.data))
        if request.data:
            self.enabled_at = time.monotonic()
        response.success = True
        response.message = f"{self.skill} {'enabled' if request.data else 'disabled'}"
        self.get_logger().info(response.message)
        return response

    def on_lease(self, msg) -> None:
        if msg.holder == self.skill:
            self.lease_at = time.monotonic()

    def check_lease(self) -> None:
        """Enabled, the skill stops once no lease naming it has come for lease_s (counted from
        the enable call at first)."""
        now = time.monotonic()
        if self.runner is not None and self.runner.enabled and \
                now - max(self.lease_at, self.enabled_at) > self.lease_s:
            self.runner.enable(False)
            self.get_logger().warn(f"{self.skill}: no lease from the planner for "
                                   f"{self.lease_s:g} s: stopped (the robot holds)")

    def lease_holds(self) -> bool:
        """A lease naming this skill came within lease_s: only then does it sample."""
        return time.monotonic() - self.lease_at <= self.lease_s

    def on_observation(self, msg) -> None:
        if self.runner is None:
            return
        self.check_lease()  # a lapsed lease stops the skill before it samples again
        try:  # observed while disabled too: the history is current when enabled
            check_state_names(list(msg.state_names), self.runner.policy.state_names, self.skill)
            sample = self.runner.observe(np.asarray(msg.state, np.float32), self.image,
                                         may_sample=self.lease_holds())
        except ValueError as exc:
            self.get_logger().error(f"{self.skill}: refused observation: {exc}",
                                    throttle_duration_sec=2.0)
            return
        if sample is not None:
            self.publish_sample(sample, msg.header.stamp)

    def publish_sample(self, sample, stamp) -> None:
        """Chunk and beliefs, stamped as the observation they were sampled from: the robot
        lines the chunk up."""
        policy = self.runner.policy
        horizon, dim = sample.actions.shape
        self.action_pub.publish(ActionChunk(
            header=Header(stamp=stamp, frame_id="world"), skill=self.skill, horizon=horizon,
            action_dim=dim, actions=sample.actions.reshape(-1).astype(np.float32),
            execute_steps=self.runner.execute_steps))
        self.beliefs_pub.publish(PredicateBeliefs(
            header=Header(stamp=stamp, frame_id="world"), skill=self.skill,
            names=policy.predicate_names, horizon=horizon,
            beliefs=sample.beliefs.reshape(-1).astype(np.float32),
            next_state=[bool(b >= self.threshold) for b in sample.beliefs[0]]))
        self.latencies.append(sample.latency_s)
        self.sample_times.append(time.monotonic())

    def publish_diagnostics(self) -> None:
        now = time.monotonic()
        runner = self.runner
        recent = [t for t in self.sample_times if now - t <= 5.0]
        self.sample_times = recent
        latencies, self.latencies = self.latencies[-50:], []
        enabled = runner is not None and runner.enabled
        values = {"lifecycle": self._state_machine.current_state[1], "enabled": str(enabled),
                  "compiled": str(self.compiled),
                  "samples": str(runner.samples if runner else 0),
                  "sample_rate_hz": f"{len(recent) / 5.0:.2f}"}
        if runner is not None:
            # each sample covers the steps until the next one
            values["control_rate_hz"] = \
                f"{len(recent) * (runner.execute_steps - runner.sample_ahead) / 5.0:.2f}"
        if latencies:
            values["inference_ms_median"] = f"{1000 * float(np.median(latencies)):.2f}"
            values["inference_ms_max"] = f"{1000 * max(latencies):.2f}"
        status = DiagnosticStatus(
            level=DiagnosticStatus.OK, name=f"{self.get_name()}: skill {self.skill}",
            message="running" if enabled else "idle", hardware_id=self.skill,
            values=[KeyValue(key=k, value=v) for k, v in values.items()])
        self.diagnostics_pub.publish(
            DiagnosticArray(header=Header(stamp=self.get_clock().now().to_msg()), status=[status]))


def load_runner(checkpoint: str, device: str, sampler_steps: int, belief_samples: int,
                execute_steps: int, sample_ahead: int) -> SkillRunner:
    """The skill's receding-horizon loop on its checkpoint, warmed up; raises what is wrong."""
    policy = load_policy(shared_file(checkpoint), device=device)
    if sampler_steps > 0:
        policy.set_sampler_steps(sampler_steps)
    policy.set_belief_samples(belief_samples)
    if policy.predicate_names == [] or policy.config.approach not in ("pacts",):
        raise ValueError(f"checkpoint {checkpoint} is a '{policy.config.approach}' policy; "
                         "skill_node runs PACTS skills (actions and beliefs)")
    runner = SkillRunner(policy, execute_steps=execute_steps, sample_ahead=sample_ahead)
    runner.warm_up(calls=1)
    return runner


def main(args=None):
    return spin_nodes([SkillNode], args)
