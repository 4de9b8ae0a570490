"""Local adjustment core: reach from 3D points (not raw depth), standing poses, the mask choice."""
import math

import numpy as np
import pytest

from prompter_common.camera import Intrinsics, optical_rotation
from prompter_common.profile import load_profile
from prompter_controller.grid import GridFrame
from prompter_controller.local_adjustment import (centre_horizon, choose_instance, facing_pose, horizon_actions,
                                                  is_reachable, raw_reach_distance, reach_distance, standing_pose,
                                                  target_points, turn_actions)

PROFILE = load_profile("alfred_agent")
INTR = Intrinsics.from_profile(PROFILE)
CAM_H = PROFILE.camera.height          # 1.576 m


def floor_view(horizon_deg, target_xy, half=0.05):
    """Depth of a floor seen from (0, 0, CAM_H) facing +x, and the mask of a small square on it."""
    rot = optical_rotation(0.0, horizon_deg)
    u, v = np.meshgrid(np.arange(INTR.width), np.arange(INTR.height))
    rays = np.stack([(u - INTR.cx) / INTR.fx, (v - INTR.cy) / INTR.fy, np.ones(u.shape)], axis=-1) @ rot.T
    t = np.where(rays[..., 2] < -1e-6, CAM_H / -np.minimum(rays[..., 2], -1e-6), np.inf)   # ray length to z = 0
    hit = rays * t[..., None]
    depth = (t * 1.0).astype(np.float32)      # optical z of ray (x, y, 1) scaled by t is t itself
    mask = (np.abs(hit[..., 0] - target_xy[0]) <= half) & (np.abs(hit[..., 1] - target_xy[1]) <= half)
    return depth, mask, (0.0, 0.0, CAM_H), rot


def test_tilted_camera_reach_is_horizontal_not_raw_depth():
    depth, mask, pos, rot = floor_view(45.0, (1.2, 0.0))
    assert mask.sum() > 20
    assert raw_reach_distance(mask, depth) > 1.5                       # ~1.9 m of depth
    pts = target_points(mask, depth, INTR, pos, rot)
    assert np.allclose(pts[:, 2], 0.0, atol=1e-3)                       # back on the floor
    assert reach_distance(pts, (0.0, 0.0)) == pytest.approx(1.15, abs=0.01)
    assert is_reachable(mask, depth, INTR, pos, rot, (0.0, 0.0), 1.5, mode="corrected")
    assert not is_reachable(mask, depth, INTR, pos, rot, (0.0, 0.0), 1.5, mode="raw")
    with pytest.raises(ValueError):
        is_reachable(mask, depth, INTR, pos, rot, (0.0, 0.0), 1.5, mode="euclid")


def test_the_mask_is_the_largest_instance_of_the_class():
    inst = np.zeros((10, 10), np.int32)
    inst[:2, :2], inst[5:, 5:], inst[0, 9] = 3, 7, 9
    iid, mask = choose_instance(inst, {3: "Apple", 7: "Apple", 9: "Mug"}, "Apple")
    assert iid == 7 and mask.sum() == 25
    assert choose_instance(inst, {3: "Apple"}, "Mug") is None


def target_cluster(x, y, z=0.9):
    """Points of a cabinet door front: a 0.4 m x 0.4 m vertical patch facing -x."""
    yy, zz = np.meshgrid(np.linspace(y - 0.2, y + 0.2, 9), np.linspace(z - 0.2, z + 0.2, 9))
    return np.stack([np.full(yy.size, x), yy.ravel(), zz.ravel()], axis=1)


@pytest.mark.parametrize("offset", [True, False])
def test_standing_pose_keeps_the_deform_offset(offset):
    frame = GridFrame(0.05, (0.0, 0.0))
    trav = np.ones((100, 100), bool)
    trav[:, 62:] = False                                              # the cabinet and the wall behind
    pts = target_cluster(3.1, 2.5)
    pose = (2.775, 2.525, 0.0)                                        # 0.325 m from the door
    sp = standing_pose(pts, trav, frame, pose, 0.0, PROFILE, "OpenObject", offset=offset)
    gap = reach_distance(pts, (sp.x, sp.y))
    assert gap <= PROFILE.arm.reach
    if offset:
        assert gap >= PROFILE.interaction.deform_offset
    else:
        assert (sp.x, sp.y) == pytest.approx(pose[:2])                # already close enough: stay
    assert trav[sp.cell] and sp.plan.path[-1] == sp.cell
    # on the robot's lattice, facing the door, with a horizon LookUp/LookDown can reach
    steps = np.subtract((sp.x, sp.y), pose[:2]) / PROFILE.base.step
    assert np.allclose(steps, np.round(steps))
    assert math.cos(sp.yaw) == pytest.approx(1.0)
    assert sp.horizon_deg % PROFILE.camera.horizon_step_deg == 0
    assert PROFILE.camera.horizon_min_deg <= sp.horizon_deg <= PROFILE.camera.horizon_max_deg
    # a non-deforming action does not stand back
    near = standing_pose(pts, trav, frame, pose, 0.0, PROFILE, "PickupObject")
    assert (near.x, near.y) == pytest.approx(pose[:2])


def test_a_walk_towards_a_target_ends_facing_it():
    from prompter_controller.navigation import plan_path
    frame = GridFrame(0.05, (0.0, 0.0))
    plan = plan_path(np.ones((100, 100), bool), frame.cell(1.0, 1.0), frame.cell(1.0, 3.0), frame)
    # walking north (+y), the target east of where the walk ends
    sp = facing_pose(plan, (3.0, 3.0, 0.9), (1.0, 1.0, math.pi / 2), 0.0, PROFILE)
    assert sp.cell == plan.path[-1] and (sp.x, sp.y) == pytest.approx(frame.xy(*plan.path[-1]))
    assert math.cos(sp.yaw) == pytest.approx(1.0)                              # a quarter turn right
    assert sp.horizon_deg > 0 and sp.distance == pytest.approx(2.0, abs=0.05)   # looking down at 0.9 m


def test_raw_mode_stands_closer_for_a_low_target():
    frame = GridFrame(0.05, (0.0, 0.0))
    trav = np.ones((100, 100), bool)
    pts = target_cluster(4.0, 2.5, z=0.1)                             # low: raw distance >> horizontal
    pose = (1.025, 2.525, 0.0)
    corrected = standing_pose(pts, trav, frame, pose, 0.0, PROFILE, "PickupObject")
    raw = standing_pose(pts, trav, frame, pose, 0.0, PROFILE, "PickupObject", mode="raw")
    assert reach_distance(pts, (raw.x, raw.y)) < reach_distance(pts, (corrected.x, corrected.y)) - 0.2
    assert standing_pose(pts, np.zeros_like(trav), frame, pose, 0.0, PROFILE, "PickupObject") is None


def test_horizon_and_turn_helpers():
    cam = PROFILE.camera
    # a floor point 1.2 m away: atan(1.576 / 1.2) = 52.7 deg -> the reachable 60
    assert centre_horizon(CAM_H, (0, 0), (1.2, 0, 0), cam, 0.0) == 60.0
    assert centre_horizon(CAM_H, (0, 0), (0.1, 0, 0), cam, 0.0) == cam.horizon_max_deg   # clamped
    assert centre_horizon(CAM_H, (0, 0), (1.0, 0, 3.0), cam, 0.0) == cam.horizon_min_deg
    assert horizon_actions(0.0, 45.0, 15.0) == ["LookDown"] * 3
    assert horizon_actions(30.0, -15.0, 15.0) == ["LookUp"] * 3
    assert turn_actions(0.0, math.pi / 2, 90) == ["RotateLeft"]
    assert turn_actions(0.0, -math.pi / 2, 90) == ["RotateRight"]
    assert len(turn_actions(0.0, math.pi, 90)) == 2
