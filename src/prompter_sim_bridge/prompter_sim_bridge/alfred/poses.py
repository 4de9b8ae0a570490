"""What the floor plan's interaction poses say about where a receptacle stands.

``FloorPlanN-openable.json`` gives, for each receptacle, the pose ALFRED's agent interacts with
it from, looking at it, within ALFRED's 1.5 m interaction distance.  Where the rebuild's box at
the id's point cannot be that (the point is on free floor, or the pose faces another leg of an
L-shaped counter), the receptacle is the first blocked floor ahead of the pose.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from ..world import builder
from .items import Item, clip, dims, sliver
from .blocks import CLEAR

AHEAD_MAX = 1.5            # ALFRED's interaction distance: a receptacle is within this of its pose, m
ONTO_LEG = 0.1             # an object this near a new leg's box goes with it, m


def ahead_of_pose(it: Item, depth: float, width: float, free):
    """Where the id's point lies on free floor (an L-shaped counter's centre, say), nothing can
    stand there; but ALFRED's agent interacts with it from its recorded pose, looking at it, so the
    receptacle is the first blocked floor ahead of that pose: the class's shape there, its front
    towards the pose, clipped as any other.  None if no blocked floor lies within reach."""
    px, py, yaw, _ = it.pose
    ux, uy = math.cos(yaw), math.sin(yaw)
    for t in np.arange(CLEAR, AHEAD_MAX, 0.05):
        ex, ey = px + ux * t, py + uy * t
        if np.hypot(free[:, 0] - ex, free[:, 1] - ey).min() >= CLEAR - 1e-9:
            break
    else:
        return None
    cx, cy = ex + ux * depth / 2, ey + uy * depth / 2
    hx, hy = (depth / 2, width / 2) if abs(ux) > 0.5 else (width / 2, depth / 2)
    rect = clip((cx - hx, cy - hy, cx + hx, cy + hy), (cx, cy), free)
    if sliver(rect):
        return None
    it.front = math.remainder(yaw + math.pi, 2 * math.pi)
    return rect


def leg_ahead(it: Item, free) -> Optional[Item]:
    """THOR's counters run round corners, and the id's point is the middle of the whole; one box
    there can be the leg ALFRED's agent does not face from its pose.  Then the leg ahead of the
    pose is a receptacle of its own (id ``<id>|2``, one counter to the rules and the goals), and
    the objects on it go with it."""
    if it.cls != "CounterTop" or it.pose is None or sliver(it.rect) or in_view(it.rect, it.pose):
        return None
    depth, width, _, _ = dims(it.cls)
    leg = Item(f"{it.id}|2", it.cls, it.x, it.y, it.h, it.front, pose=it.pose)
    rect = ahead_of_pose(leg, depth, width, free)
    if rect is None or builder.overlap(rect, it.rect):
        return None
    leg.rect = tuple(float(v) for v in rect)
    leg.x, leg.y = (rect[0] + rect[2]) / 2, (rect[1] + rect[3]) / 2
    x0, y0, x1, y1 = rect
    for o in [o for o in it.objects if x0 - ONTO_LEG <= o.x <= x1 + ONTO_LEG and y0 - ONTO_LEG <= o.y <= y1 + ONTO_LEG]:
        it.objects.remove(o)
        leg.objects.append(o)
        o.parent = leg.id
    return leg


def in_view(rect, pose) -> bool:
    """Whether some of ``rect`` lies within ALFRED's interaction distance and horizontal field of
    view (60 degrees) from the pose."""
    px, py, yaw, _ = pose
    x0, y0, x1, y1 = rect
    for x in np.linspace(x0, x1, 7):
        for y in np.linspace(y0, y1, 7):
            d = math.hypot(x - px, y - py)
            if d < AHEAD_MAX and abs(math.remainder(math.atan2(y - py, x - px) - yaw, 2 * math.pi)) < math.radians(30):
                return True
    return False
