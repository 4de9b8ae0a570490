"""The expert saw what it touched: cut rebuilt furniture back off those lines of sight.

ALFRED's expert only interacts with objects in view, so each interaction is also a measurement:
the straight line from THOR's camera at the expert's pose to the object crossed nothing solid.
Our per-class boxes are guesses (a TV stand grown over a side table, a dresser's top slab over
its lower shelf), so where a box cuts such a line it gives up the side that faces the camera,
and a block of the shell on such a line is lowered or left out (blocks.py).  Boxes that are
not the object's own receptacle are cut; the object's own cabinet or bin keeps its body and
lets the line in through its opening instead (a taller door opening, a lower rim).
"""
from __future__ import annotations

import math
from typing import Dict, List, Optional, Tuple

import numpy as np

from ..world import builder
from ..world.scene import Receptacle, SceneObject
from . import frames
from .data import expert_poses

CAMERA_HEIGHT = 1.576      # THOR's agent camera above the floor, m
MIN_SIDE = 0.15            # a cut box keeps at least this much of each side, m
MARGIN = 0.02              # a cut clears the line by this much, m
END = 0.04                 # the line stops this short of the object's centre (its own support), m
MAX_RAISE = 0.15           # the most a cabinet's opening is raised to let a line in, m
TOUCH = ("PickupObject", "SliceObject", "ToggleObjectOn", "ToggleObjectOff", "OpenObject", "CloseObject")

Line = Tuple[np.ndarray, np.ndarray]


def expert_lines(traj: dict, objects: Dict[str, SceneObject]) -> List[Tuple[str, Line]]:
    """(object id, (camera point, object centre)) for each interaction with a pickupable object."""
    poses, out = expert_poses(traj), []
    for k, a in enumerate(traj["plan"]["low_actions"]):
        api = a["api_action"]
        o = objects.get(api.get("objectId", ""))
        if api["action"] not in TOUCH or o is None:
            continue
        x, y, _ = frames.thor_to_map(poses[k][0], 0.0, poses[k][1])
        cam, end = np.array([x, y, CAMERA_HEIGHT]), np.array([o.x, o.y, o.z])
        d = end - cam
        n = float(np.linalg.norm(d))
        if n > END:
            out.append((o.id, (cam, cam + d * (1 - END / n))))
    return out


def crossing(line: Line, box) -> Optional[Tuple[float, float]]:
    """Parameters (t0, t1) where the segment runs inside the axis-aligned box (x0, y0, z0, x1, y1, z1)."""
    a, b = line
    d = b - a
    t0, t1 = 0.0, 1.0
    for k in range(3):
        lo, hi = box[k], box[k + 3]
        if abs(d[k]) < 1e-9:
            if not lo < a[k] < hi:
                return None
            continue
        u, v = (lo - a[k]) / d[k], (hi - a[k]) / d[k]
        t0, t1 = max(t0, min(u, v)), min(t1, max(u, v))
        if t0 >= t1:
            return None
    return t0, t1


def _box(r: Receptacle):
    x0, y0, x1, y1 = builder.footprint(r)
    return x0, y0, r.z, x1, y1, r.z + builder.recep_size(r)[2]


def _set_rect(r: Receptacle, rect) -> None:
    x0, y0, x1, y1 = (float(v) for v in rect)
    sz = builder.recep_size(r)[2]
    r.x, r.y = (x0 + x1) / 2, (y0 + y1) / 2
    w, h = x1 - x0, y1 - y0
    r.size = (round(w, 4), round(h, 4), sz) if abs(math.cos(r.yaw)) > 0.5 else (round(h, 4), round(w, 4), sz)


def _cut(r: Receptacle, line: Line, span) -> bool:
    """Give up the side of ``r`` that faces the camera, beyond where the line crosses it."""
    a, b = line
    p, q = a + span[0] * (b - a), a + span[1] * (b - a)
    x0, y0, x1, y1 = builder.footprint(r)
    lo_x, hi_x = min(p[0], q[0]) - MARGIN, max(p[0], q[0]) + MARGIN
    lo_y, hi_y = min(p[1], q[1]) - MARGIN, max(p[1], q[1]) + MARGIN
    options = []
    if a[0] < x0 or a[0] < (x0 + x1) / 2:        # the camera is on the -x side: drop the -x part
        options.append((hi_x, y0, x1, y1))
    if a[0] > x1 or a[0] > (x0 + x1) / 2:
        options.append((x0, y0, lo_x, y1))
    if a[1] < y0 or a[1] < (y0 + y1) / 2:
        options.append((x0, hi_y, x1, y1))
    if a[1] > y1 or a[1] > (y0 + y1) / 2:
        options.append((x0, y0, x1, lo_y))
    options = [o for o in options if o[2] - o[0] >= MIN_SIDE and o[3] - o[1] >= MIN_SIDE]
    if not options:
        return False
    _set_rect(r, max(options, key=lambda o: (o[2] - o[0]) * (o[3] - o[1])))
    return True


def clear(recs: List[Receptacle], objects: List[SceneObject], traj: dict) -> List[Line]:
    """Cut every receptacle that blocks one of the expert's lines of sight; returns the lines (the
    shell keeps its blocks off them)."""
    by_id = {o.id: o for o in objects}
    lines = expert_lines(traj, by_id)
    for oid, line in lines:
        keep = set()
        o = by_id[oid]
        while o is not None and o.parent:         # its own receptacle and what that stands in
            keep.add(o.parent)
            o = by_id.get(o.parent)
        # A counter with the object's sink sunk into it has a hole there, not a top.
        sinks = [builder.footprint(r) for r in recs if r.id in keep and r.cls == "SinkBasin"]
        for r in recs:
            if r.id in keep or builder.recep_spec(r.cls).get("build", "box") != "box" or \
                    any(builder.overlap(f, builder.footprint(r)) for f in sinks):
                continue
            for _ in range(3):
                span = crossing(line, _box(r))
                if span is None or not _cut(r, line, span):
                    break
    return [line for _, line in lines]


def open_up(recs: List[Receptacle], objects: List[SceneObject], traj: dict) -> None:
    """After the objects have settled: each object's own cabinet or bin lets its line in."""
    by_id, recs_by_id = {o.id: o for o in objects}, {r.id: r for r in recs}
    for oid, line in expert_lines(traj, by_id):
        parent = recs_by_id.get(by_id[oid].parent)
        if parent is not None:
            _fit_opening(parent, line)


def _fit_opening(r: Receptacle, line: Line) -> None:
    """Let the line into the object's own container through its opening: a cabinet's door opening
    reaches up to where the line crosses its front, a bin's rim stays below where the line
    crosses its wall."""
    a, b = line
    d = b - a
    if r.cls == "Cabinet" and r.cavity is not None:
        c, s = math.cos(r.yaw), math.sin(r.yaw)
        k = 0 if abs(c) > 0.5 else 1
        front = (r.x if k == 0 else r.y) + (c if k == 0 else s) * builder.recep_size(r)[0] / 2
        if abs(d[k]) < 1e-9:
            return
        t = (front - a[k]) / d[k]
        z_front = a[2] + t * d[2]
        z0, z1 = r.cavity
        if 0 < t < 1 and r.z + z1 < z_front + MARGIN < r.z + z1 + MAX_RAISE:
            top = round(z_front + MARGIN - r.z, 4)
            sx, sy, sz = builder.recep_size(r)
            r.size, r.cavity = (sx, sy, round(sz + top - z1, 4)), (z0, top)
    elif r.cls in builder.BINS:
        # The line must clear the rim's inner edge: where it enters the hollow's sides.
        x0, y0, z0, x1, y1, z1 = _box(r)
        t = builder.RIM_T
        span = crossing(line, (x0 + t, y0 + t, z0, x1 - t, y1 - t, z1))
        sx, sy, sz = builder.recep_size(r)
        if span is None:
            return
        z_in = a[2] + span[0] * d[2]
        floor = r.z + sz - builder.recess(r)
        if z_in < r.z + sz - 1e-6 and z_in - MARGIN > floor + 0.05:   # through the wall, not over it
            top = round(z_in - MARGIN - r.z, 4)
            r.size, r.cavity = (sx, sy, top), (round(floor - r.z, 4), top)
