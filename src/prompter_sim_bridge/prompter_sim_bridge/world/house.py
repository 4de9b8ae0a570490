"""Seeded multi-room houses: 3 to 6 ALFRED rooms joined by doorways, at least 10 m x 10 m.

``generate_house(seed, n_rooms=None)`` draws the room types (always a Kitchen and a LivingRoom),
gives each an area from its ``rooms.json`` size range, and slices a rectangle of at least
10 m x 10 m into one rectangle per room (a treemap: every cut is a straight interior wall).
Doorways join rooms along a random spanning tree of the rooms that share a wall (bathrooms stay
leaves, as bathrooms do), sometimes with one extra door for a loop.  Each room is furnished as
``procedural.furnish`` furnishes its type, with the floor on both sides of every doorway kept
free and what stands against a wall set so that a grid cell lies where the widest body gets
closest to it.  A house serves every robot shipped: on the 0.25 m grid the widest (TIAGo,
radius 0.30 m) can drive from every room to every other, and from that floor the shortest arm
(Stretch's 0.80 m) reaches every receptacle, faucet and object (an object laid out of its reach
is laid again on the reachable part of its receptacle, or left out).  The start pose is a free
cell of that connected floor.  One ``numpy`` Generator, millimetre rounding: the same seed
gives the same house byte for byte.
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import Dict, List, Optional, Tuple

import numpy as np

from . import builder
from .procedural import (GRID, WALL_T, Box2, IdMaker, _all_approachable, _footprint, _gap, _largest_component,
                         _put_on, _r, _snap, _wrap, furnish, room_specs)
from .scene import AgentStart, Episode, Room, Scene, Wall

MAX_ROBOT_R = 0.30    # TIAGo's base radius, the largest of robot_profiles/*.yaml
MIN_ARM_REACH = 0.80  # Stretch's arm, the shortest of robot_profiles/*.yaml
DOOR_W = 1.0          # doorway width: TIAGo's 0.6 m diameter with 0.2 m to spare either side
JAMB = 0.35           # least wall between a doorway and a room corner
DOOR_CLEAR = 1.0      # free floor kept on both sides of a doorway, m deep
MIN_HOUSE = 10.0      # least side of the house, m
MAX_ASPECT = 2.2      # longest / shortest side of a room
REACH = MIN_ARM_REACH - 0.05   # what the tasks need lies this close to driveable floor (5 cm spare)


def generate_house(seed: int, n_rooms: Optional[int] = None, attempts: int = 200) -> Scene:
    """A furnished house of ``n_rooms`` (3..6; drawn from the seed when None)."""
    rng = np.random.default_rng(seed)
    if n_rooms is None:
        n_rooms = int(rng.integers(3, 7))
    if not 3 <= n_rooms <= 6:
        raise ValueError(f"a house has 3 to 6 rooms, got {n_rooms}")
    types = _room_types(rng, n_rooms)
    for _ in range(attempts):
        scene = _try_house(rng, types, seed)
        if scene is not None:
            return scene
    raise RuntimeError(f"could not build a {n_rooms}-room house for seed {seed} in {attempts} attempts")


def room_at(scene: Scene, x: float, y: float) -> Optional[Room]:
    """The room whose (rectangular) outline holds (x, y): "the Mug in the kitchen"."""
    for room in scene.rooms:
        xs, ys = [q[0] for q in room.polygon], [q[1] for q in room.polygon]
        if min(xs) <= x <= max(xs) and min(ys) <= y <= max(ys):
            return room
    return None


def _room_types(rng, n: int) -> List[str]:
    if n == 3:
        return ["Kitchen", "LivingRoom", ("Bedroom", "Bathroom")[int(rng.integers(2))]]
    types = ["Kitchen", "LivingRoom", "Bedroom", "Bathroom"]
    for _ in range(n - 4):               # bigger houses gain bedrooms more than bathrooms, and
        extra = ("Bedroom", "Bedroom", "Bathroom")[int(rng.integers(3))]    # two bathrooms at most
        types.append("Bedroom" if extra == "Bathroom" and "Bathroom" in types[4:] else extra)
    return types


def _try_house(rng, types: List[str], seed: int) -> Optional[Scene]:
    for _ in range(100):                 # floor plans are cheap; furnishing is not
        layout = _layout(rng, types)
        if layout is not None:
            break
    else:
        return None
    W, D, rects = layout
    doors = _doors(rng, types, rects)
    if doors is None:
        return None
    walls, keep_out = _walls(W, D, rects, doors)
    new_id = IdMaker()
    recs, objects, solid = [], [], []
    for i, room_type in enumerate(types):
        x0, x1, y0, y1 = rects[i]
        inner = (x0 + WALL_T / 2, x1 - WALL_T / 2, y0 + WALL_T / 2, y1 - WALL_T / 2)
        for _ in range(20):
            counts = dict(new_id.counts)
            furnished = furnish(rng, room_type, inner, keep_out[i], new_id, MAX_ROBOT_R)
            if furnished is not None:
                break
            new_id.counts = counts                  # a failed try must not leave gaps in the ids
        else:
            return None
        recs += furnished[0]
        objects += furnished[1]
        solid += furnished[2]
    cells = _connected_floor(W, D, walls, solid, rects)
    if cells is None or not _all_approachable(recs, cells, REACH) or not _faucets_in_reach(recs, cells):
        return None
    objects = _lay_within_reach(rng, recs, objects, cells)
    x, y = cells[int(rng.integers(len(cells)))]
    yaw = _wrap(int(rng.integers(4)) * math.pi / 2)
    seen: Dict[str, int] = {}
    rooms = []
    for t, (x0, x1, y0, y1) in zip(types, rects):
        seen[t] = seen.get(t, 0) + 1
        rooms.append(Room(f"{t.lower()}_{seen[t] - 1}", t, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]))
    # A house has no single room type: the task generator names the room (Room.room_type).
    episode = Episode(id=f"procedural/House/seed{seed}")
    return Scene(rooms, walls, recs, objects, AgentStart(_r(x), _r(y), yaw, 30.0), episode)


# -- floor plan ---------------------------------------------------------------------------------
def _layout(rng, types: List[str]):
    """House size and one rectangle (xmin, xmax, ymin, ymax) per room, or None if a room came
    out too narrow or too small for its type."""
    specs = [room_specs()[t]["size"] for t in types]
    areas = np.array([rng.uniform(*w) * rng.uniform(*d) for w, d in specs])
    aspect = rng.uniform(1.0, 1.4)
    W = max(MIN_HOUSE, math.sqrt(areas.sum() * aspect))
    D = max(MIN_HOUSE, areas.sum() / W)
    if rng.random() < 0.5:
        W, D = D, W
    W, D = math.ceil(W / GRID) * GRID, math.ceil(D / GRID) * GRID
    caps = np.array([w[1] * d[1] for w, d in specs])
    areas = _fill(areas, caps, W * D)
    order = [int(i) for i in rng.permutation(len(types))]
    need = [min(min(s) for s in room_specs()[t]["size"]) for t in types]   # least side per type
    score, rects = _slice((0.0, W, 0.0, D), [(i, areas[i], need[i]) for i in order])
    if score > 1.0:
        return None
    return W, D, [rects[i] for i in range(len(types))]


def _fill(areas, caps, total, rounds=8):
    """Grow the areas to ``total``, in proportion but no room past its type's largest size (so
    a small house's extra floor goes to the living room, not the bathroom)."""
    a = areas.copy()
    for _ in range(rounds):
        short = total - a.sum()
        room = a < caps - 1e-9
        if short <= 1e-9 or not room.any():
            break
        a[room] += short * a[room] / a[room].sum()
        a = np.minimum(a, caps)
    return a * total / a.sum()       # all capped: everything grows alike


def _slice(rect: Box2, items) -> Tuple[float, Dict[int, Box2]]:
    """Treemap of ``items`` (room, area, least side) in their order: try every place and
    direction of the first cut, keep the plan whose worst room is least bad (badness <= 1: no
    side shorter than its type needs, no room longer than MAX_ASPECT times its width)."""
    x0, x1, y0, y1 = rect
    if len(items) == 1:
        short, long_ = sorted((x1 - x0, y1 - y0))
        bad = max(items[0][2] / short, long_ / short / MAX_ASPECT) if short > 0 else math.inf
        return bad, {items[0][0]: rect}
    total = sum(a for _, a, _ in items)
    best = (math.inf, {})
    for k in range(1, len(items)):
        frac = sum(a for _, a, _ in items[:k]) / total
        for across_x in (True, False):
            if across_x:
                cut = _snap(x0 + frac * (x1 - x0), GRID)
                halves = (x0, cut, y0, y1), (cut, x1, y0, y1)
            else:
                cut = _snap(y0 + frac * (y1 - y0), GRID)
                halves = (x0, x1, y0, cut), (x0, x1, cut, y1)
            s1, r1 = _slice(halves[0], items[:k])
            if s1 >= best[0]:
                continue
            s2, r2 = _slice(halves[1], items[k:])
            if max(s1, s2) < best[0]:
                best = (max(s1, s2), {**r1, **r2})
    return best


def _shared(a: Box2, b: Box2):
    """The wall two rooms share as (axis, position, lo, hi): axis 'x' = a wall at x = position
    running from y = lo to hi; None if they share less than a doorway needs."""
    need = DOOR_W + 2 * JAMB + GRID          # room for a doorway centred on a grid line
    for axis, (p0, p1, q0, q1), (r0, r1, s0, s1) in (("x", a, b), ("y", a[2:] + a[:2], b[2:] + b[:2])):
        lo, hi = max(q0, s0), min(q1, s1)
        if hi - lo >= need and (abs(p1 - r0) < 1e-6 or abs(r1 - p0) < 1e-6):
            return axis, (p1 if abs(p1 - r0) < 1e-6 else p0), lo, hi
    return None


def _doors(rng, types, rects):
    """Doorways as {(i, j): (axis, position, centre)}: a random spanning tree grown from the
    living room that never passes through a bathroom, plus sometimes one extra door."""
    n = len(rects)
    edges = {(i, j): s for i in range(n) for j in range(i + 1, n) if (s := _shared(rects[i], rects[j]))}
    tree, chosen = {types.index("LivingRoom")}, []
    while len(tree) < n:
        frontier = [e for e in edges if (e[0] in tree) != (e[1] in tree)]
        through = [e for e in frontier if types[e[0] if e[0] in tree else e[1]] != "Bathroom"]
        pool = through or frontier
        if not pool:
            return None                               # some room shares no wall wide enough
        e = pool[int(rng.integers(len(pool)))]
        chosen.append(e)
        tree |= set(e)
    spare = [e for e in edges if e not in chosen and "Bathroom" not in (types[e[0]], types[e[1]])]
    if spare and rng.random() < 0.5:
        chosen.append(spare[int(rng.integers(len(spare)))])
    doors = {}
    for e in sorted(chosen):
        axis, pos, lo, hi = edges[e]
        a, b = lo + JAMB + DOOR_W / 2, hi - JAMB - DOOR_W / 2
        doors[e] = (axis, pos, _snap(rng.uniform(a, b), GRID, a, b))
    return doors


def _walls(W, D, rects, doors):
    """Walls (each room edge on the outline; one per pair of rooms sharing an edge, with its
    doorway) and, per room, the boxes of floor kept free in front of its doorways."""
    walls: List[Wall] = []
    keep: List[List[Box2]] = [[] for _ in rects]
    for x0, x1, y0, y1 in rects:
        for axis, pos, lo, hi in (("y", y0, x0, x1), ("y", y1, x0, x1), ("x", x0, y0, y1), ("x", x1, y0, y1)):
            if abs(pos) < 1e-6 or abs(pos - (W if axis == "x" else D)) < 1e-6:
                walls.append(_wall(axis, pos, lo, hi))
    for i in range(len(rects)):
        for j in range(i + 1, len(rects)):
            s = _touching(rects[i], rects[j])
            if s is None:
                continue
            axis, pos, lo, hi = s
            door = doors.get((i, j))
            w = _wall(axis, pos, lo, hi)
            if door is not None:
                c = door[2]
                w.doorways = [(_r(c - DOOR_W / 2 - lo), DOOR_W)]
                for k in (i, j):
                    keep[k].append(_door_keep(axis, pos, c, rects[k]))
            walls.append(w)
    return walls, keep


def _touching(a: Box2, b: Box2):
    """Like _shared, for any length of common wall (walls without a doorway)."""
    for axis, (p0, p1, q0, q1), (r0, r1, s0, s1) in (("x", a, b), ("y", a[2:] + a[:2], b[2:] + b[:2])):
        lo, hi = max(q0, s0), min(q1, s1)
        if hi - lo > 1e-6 and (abs(p1 - r0) < 1e-6 or abs(r1 - p0) < 1e-6):
            return axis, (p1 if abs(p1 - r0) < 1e-6 else p0), lo, hi
    return None


def _wall(axis, pos, lo, hi) -> Wall:
    return Wall(pos, lo, pos, hi) if axis == "x" else Wall(lo, pos, hi, pos)


def _door_keep(axis, pos, c, rect: Box2) -> Box2:
    """Floor DOOR_CLEAR deep on ``rect``'s side of a doorway, a little wider than the doorway."""
    half = DOOR_W / 2 + 0.15
    x0, x1, y0, y1 = rect
    centre = ((x0 + x1) / 2) if axis == "x" else ((y0 + y1) / 2)
    face = pos + WALL_T / 2 if centre > pos else pos - WALL_T / 2
    depth = (face, face + DOOR_CLEAR) if centre > pos else (face - DOOR_CLEAR, face)
    return (*depth, c - half, c + half) if axis == "x" else (c - half, c + half, *depth)


# -- the shortest arm ---------------------------------------------------------------------------
def _object_box(cls: str, x: float, y: float, yaw: float) -> Box2:
    sx, sy, _ = builder.object_spec(cls)["size"]
    return _footprint(x, y, yaw, sx, sy)


def _faucets_in_reach(recs, cells: np.ndarray) -> bool:
    """Every sink's faucet (builder._add_faucet: on the back rim) within REACH of the floor."""
    fx, fy, _ = builder.classes()["parts"]["Faucet"]["size"]
    for r in recs:
        if r.cls == "SinkBasin":
            x, y = builder.local_to_map(r, -builder.recep_size(r)[0] / 2 + builder.RIM_T / 2, 0.0)
            if _gap(cells, _footprint(x, y, r.yaw, fx, fy)) > REACH:
                return False
    return True


def _lay_within_reach(rng, recs, objects, cells: np.ndarray) -> list:
    """The objects, each one that lies beyond REACH of the floor laid again on the reachable part of
    its receptacle (the middle of a bed, the back of a deep counter are not), or left out if
    none is free.  Ids stay: a left-out object leaves a gap in its class's count."""
    by_id = {r.id: r for r in recs}
    kept = []
    for k, o in enumerate(objects):
        if o.parent is None or _gap(cells, _object_box(o.cls, o.x, o.y, o.yaw)) <= REACH:
            kept.append(o)
            continue
        others = kept + objects[k + 1:]
        moved = _put_on(rng, o.cls, by_id[o.parent], others, recs, tries=60,
                        where=lambda x, y, yaw, c=o.cls: _gap(cells, _object_box(c, x, y, yaw)) <= REACH)
        if moved is not None:
            kept.append(replace(o, x=moved.x, y=moved.y, z=moved.z, yaw=moved.yaw))
    return kept


# -- the robot's grid ---------------------------------------------------------------------------
def wall_boxes(walls: List[Wall]) -> List[Box2]:
    """Floor footprints of the wall pieces a robot can hit (lintels over doorways excluded)."""
    out = []
    for w in walls:
        for (cx, cy, cz), (hx, hy, hz) in builder._wall_panels(w):
            if cz - hz < 0.5:
                out.append((cx - hx, cx + hx, cy - hy, cy + hy))
    return out


def free_grid(W, D, boxes: List[Box2], radius: float):
    """Grid cell centres (multiples of GRID inside the house) and which of them a robot of
    ``radius`` can stand on, 2 cm clear of every box."""
    xs, ys = GRID * np.arange(1, round(W / GRID)), GRID * np.arange(1, round(D / GRID))
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    free = np.ones(gx.shape, dtype=bool)
    for x0, x1, y0, y1 in boxes:
        dx = np.maximum(np.maximum(x0 - gx, gx - x1), 0.0)
        dy = np.maximum(np.maximum(y0 - gy, gy - y1), 0.0)
        free &= np.hypot(dx, dy) >= radius + 0.02
    return gx, gy, free


def _connected_floor(W, D, walls, solid, rects, radius: float = MAX_ROBOT_R):
    """Cells of the largest 4-connected free region, (N, 2), if it reaches into every room."""
    gx, gy, free = free_grid(W, D, wall_boxes(walls) + solid, radius)
    region = _largest_component(free)
    for x0, x1, y0, y1 in rects:
        if not np.any(region & (gx > x0) & (gx < x1) & (gy > y0) & (gy < y1)):
            return None
    return np.stack([gx[region], gy[region]], axis=1)
