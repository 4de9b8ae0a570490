"""Local adjustment: is the target in view within the arm's reach, and if not, where to stand.

Prompter's point: reach is a horizontal distance from the robot's centre to the target (as the
simulator judges it), so it must come from the target's 3D points (depth back-projected through
the camera pose), not from the raw depth value, which for a camera 1.5 m up looking down at a
table is far longer than the horizontal distance.  ``mode='raw'`` keeps the uncorrected rule
for the paper's ablation.  For deforming actions (a door that swings open) the robot stands
at least the profile's ``deform_offset`` from the target.

Conventions: camera position and rotation (map <- optical, REP-103/REP-118 z-depth) as
``prompter_common.camera`` builds them; grids as :mod:`prompter_controller.grid`; horizon in
degrees, positive looking down.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Mapping, Optional, Tuple

import numpy as np

from prompter_common.camera import Intrinsics

from .grid import Cell, GridFrame
from .navigation import Plan, plan_path

MAX_POINTS = 4000      # target points kept for distance tests (a 300x300 mask has up to 90k)


# -- the target in view ------------------------------------------------------------------------
def choose_instance(instances: np.ndarray, labels: Mapping[int, str], target: str) -> Optional[Tuple[int, np.ndarray]]:
    """The largest instance of class ``target`` in view: (id, mask), or None.  ``labels`` maps
    instance ids to class names (perception's labels); its interaction mask is this mask."""
    ids = [int(i) for i, cls in labels.items() if cls == target]
    if not ids:
        return None
    areas = np.bincount(instances.ravel().clip(0), minlength=max(ids) + 1)
    best = max(ids, key=lambda i: areas[i])
    return (best, instances == best) if areas[best] > 0 else None


def target_points(mask: np.ndarray, depth: np.ndarray, intr: Intrinsics, cam_position,
                  cam_rotation: np.ndarray) -> np.ndarray:
    """Map-frame 3D points (N, 3) of the mask's pixels with a valid depth."""
    sel = mask & np.isfinite(depth) & (depth > 0)
    v, u = np.nonzero(sel)
    z = depth[v, u].astype(float)
    rays = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones_like(z)], axis=1)
    return (rays * z[:, None]) @ np.asarray(cam_rotation, float).T + np.asarray(cam_position, float)


def reach_distance(points: np.ndarray, robot_xy) -> float:
    """Corrected reach: horizontal distance from the robot's centre to the nearest target point."""
    if len(points) == 0:
        return math.inf
    return float(np.min(np.hypot(points[:, 0] - robot_xy[0], points[:, 1] - robot_xy[1])))


def raw_reach_distance(mask: np.ndarray, depth: np.ndarray) -> float:
    """Uncorrected reach (the paper's ablation): the raw depth of the nearest mask pixel."""
    d = depth[mask & np.isfinite(depth) & (depth > 0)]
    return float(d.min()) if d.size else math.inf


def is_reachable(mask, depth, intr: Intrinsics, cam_position, cam_rotation, robot_xy, reach: float,
                 mode: str = "corrected") -> bool:
    if mode == "raw":
        return raw_reach_distance(mask, depth) <= reach
    if mode != "corrected":
        raise ValueError(f"reach mode must be 'corrected' or 'raw', got {mode!r}")
    return reach_distance(target_points(mask, depth, intr, cam_position, cam_rotation), robot_xy) <= reach


# -- where to stand ----------------------------------------------------------------------------
@dataclass
class StandingPose:
    cell: Cell
    x: float
    y: float
    yaw: float             # one of the robot's headings (its yaw plus multiples of the rotation)
    horizon_deg: float     # a reachable horizon that centres the target
    distance: float        # to the target's nearest point, by the mode's rule
    plan: Plan             # the path there from the robot's cell


def centre_horizon(cam_height: float, xy, target_xyz, camera, current_deg: float) -> float:
    """The horizon, among those LookUp/LookDown reach from ``current_deg``, nearest to the one
    pointing the optical axis at ``target_xyz``."""
    ground = math.hypot(target_xyz[0] - xy[0], target_xyz[1] - xy[1])
    want = math.degrees(math.atan2(cam_height - target_xyz[2], ground))
    s = camera.horizon_step_deg
    k_lo = math.ceil((camera.horizon_min_deg - current_deg) / s - 1e-6)
    k_hi = math.floor((camera.horizon_max_deg - current_deg) / s + 1e-6)
    k = min(max(round((want - current_deg) / s), k_lo), k_hi)
    return current_deg + k * s


def horizon_actions(current_deg: float, wanted_deg: float, step_deg: float) -> List[str]:
    n = int(round((wanted_deg - current_deg) / step_deg))
    return ["LookDown"] * n if n > 0 else ["LookUp"] * (-n)


def turn_actions(yaw: float, wanted_yaw: float, rotation_deg: float) -> List[str]:
    rot = math.radians(rotation_deg)
    n_head = max(1, int(round(2 * math.pi / rot)))
    k = int(round(((wanted_yaw - yaw) % (2 * math.pi)) / rot)) % n_head
    return ["RotateLeft"] * k if k <= n_head // 2 else ["RotateRight"] * (n_head - k)


def _candidates(frame: GridFrame, shape, pose, step: float, rotation_deg: float, lo, hi) -> np.ndarray:
    """Map (x, y) where the robot can stand within the box lo..hi: its own MoveAhead lattice
    (when rotations come in quarter turns), else every cell centre."""
    x, y, yaw = pose
    if (90.0 / rotation_deg) % 1 < 1e-6:
        c, s = math.cos(yaw), math.sin(yaw)
        n = int(math.ceil(max(np.hypot(hi[0] - x, hi[1] - y), np.hypot(lo[0] - x, lo[1] - y),
                              np.hypot(hi[0] - x, lo[1] - y), np.hypot(lo[0] - x, hi[1] - y)) / step))
        a, b = np.mgrid[-n:n + 1, -n:n + 1].reshape(2, -1) * step
        pts = np.stack([x + c * a - s * b, y + s * a + c * b], axis=1)
    else:
        xs, ys = frame.centres(shape)
        pts = np.stack([xs.ravel(), ys.ravel()], axis=1)
    keep = (pts[:, 0] >= lo[0]) & (pts[:, 0] <= hi[0]) & (pts[:, 1] >= lo[1]) & (pts[:, 1] <= hi[1])
    return pts[keep]


def standing_pose(points: np.ndarray, traversable: np.ndarray, frame: GridFrame, pose, horizon_deg: float,
                  profile, action: str, offset: bool = True, mode: str = "corrected",
                  reach: Optional[float] = None, margin: float = 0.05,
                  fov_margin_deg: float = 5.0) -> Optional[StandingPose]:
    """The nearest (by path) pose from which ``action`` on the target points would succeed.

    A pose qualifies if its cell is traversable on the inflated map; the target's nearest point
    is within ``reach - margin`` (horizontal by the ``corrected`` rule; the camera-to-point
    distance, what raw depth shows when the target is centred, by ``raw``); for the profile's
    deforming actions with ``offset`` on, it is at least ``deform_offset`` away; and one of the
    robot's headings has the target centre within the camera's field of view."""
    if mode not in ("corrected", "raw"):
        raise ValueError(f"reach mode must be 'corrected' or 'raw', got {mode!r}")
    if len(points) == 0:
        return None
    pts = points[:: max(1, len(points) // MAX_POINTS)]
    reach = profile.arm.reach if reach is None else reach
    near = profile.base.radius
    if offset and action in profile.interaction.deforming_actions:
        near = max(near, profile.interaction.deform_offset)
    cam_h = profile.camera.height
    centre = np.median(pts, axis=0)
    lo, hi = pts[:, :2].min(axis=0) - reach, pts[:, :2].max(axis=0) + reach
    cand = _candidates(frame, traversable.shape, pose, profile.base.step, profile.base.rotation_deg, lo, hi)
    cells = frame.cells(cand)
    h, w = traversable.shape
    ok = (cells[:, 0] >= 0) & (cells[:, 0] < h) & (cells[:, 1] >= 0) & (cells[:, 1] < w)
    cand, cells = cand[ok], cells[ok]
    free = traversable[cells[:, 0], cells[:, 1]]
    cand, cells = cand[free], cells[free]
    if not len(cand):
        return None
    horiz = np.hypot(cand[:, None, 0] - pts[None, :, 0], cand[:, None, 1] - pts[None, :, 1])
    dist = horiz if mode == "corrected" else np.hypot(horiz, cam_h - pts[None, :, 2])
    nearest = dist.min(axis=1)
    gap = horiz.min(axis=1)
    # the bearing to the target centre must fall inside the view at one of the robot's headings
    rot = math.radians(profile.base.rotation_deg)
    bearing = np.arctan2(centre[1] - cand[:, 1], centre[0] - cand[:, 0]) - pose[2]
    off = np.abs((bearing + rot / 2) % rot - rot / 2)
    in_view = off <= math.radians(profile.camera.hfov_deg / 2 - fov_margin_deg)
    good = (nearest <= reach - margin) & (gap >= near) & in_view
    if not good.any():
        return None
    goal = np.zeros(traversable.shape, bool)
    goal[cells[good, 0], cells[good, 1]] = True
    plan = plan_path(traversable, frame.cell(pose[0], pose[1]), goal, frame)
    if plan is None:
        return None
    end = plan.path[-1]
    k = int(np.flatnonzero(good & (cells[:, 0] == end[0]) & (cells[:, 1] == end[1]))[0])
    x, y = (float(v) for v in cand[k])
    yaw = _heading(pose[2], bearing[k], rot)
    horizon = centre_horizon(cam_h, (x, y), centre, profile.camera, horizon_deg)
    return StandingPose(end, x, y, yaw, horizon, float(nearest[k]), plan)


def facing_pose(plan: Plan, target_xyz, pose, horizon_deg: float, profile) -> StandingPose:
    """The end of ``plan`` as a standing pose turned towards ``target_xyz``: a walk towards a
    target to commit to, where no pose within reach is known."""
    end = plan.path[-1]
    x, y = plan.frame.xy(*end)
    bearing = math.atan2(target_xyz[1] - y, target_xyz[0] - x) - pose[2]
    yaw = _heading(pose[2], bearing, math.radians(profile.base.rotation_deg))
    horizon = centre_horizon(profile.camera.height, (x, y), target_xyz, profile.camera, horizon_deg)
    return StandingPose(end, x, y, yaw, horizon, math.hypot(target_xyz[0] - x, target_xyz[1] - y), plan)


def _heading(yaw: float, bearing: float, rot: float) -> float:
    """The robot's heading (its yaw plus whole rotations) nearest ``bearing`` off its yaw."""
    out = yaw + rot * round((bearing % (2 * math.pi)) / rot)
    return math.atan2(math.sin(out), math.cos(out))

