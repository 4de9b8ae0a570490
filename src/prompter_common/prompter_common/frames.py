"""The robot's coordinate frames (REP-105, REP-103), ROS-free: what /tf and /tf_static carry.

    map -> odom -> base_link -> camera_link -> camera_color_optical_frame

``map`` is the episode's fixed frame (the frame of every pose topic). ``odom`` is where the
robot started: the simulator's odometry is exact, so ``map -> odom`` is the start pose and
stays fixed for the episode, and ``odom -> base_link`` is the motion since. ``camera_link``
sits at the profile's camera height above the base, pitched down by the head's horizon (a
joint, so it is on /tf); the optical frame (z forward, x right, y down) is a fixed turn of it
and goes on /tf_static. A transform is (parent, child, (x, y, z), quaternion (x, y, z, w)).
"""
from __future__ import annotations

import math
from typing import List, Tuple

from .camera import yaw_to_quaternion

MAP, ODOM, BASE, CAMERA, OPTICAL = "map", "odom", "base_link", "camera_link", "camera_color_optical_frame"
Transform = Tuple[str, str, Tuple[float, float, float], Tuple[float, float, float, float]]
# camera_link (x forward, y left, z up) -> optical (z forward, x right, y down): REP-103's turn
OPTICAL_TURN = (-0.5, 0.5, -0.5, 0.5)


def pitch_quaternion(pitch: float) -> Tuple[float, float, float, float]:
    """A turn about y: positive tips the x axis down (a camera looking down by ``pitch``)."""
    return (0.0, math.sin(pitch / 2), 0.0, math.cos(pitch / 2))


def odometry(start: Tuple[float, float, float], pose: Tuple[float, float, float]) -> Tuple[float, float, float]:
    """(x, y, yaw) of the base in ``odom``: ``pose`` (map) seen from ``start`` (map)."""
    x0, y0, yaw0 = start
    x, y, yaw = pose
    c, s = math.cos(yaw0), math.sin(yaw0)
    dx, dy = x - x0, y - y0
    return c * dx + s * dy, -s * dx + c * dy, math.remainder(yaw - yaw0, 2 * math.pi)


def moving(start: Tuple[float, float, float], pose: Tuple[float, float, float], camera_height: float,
           horizon_deg: float) -> List[Transform]:
    """The transforms for /tf at one observation: map -> odom -> base_link -> camera_link."""
    ox, oy, oyaw = odometry(start, pose)
    return [(MAP, ODOM, (start[0], start[1], 0.0), yaw_to_quaternion(start[2])),
            (ODOM, BASE, (ox, oy, 0.0), yaw_to_quaternion(oyaw)),
            (BASE, CAMERA, (0.0, 0.0, camera_height), pitch_quaternion(math.radians(horizon_deg)))]


def static() -> List[Transform]:
    """The transforms for /tf_static."""
    return [(CAMERA, OPTICAL, (0.0, 0.0, 0.0), OPTICAL_TURN)]
