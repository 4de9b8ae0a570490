"""vision: turns camera frames into the perception outputs the map and controller read.

Mode ``gt`` passes the simulator's depth and instance ids through with their labels (the
paper's "+ gt vision").  Mode ``noisy`` degrades them with the seeded error model of
``noisy.py`` (parameter ``noise_strength``, 0 to 1): the three inputs of one frame are paired by
their header stamp and the three outputs published together.  Mode ``learned`` reads only the
RGB frame (``camera/color/image_raw``) and the camera's pose (``camera/pose``, for its height
and tilt: a robot knows them from its joints), paired by stamp, and runs the network of
``vision/model.py``: depth, instances and labels from RGB, as a real robot must.  Parameter
``depth`` says where depth comes from (``depth.py``): the mode's own (``learned``: the
network; ``gt``: the simulator's), ``sensor``: the robot's depth camera on
``camera/aligned_depth_to_color/image_raw`` (with learned vision, the network fills its holes),
or ``gt`` under learned segmentation.  Each output keeps its input's header, so consumers can
pair them.
"""
from __future__ import annotations

import sys
from collections import OrderedDict

from geometry_msgs.msg import PoseStamped
from prompter_interfaces.msg import InstanceLabel, InstanceLabels
from sensor_msgs.msg import Image

from prompter_common.camera import quaternion_to_rotation
from prompter_common.ros.conversions import ImageError, from_image, image_error, to_image
from prompter_common.ros.node_support import FRAMES, ConfigError, GraphNode, declare, declare_profile, main_for, switch

from . import depth as D
from .noisy import NoiseModel

PENDING = 8          # frames waiting for their other parts; older ones are dropped


class VisionNode(GraphNode):
    def __init__(self, **node_kwargs):
        super().__init__("vision", **node_kwargs)
        self.mode = switch(self, "vision")
        self.depth = switch(self, "depth", D.SOURCES[self.mode][0])
        if self.depth not in D.SOURCES[self.mode]:
            raise ConfigError(f"parameter depth: {self.depth!r} does not go with mode {self.mode} "
                              f"(one of {', '.join(D.SOURCES[self.mode])})")
        strength = switch(self, "noise_strength")
        self.profile = declare_profile(self)
        seed = declare(self, "noise_seed", 0, "mode noisy: seed of the error model.", read_only=True)
        self.pub_depth = self.create_publisher(Image, "perception/depth/image_raw", FRAMES)
        self.pub_inst = self.create_publisher(Image, "perception/instances/image_raw", FRAMES)
        self.pub_labels = self.create_publisher(InstanceLabels, "perception/instances/labels", FRAMES)
        if self.mode == "learned":
            weights = declare(self, "weights", "", "mode learned: weights file; empty = the shipped ones.",
                              read_only=True)
            threads = declare(self, "threads", 1, "mode learned: CPU threads for the network.", read_only=True)
            from .vision.model import MIN_SCORE, SMALL_BOOST, ModelError, Perceiver  # torch loads only here
            min_score = declare(self, "min_score", MIN_SCORE, "mode learned: instances whose mean class "
                                "probability is lower are dropped.", read_only=True)
            boost = declare(self, "small_boost", SMALL_BOOST, "mode learned: factor on the probabilities of "
                            "pickupable (small) classes before each pixel's class is chosen.", read_only=True)
            try:
                self.perceiver = Perceiver(self.profile, weights or None, threads=int(threads),
                                           min_score=float(min_score), small_boost=float(boost))
            except ModelError as e:
                raise ConfigError(str(e)) from None
            self.pending = OrderedDict()
            parts = 2 if self.depth == "learned" else 3
            rgb = "camera/color/image_raw"
            self.create_subscription(Image, rgb, self._image(rgb, "rgb8", lambda m: self._part("rgb", m, parts)),
                                     FRAMES)
            self.create_subscription(PoseStamped, "camera/pose", lambda m: self._part("pose", m, parts), FRAMES)
            if self.depth != "learned":
                topic = D.SENSOR_TOPIC if self.depth == "sensor" else "camera/depth/image_raw"
                self.create_subscription(Image, topic, self._image(topic, "32FC1",
                                                                   lambda m: self._part("depth", m, parts)), FRAMES)
        elif self.mode == "gt":
            topic = D.SENSOR_TOPIC if self.depth == "sensor" else "camera/depth/image_raw"
            self.create_subscription(Image, topic, self._image(topic, "32FC1", self.pub_depth.publish), FRAMES)
            self.create_subscription(Image, "camera/instances/image_raw",
                                     self._image("camera/instances/image_raw", "32SC1", self.pub_inst.publish), FRAMES)
            self.create_subscription(InstanceLabels, "camera/instances/labels", self.pub_labels.publish, FRAMES)
        else:
            try:
                self.model = NoiseModel(float(strength), int(seed))
            except ValueError as e:
                raise ConfigError(f"parameter noise_strength: {e}") from None
            self.pending: "OrderedDict[tuple, dict]" = OrderedDict()
            for topic, encoding, key in (("camera/depth/image_raw", "32FC1", "depth"),
                                         ("camera/instances/image_raw", "32SC1", "inst")):
                self.create_subscription(Image, topic, self._image(topic, encoding,
                                                                   lambda m, k=key: self._part(k, m, 3)), FRAMES)
            self.create_subscription(InstanceLabels, "camera/instances/labels", lambda m: self._part("labels", m, 3),
                                     FRAMES)
        self.get_logger().info(f"vision up, mode {self.mode}, depth {self.depth}")

    def _image(self, topic: str, encoding: str, then):
        """A subscription callback passing a well-formed image of the camera's size to ``then``;
        a malformed one is dropped here with a warning that names it, in every mode (passed on
        in mode gt, it would fail in each reader; paired, it would hold its frame's parts)."""
        shape = (self.profile.camera.height_px, self.profile.camera.width)

        def on_image(msg: Image):
            error = image_error(msg, encoding, shape)
            if error:
                self.get_logger().warning(f"{topic}: frame dropped: {error}")
                return
            then(msg)
        return on_image

    def _perceive(self, parts: dict):
        msg, pose = parts["rgb"], parts["pose"].pose.orientation
        try:
            rgb = from_image(msg, "rgb8")
            rotation = quaternion_to_rotation((pose.x, pose.y, pose.z, pose.w))
            depth, inst, labels = self.perceiver(rgb, rotation)
            if self.depth != "learned":
                measured = from_image(parts["depth"], "32FC1", shape=depth.shape)
                depth = D.from_sensor(measured, depth) if self.depth == "sensor" else measured
        except (ImageError, ValueError) as e:
            self.get_logger().error(f"frame dropped: {e}")
            return
        self._publish(msg.header, depth, inst, labels)

    def _publish(self, header, depth, inst, labels):
        """One frame's three outputs under its input's header; ``labels``: (id, class, score)."""
        self.pub_depth.publish(to_image(depth, "32FC1", header))
        self.pub_inst.publish(to_image(inst, "32SC1", header))
        out = InstanceLabels(header=header)
        out.labels = [InstanceLabel(id=int(i), class_name=c, score=float(s)) for i, c, s in labels]
        self.pub_labels.publish(out)

    def _part(self, key: str, msg, needed: int):
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        parts = self.pending.setdefault(stamp, {})
        parts[key] = msg
        while len(self.pending) > PENDING:
            self.pending.popitem(last=False)
        if len(parts) == needed:
            del self.pending[stamp]
            (self._perceive if self.mode == "learned" else self._degrade)(parts)

    def _degrade(self, parts: dict):
        try:
            depth = from_image(parts["depth"], "32FC1")
            inst = from_image(parts["inst"], "32SC1", shape=depth.shape)
        except ImageError as e:
            self.get_logger().error(f"frame dropped: {e}")
            return
        labels = {lab.id: lab.class_name for lab in parts["labels"].labels}
        depth, inst, labels = self.model.apply(depth, inst, labels)
        self._publish(parts["depth"].header, depth, inst, [(i, c, 1.0) for i, c in sorted(labels.items())])


def main(args=None):
    sys.exit(main_for(VisionNode, args, inline=True))   # no callback waits on another node
