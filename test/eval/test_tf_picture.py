"""prompter-tf-picture: a recording written by the benchmark's Recorder from frames.py's
transforms of a known trajectory is read back to those poses, and its camera views point
where the camera looked."""
import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from rclpy.serialization import serialize_message
from sensor_msgs.msg import CameraInfo
from std_msgs.msg import Header
from tf2_msgs.msg import TFMessage

from prompter_common import frames
from prompter_common.camera import Intrinsics, quaternion_to_yaw, rotation_to_quaternion
from prompter_common.ros.conversions import camera_info, transform_stamped
from prompter_eval import tf_picture
from prompter_eval.recorder import Recorder

START = (1.0, 2.0, 0.5)
# (x, y, yaw) in map, horizon (deg): forward along the start's heading, a turn, down-looks
TRAJECTORY = [((1.0, 2.0, 0.5), 0.0), ((1.0 + 0.25 * math.cos(0.5), 2.0 + 0.25 * math.sin(0.5), 0.5), 0.0),
              ((1.0 + 0.25 * math.cos(0.5), 2.0 + 0.25 * math.sin(0.5), 0.5 + math.pi / 2), 30.0),
              ((0.9, 2.6, 2.5), 60.0), ((0.4, 2.8, -2.9), 30.0)]
HEIGHT = 1.31
INTRINSICS = Intrinsics.from_hfov(300, 200, 60)


class _Node:
    """What Recorder needs of a node: the graph's topics, and subscriptions (their callbacks
    are kept, for the test to deliver the serialized messages DDS would)."""

    def __init__(self, topics):
        self.topics, self.callbacks = topics, {}

    def get_topic_names_and_types(self):
        return [(t, [k]) for t, k in self.topics.items()]

    def create_subscription(self, _cls, topic, callback, _qos, raw=False):
        assert raw
        self.callbacks[topic] = callback
        return topic


def _record(path, with_tf=True):
    topics = {"/camera/color/camera_info": "sensor_msgs/msg/CameraInfo"}
    if with_tf:
        topics.update({"/tf": "tf2_msgs/msg/TFMessage", "/tf_static": "tf2_msgs/msg/TFMessage"})
    node = _Node(topics)
    recorder = Recorder(node, list(topics))
    assert recorder.subscribe(timeout=0.0) == []
    send = lambda topic, msg: node.callbacks[topic](serialize_message(msg))   # noqa: E731
    if with_tf:      # latched, long before the episode: the recorder heads the file with it
        send("/tf_static", TFMessage(transforms=[transform_stamped(t, Time(sec=1)) for t in frames.static()]))
    recorder.start(path)
    for k, (pose, horizon) in enumerate(TRAJECTORY):
        stamp = Time(sec=100 + k, nanosec=5)
        if with_tf:
            send("/tf", TFMessage(transforms=[transform_stamped(t, stamp)
                                              for t in frames.moving(START, pose, HEIGHT, horizon)]))
        send("/camera/color/camera_info", camera_info(INTRINSICS, Header(stamp=stamp, frame_id=frames.OPTICAL)))
    recorder.stop()


def test_the_recorded_tf_composes_to_the_robots_poses_and_its_camera_views(tmp_path):
    _record(tmp_path / "ep.mcap")
    buf, info = tf_picture.read(tmp_path / "ep.mcap")
    assert isinstance(info, CameraInfo) and info.header.frame_id == frames.OPTICAL
    seq, root, odom = tf_picture.poses(buf, info.header.frame_id)
    assert root == frames.MAP and len(seq) == len(TRAJECTORY)
    assert np.allclose(odom[:2, 3], START[:2])          # odom lies where the robot started
    rays = tf_picture.corner_rays(info.k, info.width, info.height)
    half_v = math.atan((INTRINSICS.height / 2) / INTRINSICS.fy)
    for (t, base, cam), (k, ((x, y, yaw), horizon)) in zip(seq, enumerate(TRAJECTORY)):
        assert t == pytest.approx(k)
        assert base[:2, 3] == pytest.approx([x, y], abs=1e-9)
        assert math.remainder(quaternion_to_yaw(rotation_to_quaternion(base[:3, :3])) - yaw, 2 * math.pi) \
            == pytest.approx(0.0, abs=1e-9)
        assert tf_picture.height_and_tilt(cam) == pytest.approx((HEIGHT, horizon))
        # the view on the floor lies straight ahead of the robot, symmetric about its heading ...
        foot = tf_picture.floor_footprint(cam, rays, reach=2.5)
        ahead = foot - [x, y]
        forward = ahead @ [math.cos(yaw), math.sin(yaw)]
        left = ahead @ [-math.sin(yaw), math.cos(yaw)]
        assert (forward > 0).all()
        assert left[0] == pytest.approx(-left[1]) and left[3] == pytest.approx(-left[2])
        assert left[0] > 0 and left[3] > 0             # the image's left is the robot's left
        # ... its near edge where the bottom rays meet the floor, its far edge there too when
        # the camera looks down far enough, else cut at the reach
        if horizon > 0:
            near = HEIGHT / math.tan(math.radians(horizon) + half_v)
            assert forward[2] == pytest.approx(near) and forward[3] == pytest.approx(near)
        far = math.radians(horizon) - half_v
        if far > 0 and HEIGHT / math.tan(far) < 2.0:      # 60 deg down: the whole view is on the floor
            assert forward[:2] == pytest.approx([HEIGHT / math.tan(far)] * 2)
        else:
            assert np.hypot(*ahead[:2].T) == pytest.approx([2.5, 2.5])


def test_the_picture_is_written_and_a_recording_without_tf_is_refused_in_one_line(tmp_path, capsys):
    _record(tmp_path / "ep.mcap")
    assert tf_picture.main([str(tmp_path / "ep.mcap"), "--out", str(tmp_path / "tf.png")]) == 0
    assert (tmp_path / "tf.png").read_bytes()[:4] == b"\x89PNG"
    assert f"{len(TRAJECTORY)} stamps" in capsys.readouterr().out
    _record(tmp_path / "no_tf.mcap", with_tf=False)
    assert tf_picture.main([str(tmp_path / "no_tf.mcap"), "--out", str(tmp_path / "no.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no /tf messages" in err[0] and "/camera/color/camera_info" in err[0]
    assert not (tmp_path / "no.png").exists()
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap")
    assert tf_picture.main([str(tmp_path / "junk.mcap")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
