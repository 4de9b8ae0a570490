"""The shell of a rebuilt ALFRED room: walls around everything known, and solid blocks over the
grid points ALFRED's agent could not reach that no receptacle covers (blocks.py), so the house
blocks every robot where ALFRED's blocked it (the rest of the rebuild is in rebuild.py)."""
from __future__ import annotations

import math
from typing import List, Tuple

from ..world import builder
from ..world.scene import Room, Wall
from . import blocks, frames
from .data import FloorPlan
from .items import gap

COVER = 0.05               # a point this close to a receptacle's footprint is that receptacle's, m
BODY = 1.5                 # a receptacle lower than this hits ALFRED's agent (its body is 1.55 m tall), m
MARGIN = 0.6               # walls stand this far outside everything we know of, m


def room_type(floor_plan: str) -> str:
    n = int(floor_plan.replace("FloorPlan", "") or 0)
    return {0: "Kitchen", 2: "LivingRoom", 3: "Bedroom", 4: "Bathroom"}.get(n // 100, "Kitchen")


def shell(fp: FloorPlan, free, recs, objects, floor_plan, lines=()) -> Tuple[List[Wall], List[Room]]:
    """Walls around everything known, and solid blocks over the blocked points that no object or
    receptacle covers and that no receptacle already keeps ALFRED's agent off."""
    pts = [tuple(q) for q in free] + [(r.x, r.y) for r in recs] + [(o.x, o.y) for o in objects]
    xs, ys = [q[0] for q in pts], [q[1] for q in pts]
    x0, y0 = min(xs) - MARGIN, min(ys) - MARGIN
    x1, y1 = max(xs) + MARGIN, max(ys) + MARGIN
    walls = [Wall(x0, y0, x1, y0), Wall(x1, y0, x1, y1), Wall(x1, y1, x0, y1), Wall(x0, y1, x0, y0)]
    covered = [builder.footprint(r) for r in recs]
    standing = [builder.footprint(r) for r in recs if r.z < BODY]
    g = frames.GRID
    # An object lying where ALFRED's agent could not stand (a bat in a corner, a floor lamp) is
    # known: no block is built over it, and what kept the agent off may have been the object.
    held = set()
    for o in objects:
        reach = g / 2 + builder.object_radius(o.cls)
        held |= {(i, j) for i in range(math.ceil((o.x - reach) / g), math.floor((o.x + reach) / g) + 1)
                 for j in range(math.ceil((o.y - reach) / g), math.floor((o.y + reach) / g) + 1)}
    blocked, near = set(), set()
    for j in range(math.ceil(y0 / g), math.floor(y1 / g) + 1):
        for i in range(math.ceil(x0 / g), math.floor(x1 / g) + 1):
            x, y = i * g, j * g
            if (i, j) in fp.free or not (x0 < x < x1 and y0 < y < y1):
                continue
            if (i, j) in held or any(gap(f, (x, y, x, y)) <= COVER for f in covered) or \
                    any(gap(f, (x, y, x, y)) < blocks.AGENT_R - 0.01 for f in standing):
                near.add((i, j))            # a receptacle or an object is there, or a receptacle
                                            # already keeps ALFRED's agent off
            else:
                blocked.add((i, j))
    walls += [_wall(b) for b in blocks.solid(blocked, fp.free, near, lines)]
    room = Room("room", room_type(floor_plan), [(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
    return walls, [room]


def _wall(box) -> Wall:
    """A box as the wall that draws it: along its longer side, as thick as its shorter one (a
    wall's end pieces reach half a thickness past its end points)."""
    x0, y0, x1, y1, height = box
    if x1 - x0 >= y1 - y0:
        t, y = y1 - y0, (y0 + y1) / 2
        return Wall(x0 + t / 2, y, x1 - t / 2 + 1e-4, y, height=height, thickness=round(t, 4))
    t, x = x1 - x0, (x0 + x1) / 2
    return Wall(x, y0 + t / 2, x, y1 - t / 2 + 1e-4, height=height, thickness=round(t, 4))
