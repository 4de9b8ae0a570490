"""Target triangulation: where the target in view is, from its rays in several frames.

One frame's learned depth places a small object badly: on the agent's own approach views the
network regresses towards ~1.6 m, so an object 0.75-1.0 m away reads 1.7 times too far and one
at 2-3 m 0.8 times too near (34 `valid_seen` episodes, median over frames).  The ray through the
object's pixels is exact, though: the camera's pose is known.  As the robot walks, the rays to
one object from different places cross at the object (motion stereo); their least-squares
crossing gives its range, and the frame's target points are moved along their own rays to it.

Rays are kept per subtask target.  A new ray that misses the others' crossing (another instance
of the class took the view, or the mask slid onto something else) drops the oldest rays until
the rest agree again.  The median pixel of a large receptacle is not quite one point of it from
every side, so its rays can cross at the wrong range; the policy then hears "out of reach" and
starts them afresh.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional

import numpy as np

from prompter_common.camera import Intrinsics

# the truth's range over the frame's own depth at the same pixel: on the agent's frames the
# network's depth over the truth has 10th percentiles down to 0.42 and 90th up to 2.27 over the
# distance bands (34 valid_seen episodes)
RANGE_RATIO = (0.4, 2.5)


@dataclass
class Ray:
    origin: np.ndarray      # camera position, map frame (3,)
    direction: np.ndarray   # unit vector towards the mask's median pixel (3,)
    per_depth: float = 1.0  # metres along the ray per metre of z-depth (REP-118) at that pixel


def mask_ray(mask: np.ndarray, intr: Intrinsics, cam_position, cam_rotation) -> Optional[Ray]:
    """The ray from the camera through the mask's median pixel (robust to a ragged outline),
    or None for an empty mask."""
    v, u = np.nonzero(mask)
    if not len(u):
        return None
    return pixel_ray(float(np.median(u)), float(np.median(v)), intr, cam_position, cam_rotation)


def pixel_ray(u: float, v: float, intr: Intrinsics, cam_position, cam_rotation) -> Ray:
    """The ray from the camera through pixel (u, v)."""
    optical = np.array([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, 1.0])
    n = float(np.linalg.norm(optical))
    return Ray(np.asarray(cam_position, float), np.asarray(cam_rotation, float) @ optical / n, n)


def cut_by_edge(mask: np.ndarray) -> bool:
    """Whether the mask touches the image's edge (its median pixel is then not the object's)."""
    return bool(mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any())


def crossing(rays: List[Ray]) -> np.ndarray:
    """The point nearest to all rays in the least-squares sense: sum_i (I - d_i d_i^T)(p - o_i) = 0
    (for parallel rays, the minimum-norm one of the solutions along them)."""
    a, b = np.zeros((3, 3)), np.zeros(3)
    for r in rays:
        m = np.eye(3) - np.outer(r.direction, r.direction)
        a += m
        b += m @ r.origin
    return np.linalg.lstsq(a, b, rcond=None)[0]


def miss(ray: Ray, p: np.ndarray) -> float:
    """Distance from ``p`` to the ray's line, m."""
    w = p - ray.origin
    return float(np.linalg.norm(w - (w @ ray.direction) * ray.direction))


def segment_miss(ray: Ray, along: Ray, t0: float, t1: float, z_weight: float = 1.0,
                 ahead: float = 0.2, within: float = math.inf) -> float:
    """How near ``ray``, between ``ahead`` and ``within`` m in front of its camera, passes to the
    stretch of ``along`` from ``t0`` to ``t1`` m, m; heights count ``z_weight`` as much (inf:
    never there)."""
    w = np.array([1.0, 1.0, z_weight])
    ts = np.linspace(t0, max(t1, t0), 30)
    pts = (along.origin + ts[:, None] * along.direction) * w
    o, d = ray.origin * w, ray.direction * w
    d = d / np.linalg.norm(d)
    t = (pts - o) @ d
    off = np.linalg.norm(pts - o - t[:, None] * d, axis=1)
    there = (t > ahead) & (t <= within)
    return float(off[there].min()) if there.any() else math.inf


class Triangulator:
    """The target's rays of one subtask and their crossing.

    ``min_parallax_deg``: the widest angle between two rays must reach this before a crossing is
    trusted (a 2-pixel jitter of the median pixel is 0.4 deg at 60 deg / 300 pixels);
    ``max_miss``: every kept ray passes this near the crossing, m; ``keep``: rays kept (a ray
    from where the last one was taken, as a turn or a tilt gives, replaces it)."""

    def __init__(self, min_parallax_deg: float = 5.0, max_miss: float = 0.08, keep: int = 24):
        self.min_cos = math.cos(math.radians(min_parallax_deg))
        self.max_miss, self.keep = max_miss, keep
        self.rays: List[Ray] = []

    def reset(self):
        self.rays = []

    def add(self, ray: Optional[Ray]):
        if ray is None:
            return
        if self.rays and np.linalg.norm(self.rays[-1].origin - ray.origin) < 0.05:
            self.rays.pop()
        self.rays = (self.rays + [ray])[-self.keep:]
        while len(self.rays) >= 2:
            p = crossing(self.rays)
            if all(miss(r, p) <= self.max_miss for r in self.rays):
                return
            self.rays.pop(0)

    def estimate(self) -> Optional[np.ndarray]:
        """The target's point (3,), or None while the rays cross too flatly to say."""
        if len(self.rays) < 2:
            return None
        dirs = np.array([r.direction for r in self.rays])
        if (dirs @ dirs.T).min() > self.min_cos:
            return None
        p = crossing(self.rays)
        # in front of every camera that saw it, and not at the camera
        if min((p - r.origin) @ r.direction for r in self.rays) < 0.2:
            return None
        return p


def range_scale(ray: Ray, z_depth: float, target: np.ndarray) -> float:
    """``target``'s range along ``ray`` over the frame's own range there (``z_depth`` at that pixel)."""
    return float((target - ray.origin) @ ray.direction) / max(z_depth * ray.per_depth, 1e-3)


def rescale(points: np.ndarray, scale: float, origin: np.ndarray) -> np.ndarray:
    """``points`` (N, 3) moved along their rays from the camera at ``origin`` by ``scale``."""
    return origin + scale * (points - origin)
