"""semantic_map: the semantic map core on the graph.

Pairs perception depth, instances, labels and the camera pose by their shared header stamp
(message_filters is not in the wheels; a small stamp-keyed buffer does the same), updates the
map, and publishes one consistent snapshot per frame, stamped with the frame's stamp so the
controller can wait for the map of the frame it acted on.  Published grids cover only the
explored window, so publishing costs what was explored, not the map's allocated size.  The
same grids also go out one per topic (``semantic_map/obstacles``, ``semantic_map/layers/<class>``)
for viewers, but only while a topic has a subscriber: a viewer that joins gets the next frame's.
Reset the map before resetting the sim's episode: the first frame of the episode then lands
in the fresh map.
"""
from __future__ import annotations

import array
import math
import sys

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import MapMetaData, OccupancyGrid, Path
from prompter_interfaces.msg import InstanceLabels, SemanticMap
from rclpy.exceptions import InvalidTopicNameException
from rclpy.validate_full_topic_name import validate_full_topic_name
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header
from std_srvs.srv import Trigger

from prompter_common.camera import Intrinsics, quaternion_to_rotation
from prompter_common.ros.conversions import (ImageError, camera_info_error, from_image, from_pose,
                                             intrinsics_from_camera_info, pose_error, to_pose)
from prompter_common.ros.node_support import FRAMES, LATCHED, GraphNode, declare, declare_profile, main_for, switch

from .semantic_map import SemanticMap as MapCore

PARTS = ("depth", "instances", "labels", "pose")
PENDING_MAX = 10  # frames waiting for a missing part; older ones are dropped


class SemanticMapNode(GraphNode):
    def __init__(self, **node_kwargs):
        super().__init__("semantic_map", **node_kwargs)
        self.profile = declare_profile(self)
        p = lambda name, default, text: declare(self, name, default, text, read_only=True)  # noqa: E731
        self.resolution = p("resolution", 0.05, "Cell size of every map layer, m.")
        max_height = p("obstacle_max_height", -1.0, "Top of the obstacle band, m; < 0 = the profile's camera height.")
        max_depth = p("max_depth", 5.0, "Depth beyond this is ignored, m.")
        self.core = MapCore(
            resolution=self.resolution,
            size_m=p("size_m", 24.0, "Side of the square map, m, centred on the first camera position."),
            grow=p("grow", True, "Widen the map when the camera sees past its edge."),
            max_size_m=p("max_size_m", 60.0, "The map never grows past this side, m."),
            camera_height=self.profile.camera.height,
            floor_height=switch(self, "floor_height"),
            obstacle_max_height=None if max_height < 0 else max_height,
            max_depth=max_depth,
            obstacle_max_depth=switch(self, "obstacle_max_depth"),
            floor_clearing=switch(self, "floor_clearing"),
            obstacle_min_points=p("obstacle_min_points", 2, "Points in the band that make a cell an obstacle."),
            class_saturation=p("class_saturation", 10, "Points of a class that make its evidence 100."),
            pixel_stride=p("pixel_stride", 1, "Use every n-th pixel in each direction."))
        # read-only: set at launch, never by whoever is on the domain (save_png writes there)
        self.png_path = declare(self, "png_path", "semantic_map.png", "Where semantic_map/save_png writes.",
                                read_only=True)
        self.intrinsics = Intrinsics.from_profile(self.profile)  # until camera_info arrives
        self.pending = {}
        self.names_ok = set()       # class names checked to make layer topics
        self.last_pose = self.goal = self.path = None
        self.frames = self.dropped = 0

        self.pub_map = self.create_publisher(SemanticMap, "semantic_map", LATCHED)
        self.pub_layers = {"obstacles": self.create_publisher(OccupancyGrid, "semantic_map/obstacles", LATCHED),
                           "explored": self.create_publisher(OccupancyGrid, "semantic_map/explored", LATCHED)}
        self.create_subscription(Image, "perception/depth/image_raw", lambda m: self.on_part("depth", m), FRAMES)
        self.create_subscription(Image, "perception/instances/image_raw",
                                 lambda m: self.on_part("instances", m), FRAMES)
        self.create_subscription(InstanceLabels, "perception/instances/labels",
                                 lambda m: self.on_part("labels", m), FRAMES)
        self.create_subscription(PoseStamped, "camera/pose", lambda m: self.on_part("pose", m), FRAMES)
        self.create_subscription(CameraInfo, "camera/camera_info", self.on_info, LATCHED)
        # Only for the picture: what the controller is heading for.
        self.create_subscription(PoseStamped, "controller/goal", lambda m: setattr(self, "goal", m), 1)
        self.create_subscription(Path, "controller/path", lambda m: setattr(self, "path", m), 1)
        self.create_service(Trigger, "semantic_map/reset", self.on_reset)
        self.create_service(Trigger, "semantic_map/save_png", self.on_save_png)
        self.get_logger().info(f"semantic map up, {self.resolution} m cells, robot {self.profile.name}")

    def on_info(self, msg: CameraInfo):
        error = camera_info_error(msg)
        if error:   # latched: taken, it would break every frame after it
            self.get_logger().warning(f"camera_info dropped: {error}; keeping {self.intrinsics}")
            return
        self.intrinsics = intrinsics_from_camera_info(msg)

    def on_part(self, part: str, msg):
        key = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        entry = self.pending.setdefault(key, {})
        entry[part] = msg
        if len(entry) == len(PARTS):
            del self.pending[key]
            for old in [k for k in self.pending if k < key]:  # their missing part will not come now
                del self.pending[old]
            self.process(entry)
        elif len(self.pending) > PENDING_MAX:
            del self.pending[min(self.pending)]

    def process(self, entry):
        intr = self.intrinsics
        shape = (intr.height, intr.width)
        try:
            depth = from_image(entry["depth"], "32FC1", shape)
            instances = from_image(entry["instances"], "32SC1", shape)
            labels = self.labels(entry["labels"])
            pose = entry["pose"]
            error = pose_error(pose.pose)
            if error:    # a NaN would place the map nowhere, for good
                raise ValueError(f"camera pose: {error}")
            position, q = from_pose(pose.pose)
            self.core.update(depth, instances, labels, position, quaternion_to_rotation(q), intr)
        except (ImageError, ValueError) as e:  # ImageError is a ValueError; the core's checks too
            self.dropped += 1
            self.get_logger().warning(f"frame {entry['depth'].header.stamp.sec}.{entry['depth'].header.stamp.nanosec:09d}"
                                      f" dropped: {e}")
            return
        self.last_pose = pose
        self.frames += 1
        self.publish(pose.header)

    def labels(self, msg: InstanceLabels) -> dict:
        """id -> class; ValueError for a class name that cannot name its layer's topic (creating
        that publisher would raise in the callback and end the node)."""
        for lab in msg.labels:
            name = lab.class_name
            if name in self.names_ok:
                continue
            if name in ("obstacles", "explored"):     # its evidence would replace the map's own layer
                raise ValueError(f"label {lab.id}: class name {name!r} is a layer of the map's own")
            try:
                validate_full_topic_name(f"/semantic_map/layers/{name}")
            except InvalidTopicNameException:
                raise ValueError(f"label {lab.id}: class name {name[:40]!r} is not a ROS name "
                                 "(letters, digits and _, not a digit first)") from None
            self.names_ok.add(name)
        return {lab.id: lab.class_name for lab in msg.labels}

    def publish(self, header):
        snap = self.core.snapshot()
        if snap is None:
            return
        (x0, y0), layers = snap
        height, width = layers["obstacles"].shape
        info = MapMetaData(map_load_time=header.stamp, resolution=float(self.core.resolution), width=int(width),
                           height=int(height), origin=to_pose((x0, y0, 0.0), (0, 0, 0, 1)))
        head = Header(stamp=header.stamp, frame_id=header.frame_id or "map")
        names, grids = [], []
        for name, cells in layers.items():
            grid = OccupancyGrid(header=head, info=info)
            grid.data = array.array("b", cells.tobytes())  # the fast path: no per-cell checks
            names.append(name)
            grids.append(grid)
        self.pub_map.publish(SemanticMap(header=head, layer_names=names, layers=grids))
        for name, grid in zip(names, grids):
            pub = self.pub_layers.get(name)
            if pub is None:  # one topic per class, created when the class is first seen (GraphNode:
                # without QoS-event handlers, which made 40 class layers a quarter of this node's time)
                pub = self.pub_layers[name] = self.create_publisher(
                    OccupancyGrid, f"semantic_map/layers/{name}", LATCHED)
            if pub.get_subscription_count() > 0:   # a layer nobody views is not serialised
                pub.publish(grid)

    def on_reset(self, _request, response):
        self.core.reset()
        self.pending.clear()
        self.last_pose = self.goal = self.path = None
        self.frames = 0
        response.success, response.message = True, "map cleared"
        return response

    def on_save_png(self, _request, response):
        path = self.get_parameter("png_path").value
        robot = goal = path_xy = None
        if self.last_pose is not None:  # the robot's heading is the optical axis on the floor
            position, q = from_pose(self.last_pose.pose)
            forward = quaternion_to_rotation(q)[:, 2]
            robot = (position[0], position[1], math.atan2(forward[1], forward[0]))
        if self.goal is not None:
            goal = (self.goal.pose.position.x, self.goal.pose.position.y)
        if self.path is not None and self.path.poses:
            path_xy = [(s.pose.position.x, s.pose.position.y) for s in self.path.poses]
        try:
            self.core.render_png(path, robot, goal, path_xy)
        except OSError as e:
            response.success, response.message = False, f"could not write {path}: {e}"
            return response
        response.success, response.message = True, f"wrote {path} ({self.frames} frames)"
        return response


def main(args=None):
    sys.exit(main_for(SemanticMapNode, args, inline=True))   # no callback waits on another node
