"""sensor_msgs/geometry_msgs <-> numpy, with the checks that turn bad input into clear errors.

Imports message types only (no rclpy), so cores and tests can use it without a ROS graph.
"""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Pose, PoseStamped, TransformStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header

from ..camera import Intrinsics

# encoding -> (dtype, channels)
_ENCODINGS = {
    "rgb8": (np.uint8, 3),
    "mono8": (np.uint8, 1),
    "32FC1": (np.float32, 1),
    "32SC1": (np.int32, 1),
}


class ImageError(ValueError):
    """An Image message that cannot be read as the caller needs it."""


def to_image(array: np.ndarray, encoding: str, header=None) -> Image:
    dtype, channels = _ENCODINGS[encoding]
    a = np.ascontiguousarray(array, dtype=dtype)
    if (channels == 1 and a.ndim != 2) or (channels > 1 and (a.ndim != 3 or a.shape[2] != channels)):
        raise ImageError(f"array of shape {a.shape} does not fit encoding {encoding}")
    msg = Image()
    if header is not None:
        msg.header = header
    msg.height, msg.width = a.shape[:2]
    msg.encoding = encoding
    msg.is_bigendian = 0
    msg.step = a.strides[0]
    msg.data = a.tobytes()
    return msg


def image_error(msg: Image, encoding: str | tuple = None, shape: tuple = None) -> str:
    """Why ``msg`` cannot be read as an image of ``encoding`` (one or several) and ``shape``
    (h, w), in one line, or '' when it can: checks the header against the data, decodes nothing."""
    allowed = (encoding,) if isinstance(encoding, str) else encoding
    if msg.encoding not in _ENCODINGS:   # cut: the text of a bad message can be any length
        return f"unsupported encoding {msg.encoding[:40]!r}; supported: {', '.join(_ENCODINGS)}"
    if allowed and msg.encoding not in allowed:
        return f"encoding {msg.encoding!r}, expected {' or '.join(allowed)}"
    if shape is not None and (msg.height, msg.width) != tuple(shape):
        return f"image is {msg.width}x{msg.height}, expected {shape[1]}x{shape[0]}"
    if not msg.width or not msg.height:
        return f"empty image ({msg.width}x{msg.height})"
    dtype, channels = _ENCODINGS[msg.encoding]
    row = msg.width * channels * np.dtype(dtype).itemsize
    if msg.step < row:
        return f"{msg.width}x{msg.height} {msg.encoding}: step {msg.step} is less than a row's {row} bytes"
    if len(msg.data) != msg.step * msg.height:   # sensor_msgs/Image: data is step * height bytes, no more
        return f"{msg.width}x{msg.height} {msg.encoding} needs {msg.step * msg.height} bytes, got {len(msg.data)}"
    return ""


def from_image(msg: Image, encoding: str | tuple = None, shape: tuple = None) -> np.ndarray:
    """Array view of an Image; ``encoding`` (one or several) and ``shape`` (h, w) are checked
    (:func:`image_error`: ImageError says what is wrong)."""
    error = image_error(msg, encoding, shape)
    if error:
        raise ImageError(error)
    dtype, channels = _ENCODINGS[msg.encoding]
    row = msg.width * channels * np.dtype(dtype).itemsize
    buf = np.frombuffer(bytes(msg.data), dtype=np.uint8).reshape(msg.height, msg.step)[:, :row]
    a = buf.copy().view(dtype)
    if msg.is_bigendian != (np.dtype(dtype).byteorder == ">"):
        a = a.byteswap() if np.dtype(dtype).itemsize > 1 else a
    return a.reshape(msg.height, msg.width, channels) if channels > 1 else a.reshape(msg.height, msg.width)


def camera_info(intr: Intrinsics, header=None) -> CameraInfo:
    msg = CameraInfo()
    if header is not None:
        msg.header = header
    msg.width, msg.height = intr.width, intr.height
    msg.distortion_model = "plumb_bob"
    msg.d = [0.0] * 5
    msg.k = [intr.fx, 0.0, intr.cx, 0.0, intr.fy, intr.cy, 0.0, 0.0, 1.0]
    msg.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.p = [intr.fx, 0.0, intr.cx, 0.0, 0.0, intr.fy, intr.cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg


def camera_info_error(msg: CameraInfo) -> str:
    """Why ``msg`` cannot be projected with, in one line, or '' when it can."""
    fx, fy, cx, cy = msg.k[0], msg.k[4], msg.k[2], msg.k[5]
    if not msg.width or not msg.height:
        return f"image size {msg.width}x{msg.height}"
    if not (math.isfinite(fx) and math.isfinite(fy) and fx > 0 and fy > 0):
        return f"focal length fx {fx:g}, fy {fy:g}: not positive and finite"
    if not (math.isfinite(cx) and math.isfinite(cy)):
        return f"principal point ({cx:g}, {cy:g}) not finite"
    return ""


def intrinsics_from_camera_info(msg: CameraInfo) -> Intrinsics:
    return Intrinsics(msg.width, msg.height, msg.k[0], msg.k[4], msg.k[2], msg.k[5])


def to_pose(position, quaternion) -> Pose:
    p = Pose()
    p.position.x, p.position.y, p.position.z = (float(v) for v in position)
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = (float(v) for v in quaternion)
    return p


def pose_stamped(position, quaternion, header) -> PoseStamped:
    msg = PoseStamped()
    msg.header = header
    msg.pose = to_pose(position, quaternion)
    return msg


def from_pose(pose: Pose):
    """(position (3,), quaternion (x, y, z, w)) of a Pose."""
    p, q = pose.position, pose.orientation
    return np.array([p.x, p.y, p.z]), (q.x, q.y, q.z, q.w)


def pose_error(pose: Pose) -> str:
    """Why ``pose`` is no pose (a value not finite, an orientation not a unit quaternion, as
    tf2 checks it), in one line, or '' when it is one."""
    position, q = from_pose(pose)
    if not (np.isfinite(position).all() and np.isfinite(q).all()):
        return f"position {tuple(position.tolist())} or orientation {q} not finite"
    norm = math.sqrt(sum(v * v for v in q))
    if abs(norm - 1.0) > 0.01:
        return f"orientation {q} is not a unit quaternion (norm {norm:.3g})"
    return ""


def transform_stamped(transform, stamp) -> TransformStamped:
    """A ``frames`` transform (parent, child, xyz, quaternion) as a TransformStamped."""
    parent, child, (x, y, z), (qx, qy, qz, qw) = transform
    msg = TransformStamped(header=Header(stamp=stamp, frame_id=parent), child_frame_id=child)
    t, r = msg.transform.translation, msg.transform.rotation
    t.x, t.y, t.z = float(x), float(y), float(z)
    r.x, r.y, r.z, r.w = float(qx), float(qy), float(qz), float(qw)
    return msg


def odometry_msg(transform, stamp) -> Odometry:
    """nav_msgs/Odometry of the odom -> base_link transform (exact, so no covariance; the
    simulator's moves are discrete, so no twist)."""
    parent, child, xyz, q = transform
    msg = Odometry(header=Header(stamp=stamp, frame_id=parent), child_frame_id=child)
    msg.pose.pose = to_pose(xyz, q)
    return msg
