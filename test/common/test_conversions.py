"""Image and pose conversions: what nodes rely on to reject bad input clearly."""
import math

import numpy as np
import pytest

from prompter_common.camera import (Intrinsics, depth_to_points, optical_rotation, quaternion_to_rotation,
                                    quaternion_to_yaw, rotation_to_quaternion, yaw_to_quaternion)
from prompter_common.ros.conversions import (ImageError, camera_info, camera_info_error, from_image,
                                             intrinsics_from_camera_info, pose_error, to_image, to_pose)


@pytest.mark.parametrize("encoding,array", [
    ("rgb8", np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)),
    ("32FC1", np.array([[0.5, 1.25, 7.0], [2.0, 3.0, np.inf]], dtype=np.float32)),
    ("32SC1", np.array([[0, -1, 7], [2 ** 30, 3, 4]], dtype=np.int32)),
    ("mono8", np.array([[0, 255, 1]], dtype=np.uint8)),
])
def test_image_round_trip(encoding, array):
    msg = to_image(array, encoding)
    assert (msg.height, msg.width, msg.encoding) == (array.shape[0], array.shape[1], encoding)
    np.testing.assert_array_equal(from_image(msg, encoding, array.shape[:2]), array)


def test_wrong_encoding_and_size_are_named():
    msg = to_image(np.zeros((4, 5), np.uint8), "mono8")
    with pytest.raises(ImageError, match="expected 32FC1"):
        from_image(msg, "32FC1")
    with pytest.raises(ImageError, match="5x4, expected 300x300"):
        from_image(msg, "mono8", (300, 300))
    msg.data = bytes(3)
    with pytest.raises(ImageError, match="5x4 mono8 needs 20 bytes, got 3"):
        from_image(msg, "mono8")
    msg.data = bytes(27)            # too long is malformed too (it failed in numpy's reshape, uncaught)
    with pytest.raises(ImageError, match="needs 20 bytes, got 27"):
        from_image(msg, "mono8")
    msg.encoding = "bgr16"
    with pytest.raises(ImageError, match="unsupported"):
        from_image(msg)


def test_camera_info_matches_hfov():
    intr = Intrinsics.from_hfov(300, 300, 60.0)
    assert intr.fx == pytest.approx(150 / math.tan(math.radians(30)))
    back = intrinsics_from_camera_info(camera_info(intr))
    assert back == intr


def test_optical_frame_axes_follow_rep103():
    # yaw 90 deg (facing +y), level: optical z along +y, x (right) along +x, y (down) along -z
    r = optical_rotation(math.pi / 2, 0.0)
    np.testing.assert_allclose(r[:, 2], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(r[:, 0], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(r[:, 1], [0, 0, -1], atol=1e-12)
    # looking 30 deg down: the optical axis descends
    assert optical_rotation(0.0, 30.0)[2, 2] == pytest.approx(-0.5)


@pytest.mark.parametrize("yaw,horizon", [(0, 0), (1.0, 30), (-2.5, -30), (3.1, 60)])
def test_quaternion_round_trip(yaw, horizon):
    r = optical_rotation(yaw, horizon)
    np.testing.assert_allclose(quaternion_to_rotation(rotation_to_quaternion(r)), r, atol=1e-9)
    assert quaternion_to_yaw(yaw_to_quaternion(yaw)) == pytest.approx(yaw)


def test_depth_back_projection_lands_on_the_floor():
    # a camera 1.5 m high looking 90 deg down sees the floor at depth 1.5 everywhere
    intr = Intrinsics.from_hfov(8, 6, 60.0)
    pts = depth_to_points(np.full((6, 8), 1.5, np.float32), intr, (2.0, 3.0, 1.5), optical_rotation(0.3, 90.0))
    np.testing.assert_allclose(pts[..., 2], 0.0, atol=1e-5)
    centre = pts[2:4, 3:5].reshape(-1, 3).mean(axis=0)
    np.testing.assert_allclose(centre[:2], [2.0, 3.0], atol=1e-5)


def test_camera_infos_and_poses_that_cannot_be_used_are_named():
    info = camera_info(Intrinsics.from_hfov(300, 300, 60.0))
    assert camera_info_error(info) == ""
    info.k[0] = math.nan
    assert camera_info_error(info).startswith("focal length fx nan")
    info.width = 0
    assert camera_info_error(info) == "image size 0x300"
    pose = to_pose((1.0, 2.0, 1.5), (0.0, 0.0, 0.0, 1.0))
    assert pose_error(pose) == ""
    assert "not a unit quaternion (norm 0)" in pose_error(to_pose((1.0, 2.0, 1.5), (0.0, 0.0, 0.0, 0.0)))
    assert "not finite" in pose_error(to_pose((math.inf, 2.0, 1.5), (0.0, 0.0, 0.0, 1.0)))
