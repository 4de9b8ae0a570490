"""Camera geometry, navigation and episode bookkeeping of the simulated household."""
import math

import numpy as np
import pybullet as p

from prompter_common.action_result import ActionResult as R
from prompter_common.camera import Intrinsics
from prompter_sim_bridge.world import Scene, World

from sim_scenes import INNER, kitchen


def test_depth_is_z_depth_of_a_wall_at_known_distance(world):
    obs = world.teleport(4.0, 4.5, yaw=0.0, horizon_deg=0.0)     # facing the east wall, nothing between
    band = obs.depth[120:181, :]                                  # rows around the optical axis: wall only
    assert np.all(obs.instances[120:181, :] == 0)
    # z-depth is constant over a fronto-parallel plane; ray length would grow to 1/cos(30 deg) at the edges.
    np.testing.assert_allclose(band, INNER - 4.0, atol=2e-3)
    assert obs.depth.dtype == np.float32 and obs.rgb.dtype == np.uint8 and obs.instances.dtype == np.int32


def test_camera_intrinsics_match_hfov_and_project_a_marker(world, profile):
    intr = Intrinsics.from_profile(profile)
    assert math.isclose(intr.fx, 150 / math.tan(math.radians(30)), rel_tol=1e-9)
    obs = world.teleport(4.0, 4.5, yaw=0.0, horizon_deg=15.0)
    # A small marker at a known map point, projected with the intrinsics and the camera pose.
    marker = np.array([5.2, 4.2, 1.2])
    cs = p.createCollisionShape(p.GEOM_SPHERE, radius=0.03, physicsClientId=world.client)
    vs = p.createVisualShape(p.GEOM_SPHERE, radius=0.03, rgbaColor=[1, 0, 0, 1], physicsClientId=world.client)
    body = p.createMultiBody(0, cs, vs, marker.tolist(), physicsClientId=world.client)
    world.built.lut[body, 0] = 999
    world.built.labels[999] = "Marker"
    obs = world.render()
    pos, rot = world.camera_pose()
    pc = rot.T @ (marker - np.array(pos))                  # marker in the optical frame
    u, v = intr.cx + intr.fx * pc[0] / pc[2], intr.cy + intr.fy * pc[1] / pc[2]
    rows, cols = np.nonzero(obs.instances == 999)
    assert abs(cols.mean() - u) < 1.0 and abs(rows.mean() - v) < 1.0
    np.testing.assert_allclose(obs.depth[int(round(v)), int(round(u))], pc[2] - 0.03, atol=0.01)
    # The published optical-frame quaternion is the same rotation.
    from prompter_common.camera import quaternion_to_rotation
    np.testing.assert_allclose(quaternion_to_rotation(obs.camera_pose[1]), rot, atol=1e-9)


def test_move_ahead_into_a_wall_fails_and_counts(world):
    world.teleport(INNER - 0.2 - 0.1, 4.5, yaw=0.0)
    res = world.step("MoveAhead")
    assert res.code is R.BLOCKED and "wall" in res.message
    assert res.observation.agent_pose[:2] == (INNER - 0.3, 4.5) and res.observation.failed_actions == 1
    world.teleport(3.0, 4.5, yaw=0.0)
    res = world.step("MoveAhead")
    assert res.success and math.isclose(res.observation.agent_pose[0], 3.25)


def test_move_ahead_blocked_by_furniture(world):
    world.teleport(3.0, 3.5, yaw=-math.pi / 2)      # table edge at y=2.75: 0.55 m ahead of the centre
    assert world.step("MoveAhead").success           # centre 3.25, body reaches 3.05
    res = world.step("MoveAhead")                    # body would reach 2.80 > table edge 2.75: free still
    assert res.success
    res = world.step("MoveAhead")
    assert not res.success and "DiningTable" in res.message


def test_rotate_four_times_returns_to_start(world):
    yaw0 = world.obs.agent_pose[2]
    for action in ("RotateLeft", "RotateRight"):
        for _ in range(4):
            assert world.step(action).success
        assert math.isclose(math.remainder(world.obs.agent_pose[2] - yaw0, 2 * math.pi), 0.0, abs_tol=1e-9)
    world.step("RotateLeft")
    assert math.isclose(world.obs.agent_pose[2], yaw0 + math.pi / 2)


def test_look_down_clamps_at_horizon_max(world, profile):
    for expected in (15, 30, 45, 60):
        res = world.step("LookDown")
        assert res.success and res.observation.horizon_deg == expected
    res = world.step("LookDown")
    assert not res.success and res.observation.horizon_deg == profile.camera.horizon_max_deg
    assert res.observation.failed_actions == 1
    for _ in range(6):
        world.step("LookUp")
    assert world.obs.horizon_deg == profile.camera.horizon_min_deg


def test_ten_failed_actions_end_the_episode(world):
    world.teleport(INNER - 0.3, 4.5, yaw=0.0)
    for k in range(1, 11):
        res = world.step("MoveAhead")
        assert not res.success and res.observation.failed_actions == k
        assert res.done == (k == 10)
    res = world.step("RotateLeft")
    assert not res.success and res.done and "over" in res.message


def test_step_limit_ends_the_episode(profile):
    w = World(profile, max_steps=3)
    w.reset(kitchen())
    assert [w.step("RotateLeft").done for _ in range(3)] == [False, False, True]
    w.close()


def test_bad_input_answers_with_a_message_and_never_raises(profile, world):
    fresh = World(profile)
    res = fresh.step("MoveAhead")
    assert not res.success and "reset" in res.message
    fresh.close()
    steps = world.obs.steps
    checks = [
        (("Fly",), "unknown action"),
        (("PickupObject",), "needs a mask"),
        (("PickupObject", np.zeros((10, 10), bool)), "shape"),
        (("PickupObject", np.zeros((300, 300), np.float32)), "bool or uint8"),
        (("PickupObject", [[0] * 300] * 300), "numpy"),
    ]
    for args, words in checks:
        res = world.step(*args)
        assert not res.success and words in res.message, res.message
    assert world.obs.steps == steps and world.obs.failed_actions == 0   # client errors are not actions
    res = world.step("PickupObject", np.zeros((300, 300), np.uint8))   # well-formed but empty: a failed action
    assert res.code is R.NOTHING_UNDER_MASK and "empty" in res.message and res.observation.failed_actions == 1


def test_scene_round_trips_through_json():
    s = kitchen()
    text = s.to_json()
    assert Scene.from_json(text).to_json() == text


def test_an_unrendered_walk_shows_what_a_rendered_one_would_when_looked_at(world, monkeypatch):
    """The expert walks without rendering (render=False, place); the view it then reads is the
    one a rendered walk would show, and only that look is rendered."""
    path = ["RotateLeft", "MoveAhead", "LookDown", "RotateRight"]
    start = (world.x, world.y, world.yaw, world.horizon)
    for a in path:
        assert world.step(a).success
    rendered = world.obs
    world.teleport(*start)
    calls = []
    original = world._render
    monkeypatch.setattr(world, "_render", lambda: calls.append(1) or original())
    for a in path:
        result = world.step(a, render=False)
        assert result.success and result.observation is None
    assert world.place(*start) and world.place(rendered.agent_pose[0], rendered.agent_pose[1],
                                               rendered.agent_pose[2], rendered.horizon_deg)
    assert calls == []
    lazy = world.obs
    assert len(calls) == 1
    assert np.array_equal(lazy.instances, rendered.instances) and np.array_equal(lazy.depth, rendered.depth)
    assert lazy.steps == rendered.steps + len(path)
    world.obs
    assert len(calls) == 1          # read twice, rendered once
