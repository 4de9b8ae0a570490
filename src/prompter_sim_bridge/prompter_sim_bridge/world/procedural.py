"""Seeded single rooms of the four ALFRED room types: the scene source that needs no dataset.

``generate_room(seed, room_type)`` furnishes a rectangular room (``data/rooms.json``):
receptacles against the walls facing inwards, each with free floor in front of it (door swing
and standing room), a few free-standing ones, appliances on counters, and pickupable objects
only where the vocabulary allows them (closed containers get some).  The start pose lies on the
0.25 m grid, on the largest connected patch of free floor, from which every receptacle can be
approached.  Everything comes from one ``numpy`` Generator and is rounded to millimetres, so
the same seed gives the same scene byte for byte.

``furnish`` does the furnishing inside any floor box, leaving given keep-out boxes free:
``house.py`` uses it for each room of a multi-room house.  Episodes and expert plans are filled
into ``Scene.episode`` by a task generator.
"""
from __future__ import annotations

import json
import math
from functools import lru_cache
from pathlib import Path
from typing import List, Optional, Tuple

import numpy as np

from prompter_common import vocabulary as V

from . import builder
from .scene import AgentStart, Episode, Receptacle, Room, Scene, SceneObject, Wall

ROOM_TYPES = ("Kitchen", "LivingRoom", "Bedroom", "Bathroom")
GRID = 0.25          # ALFRED's agent grid; room sizes and start poses snap to it
WALL_T = 0.1
FRONT_CLEAR = 0.7    # free floor kept in front of every receptacle, m
ROBOT_R = 0.2        # radius the generator keeps the start area free for (alfred_agent's)
APPLIANCE_SET_BACK = 0.25   # a counter appliance's front at most this far behind the counter's (houses)

Box2 = Tuple[float, float, float, float]   # xmin, xmax, ymin, ymax


@lru_cache(maxsize=1)
def room_specs() -> dict:
    return json.loads((Path(__file__).parent / "data" / "rooms.json").read_text())


def generate_room(seed: int, room_type: Optional[str] = None, attempts: int = 50) -> Scene:
    """A furnished room; raises ValueError for an unknown room type."""
    rng = np.random.default_rng(seed)
    if room_type is None:
        room_type = ROOM_TYPES[int(rng.integers(len(ROOM_TYPES)))]
    if room_type not in ROOM_TYPES:
        raise ValueError(f"unknown room type {room_type!r}; known: {', '.join(ROOM_TYPES)}")
    for _ in range(attempts):
        scene = _try_room(rng, room_type, seed)
        if scene is not None:
            return scene
    raise RuntimeError(f"could not furnish a {room_type} for seed {seed} in {attempts} attempts")


def _try_room(rng, room_type: str, seed: int) -> Optional[Scene]:
    spec = room_specs()[room_type]
    (w0, w1), (d0, d1) = spec["size"]
    W = _snap(rng.uniform(w0, w1), GRID)
    D = _snap(rng.uniform(d0, d1), GRID)
    room = Room("room_0", room_type, [(0.0, 0.0), (W, 0.0), (W, D), (0.0, D)])
    walls = [Wall(0.0, 0.0, W, 0.0), Wall(W, 0.0, W, D), Wall(W, D, 0.0, D), Wall(0.0, D, 0.0, 0.0)]
    inner = (WALL_T / 2, W - WALL_T / 2, WALL_T / 2, D - WALL_T / 2)
    furnished = furnish(rng, room_type, inner, [], IdMaker())
    if furnished is None:
        return None
    recs, objects, solid = furnished
    start = _start_pose(rng, W, D, solid)
    if start is None or not _all_approachable(recs, start[1]):
        return None
    (sx, sy, syaw), _ = start
    episode = Episode(id=f"procedural/{room_type}/seed{seed}", room_type=room_type)
    return Scene([room], walls, recs, objects, AgentStart(sx, sy, syaw, 30.0), episode)


class IdMaker:
    """Scene ids ``Cls_k``, counted per class; shared by the rooms of a house so ids stay unique."""

    def __init__(self):
        self.counts = {}

    def __call__(self, cls: str) -> str:
        self.counts[cls] = self.counts.get(cls, 0) + 1
        return f"{cls}_{self.counts[cls] - 1}"


def furnish(rng, room_type: str, inner: Box2, keep_out: List[Box2], new_id: IdMaker,
            body_r: Optional[float] = None):
    """Receptacles and objects of ``room_type`` inside the floor box ``inner``, leaving the
    ``keep_out`` boxes (floor in front of doorways) free.  With ``body_r``, what stands against a
    wall stands out from it just so far that a grid cell lies where a body of that radius gets
    closest (``_fronts_on_grid``).  Returns (receptacles, objects, solid footprints), or None when
    a required receptacle did not fit (the caller tries again)."""
    spec = room_specs()[room_type]
    recs: List[Receptacle] = []
    solid: List[Box2] = []               # footprints that block the floor
    keep: List[Box2] = list(keep_out)    # free floor in front of receptacles and doorways
    for cls, lo, hi in spec["wall"]:
        for k in range(int(rng.integers(lo, hi + 1))):
            placed = _place_against_wall(rng, cls, inner, solid, keep, body_r)
            if placed is None:
                if k < lo:
                    return None             # a required receptacle did not fit: try another layout
                break
            x, y, yaw, z = placed
            recs.append(Receptacle(new_id(cls), cls, x, y, _r(yaw), z))
    for cls, lo, hi in spec["centre"]:
        for _ in range(int(rng.integers(lo, hi + 1))):
            placed = _place_free(rng, builder.recep_spec(cls)["size"], inner, solid, keep, margin=0.75)
            if placed is not None:
                x, y, yaw = placed
                recs.append(Receptacle(new_id(cls), cls, x, y, _r(yaw)))
    counters = [r for r in recs if r.cls == "CounterTop"]
    for cls, lo, hi in spec["counter"]:
        for k in range(int(rng.integers(lo, hi + 1))):
            r = _place_on_counter(rng, cls, counters, recs, reach_front=body_r is not None)
            if r is None:
                if k < lo:
                    return None
                break
            r.id = new_id(cls)
            recs.append(r)
    objects: List[SceneObject] = []
    for cls, prob, where in spec["fixed"]:
        if rng.random() >= prob:
            continue
        if where == "floor":
            size = builder.object_spec(cls)["size"]
            placed = _place_free(rng, size, inner, solid, keep, margin=0.3)
            if placed:
                x, y, _yaw = placed
                objects.append(SceneObject(new_id(cls), cls, x, y, _r(builder.object_half_height(cls))))
        else:
            hosts = [r for r in recs if r.cls == where]
            if hosts:
                o = _put_on(rng, cls, hosts[int(rng.integers(len(hosts)))], objects, recs)
                if o is not None:
                    o.id = new_id(cls)
                    objects.append(o)
    _add_objects(rng, spec, recs, objects, new_id)
    return recs, objects, solid


# -- receptacles ------------------------------------------------------------------------------
def _place_against_wall(rng, cls, inner, solid, keep, body_r=None, tries=60):
    spec = builder.recep_spec(cls)
    sx, sy, _ = spec["size"]
    xmin, xmax, ymin, ymax = inner
    wall_mounted = spec.get("mount") == "wall"
    clear = max(FRONT_CLEAR, sy + 0.1) if spec.get("open") == "hinge" else FRONT_CLEAR
    for _ in range(tries):
        side = int(rng.integers(4))
        # (outward-facing wall) -> yaw of the front, which faces into the room
        if side == 0:
            yaw, along = math.pi / 2, (xmin + sy / 2, xmax - sy / 2)
        elif side == 1:
            yaw, along = math.pi, (ymin + sy / 2, ymax - sy / 2)
        elif side == 2:
            yaw, along = -math.pi / 2, (xmin + sy / 2, xmax - sy / 2)
        else:
            yaw, along = 0.0, (ymin + sy / 2, ymax - sy / 2)
        if along[1] < along[0]:
            continue
        t = _snap(rng.uniform(*along), 0.05, lo=along[0], hi=along[1])
        off = sx / 2 + 0.005
        if body_r is not None and not wall_mounted:
            wall, inward = {0: (ymin, 1), 1: (xmax, -1), 2: (ymax, -1), 3: (xmin, 1)}[side]
            off = sx / 2 + _fronts_on_grid(wall, inward, sx, body_r)
        x, y = {0: (t, ymin + off), 1: (xmax - off, t), 2: (t, ymax - off), 3: (xmin + off, t)}[side]
        fp = _footprint(x, y, yaw, sx, sy)
        # The floor kept free in front; for a body, wide enough that a grid cell in it has the
        # body's clearance either side (a hanger 0.2 m wide between a toilet and a cabinet is
        # otherwise within reach of no cell TIAGo stands on).
        wide = sy if body_r is None else max(sy, 2 * (body_r + 0.02) + GRID)
        front = _footprint(x + math.cos(yaw) * (sx + clear) / 2, y + math.sin(yaw) * (sx + clear) / 2,
                           yaw, clear, wide)
        if any(_overlap(fp, b) for b in solid + keep) or any(_overlap(front, b) for b in solid):
            continue
        if not _inside(front, inner):
            continue
        solid.append(fp)
        keep.append(front)
        z = spec.get("mount_z", 0.0) if wall_mounted else 0.0
        return _r(x), _r(y), yaw, z
    return None


def _fronts_on_grid(wall: float, inward: int, depth: float, body_r: float) -> float:
    """The gap to leave between a wall's face (at ``wall``; the room lies towards ``inward``) and a
    piece ``depth`` deep, so that a grid line lies just as far before the piece's front as a
    body of ``body_r`` must keep (2 cm, as the free cells keep).  The robot moves on the 0.25 m
    grid: flush against the wall, the nearest cell it can stand on may lie up to a step further
    off, and a short arm (Stretch's 0.80 m) then misses the back of a counter or a sink's faucet
    that it reaches from the cell before.  The gap is 3 mm to 0.253 m."""
    clear = body_r + 0.02
    front = wall + inward * (0.005 + depth)           # flush (5 mm off the wall)
    k = (front + inward * clear) / GRID
    line = GRID * (math.ceil(k - 1e-9) if inward > 0 else math.floor(k + 1e-9))
    return abs(line - inward * (clear + 0.002) - wall) - depth    # 2 mm spare for mm rounding


def _place_free(rng, size, inner, solid, keep, margin, tries=60):
    """A free-standing footprint with ``margin`` of free floor all round."""
    sx, sy = size[0], size[1]
    xmin, xmax, ymin, ymax = inner
    for _ in range(tries):
        yaw = (0.0, math.pi / 2)[int(rng.integers(2))]
        hx, hy = (sx / 2, sy / 2) if yaw == 0.0 else (sy / 2, sx / 2)
        lo_x, hi_x, lo_y, hi_y = xmin + hx + margin, xmax - hx - margin, ymin + hy + margin, ymax - hy - margin
        if hi_x < lo_x or hi_y < lo_y:
            return None
        x, y = _snap(rng.uniform(lo_x, hi_x), 0.05, lo_x, hi_x), _snap(rng.uniform(lo_y, hi_y), 0.05, lo_y, hi_y)
        fp = (x - hx, x + hx, y - hy, y + hy)
        grown = (fp[0] - margin, fp[1] + margin, fp[2] - margin, fp[3] + margin)
        if any(_overlap(grown, b) for b in solid) or any(_overlap(fp, b) for b in keep):
            continue
        solid.append(fp)
        return _r(x), _r(y), yaw
    return None


def _place_on_counter(rng, cls, counters, recs, reach_front=False, tries=20):
    """An appliance on a counter, its back flush with the counter's back, clear of the others
    (with ``reach_front``, a shallow one stands forward, its front APPLIANCE_SET_BACK behind the
    counter's: a toaster at the back of a deep counter is beyond a short arm)."""
    sx, sy, _ = builder.recep_spec(cls)["size"]
    for _ in range(tries if counters else 0):
        c = counters[int(rng.integers(len(counters)))]
        csx, csy, csz = builder.recep_size(c)
        if csy < sy:
            continue
        v = _snap(rng.uniform(-csy / 2 + sy / 2, csy / 2 - sy / 2), 0.05, -csy / 2 + sy / 2, csy / 2 - sy / 2)
        taken = [q for q in recs if q.parent == c.id]
        if any(abs(_local_v(c, q) - v) < (sy + builder.recep_size(q)[1]) / 2 + 0.05 for q in taken):
            continue
        u = -csx / 2 + sx / 2 + 0.01
        if reach_front:
            u = max(u, csx / 2 - APPLIANCE_SET_BACK - sx / 2)
        x, y = builder.local_to_map(c, u, v)
        return Receptacle("", cls, _r(x), _r(y), c.yaw, _r(c.z + csz), parent=c.id)
    return None


# -- objects ----------------------------------------------------------------------------------
def _add_objects(rng, spec, recs, objects, new_id):
    pool = [c for c in spec["objects"] if c in V.PICKUPABLE and any(_allowed(c, r.cls) for r in recs)]
    # Hide something in most closed containers first, so search has to open things.
    for r in recs:
        if r.cls in V.OPENABLE and rng.random() < 0.6:
            inside = [c for c in pool if _allowed(c, r.cls)]
            if inside:
                o = _put_on(rng, inside[int(rng.integers(len(inside)))], r, objects, recs)
                if o is not None:
                    o.id = new_id(o.cls)
                    objects.append(o)
    lo, hi = spec["n_objects"]
    for _ in range(int(rng.integers(lo, hi + 1))):
        cls = pool[int(rng.integers(len(pool)))]
        hosts = [r for r in recs if _allowed(cls, r.cls)]
        o = _put_on(rng, cls, hosts[int(rng.integers(len(hosts)))], objects, recs)
        if o is not None:
            o.id = new_id(cls)
            objects.append(o)


def _put_on(rng, cls, r: Receptacle, objects, recs, tries=25, where=None) -> Optional[SceneObject]:
    """A random free spot on/in ``r`` for ``cls``, clear of what already rests there (and, given
    ``where(x, y, yaw)``, one it accepts)."""
    s = builder.surface(r)
    sx, sy, _ = builder.object_spec(cls)["size"]
    rad = max(sx, sy) / 2
    if rad > min(s.hx, s.hy) + 0.005:          # does not fit in (a plate in a microwave)
        return None
    taken = [(o.x, o.y, builder.object_radius(o.cls)) for o in objects if o.parent == r.id]
    taken += [(q.x, q.y, math.hypot(*builder.recep_size(q)[:2]) / 2) for q in recs if q.parent == r.id]
    for _ in range(tries):
        u = s.cx + rng.uniform(-1, 1) * max(s.hx - rad, 0.0)
        v = rng.uniform(-1, 1) * max(s.hy - rad, 0.0)
        x, y = builder.local_to_map(r, u, v)
        if all(math.hypot(x - ox, y - oy) >= rad + orad + 0.01 for ox, oy, orad in taken):
            yaw = _r(r.yaw + (0.0, math.pi / 2)[int(rng.integers(2))])
            if where is not None and not where(_r(x), _r(y), _wrap(yaw)):
                continue
            return SceneObject("", cls, _r(x), _r(y), _r(s.z + builder.object_half_height(cls)), _wrap(yaw), parent=r.id)
    return None


# -- start pose and reachability ---------------------------------------------------------------
def _start_pose(rng, W, D, solid):
    """A random free 0.25 m grid cell in the largest 4-connected free region, and that region."""
    nx, ny = int(round(W / GRID)) - 1, int(round(D / GRID)) - 1
    xs, ys = GRID * np.arange(1, nx + 1), GRID * np.arange(1, ny + 1)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    free = (gx - ROBOT_R >= WALL_T / 2) & (gx + ROBOT_R <= W - WALL_T / 2) & \
           (gy - ROBOT_R >= WALL_T / 2) & (gy + ROBOT_R <= D - WALL_T / 2)
    for x0, x1, y0, y1 in solid:   # distance from a cell to each footprint box
        dx = np.maximum(np.maximum(x0 - gx, gx - x1), 0.0)
        dy = np.maximum(np.maximum(y0 - gy, gy - y1), 0.0)
        free &= np.hypot(dx, dy) >= ROBOT_R + 0.02
    region = _largest_component(free)
    cells = np.argwhere(region)
    if len(cells) == 0:
        return None
    i, j = cells[int(rng.integers(len(cells)))]
    yaw = _r(int(rng.integers(4)) * math.pi / 2)
    return (float(xs[i]), float(ys[j]), _wrap(yaw)), np.stack([gx[region], gy[region]], axis=1)


def _largest_component(free: np.ndarray) -> np.ndarray:
    label = np.zeros(free.shape, dtype=np.int32)
    best, best_n, n = 0, 0, 0
    for seed in map(tuple, np.argwhere(free)):
        if label[seed]:
            continue
        n += 1
        stack, count = [seed], 0
        label[seed] = n
        while stack:
            i, j = stack.pop()
            count += 1
            for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
                if 0 <= a < free.shape[0] and 0 <= b < free.shape[1] and free[a, b] and not label[a, b]:
                    label[a, b] = n
                    stack.append((a, b))
        if count > best_n:
            best, best_n = n, count
    return label == best if best else np.zeros_like(free)


def _all_approachable(recs, cells: np.ndarray, reach: float = 1.0) -> bool:
    """Every receptacle has a reachable cell within ``reach`` of its footprint (with room to spare
    below the 1.5 m arm)."""
    for r in recs:
        sx, sy, _ = builder.recep_size(r)
        if _gap(cells, _footprint(r.x, r.y, r.yaw, sx, sy)) > reach:
            return False
    return True


def _gap(cells: np.ndarray, box: Box2) -> float:
    """Horizontal distance from the nearest of ``cells`` (N, 2) to a box."""
    x0, x1, y0, y1 = box
    dx = np.maximum(np.maximum(x0 - cells[:, 0], cells[:, 0] - x1), 0.0)
    dy = np.maximum(np.maximum(y0 - cells[:, 1], cells[:, 1] - y1), 0.0)
    return float(np.min(np.hypot(dx, dy)))


# -- small helpers ----------------------------------------------------------------------------
def _footprint(x, y, yaw, sx, sy) -> Box2:
    c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
    hx, hy = (c * sx + s * sy) / 2, (s * sx + c * sy) / 2
    return (x - hx, x + hx, y - hy, y + hy)


def _overlap(a: Box2, b: Box2) -> bool:
    return a[0] < b[1] - 1e-9 and b[0] < a[1] - 1e-9 and a[2] < b[3] - 1e-9 and b[2] < a[3] - 1e-9


def _inside(a: Box2, box: Box2) -> bool:
    return a[0] >= box[0] - 1e-9 and a[1] <= box[1] + 1e-9 and a[2] >= box[2] - 1e-9 and a[3] <= box[3] + 1e-9


def _local_v(c: Receptacle, q: Receptacle) -> float:
    return -math.sin(c.yaw) * (q.x - c.x) + math.cos(c.yaw) * (q.y - c.y)


def _allowed(obj_cls, recep_cls) -> bool:
    try:
        return V.can_place(obj_cls, recep_cls, generator=True)   # ALFRED's generator's table
    except V.UnknownClassError:
        return False




def _snap(v, step, lo=None, hi=None):
    s = round(v / step) * step
    if lo is not None and s < lo - 1e-9:
        s += step
    if hi is not None and s > hi + 1e-9:
        s -= step
    return round(s, 4)


def _r(v) -> float:
    return round(float(v), 4)


def _wrap(a) -> float:
    return _r(math.remainder(a, 2 * math.pi))
