"""The tf chain map -> odom -> base_link -> camera_link -> optical lands where the camera is."""
import math

import numpy as np
import pytest

from prompter_common import frames as F
from prompter_common.camera import optical_rotation, quaternion_to_rotation


def _compose(transforms):
    r, t = np.eye(3), np.zeros(3)
    for _, _, xyz, q in transforms:
        t = t + r @ np.asarray(xyz)
        r = r @ quaternion_to_rotation(q)
    return r, t


@pytest.mark.parametrize("start, pose, horizon", [((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0),
                                                  ((1.5, -2.25, math.pi / 2), (2.5, -1.0, math.pi), 30.0),
                                                  ((-3.0, 4.0, -math.pi / 2), (-3.25, 4.0, 0.0), -30.0)])
def test_the_chain_is_the_camera_pose_the_images_were_taken_from(start, pose, horizon):
    chain = F.moving(start, pose, 1.576, horizon) + F.static()
    assert [(p, c) for p, c, _, _ in chain] == [("map", "odom"), ("odom", "base_link"),
                                                 ("base_link", "camera_link"),
                                                 ("camera_link", "camera_color_optical_frame")]
    r, t = _compose(chain)
    np.testing.assert_allclose(t, [pose[0], pose[1], 1.576], atol=1e-9)
    np.testing.assert_allclose(r, optical_rotation(pose[2], horizon), atol=1e-9)


def test_odometry_starts_at_zero_and_moving_ahead_is_plus_x():
    start = (2.0, 3.0, math.pi / 2)
    assert F.odometry(start, start) == pytest.approx((0.0, 0.0, 0.0))
    # a step north, facing north: 0.25 m forward in odom
    assert F.odometry(start, (2.0, 3.25, math.pi / 2)) == pytest.approx((0.25, 0.0, 0.0))
    base = _compose(F.moving(start, (2.0, 3.25, math.pi / 2), 1.0, 0.0)[:2])
    np.testing.assert_allclose(base[1], [2.0, 3.25, 0.0], atol=1e-12)
