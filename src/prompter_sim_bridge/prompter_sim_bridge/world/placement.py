"""Where PutObject lays an object down: a free spot for its real footprint on a receptacle's surface.

The surface is rasterised in the receptacle's local frame; what already rests on it is drawn as
its own footprint (an oriented rectangle, or a disc for round classes), and the held object's
footprint, at its current yaw and turned a quarter, is the structuring element: a spot is free
where that footprint fits inside the surface (erosion) and misses every occupant (dilation).
A knife therefore fits into a drawer beside a spoon, which the circles of their longest sides
never allowed.  Of the free spots the first one the camera sees (by ray test), nearest the
middle of the view, wins, so the object stays in view and in reach, as ALFRED's PutObject keeps
it in the agent's view; with none in full sight, the first whose top peeks out, else the free
spot nearest the surface's middle.
"""
from __future__ import annotations

import math
from typing import List, Optional, Tuple

import cv2
import numpy as np
import pybullet as p

from . import builder
from .scene import Receptacle, SceneObject

RES = 0.01           # raster cell, m
SHELF_GAP = 0.25     # an occupant resting this far above the surface is on another shelf, m
SLACK = 0.01         # occupants are drawn this much smaller: our per-class sizes are approximations, m
CANDIDATES = 48      # spots per orientation tried for a clear view: the ones nearest the middle of the view,
PEEK = 0.03         # an object whose top shows this much is found again by a later look, m
SPREAD = 160         # then this many more spread over the rest of the surface (a basin's far side)


def footprint(cls: str) -> Tuple[float, float, bool]:
    """(length along its x, width along its y, round?) of an object class."""
    spec = builder.object_spec(cls)
    sx, sy, _ = spec["size"]
    if spec["shape"] in ("sphere", "cylinder"):
        return sx, sx, True
    return sx, sy, False


def half_extents(cls: str, yaw: float) -> Tuple[float, float]:
    """Half extents along a frame's x and y of an object class lying at ``yaw`` in that frame."""
    length, width, round_ = footprint(cls)
    if round_:
        return length / 2, length / 2
    c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
    return (c * length + s * width) / 2, (s * length + c * width) / 2


def _corners(cu: float, cv: float, length: float, width: float, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    hl, hw = length / 2, width / 2
    return np.array([(cu + c * a - s * b, cv + s * a + c * b) for a, b in
                     ((hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw))])


def _draw(img: np.ndarray, pts_px: np.ndarray) -> None:
    cv2.fillConvexPoly(img, np.round(pts_px).astype(np.int32), 1)


def _kernel(length: float, width: float, yaw: float, round_: bool) -> np.ndarray:
    """The footprint as a centred, odd-sized binary structuring element."""
    half = math.hypot(length, width) / 2 if not round_ else length / 2
    n = 2 * int(math.ceil(half / RES)) + 1
    k = np.zeros((n, n), np.uint8)
    mid = n // 2
    if round_:
        cv2.circle(k, (mid, mid), max(int(round(length / 2 / RES)), 0), 1, -1)
    else:
        _draw(k, _corners(0, 0, length, width, yaw) / RES + mid)
    return k


def free_spot(world, r: Receptacle, held: SceneObject) -> Optional[Tuple[float, float, float, float]]:
    """(x, y, surface z, yaw) of the free spot on/in ``r`` that the camera sees, nearest the middle
    of the view; None if nothing fits.

    A fridge is tall: when its floor is full (or hidden) the object goes on a shelf further up
    (ALFRED's fridges have shelves; ours are levels SHELF_GAP apart, as the rebuilt fridges keep
    ALFRED's heights).  So does a cabinet at least two levels tall (THOR's base cabinets have a
    shelf: a bathroom's held 2 of the 4 things ALFRED's expert puts in without it).
    A bin (``builder.BINS``) takes what no longer fits beside its contents on top of them."""
    s = builder.surface(r)
    levels = [s.z]
    z0, z1 = builder.cavity(r) if r.cls in ("Fridge", "Cabinet") else (0.0, 0.0)
    if r.cls == "Fridge" or z1 - z0 >= 2 * SHELF_GAP:
        top = r.z + z1 - 2 * builder.object_half_height(held.cls)
        while levels[-1] + SHELF_GAP <= top:
            levels.append(levels[-1] + SHELF_GAP)
    top = 2 * builder.object_half_height(held.cls)
    first = None
    mid = (r.x + math.cos(r.yaw) * s.cx, r.y + math.sin(r.yaw) * s.cx)
    for z in levels:
        spots = _spot_at(world, r, held, s, z)
        if not spots:
            continue
        # The first spot the camera sees (a rim, a shelf's edge or the fridge's plinth can hide the
        # spot nearest the middle of the view): ALFRED's PutObject keeps the object in view.
        seen = _visible(world, [(x, y, z + 0.7 * top) for x, y, z, _ in spots])
        if seen is not None:
            return spots[seen]
        if first is None:
            # None in full sight: the first whose top peeks out; else the one nearest the surface's
            # middle, not the one nearest the view's, which then lies under the near rim, where
            # no later look finds it.
            peek = _visible(world, [(x, y, z + top + PEEK) for x, y, z, _ in spots])
            first = spots[peek] if peek is not None else min(
                spots, key=lambda q: math.hypot(q[0] - mid[0], q[1] - mid[1]))
    if first is not None:
        return first
    if r.cls in builder.BINS:
        occupants = [o for o in world.scene.objects if o.parent == r.id and o.id != held.id]
        z = max((o.z + builder.object_half_height(o.cls) for o in occupants), default=s.z)
        return float(r.x), float(r.y), z, held.yaw
    return None


def _aim(world, z: float) -> Tuple[float, float]:
    """Where the camera's optical axis meets the plane at height z, no farther than the arm reaches
    (the robot's own spot if it looks level or up): the spot nearest it is in the middle of the view,
    not in the shadow of a rim or a shelf's edge."""
    (cx, cy, cz), rot = world.camera_pose()
    f = rot[:, 2]
    if f[2] >= -1e-6 or cz <= z:
        return world.x, world.y
    t = (z - cz) / f[2]
    dx, dy = f[0] * t, f[1] * t
    d, reach = math.hypot(dx, dy), 0.8 * world.profile.arm.reach
    if d > reach:
        dx, dy = dx * reach / d, dy * reach / d
    return cx + dx, cy + dy


def _visible(world, points) -> Optional[int]:
    """Index of the first point that is in the camera's view with a clear line of sight, or None."""
    (cx, cy, cz), rot = world.camera_pose()
    cam, k = np.array([cx, cy, cz]), world.intrinsics
    pts = np.asarray(points, dtype=float)
    pc = (pts - cam) @ rot                      # optical frame: x right, y down, z forward
    with np.errstate(divide="ignore", invalid="ignore"):
        u, v = k.fx * pc[:, 0] / pc[:, 2] + k.cx, k.fy * pc[:, 1] / pc[:, 2] + k.cy
    in_view = (pc[:, 2] > 0) & (u >= 0) & (u < 2 * k.cx) & (v >= 0) & (v < 2 * k.cy)
    idx = np.flatnonzero(in_view)
    if not len(idx):
        return None
    d = pts[idx] - cam
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    start = cam + d * (world.profile.base.radius + 0.02)     # from outside the robot's own body
    hits = p.rayTestBatch(start.tolist(), pts[idx].tolist(), physicsClientId=world.client)
    for i, h in zip(idx, hits):
        if h[0] < 0:
            return int(i)
    return None


def _spot_at(world, r: Receptacle, held: SceneObject, s, z: float) -> List[Tuple[float, float, float, float]]:
    """Free spots (x, y, z, yaw) at one level ``z`` of the surface ``s``, nearest the middle of the
    view first; occupants are what rests at that level."""
    nu, nv = max(int(round(2 * s.hx / RES)), 1), max(int(round(2 * s.hy / RES)), 1)
    u0, v0 = s.cx - s.hx, -s.hy
    c, sn = math.cos(r.yaw), math.sin(r.yaw)

    def local(x, y):
        return c * (x - r.x) + sn * (y - r.y), -sn * (x - r.x) + c * (y - r.y)

    def to_px(pts):                              # local (u, v) -> raster (col, row)
        return np.stack([(pts[:, 0] - u0) / RES - 0.5, (pts[:, 1] - v0) / RES - 0.5], axis=1)

    occ = np.zeros((nv, nu), np.uint8)
    for o in world.scene.objects:
        rest = o.z - builder.object_half_height(o.cls)
        if o.parent != r.id or o.id == held.id or not z - 0.05 <= rest < z + SHELF_GAP - 0.05:
            continue
        length, width, round_ = footprint(o.cls)
        u, v = local(o.x, o.y)
        if round_:
            col, row = to_px(np.array([[u, v]]))[0]
            cv2.circle(occ, (int(round(col)), int(round(row))), max(int(round((length / 2 - SLACK) / RES)), 0), 1, -1)
        else:
            _draw(occ, to_px(_corners(u, v, max(length - 2 * SLACK, RES), max(width - 2 * SLACK, RES), o.yaw - r.yaw)))
    for q in world.scene.receptacles:            # a receptacle standing on this one (a microwave on a counter)
        if q.parent == r.id:
            sx, sy, _ = builder.recep_size(q)
            u, v = local(q.x, q.y)
            _draw(occ, to_px(_corners(u, v, sx, sy, q.yaw - r.yaw)))

    length, width, round_ = footprint(held.cls)
    uu, vv = np.meshgrid(u0 + (np.arange(nu) + 0.5) * RES, v0 + (np.arange(nv) + 0.5) * RES)
    mx, my = r.x + c * uu - sn * vv, r.y + sn * uu + c * vv
    ax, ay = _aim(world, z)
    dist = np.hypot(mx - ax, my - ay)
    cands: List[Tuple[float, float, float, float]] = []          # (distance, x, y, yaw)
    for turn in ((0.0,) if round_ else (0.0, math.pi / 2)):
        k = _kernel(length, width, held.yaw - r.yaw + turn, round_)
        inside = cv2.erode(np.ones_like(occ), k, borderType=cv2.BORDER_CONSTANT, borderValue=0)
        if not inside.any():                     # narrower than the object: it may overhang the middle
            inside[nv // 2, nu // 2] = 1
        free = np.flatnonzero(inside.astype(bool) & ~cv2.dilate(occ, k).astype(bool))
        free = free[np.argsort(dist.flat[free], kind="stable")]
        if len(free) > CANDIDATES:   # the nearest ones, then a spread of the rest (a basin's far side)
            rest = free[CANDIDATES:]
            spread = np.linspace(0, len(rest) - 1, min(len(rest), SPREAD)).astype(int)
            free = np.concatenate([free[:CANDIDATES], rest[spread]])
        cands += [(float(dist.flat[i]), float(mx.flat[i]), float(my.flat[i]), held.yaw + turn) for i in free]
    cands.sort(key=lambda q: q[0])
    return [(x, y, z, math.remainder(yaw, 2 * math.pi)) for _, x, y, yaw in cands]
