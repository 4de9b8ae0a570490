"""controller: serves ``follow_instruction``: parse, then act until the plan is done.

Each step: wait for the observation of the last action (perception frame + poses, paired by
the stamp the simulator answered with) and for the semantic map built from it, ask the policy
core for one action, execute it through ``sim/execute_action``, and report. Every physical
constraint and the search strategy are parameters, so the paper's ablations are runs.
"""
from __future__ import annotations

import math
import sys
import threading
import time
from typing import Dict, Optional

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from prompter_interfaces.action import FollowInstruction
from prompter_interfaces.msg import ControllerStatus, InstanceLabels, SemanticMap, Subtask
from prompter_interfaces.srv import ExecuteAction, GetCollocation, ParseInstruction
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header
from std_srvs.srv import Trigger

from prompter_common import action_result
from prompter_common.camera import quaternion_to_rotation, quaternion_to_yaw
from prompter_common.ros.conversions import (camera_info_error, from_image, from_pose, intrinsics_from_camera_info,
                                             to_image)
from prompter_common.ros.node_support import (FRAMES, LATCHED, ConfigError, GraphNode, ServiceTimeout, call, declare,
                                          declare_profile, main_for, switch)
from prompter_common.ros import profiling
from prompter_common.ros.profiling import section

from .episode_loop import CANCELLED, refusal, run_policy
from .policy import Decision, Frame, MapView, Policy
from .switch_params import policy_params


def stamp_key(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class ControllerNode(GraphNode):
    def __init__(self, **node_kwargs):
        super().__init__("controller", **node_kwargs)
        self.profile = declare_profile(self)
        self.params = policy_params(
            lambda key: switch(self, key),
            triangulated_margin=declare(self, "triangulated_margin", 0.1,
                                        "reach_margin once the target is triangulated, m.", read_only=True),
            seed=declare(self, "seed", 0, "Seed of the search's random choices.", read_only=True))
        self.timeout = declare(self, "service_timeout", 10.0, "Seconds to wait for a service answer.")
        self.collocation_timeout = declare(self, "collocation_timeout", 300.0,
                                           "Seconds to wait for llm/collocation: a target its cache lacks "
                                           "costs a model load and about a minute on a CPU.")
        self.frame_timeout = declare(self, "frame_timeout", 5.0, "Seconds to wait for the frame and map of an action.")
        self.max_steps = declare(self, "max_steps", 1000, "Actions per episode at most (ALFRED: 1000).")
        self.stable_ids = switch(self, "instance_ids") == "stable"
        group = ReentrantCallbackGroup()
        self.parse = self.create_client(ParseInstruction, "language/parse", callback_group=group)
        self.collocation = self.create_client(GetCollocation, "llm/collocation", callback_group=group)
        # ground truth, asked only with search=oracle (the search's upper bound)
        self.oracle = self.create_client(GetCollocation, "sim/oracle_collocation", callback_group=group)
        self.execute = self.create_client(ExecuteAction, "sim/execute_action", callback_group=group)
        self.republish = self.create_client(Trigger, "sim/publish_observation", callback_group=group)
        self.pub_status = self.create_publisher(ControllerStatus, "controller/status", LATCHED)
        self.pub_goal = self.create_publisher(PoseStamped, "controller/goal", LATCHED)
        self.pub_path = self.create_publisher(Path, "controller/path", LATCHED)

        self.lock = threading.Condition()
        self.parts: Dict[int, dict] = {}           # stamp -> {depth, instances, labels, camera, agent}
        self.map_msg: Optional[SemanticMap] = None
        self.info: Optional[CameraInfo] = None
        for topic, kind, key in [("perception/depth/image_raw", Image, "depth"),
                                 ("perception/instances/image_raw", Image, "instances"),
                                 ("perception/instances/labels", InstanceLabels, "labels"),
                                 ("camera/pose", PoseStamped, "camera"), ("agent/pose", PoseStamped, "agent")]:
            self.create_subscription(kind, topic, lambda m, k=key: self.on_part(k, m), FRAMES, callback_group=group)
        self.create_subscription(SemanticMap, "semantic_map", self.on_map, LATCHED, callback_group=group)
        self.create_subscription(CameraInfo, "camera/camera_info", self.on_info, LATCHED, callback_group=group)
        # One robot follows one instruction at a time: rclpy's defaults would accept every goal
        # (two episodes driving one base) and refuse every cancel.
        self.following: Optional[str] = None        # the instruction of the goal being followed
        self.goal_lock = threading.Lock()
        self.server = ActionServer(self, FollowInstruction, "follow_instruction", self.on_goal, callback_group=group,
                                   goal_callback=self.on_goal_request, cancel_callback=lambda _: CancelResponse.ACCEPT)
        self.status("idle", message="waiting for an instruction")
        self.get_logger().info(f"controller up, robot {self.profile.name}, search {self.params.search}")

    # -- inputs ------------------------------------------------------------------------------------
    def on_part(self, key, msg):
        with self.lock:
            self.parts.setdefault(stamp_key(msg.header.stamp), {})[key] = msg
            while len(self.parts) > 8:  # old frames nobody waits for
                self.parts.pop(min(self.parts))
            self.lock.notify_all()

    def on_map(self, msg):
        with self.lock:
            self.map_msg = msg
            self.lock.notify_all()

    def on_info(self, msg):
        error = camera_info_error(msg)
        if error:   # latched: taken, every later frame would be projected with it
            self.get_logger().warning(f"camera_info dropped: {error}")
            return
        self.info = msg

    def wait_observation(self, stamp: int):
        """The frame with ``stamp`` and the map built from it (or the newest map after a timeout)."""
        deadline = time.monotonic() + self.frame_timeout
        with self.lock:
            while time.monotonic() < deadline:
                parts = self.parts.get(stamp, {})
                have_map = self.map_msg is not None and stamp_key(self.map_msg.header.stamp) >= stamp
                if len(parts) == 5 and have_map and self.info is not None:
                    return parts, self.map_msg
                self.lock.wait(0.05)
            parts = self.parts.get(stamp, {})
            if len(parts) < 5 or self.info is None or self.map_msg is None:   # a map, if an older one
                raise ServiceTimeout(f"no complete frame for stamp {stamp} within {self.frame_timeout:.1f} s "
                                     f"(have {sorted(parts)}{', no map yet' if self.map_msg is None else ''})")
            return parts, self.map_msg

    def observation(self, stamp: Optional[int], tries: int = 3):
        """The frame ``stamp`` and its map; without a stamp, or when that frame was lost (a
        publisher not yet matched right after start-up drops it), a fresh one from the sim."""
        for attempt in range(tries):
            if stamp is not None:
                try:
                    return self.wait_observation(stamp)
                except ServiceTimeout:
                    if attempt == tries - 1:
                        raise
            fresh = call(self.republish, Trigger.Request(), self.timeout)
            if not fresh.success:
                raise RuntimeError(f"sim: {fresh.message}")
            sec, nsec = fresh.message.split(".")
            stamp = int(sec) * 1_000_000_000 + int(nsec)
        return self.wait_observation(stamp)

    def frame(self, parts) -> Frame:
        cam = self.profile.camera
        depth = from_image(parts["depth"], "32FC1", (cam.height_px, cam.width))
        inst = from_image(parts["instances"], "32SC1", (cam.height_px, cam.width))
        labels = {lab.id: lab.class_name for lab in parts["labels"].labels}
        position, q = from_pose(parts["camera"].pose)
        rotation = quaternion_to_rotation(q)
        apos, aq = from_pose(parts["agent"].pose)
        horizon = math.degrees(math.asin(max(-1.0, min(1.0, -rotation[2, 2]))))
        return Frame(depth, inst, labels, position, rotation, intrinsics_from_camera_info(self.info),
                     (float(apos[0]), float(apos[1]), quaternion_to_yaw(aq)), horizon, self.stable_ids)

    @staticmethod
    def map_view(msg: Optional[SemanticMap]) -> MapView:
        if msg is None or not msg.layers:
            raise ServiceTimeout("no semantic map yet")
        info = msg.layers[0].info
        grids = {n: np.asarray(g.data, dtype=np.int8).reshape(info.height, info.width)
                 for n, g in zip(msg.layer_names, msg.layers)}
        return MapView.from_occupancy((info.origin.position.x, info.origin.position.y), info.resolution, grids)

    # -- the episode loop ----------------------------------------------------------------------------
    def collocation_probs(self, targets, landmarks, oracle: bool = False) -> np.ndarray:
        """The search's ``llm`` provider: (T, L) p(target | landmark) from llm/collocation; with
        ``oracle``, from the simulator's sim/oracle_collocation (``search=oracle``)."""
        client, name = (self.oracle, "sim/oracle_collocation") if oracle else (self.collocation, "llm/collocation")
        r = call(client, GetCollocation.Request(targets=[str(t) for t in targets],
                                                landmarks=[str(l) for l in landmarks]),
                 self.timeout if oracle else self.collocation_timeout)
        if not r.success:
            raise RuntimeError(f"{name}: {r.message}")
        self.get_logger().info(f"{name}: {len(targets)} targets x {len(landmarks)} landmarks "
                               f"({'cached' if r.from_cache else 'computed'}, {r.model})")
        return np.asarray(r.probabilities, dtype=float).reshape(len(targets), len(landmarks))

    def search_query(self):
        """The callable the policy's ``llm`` or ``oracle`` search asks; None for the others."""
        if self.params.search == "llm":
            return self.collocation_probs
        if self.params.search == "oracle":
            return lambda targets, landmarks: self.collocation_probs(targets, landmarks, oracle=True)
        return None

    def on_goal_request(self, goal) -> GoalResponse:
        """Accept a goal only while none is being followed; the log says why one is refused
        (the action protocol carries no reason)."""
        with self.goal_lock:
            if self.following is not None:
                self.get_logger().warn(f"goal refused: still following {self.following[:80]!r} "
                                       "(one instruction at a time; cancel it first)")
                return GoalResponse.REJECT
            self.following = goal.instruction or "(empty instruction)"
        return GoalResponse.ACCEPT

    def on_goal(self, handle):
        try:
            return self.follow(handle)
        finally:                                    # free for the next goal once this one has ended
            with self.goal_lock:
                self.following = None

    def follow(self, handle):
        goal, result = handle.request, FollowInstruction.Result()
        try:
            result.success, result.steps, result.reason = self.run(handle, goal, result)
        except (ServiceTimeout, RuntimeError, ConfigError) as e:
            result.success, result.reason = False, str(e)
        if handle.is_cancel_requested:
            result.success, result.reason = False, CANCELLED
        self.status("succeeded" if result.success else ("cancelled" if handle.is_cancel_requested else "gave_up"),
                    message=result.reason)
        # one call site per severity: rclpy refuses a site whose severity changes between calls
        if result.success:
            self.get_logger().info(f"episode over: {result.reason}")
        else:
            self.get_logger().warn(f"episode over: {result.reason}")
        if handle.is_cancel_requested:
            handle.canceled()
        else:
            handle.succeed() if result.success else handle.abort()
        return result

    def run(self, handle, goal, result):
        self.status("parsing", message=goal.instruction[:200])
        parsed = call(self.parse, ParseInstruction.Request(instruction=goal.instruction,
                                                           episode_id=goal.episode_id), self.timeout)
        result.plan = parsed.plan            # the benchmark tells language errors from the rest by it
        if not parsed.success:
            return False, 0, f"language: {parsed.message}"
        why = refusal(parsed.plan.confidence, self.params.min_confidence)
        if why:
            return False, 0, why
        subtasks = [(s.object_class, s.action) for s in parsed.plan.subtasks]
        policy = Policy(self.profile, self.params, self.search_query())
        policy.reset(subtasks)
        stamp = None

        def observe():
            with section("wait for frame + map"):
                parts, map_msg = self.observation(stamp)
            with section("frame from messages"):
                frame = self.frame(parts)
            with section("map from message"):
                return frame, self.map_view(map_msg)

        if profiling.enabled():          # the policy's share of a step, for prompter-graph-profile
            decide = policy.decide

            def timed_decide(frame, view):
                with section("policy decide"):
                    return decide(frame, view)
            policy.decide = timed_decide

        def act(decision):
            nonlocal stamp
            request = ExecuteAction.Request(action=decision.action)
            if decision.mask is not None:
                request.mask = to_image(decision.mask.astype(np.uint8) * 255, "mono8")
            r = call(self.execute, request, self.timeout)
            if not r.success:   # the simulator's text names ground truth: for the log, never the policy
                self.get_logger().debug(f"{decision.action}: {r.message}")
            stamp = stamp_key(r.stamp) if r.success else stamp
            return action_result.parse(r.result), r.done, r.message

        out = run_policy(policy, observe, act, self.max_steps,
                         before_act=lambda decision, step: self.report(handle, policy, decision, step),
                         cancelled=lambda: handle.is_cancel_requested)
        return out.finished, out.steps, out.reason

    # -- reporting -----------------------------------------------------------------------------------
    def report(self, handle, policy, d: Decision, step: int):
        cls, action = policy.subtask or ("", "")
        fb = FollowInstruction.Feedback(subtask=Subtask(object_class=cls, action=action),
                                        subtask_index=policy.k, step=step, planner=d.planner)
        handle.publish_feedback(fb)
        self.status("executing", policy.k, cls, action, d.planner, step, d.message)
        header = Header(stamp=self.get_clock().now().to_msg(), frame_id="map")
        if d.goal is not None:
            self.pub_goal.publish(PoseStamped(header=header, pose=_pose_xy(*d.goal)))
        if d.path:
            self.pub_path.publish(Path(header=header, poses=[PoseStamped(header=header, pose=_pose_xy(*p))
                                                             for p in d.path]))

    def status(self, state, index=0, cls="", action="", planner="", step=0, message=""):
        msg = ControllerStatus(state=state, subtask_index=index, subtask=Subtask(object_class=cls, action=action),
                               planner=planner, step=step, message=message)
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub_status.publish(msg)


def _pose_xy(x, y):
    from geometry_msgs.msg import Pose
    p = Pose()
    p.position.x, p.position.y, p.orientation.w = float(x), float(y), 1.0
    return p


def main(args=None):
    sys.exit(main_for(ControllerNode, args))
