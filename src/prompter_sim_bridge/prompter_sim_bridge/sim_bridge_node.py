"""sim_bridge: the simulated robot and house on the ROS graph.

Publishes the camera (colour, REP-118 depth, ground-truth instances + labels, a CameraInfo beside
each image under its stamp and a latched one on camera/camera_info; with
``depth_sensor`` on, also the modelled depth camera's reading registered to the colour image),
the agent and optical-frame poses, REP-105 frames on /tf and /tf_static with odometry on
``odom``, and the episode status; serves reset / execute / evaluate, and ``sim/oracle_collocation``.
Ground truth leaves this node only through the depth and instance topics, the evaluate service,
the oracle collocation (read by the controller with ``search=oracle`` alone) and the text of
its answers and status (for people: the controller reads the result code only).
All frames of one observation share one header stamp, so consumers can pair them.
"""
from __future__ import annotations

import sys
import threading

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from prompter_interfaces.msg import InstanceLabel, InstanceLabels, SimStatus, TaskPlan
from prompter_interfaces.srv import EvaluateEpisode, ExecuteAction, GetCollocation, ResetEpisode
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header
from std_srvs.srv import Trigger
from tf2_msgs.msg import TFMessage

from prompter_common import frames
from prompter_common.action_result import ActionResult
from prompter_common.camera import yaw_to_quaternion
from prompter_common.ros.conversions import (ImageError, camera_info, from_image, odometry_msg, pose_stamped,
                                             to_image, transform_stamped)
from prompter_common.ros.node_support import (FRAMES, LATCHED, TF, TF_STATIC, ConfigError, GraphNode, choice,
                                              declare, declare_profile, main_for, switch)
from prompter_common.ros.profiling import section

from . import episodes, feasible, goals, oracle
from .world.depth_sensor import DepthSensor
from .world.world import ACTIONS, World


class SimBridgeNode(GraphNode):
    def __init__(self, **node_kwargs):
        super().__init__("sim_bridge", **node_kwargs)
        self.profile = declare_profile(self)
        scenes = choice(self, "scenes", "procedural", episodes.SOURCES, "Where episodes come from.")
        alfred_root = declare(self, "alfred_root", "", "ALFRED data root (json_2.1.0/, layouts/, splits/).",
                              read_only=True)
        self.frame_id = declare(self, "frame_id", "map", "Fixed frame of poses.", read_only=True)
        self.optical_frame = declare(self, "optical_frame", "camera_color_optical_frame",
                                     "Frame id of the camera images.", read_only=True)
        try:
            self.source = episodes.make_source(scenes, alfred_root or None)
        except episodes.EpisodeError as e:
            raise ConfigError(str(e)) from None
        sensor = switch(self, "depth_sensor")
        self.world = World(self.profile, depth_sensor=DepthSensor() if sensor == "on" else None)
        self.episode_id = ""
        self.infeasible = ""                 # feasible.py, of the episode loaded
        self.lock = threading.Lock()  # one action at a time: the world is not re-entrant

        self.pub_rgb = self.create_publisher(Image, "camera/color/image_raw", FRAMES)
        self.pub_depth = self.create_publisher(Image, "camera/depth/image_raw", FRAMES)
        self.pub_sensor = self.create_publisher(Image, "camera/aligned_depth_to_color/image_raw", FRAMES) \
            if sensor == "on" else None
        self.pub_inst = self.create_publisher(Image, "camera/instances/image_raw", FRAMES)
        self.pub_labels = self.create_publisher(InstanceLabels, "camera/instances/labels", FRAMES)
        self.pub_info = self.create_publisher(CameraInfo, "camera/camera_info", LATCHED)
        # image_transport's convention: a CameraInfo beside each image stream, under the image's
        # stamp, for consumers that pair them by stamp (image_geometry, depth_image_proc, RViz)
        streams = ["camera/color", "camera/depth", "camera/instances"] + \
            (["camera/aligned_depth_to_color"] if sensor == "on" else [])
        self.pub_infos = [self.create_publisher(CameraInfo, f"{s}/camera_info", FRAMES) for s in streams]
        # REP-105 frames (prompter_common/frames.py): map -> odom -> base_link -> camera_link on
        # /tf under each observation's stamp, the optical frame's fixed turn on /tf_static
        self.pub_tf = self.create_publisher(TFMessage, "/tf", TF)
        self.pub_tf_static = self.create_publisher(TFMessage, "/tf_static", TF_STATIC)
        self.pub_odom = self.create_publisher(Odometry, "odom", FRAMES)
        self.start = None                    # the episode's start pose: where odom lies in map
        self.pub_agent = self.create_publisher(PoseStamped, "agent/pose", FRAMES)
        self.pub_camera = self.create_publisher(PoseStamped, "camera/pose", FRAMES)
        self.pub_status = self.create_publisher(SimStatus, "sim/status", LATCHED)
        self.create_service(ResetEpisode, "sim/reset_episode", self.on_reset)
        self.create_service(ExecuteAction, "sim/execute_action", self.on_execute)
        self.create_service(EvaluateEpisode, "sim/evaluate_episode", self.on_evaluate)
        self.create_service(GetCollocation, "sim/oracle_collocation", self.on_oracle_collocation)
        # publish the current observation again (not an action): a client that joined late, or
        # lost a frame, gets one complete observation; the message is its stamp, sec.nanosec
        self.create_service(Trigger, "sim/publish_observation", self.on_publish_observation)
        self.info = camera_info(self.world.intrinsics, self.header(self.optical_frame))
        self.pub_info.publish(self.info)
        stamp = self.info.header.stamp
        self.pub_tf_static.publish(TFMessage(transforms=[
            transform_stamped((parent, self.optical_frame if child == frames.OPTICAL else child, xyz, q), stamp)
            for parent, child, xyz, q in frames.static()]))
        self.get_logger().info(f"sim up: {scenes} scenes, robot {self.profile.name}")

    def header(self, frame_id: str, stamp=None) -> Header:
        return Header(stamp=stamp or self.get_clock().now().to_msg(), frame_id=frame_id)

    def publish(self, obs):
        """Publish one observation, every part under one stamp; returns the stamp.  An image
        nobody reads is not converted (with learned vision the ground truth's
        three, with gt vision the colour image)."""
        stamp = self.get_clock().now().to_msg()
        cam = self.header(self.optical_frame, stamp)
        read = lambda pub: pub is not None and pub.get_subscription_count() > 0   # noqa: E731
        if read(self.pub_rgb):
            self.pub_rgb.publish(to_image(obs.rgb, "rgb8", cam))
        if read(self.pub_depth):
            self.pub_depth.publish(to_image(obs.depth, "32FC1", cam))
        if read(self.pub_sensor):
            self.pub_sensor.publish(to_image(obs.sensor_depth, "32FC1", cam))
        if read(self.pub_inst):
            self.pub_inst.publish(to_image(obs.instances, "32SC1", cam))
        if read(self.pub_labels):
            self.pub_labels.publish(InstanceLabels(header=cam, labels=[
                InstanceLabel(id=int(i), class_name=c, score=1.0) for i, c in sorted(obs.labels.items())]))
        self.info.header = cam
        for pub in self.pub_infos:
            if read(pub):
                pub.publish(self.info)
        if self.start is not None:
            moving = frames.moving(self.start, obs.agent_pose, self.profile.camera.height, obs.horizon_deg)
            moving[0] = (self.frame_id,) + moving[0][1:]
            self.pub_tf.publish(TFMessage(transforms=[transform_stamped(t, stamp) for t in moving]))
            self.pub_odom.publish(odometry_msg(moving[1], stamp))
        x, y, yaw = obs.agent_pose
        self.pub_agent.publish(pose_stamped((x, y, 0.0), yaw_to_quaternion(yaw), self.header(self.frame_id, stamp)))
        position, quaternion = obs.camera_pose
        self.pub_camera.publish(pose_stamped(position, quaternion, self.header(self.frame_id, stamp)))
        return stamp

    def status(self, action: str, code: ActionResult, message: str, obs=None, done=False):
        self.pub_status.publish(SimStatus(
            header=self.header(self.frame_id), episode_id=self.episode_id,
            steps=obs.steps if obs else 0, failed_actions=obs.failed_actions if obs else 0,
            done=done, last_action=action, last_action_success=code.ok, last_action_result=int(code),
            message=message))

    def on_reset(self, request, response):
        with self.lock:
            try:
                scene = self.source.load(request.episode_id)
            except episodes.EpisodeError as e:
                response.success, response.message = False, str(e)
                return response
            except Exception as e:  # a generator or parser bug must not take the node down
                self.get_logger().error(f"reset {request.episode_id!r}: {type(e).__name__}: {e}")
                response.success, response.message = False, f"could not load {request.episode_id!r}: {e}"
                return response
            obs = self.world.reset(scene)
            self.start = obs.agent_pose
            self.infeasible = feasible.infeasible(self.world)   # of the scene as it starts
            self.episode_id = request.episode_id
            response.success, response.message = True, f"episode {request.episode_id} loaded"
            response.instruction = scene.episode.instruction
            response.step_instructions = list(scene.episode.high_descs)
            response.stamp = self.publish(obs)
            self.status("reset", ActionResult.OK, response.message, obs)
        return response

    def on_execute(self, request, response):
        with self.lock:
            mask = None
            if request.mask.width or request.mask.height:
                cam = self.profile.camera
                try:
                    mask = from_image(request.mask, "mono8", (cam.height_px, cam.width)) > 0
                except ImageError as e:
                    response.result, response.success, response.message = int(ActionResult.INVALID), False, \
                        f"bad mask: {e}"
                    return response
            if request.action not in ACTIONS:
                response.result, response.success = int(ActionResult.INVALID), False
                response.message = f"unknown action {request.action!r}; known: {', '.join(ACTIONS)}"
                return response
            with section("world step + render"):
                result = self.world.step(request.action, mask)
            obs = result.observation
            response.result, response.success = int(result.code), result.success
            response.message, response.done = result.message, result.done
            if obs is not None:
                response.steps, response.failed_actions = obs.steps, obs.failed_actions
                with section("publish observation"):
                    response.stamp = self.publish(obs)
            self.status(request.action, result.code, result.message, obs, result.done)
        return response

    def on_publish_observation(self, _request, response):
        with self.lock:
            if self.world.obs is None:
                response.success, response.message = False, "no episode loaded"
                return response
            stamp = self.publish(self.world.obs)
            response.success, response.message = True, f"{stamp.sec}.{stamp.nanosec:09d}"
        return response

    def on_evaluate(self, _request, response):
        with self.lock:
            scene = self.world.scene
            if scene is None:
                response.success, response.message = False, "no episode loaded"
                return response
            obs = self.world.obs
            names = self.world.built.name_of
            visible = {names[i] for i in obs.labels if i in names} if obs else set()
            goal = goals.evaluate(scene, self.world.holding, visible)
            ep = scene.episode
            response.success, response.episode_id = True, self.episode_id
            response.conditions_met, response.conditions_total = goal.met, goal.total
            response.goal_satisfied = goal.satisfied
            response.steps, response.failed_actions = obs.steps, obs.failed_actions
            response.collisions = self.world.collisions
            response.enclosed_classes = goals.enclosed_classes(scene)
            response.expert_steps = ep.expert_len
            response.infeasible = self.infeasible
            response.message = f"{goal.met}/{goal.total} goal conditions"
            response.ground_truth = TaskPlan(task_type=ep.task_type, object_target=ep.object,
                                             parent_target=ep.parent, mrecep_target=ep.mrecep,
                                             toggle_target=ep.toggle, sliced=ep.sliced, confidence=1.0)
        return response

    def on_oracle_collocation(self, request, response):
        """search=oracle: p(target | landmark) from where the scene has the targets now."""
        with self.lock:
            scene = self.world.scene
            if scene is None:
                response.success, response.message = False, "no episode loaded"
                return response
            try:
                rows = oracle.placement_rows(scene, list(request.targets), list(request.landmarks))
            except ValueError as e:        # an unknown class name
                response.success, response.message = False, str(e)
                return response
        response.success, response.model, response.from_cache = True, "oracle", False
        response.probabilities = rows.astype(float).ravel().tolist()
        response.message = f"{len(request.targets)} targets x {len(request.landmarks)} landmarks from the scene"
        return response

    def destroy_node(self):
        self.world.close()
        super().destroy_node()


def main(args=None):
    sys.exit(main_for(SimBridgeNode, args, inline=True))   # no callback waits on another node
