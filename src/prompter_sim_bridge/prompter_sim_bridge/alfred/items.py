"""A receptacle while the rebuild sizes it, and the geometry every sizing rule shares."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

import numpy as np

from ..world import builder
from ..world.scene import SceneObject
from .blocks import CLEAR

SLIVER = 0.01              # a footprint under this many m^2 after clipping: the id's point is on free floor

# Per class: (footprint depth, width, height, base) with base = where the id's y sits on the body:
# 'centre' (drawers, cabinets), 'bottom', or 'top' (counters, sinks and shelves carry their top).
SHAPE = {
    "Drawer": (0.45, 0.45, 0.24, "centre"), "Cabinet": (0.45, 0.50, 0.60, "centre"),
    "Microwave": (0.40, 0.50, 0.30, "bottom"), "Safe": (0.40, 0.40, 0.40, "bottom"),
    "Fridge": (0.70, 0.75, 1.80, "bottom"), "CounterTop": (0.60, 1.20, 0.92, "top"),
    "SinkBasin": (0.50, 0.70, 0.90, "top"), "BathtubBasin": (0.70, 1.40, 0.50, "top"),
    "Shelf": (0.35, 0.80, 0.03, "top"), "StoveBurner": (0.25, 0.25, 0.92, "top"),
}


@dataclass
class Item:
    """A receptacle while it is being sized: an axis-aligned rectangle in the map frame."""
    id: str
    cls: str
    x: float
    y: float
    h: float                       # THOR y of its id
    front: float = 0.0             # yaw its front faces
    rect: Tuple[float, float, float, float] = (0, 0, 0, 0)
    objects: List[SceneObject] = field(default_factory=list)
    slab: bool = False             # a top only: something it cannot carry lies under it
    pose: Optional[Tuple[float, float, float, float]] = None   # map x, y, yaw, horizon ALFRED interacts from


def dims(cls: str):
    spec = builder.recep_spec(cls)
    return SHAPE.get(cls, tuple(spec["size"]) + ("bottom",))


def clip(rect, anchor, free, clear=CLEAR):
    """Shrink ``rect`` side by side until every free cell centre is ``clear`` away, keeping the
    most area each time (a counter loses the end that pokes into the floor, not its length).
    (Growing from the id's point instead measured worse: 34% against 49% on valid_seen.)"""
    x0, y0, x1, y1 = rect
    px, py = free[:, 0], free[:, 1]
    for _ in range(400):
        dx = np.maximum(np.maximum(x0 - px, px - x1), 0.0)
        dy = np.maximum(np.maximum(y0 - py, py - y1), 0.0)
        d = np.hypot(dx, dy)
        k = int(np.argmin(d))
        if d[k] >= clear - 1e-9:
            break
        qx, qy = px[k], py[k]
        options = [(qx + clear, y0, x1, y1), (x0, y0, qx - clear, y1), (x0, qy + clear, x1, y1),
                   (x0, y0, x1, qy - clear)]
        options = [o for o in options if o[2] - o[0] > 0.02 and o[3] - o[1] > 0.02]
        if not options:                          # nothing fits here: a sliver at the id's point
            return anchor[0] - 0.01, anchor[1] - 0.01, anchor[0] + 0.01, anchor[1] + 0.01
        # Keep the id's point inside (ALFRED's receptacle is there), then the most area.
        x0, y0, x1, y1 = max(options, key=lambda o: (o[0] <= anchor[0] <= o[2] and o[1] <= anchor[1] <= o[3],
                                                     (o[2] - o[0]) * (o[3] - o[1])))
    return x0, y0, x1, y1


def sliver(rect) -> bool:
    return (rect[2] - rect[0]) * (rect[3] - rect[1]) < SLIVER


def gap(a, b) -> float:
    """Distance between two axis-aligned rectangles (x0, y0, x1, y1); 0 when they touch or overlap."""
    return math.hypot(max(a[0] - b[2], b[0] - a[2], 0.0), max(a[1] - b[3], b[1] - a[3], 0.0))
