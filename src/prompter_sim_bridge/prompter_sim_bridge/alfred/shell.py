"""The shell of a rebuilt ALFRED room: walls around everything known, and a low visible filler
on every grid point ALFRED's agent could not reach that no receptacle covers, so the house
blocks every robot where ALFRED's blocked it (the rest of the rebuild is in rebuild.py)."""
from __future__ import annotations

import math
from typing import List, Tuple

from ..world import builder
from ..world.scene import Room, Wall
from . import frames, sightlines
from .data import FloorPlan

CLEAR = 0.205              # free cell centre -> furniture, m: the alfred_agent radius plus a hair
FILLER = (0.10, 0.50)      # filler column: side, height (m); 0.1 side keeps a free neighbour touching-clear
POST_SHIFT = 0.20          # a filler beside free floor stands this far beyond its blocked cell, m (see _post)
MARGIN = 0.6               # walls stand this far outside everything we know of, m


def room_type(floor_plan: str) -> str:
    n = int(floor_plan.replace("FloorPlan", "") or 0)
    return {0: "Kitchen", 2: "LivingRoom", 3: "Bedroom", 4: "Bathroom"}.get(n // 100, "Kitchen")


def shell(fp: FloorPlan, free, recs, objects, floor_plan, lines=()) -> Tuple[List[Wall], List[Room]]:
    """Walls around everything known, and a filler on every blocked cell no receptacle covers."""
    pts = [tuple(q) for q in free] + [(r.x, r.y) for r in recs] + [(o.x, o.y) for o in objects]
    xs, ys = [q[0] for q in pts], [q[1] for q in pts]
    x0, y0 = min(xs) - MARGIN, min(ys) - MARGIN
    x1, y1 = max(xs) + MARGIN, max(ys) + MARGIN
    walls = [Wall(x0, y0, x1, y0), Wall(x1, y0, x1, y1), Wall(x1, y1, x0, y1), Wall(x0, y1, x0, y0)]
    covered = [builder.footprint(r) for r in recs]
    side, height = FILLER
    g = frames.GRID
    posts = []
    for j in range(math.ceil(y0 / g), math.floor(y1 / g) + 1):
        for i in range(math.ceil(x0 / g), math.floor(x1 / g) + 2):
            x, y = i * g, j * g
            if (i, j) in fp.free or not (x < x1 - side and y0 + side < y < y1 - side) \
                    or any(a - 0.05 <= x <= b + 0.05 and c - 0.05 <= y <= d + 0.05 for a, c, b, d in covered):
                continue
            post = _post(fp.free, i, j, side, lines, height)
            if post is not None:
                posts.append(post)
    walls += _runs(posts, side, height)
    room = Room("room", room_type(floor_plan), [(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
    return walls, [room]


def _post(free_cells, i: int, j: int, side: float, lines, height):
    """Where the filler of blocked cell (i, j) stands.  ALFRED's grid proves only that something lies
    within the agent's radius of the blocked cell and beyond it from every free one; beside free
    floor the filler stands as far back as that allows (POST_SHIFT, away from the free cells), so a
    planner that underestimates the body (a 0.10 m inflation) sees the blocked cell free and bumps,
    as in THOR, while any robot of ALFRED's agent's size or more is still kept off it."""
    g = frames.GRID
    near = [(di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1) if (di or dj) and (i + di, j + dj) in free_cells]
    ux = -sum(di / math.hypot(di, dj) for di, dj in near)
    uy = -sum(dj / math.hypot(di, dj) for di, dj in near)
    norm = math.hypot(ux, uy)
    shifts = (POST_SHIFT, 0.15, 0.10, 0.05, 0.0) if norm > 0.3 else (0.0,)
    around = [((i + di) * g, (j + dj) * g) for di in range(-2, 3) for dj in range(-2, 3) if (i + di, j + dj) in free_cells]
    for d in shifts:
        x = i * g + (d * ux / norm if d else 0.0)
        y = j * g + (d * uy / norm if d else 0.0)
        if d and any(_box_gap(x, y, side, fx, fy) < CLEAR for fx, fy in around):
            continue
        if not sightlines.blocks(lines, x, y, side, height):
            return round(x, 4), round(y, 4)
    return None


def _box_gap(x, y, side, px, py) -> float:
    """Distance from point (px, py) to the square of side ``side`` centred at (x, y)."""
    return math.hypot(max(abs(px - x) - side / 2, 0.0), max(abs(py - y) - side / 2, 0.0))


def _runs(posts, side: float, height: float) -> List[Wall]:
    """Posts on one line of y one grid step apart become one wall (fewer bodies to draw)."""
    walls, g = [], frames.GRID
    by_y = {}
    for x, y in posts:
        by_y.setdefault(y, []).append(x)
    for y, row in sorted(by_y.items()):
        row.sort()
        start = prev = row[0]
        for x in row[1:] + [None]:
            if x is not None and x - prev <= g + 1e-6:
                prev = x
                continue
            walls.append(Wall(start, y, prev + 1e-4, y, height=height, thickness=side))
            if x is not None:
                start = prev = x
    return walls
