"""The simulated household as a gymnasium-shaped core: ``reset(scene)`` then ``step(action, mask)``.

ROS-free on purpose (docs/design.md §2): the sim_bridge node only converts messages.  One
pybullet DIRECT client per World; the robot is an invisible collision cylinder of the profile's
radius, its camera a pinhole at the profile's height, FOV and resolution.  Each step renders
once (nothing is rendered when an action fails, since nothing moved); interaction rules live in
``rules.py``.  A held object is carried out of sight (not rendered): it cannot occlude the view
or be confused with the scene, and ALFRED's masks exclude it anyway.
"""
from __future__ import annotations

import copy
import math
import zlib
from dataclasses import dataclass, replace
from typing import Dict, Optional, Tuple

import numpy as np
import pybullet as p

from prompter_common.action_result import ActionResult as R
from prompter_common.camera import Intrinsics, optical_rotation, rotation_to_quaternion
from prompter_common.profile import INTERACTION_ACTIONS, RobotProfile

from . import builder, rules
from .depth_sensor import DepthSensor
from .scene import Scene

NAVIGATION_ACTIONS = ("MoveAhead", "RotateLeft", "RotateRight", "LookUp", "LookDown")
ACTIONS = NAVIGATION_ACTIONS + INTERACTION_ACTIONS + ("Stop",)
NEAR, FAR = 0.02, 20.0          # clip planes, m: near below any standoff, far beyond any house
CONTACT_EPS = 1e-3              # penetration that counts as a collision, m (touching is allowed)


@dataclass
class Observation:
    rgb: np.ndarray                 # uint8 (H, W, 3)
    depth: np.ndarray               # float32 (H, W), metres along the optical axis (REP-118)
    instances: np.ndarray           # int32 (H, W), 0 = floor / walls / nothing
    labels: Dict[int, str]          # id -> class, for the ids in view
    agent_pose: Tuple[float, float, float]          # x, y, yaw (map)
    camera_pose: Tuple[Tuple[float, float, float], Tuple[float, float, float, float]]  # optical frame
    horizon_deg: float
    holding: Optional[int]
    steps: int
    failed_actions: int
    sensor_depth: Optional[np.ndarray] = None       # float32 (H, W): the modelled RGB-D camera's, NaN = no return


@dataclass
class StepResult:
    """An action's outcome: ``code`` is what the robot is told, ``message`` the same for people
    (it may name ground truth, so it goes to logs and records only)."""
    code: R
    message: str
    observation: Optional[Observation]
    done: bool

    @property
    def success(self) -> bool:
        return self.code is R.OK


class World:
    def __init__(self, profile: RobotProfile, seed: int = 0, max_steps: int = 1000, max_failures: int = 10,
                 door_check: str = "sweep", depth_sensor: Optional[DepthSensor] = None):
        if door_check not in ("sweep", "final"):
            raise ValueError(f"door_check must be 'sweep' or 'final', got {door_check!r}")
        self.profile, self.door_check = profile, door_check
        self.depth_sensor = depth_sensor            # renders a real depth camera's reading beside the truth
        self.rng = np.random.default_rng(seed)      # reserved for noisy variants; rules are deterministic
        self.max_steps, self.max_failures = max_steps, max_failures
        cam = profile.camera
        self.intrinsics = Intrinsics.from_profile(profile)
        self._proj = p.computeProjectionMatrixFOV(cam.vfov_deg, cam.width / cam.height_px, NEAR, FAR)
        # Rays through every pixel in the optical frame (z = 1), for back-projecting depth.
        u = (np.arange(cam.width, dtype=np.float32) - self.intrinsics.cx) / self.intrinsics.fx
        v = (np.arange(cam.height_px, dtype=np.float32) - self.intrinsics.cy) / self.intrinsics.fy
        self._rays = np.stack(np.broadcast_arrays(u[None, :], v[:, None], np.float32(1.0)), axis=-1)
        self.client = p.connect(p.DIRECT)
        self.scene: Optional[Scene] = None          # the live state (ground truth)
        self.built: Optional[builder.Built] = None
        self._obs: Optional[Observation] = None
        self._stale = False                         # moved without rendering: obs renders when read

    @property
    def obs(self) -> Optional[Observation]:
        """The view from the current pose: rendered when first read after an unrendered move
        (``step(..., render=False)``, :meth:`place`), so an expert that only walks renders where
        it looks."""
        if self._stale:
            self._obs, self._stale = self._render(), False
        return self._obs

    @obs.setter
    def obs(self, value: Optional[Observation]):
        self._obs, self._stale = value, False

    # -- episode ----------------------------------------------------------------------------
    def reset(self, scene: Scene) -> Observation:
        self.scene = copy.deepcopy(scene)
        p.resetSimulation(physicsClientId=self.client)
        self.built = builder.build(self.client, self.scene)
        r, h = self.profile.base.radius, self.profile.camera.height - 0.02
        # Invisible (alpha 0) so that the camera inside it sees out; 2 cm above the floor so
        # standing on it is not a collision.
        cs = p.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=h, physicsClientId=self.client)
        vs = p.createVisualShape(p.GEOM_CYLINDER, radius=r, length=h, rgbaColor=[0, 0, 0, 0],
                                 physicsClientId=self.client)
        self._robot_z = 0.02 + h / 2
        self.robot = p.createMultiBody(0, cs, vs, (0, 0, self._robot_z), physicsClientId=self.client)
        a = self.scene.agent
        self.x, self.y, self.yaw, self.horizon = a.x, a.y, _wrap(a.yaw), float(a.horizon_deg)
        self._place_robot(self.x, self.y)
        self.holding: Optional[str] = None
        self.steps = self.failures = self.collisions = 0
        self.done = False
        if self.depth_sensor is not None:           # the same noise for the same episode, run after run
            self.depth_sensor.reset(zlib.crc32(self.scene.episode.id.encode()))
        self.obs = self._render()
        return self.obs

    def step(self, action: str, mask: Optional[np.ndarray] = None, render: bool = True) -> StepResult:
        """One action. ``render=False`` (the expert's walks) leaves the frame to be rendered
        when ``obs`` is next read; the result then carries no observation."""
        try:
            return self._step(action, mask, render)
        except Exception as e:      # a bug must not take the node down; say what happened
            return StepResult(R.INVALID, f"internal error in {action!r}: {type(e).__name__}: {e}", self.obs, self.done)

    def _step(self, action, mask, render=True) -> StepResult:
        if self.scene is None:
            return StepResult(R.INVALID, "no episode loaded: call reset(scene) first", None, False)
        if self.done:
            return StepResult(R.INVALID, "the episode is over", self.obs, True)
        if action not in ACTIONS:
            return StepResult(R.INVALID, f"unknown action {action!r}; known: {', '.join(ACTIONS)}", self.obs, False)
        if action == "Stop":
            self.done = True
            return StepResult(R.OK, "stopped", self.obs, True)
        if action in INTERACTION_ACTIONS:
            problem = self._check_mask(mask)
            if problem:
                return StepResult(R.INVALID, problem, self.obs, False)
            code, msg = rules.interact(self, action, np.asarray(mask).astype(bool))
        else:
            code, msg = getattr(self, "_" + action)()
        self.steps += 1
        if code is R.OK:
            if render:
                self.obs = self._render()
            else:
                self._stale = True
        else:
            self.failures += 1
            self.obs = replace(self.obs, steps=self.steps, failed_actions=self.failures)
        self.done = self.steps >= self.max_steps or self.failures >= self.max_failures
        return StepResult(code, msg, self.obs if render else None, self.done)

    def _check_mask(self, mask) -> Optional[str]:
        shape = (self.profile.camera.height_px, self.profile.camera.width)
        if mask is None:
            return "an interaction action needs a mask"
        if not isinstance(mask, np.ndarray) or mask.dtype not in (np.bool_, np.uint8):
            return f"mask must be a numpy bool or uint8 array, got {type(mask).__name__} {getattr(mask, 'dtype', '')}"
        if mask.shape != shape:
            return f"mask must have shape {shape}, got {mask.shape}"
        return None

    # -- navigation -------------------------------------------------------------------------
    def _MoveAhead(self):
        step = self.profile.base.step
        x, y = self.x + math.cos(self.yaw) * step, self.y + math.sin(self.yaw) * step
        hit = self.sweep_hit(self.x, self.y, x, y)
        if hit:
            self.collisions += 1
            return R.BLOCKED, f"MoveAhead blocked by {hit}"
        self.x, self.y = x, y
        self._place_robot(x, y)
        return R.OK, ""

    def _RotateLeft(self):
        self.yaw = _wrap(self.yaw + math.radians(self.profile.base.rotation_deg))
        return R.OK, ""

    def _RotateRight(self):
        self.yaw = _wrap(self.yaw - math.radians(self.profile.base.rotation_deg))
        return R.OK, ""

    def _LookUp(self):
        return self._tilt(-self.profile.camera.horizon_step_deg)

    def _LookDown(self):
        return self._tilt(self.profile.camera.horizon_step_deg)

    def _tilt(self, delta):
        c = self.profile.camera
        new = self.horizon + delta
        if not c.horizon_min_deg - 1e-6 <= new <= c.horizon_max_deg + 1e-6:
            return R.INVALID, f"horizon {new:g} deg is outside [{c.horizon_min_deg:g}, {c.horizon_max_deg:g}]"
        self.horizon = new
        return R.OK, ""

    def teleport(self, x: float, y: float, yaw: Optional[float] = None,
                 horizon_deg: Optional[float] = None) -> Optional[Observation]:
        """Put the robot at a pose (ALFRED's TeleportFull, test set-ups); not an agent action, not
        counted.  Returns None, leaving the robot where it was, if the pose collides."""
        return self.obs if self.place(x, y, yaw, horizon_deg) else None

    def place(self, x: float, y: float, yaw: Optional[float] = None, horizon_deg: Optional[float] = None) -> bool:
        """:meth:`teleport` without rendering (``obs`` renders when read); False if the pose collides."""
        if self.collision_at(x, y):
            self._place_robot(self.x, self.y)
            return False
        self.x, self.y = float(x), float(y)
        self.yaw = self.yaw if yaw is None else _wrap(yaw)
        self.horizon = self.horizon if horizon_deg is None else float(horizon_deg)
        self._stale = True
        return True

    # -- geometry queries (also used by rules) ------------------------------------------------
    def _place_robot(self, x, y):
        p.resetBasePositionAndOrientation(self.robot, (x, y, self._robot_z), (0, 0, 0, 1), physicsClientId=self.client)

    def robot_hits(self, body: int, link: Optional[int] = None) -> bool:
        kw = {} if link is None else {"linkIndexB": link}
        pts = p.getClosestPoints(self.robot, body, 0.0, physicsClientId=self.client, **kw)
        return any(pt[8] < -CONTACT_EPS for pt in pts)

    def sweep_hit(self, x0, y0, x1, y1) -> Optional[str]:
        """What the robot would hit driving straight from (x0, y0) to (x1, y1), or None (the
        start itself is not tested); leaves the robot where it stands."""
        # Sample the sweep at most one radius apart so no obstacle fits between two samples.
        n = max(1, math.ceil(round(math.hypot(x1 - x0, y1 - y0), 9) / self.profile.base.radius))
        try:
            for k in range(1, n + 1):
                hit = self.collision_at(x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n)
                if hit:
                    return hit
            return None
        finally:
            self._place_robot(self.x, self.y)

    def collision_at(self, x, y) -> Optional[str]:
        """What the robot cylinder would penetrate at (x, y), or None; leaves the robot there."""
        self._place_robot(x, y)
        b = self.built
        # broadphase: only bodies whose bounding boxes overlap the robot's need an exact test
        lo, hi = p.getAABB(self.robot, physicsClientId=self.client)
        near = {uid for uid, _link in (p.getOverlappingObjects(lo, hi, physicsClientId=self.client) or ())}
        for body in b.static_bodies:
            if body in near and self.robot_hits(body):
                return "a wall"
        for sid, body in b.body_of.items():
            if body in near and self.robot_hits(body):
                return b.labels[b.id_of[sid]]
        return None

    def camera_pose(self):
        rot = optical_rotation(self.yaw, self.horizon)
        return (self.x, self.y, self.profile.camera.height), rot

    def points_of(self, iid: int) -> np.ndarray:
        """Map-frame 3D points of the pixels of instance ``iid`` in the current view, (N, 3)."""
        sel = self.obs.instances == iid
        pos, rot = self.camera_pose()
        pts = (self._rays[sel] * self.obs.depth[sel][:, None]) @ rot.T.astype(np.float32)
        return pts + np.asarray(pos, dtype=np.float32)

    def mask_of(self, sid: str) -> np.ndarray:
        """Ground-truth mask of a scene id in the current view (for expert replays and tests)."""
        iid = self.built.id_of.get(sid, -1)
        return self.obs.instances == iid

    # -- rendering ----------------------------------------------------------------------------
    def render(self) -> Observation:
        """Render the current state without acting (what a render-only benchmark measures)."""
        return self._render()

    def _render(self) -> Observation:
        cam = self.profile.camera
        (cx, cy, cz), rot = self.camera_pose()
        fwd, down = rot[:, 2], rot[:, 1]
        view = p.computeViewMatrix((cx, cy, cz), (cx + fwd[0], cy + fwd[1], cz + fwd[2]), tuple(-down))
        _, _, rgba, zbuf, seg = p.getCameraImage(
            cam.width, cam.height_px, view, self._proj, renderer=p.ER_TINY_RENDERER,
            flags=p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX, physicsClientId=self.client)
        rgb = np.ascontiguousarray(np.reshape(rgba, (cam.height_px, cam.width, 4))[:, :, :3], dtype=np.uint8)
        zbuf = np.reshape(zbuf, (cam.height_px, cam.width)).astype(np.float32)
        # OpenGL depth buffer d in [0, 1] -> eye-space z: z = f n / (f - (f - n) d).
        depth = (FAR * NEAR / (FAR - (FAR - NEAR) * zbuf)).astype(np.float32)
        inst = self.built.segment_to_instances(np.reshape(seg, (cam.height_px, cam.width)).astype(np.int32))
        self._area = np.bincount(inst.ravel(), minlength=1)
        ids = np.flatnonzero(self._area)
        labels = {int(i): self.built.labels[int(i)] for i in ids if i}
        held = self.built.id_of.get(self.holding) if self.holding else None
        sensed = None if self.depth_sensor is None else self.depth_sensor(depth, rgb, self.intrinsics.fx)
        return Observation(rgb, depth, inst, labels, (self.x, self.y, self.yaw),
                           ((cx, cy, cz), tuple(float(q) for q in rotation_to_quaternion(rot))), self.horizon, held,
                           self.steps, self.failures, sensed)

    def close(self):
        if self.client is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass


def _wrap(a: float) -> float:
    return math.remainder(a, 2 * math.pi)
