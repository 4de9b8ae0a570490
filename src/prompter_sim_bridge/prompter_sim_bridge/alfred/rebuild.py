"""One ALFRED trajectory -> a :class:`Scene` in the map frame.

ALFRED ships no furniture geometry, only where things are: receptacle ids (``Class|x|y|z``,
from the floor plan's openable file and the expert's actions), pickupable poses, and the grid the
agent could stand on.  So each receptacle gets its class's primitive at its id's position, with
its top at the height its objects rest at, its front towards the agent ALFRED opens it from
(else the nearest free floor), and its footprint grown over the objects it carries and then cut
back until it keeps a robot radius clear of every free cell (the expert walked there).  The
expert's own actions are measurements too: its doors swing clear of where it stood (doors.py)
and what it touched was in its view (sightlines.py).  Floor that ALFRED cannot reach and no
receptacle covers becomes solid blocks, so the house blocks every robot where ALFRED's blocked
it; a block's face beside free floor lies where the grid says the unknown furniture's edge must
(blocks.py).  Ids are ALFRED's own objectIds, so a plan's ids name scene ids directly.
"""
from __future__ import annotations

import math
from decimal import ROUND_HALF_UP, Decimal
from typing import Dict, List, Tuple

import numpy as np

from prompter_common import vocabulary as V

from ..world import builder, placement
from ..world.scene import AgentStart, Episode, Receptacle, Scene, SceneObject
from ..world.world import NAVIGATION_ACTIONS
from . import doors, frames, poses, sightlines
from .blocks import CLEAR
from .data import AlfredRoot, FloorPlan, bare_trajectory, error, expert_poses, parse_id
from .items import SHAPE, Item, clip, dims, gap, sliver
from .shell import shell

SINK_DEPTH = 0.12          # an empty sink's basin below the counter top, m
SINK_MAX = 0.15            # the deepest a sink's floor lies below its rim, m
SLAB = 0.05                # thickness of a surface that has drawers or cabinets under it, m
CONTAINERS = ("Drawer", "Cabinet", "Fridge", "Microwave", "Safe")
LAMPS = ("DeskLamp", "FloorLamp")
INNER = ("Drawer", "Cabinet", "Shelf")   # parts of the furniture they stand in
BESIDE = ("GarbageCan", "Fridge")   # stand on the floor beside counters and tables, never under them
BESIDE_CLEAR = 0.15        # a surface keeps this far from their id points, m
ONTO = 0.4                 # an object this close to its surface's built part is moved onto it, m
FOOT = 0.2                 # a counter's id this near the floor marks its foot, m
MIN_INSIDE = 0.1           # a drawer or cabinet keeps at least this much height under a top, m
ABOVE = 0.8                # an object this far above a piece of furniture's usual top is not on it, m
                           # (a toilet's tank stands 0.6 m above its seat)
LOW = 0.15                 # an object this far below a surface's highest ones is not on that surface, m
# How far from its id's point a receptacle may carry objects, m (a counter runs along a wall).
EXTENT = {"CounterTop": 2.2, "DiningTable": 1.1, "Bed": 1.3, "Sofa": 1.2, "Desk": 1.0, "Dresser": 0.9,
          "TVStand": 0.9, "CoffeeTable": 0.8, "Shelf": 0.6, "Fridge": 0.55, "Cabinet": 0.5, "Drawer": 0.4,
          "SinkBasin": 0.45, "BathtubBasin": 0.8, "Microwave": 0.35, "Safe": 0.35}


def object_id(cls: str, pos: dict) -> str:
    """THOR's id format, as Unity's Mono prints it: 15 significant digits, then two decimals rounded
    half away from zero, a sign unless the value is exactly zero.  (Matches 86% of the pickups'
    ids in ALFRED's plans; the rest name the object where the floor plan first had it.)"""
    def f(v):
        d = Decimal(f"{abs(v):.15g}").quantize(Decimal("0.01"), ROUND_HALF_UP)
        return ("+" if v > 0 else "-" if v < 0 else "") + f"{d:05.2f}"
    return f"{cls}|{f(pos['x'])}|{f(pos['y'])}|{f(pos['z'])}"


def rebuild(root: AlfredRoot, task: str, repeat_idx: int, episode_id: str = "") -> Scene:
    path = root.traj_path(task)
    traj = root.traj(path)
    anns = traj["turk_annotations"]["anns"]
    if not 0 <= repeat_idx < len(anns):
        raise error(f"{path}: repeat_idx {repeat_idx} out of range (it has {len(anns)} annotations)")
    return scene_of(traj, root.floor_plan(traj["scene"]["floor_plan"]), anns[repeat_idx], episode_id)


def rebuild_floor_plan(root: AlfredRoot, name: str) -> Scene:
    """The floor plan before any trajectory places objects in it: its receptacles, its walls and
    fillers, no objects (what ``prompter-sim-check-floorplans`` checks)."""
    fp = root.floor_plan(name)
    return scene_of(bare_trajectory(fp), fp, {}, f"{name}:bare")


def scene_of(traj: dict, fp: FloorPlan, ann: dict, episode_id: str) -> Scene:
    free = np.array([(i * frames.GRID, j * frames.GRID) for i, j in sorted(fp.free)])
    objects = _objects(traj)
    items, lamps = _receptacles(traj, fp, free)
    _assign(objects, items, traj)
    for it in items.values():
        _size(it, free, items)
    legs = [leg for leg in (poses.leg_ahead(it, free) for it in items.values()) if leg is not None]
    items.update((leg.id, leg) for leg in legs)
    recs = [_shape(it, items) for it in items.values()]
    _under_tops(recs)
    _sink_into_counters(recs, items)
    _onto_counters(recs)
    doors.split_twins(recs)
    doors.split_level_shelves(recs)
    doors.clear_doors(recs, traj, CLEAR, fp.openable)
    lines = sightlines.clear(recs, objects, traj)
    _rest(objects, items, recs, free)
    sightlines.open_up(recs, objects, traj)
    walls, rooms = shell(fp, free, recs, objects + lamps, traj["scene"]["floor_plan"], lines)
    _initial_states(traj, recs, objects + lamps)
    init = traj["scene"]["init_action"]
    ax, ay, _ = frames.thor_to_map(init["x"], 0.0, init["z"])
    pp = traj["pddl_params"]
    ep = Episode(id=episode_id, task_type=traj["task_type"], instruction=ann.get("task_desc", "").strip(),
                 high_descs=[h.strip() for h in ann.get("high_descs", [])], room_type=rooms[0].room_type,
                 object=pp["object_target"], parent=pp["parent_target"], mrecep=pp["mrecep_target"],
                 toggle=pp["toggle_target"], sliced=bool(pp["object_sliced"]),
                 expert_len=len(traj["plan"]["low_actions"]), expert_poses=_interaction_poses(traj))
    return Scene(rooms=rooms, walls=walls, receptacles=recs, objects=objects + lamps,
                 agent=AgentStart(ax, ay, frames.thor_yaw_to_map(init["rotation"]), float(init["horizon"])),
                 episode=ep)


# -- what is where ---------------------------------------------------------------------------
def _objects(traj) -> List[SceneObject]:
    out, seen = [], set()
    for o in traj["scene"]["object_poses"]:
        cls = o["objectName"].split("_")[0]
        oid = object_id(cls, o["position"])
        while oid in seen:                      # two copies rounding to one id: keep both
            oid += "'"
        seen.add(oid)
        x, y, h = frames.thor_to_map(o["position"]["x"], o["position"]["y"], o["position"]["z"])
        yaw = frames.thor_yaw_to_map(o.get("rotation", {}).get("y", 0.0))
        # z is the primitive's centre; THOR's y is (near) the object's bottom until _rest settles it.
        out.append(SceneObject(oid, cls, x, y, h + builder.object_half_height(cls), yaw))
    return out


def _receptacles(traj, fp: FloorPlan, free) -> Tuple[Dict[str, Item], List[SceneObject]]:
    ids = set(fp.openable) | set(fp.fixed_ids)
    for a in traj["plan"]["low_actions"]:
        ids.update(v for k, v in a["api_action"].items() if k in ("objectId", "receptacleObjectId"))
    items, lamps = {}, []
    for oid in sorted(ids):
        cls, (x, y, h) = parse_id(oid)
        if cls in LAMPS:
            lamps.append(SceneObject(oid, cls, x, y, h + builder.object_half_height(cls)))
        elif cls in V.RECEPTACLES and cls not in V.MOVABLE_RECEPTACLES and "Sliced" not in oid:
            pose = fp.openable.get(oid)
            at = None if pose is None else frames.thor_to_map(float(pose[0]), 0.0, float(pose[1]))[:2] + \
                (frames.thor_yaw_to_map(float(pose[2])), float(pose[3]))
            items[oid] = Item(oid, cls, x, y, h, _front(x, y, free, pose), pose=at)
    return items, lamps


def _front(x, y, free, pose) -> float:
    """Yaw of the side a robot uses.  Where ALFRED records the pose it opens a receptacle from, the
    front faces that agent (it looks straight at the door); otherwise the side facing the nearest
    free floor (ALFRED rooms are axis-aligned)."""
    if pose is not None:
        return math.remainder(frames.thor_yaw_to_map(pose[2]) + math.pi, 2 * math.pi)
    best, yaw = math.inf, 0.0
    for k in range(4):
        ux, uy = round(math.cos(k * math.pi / 2)), round(math.sin(k * math.pi / 2))
        along = (free[:, 0] - x) * ux + (free[:, 1] - y) * uy
        across = np.abs((free[:, 0] - x) * uy - (free[:, 1] - y) * ux)
        ok = (along > 0) & (across < 0.4)
        d = along[ok].min() if ok.any() else math.inf
        if d < best:
            best, yaw = d, k * math.pi / 2
    return math.remainder(yaw, 2 * math.pi)


def _assign(objects: List[SceneObject], items: Dict[str, Item], traj) -> None:
    """Each object goes to the nearest receptacle that may hold it and reaches that far; what the
    expert picks up right after opening a container was in it."""
    opened, forced, moved = None, {}, set()
    for a in traj["plan"]["low_actions"]:
        act = a["api_action"]
        if act["action"] == "OpenObject":
            opened = act.get("objectId")
        elif act["action"] == "PickupObject":
            oid = act.get("objectId")
            if opened in items and oid not in moved:   # not one the expert put there itself
                forced[oid] = opened
            moved.add(oid)
        elif act["action"] == "CloseObject":
            opened = None
    holders = [m for m in objects if m.cls in V.MOVABLE_RECEPTACLES]
    for o in objects:
        h = o.z - builder.object_half_height(o.cls)
        # In a bowl, pan or pot: it rests on that (our primitives are solid, it would be buried).
        m = next((m for m in holders if m is not o and _allowed(o.cls, m.cls) and m.parent is None
                  and math.hypot(o.x - m.x, o.y - m.y) < builder.object_radius(m.cls)
                  and -0.03 < h - (m.z - builder.object_half_height(m.cls)) < 0.3), None)
        if m is not None and o.cls not in V.MOVABLE_RECEPTACLES:
            o.parent = m.id
            continue
        tid = next((k for k in forced if k and _near(k, o)), None)
        parent = forced[tid] if tid else _best(o, h, items, ())
        if parent:
            o.parent = parent
            items[parent].objects.append(o)
    _prune_low(items)


def _best(o: SceneObject, h: float, items: Dict[str, Item], exclude) -> str:
    best, parent = math.inf, None
    for it in items.values():
        if it.id in exclude or not _allowed(o.cls, it.cls) or not _height_fits(h, it):
            continue
        d = math.hypot(o.x - it.x, o.y - it.y) / EXTENT.get(it.cls, 0.7)
        if d < min(best, 1.0):
            best, parent = d, it.id
    return parent


def _prune_low(items: Dict[str, Item]) -> None:
    """A piece of furniture's top is one level of the heights its objects rest at: of the levels
    (rest heights LOW apart), the one nearest the class's usual height (a desk's top, not the
    shelf above it or the drawer below).  What lies at other levels goes to another receptacle or
    stays where ALFRED has it; the furniture becomes a slab so that what is below stays in view."""
    for it in list(items.values()):
        if it.cls in CONTAINERS or dims(it.cls)[3] != "bottom" or builder.recep_spec(it.cls).get("build", "box") != "box":
            continue
        rest = {o.id: o.z - builder.object_half_height(o.cls) for o in it.objects}
        if not rest:
            continue
        levels, heights = [], sorted(rest.values())
        for h in heights:
            if levels and h - levels[-1][-1] <= LOW:
                levels[-1].append(h)
            else:
                levels.append([h])
        usual = dims(it.cls)[2]
        top = min(levels, key=lambda lv: (abs(float(np.mean(lv)) - usual), -lv[0]))
        for o in [o for o in it.objects if not top[0] <= rest[o.id] <= top[-1]]:
            it.objects.remove(o)
            o.parent = _best(o, rest[o.id], items, (it.id,))
            if o.parent:
                items[o.parent].objects.append(o)
            elif rest[o.id] < top[0]:
                it.slab = True


def _height_fits(h: float, it: Item) -> bool:
    """Whether an object whose bottom is at height h can lie on/in this receptacle (from its id's y)."""
    base = dims(it.cls)[3]
    # ALFRED's contents lie within these heights of the id (its train plans: what is picked up
    # from an opened drawer or cabinet); a little above a drawer is the counter over it.
    if it.cls == "Drawer":
        return -0.15 < h - it.h < 0.05
    if it.cls == "Cabinet":
        return -0.7 < h - it.h < -0.05
    if base == "centre":                          # not another drawer of the same stack
        return -0.45 < h - it.h < 0.3
    if it.cls == "SinkBasin" or it.cls == "BathtubBasin":
        return -0.45 < h - it.h < 0.15
    if base == "top":                             # counters, shelves, burners carry their top
        return -0.08 < h - it.h < 0.3
    if it.cls == "Fridge":
        return True
    if it.cls in CONTAINERS:                      # a safe: from its base up
        return -0.05 < h - it.h < 0.4
    if h > it.h + dims(it.cls)[2] + ABOVE:        # a towel on the wall above a bin is not in it
        return False
    return h > 0.15 or it.cls in ("GarbageCan", "LaundryHamper")   # a table's object is not on the floor


def _near(oid: str, o: SceneObject) -> bool:
    cls, (x, y, _) = parse_id(oid)
    return cls == o.cls and math.hypot(x - o.x, y - o.y) < 0.02


def _allowed(obj_cls: str, recep_cls: str) -> bool:
    try:
        return V.can_place(obj_cls, recep_cls)
    except V.UnknownClassError:
        return False


# -- geometry ---------------------------------------------------------------------------------
def _size(it: Item, free, items: Dict[str, Item]) -> None:
    depth, width, _, _ = dims(it.cls)
    hx, hy = (depth / 2, width / 2) if abs(math.cos(it.front)) > 0.5 else (width / 2, depth / 2)
    x0, y0, x1, y1 = it.x - hx, it.y - hy, it.x + hx, it.y + hy
    if it.cls not in CONTAINERS:                 # a surface spreads under what it carries
        for o in it.objects:
            r = builder.object_radius(o.cls) + 0.03
            x0, y0, x1, y1 = min(x0, o.x - r), min(y0, o.y - r), max(x1, o.x + r), max(y1, o.y + r)
    rect = clip((x0, y0, x1, y1), (it.x, it.y), free)
    if sliver(rect) and it.pose is not None:
        rect = poses.ahead_of_pose(it, depth, width, free) or rect
    if it.cls not in CONTAINERS:                 # nor over a bin or a fridge that stands beside it
        beside = np.array([(o.x, o.y) for o in items.values() if o.cls in BESIDE and o is not it]).reshape(-1, 2)
        if len(beside):
            rect = clip(rect, (it.x, it.y), beside, clear=BESIDE_CLEAR)
    it.rect = tuple(float(v) for v in rect)


def _shape(it: Item, items: Dict[str, Item]) -> Receptacle:
    spec = builder.recep_spec(it.cls)
    _, _, height, base = dims(it.cls)
    x0, y0, x1, y1 = it.rect
    along_x = abs(math.cos(it.front)) > 0.5
    sx, sy = (x1 - x0, y1 - y0) if along_x else (y1 - y0, x1 - x0)
    rests = [o.z - builder.object_half_height(o.cls) for o in it.objects]
    build = spec.get("build", "box")
    if it.cls in CONTAINERS:
        z = it.h - height / 2 if base == "centre" else max(it.h, 0.0)
        if rests and it.cls != "Fridge":          # its floor where its contents lie
            z = min(rests) - 0.03 - (builder.WALL_T if it.cls == "Drawer" else 0.0)
        z = max(z, 0.0)
        # A fridge keeps the class's raised floor: what the expert puts in lands at eye level, in
        # view over whatever stands before it (ALFRED's heights above it are kept, see _rest).
        cav = (0.03, height - 0.03) if it.cls != "Fridge" else None
        return Receptacle(it.id, it.cls, (x0 + x1) / 2, (y0 + y1) / 2, it.front, round(z, 4),
                          (round(sx, 4), round(sy, 4), height), cavity=cav)
    top = min(rests) if rests else _bare_top(it, items, base, height)
    if build == "basin":
        recess = spec["recess"]
        top = (min(rests) + recess) if rests else (it.h + 0.05 if base == "top" else max(it.h, 0) + height)
        if it.cls in builder.BINS:                        # what lies on top of the trash sinks to the floor
            top = min(top, height)
        return Receptacle(it.id, it.cls, (x0 + x1) / 2, (y0 + y1) / 2, it.front, 0.0,
                          (round(sx, 4), round(sy, 4), round(max(top, recess + 0.05), 4)))
    z, sz = 0.0, max(top, 0.03)
    if it.cls == "Shelf" or it.slab or _has_below(it, items, top):
        z, sz = max(top - SLAB, 0.0), min(SLAB, max(top, 0.03))
    return Receptacle(it.id, it.cls, (x0 + x1) / 2, (y0 + y1) / 2, it.front, round(z, 4),
                      (round(sx, 4), round(sy, 4), round(sz, 4)))


def _sink_into_counters(recs: List[Receptacle], items: Dict[str, Item]) -> None:
    """A sink is a basin sunk into its counter (the builder cuts the counter around it): its rim is
    the top of the counter it overlaps or, failing that, of the nearest one, and its floor where
    its contents lie but no deeper than SINK_MAX below the rim (THOR's basins are shallow; a deep
    one hides what lies in it from an agent standing at the counter)."""
    counters = [r for r in recs if r.cls == "CounterTop"]
    if not counters:
        return
    for s in recs:
        if s.cls != "SinkBasin":
            continue
        a = _footprint(s)
        c = next((c for c in counters if builder.overlap(a, _footprint(c))), None) or \
            min(counters, key=lambda c: gap(a, _footprint(c)))
        if gap(a, _footprint(c)) > 1.0:
            continue
        top = c.z + builder.recep_size(c)[2]
        rests = [o.z - builder.object_half_height(o.cls) for o in items[s.id].objects]
        floor = min(rests) if rests else top - SINK_DEPTH
        floor = min(max(floor, top - SINK_MAX), top - 0.06)
        s.z, s.size, s.cavity = 0.0, (s.size[0], s.size[1], round(top, 4)), (round(floor, 4), round(top, 4))


def _onto_counters(recs: List[Receptacle]) -> None:
    """A microwave over a counter stands on it, not sunk into it (its door and contents would be hidden)."""
    counters = [r for r in recs if r.cls == "CounterTop"]
    for m in recs:
        if m.cls != "Microwave":
            continue
        for c in counters:
            top = c.z + builder.recep_size(c)[2]
            if builder.overlap(_footprint(m), _footprint(c)) and top - 0.3 < m.z < top:
                m.z = round(top, 4)


def _bare_top(it: Item, items: Dict[str, Item], base: str, height: float) -> float:
    """A surface's top when nothing rests on it: the class's height, but above the drawers and
    cabinets in its body (THOR's dresser and side-table drawers are inside them; a shelf only if
    below the class's top, since a desk's shelf stands above it), below ALFRED's
    camera where its agent looks level or down at it from its pose, above it where it looks up."""
    if base != "top":
        top = max(it.h, 0.0) + height
    elif it.h > FOOT:
        top = it.h
    else:                   # a top-based id at the floor is its foot (THOR's bathroom counters)
        top = height
    x0, y0, x1, y1 = it.rect
    inside = [c.h + SHAPE[c.cls][2] / 2 for c in items.values() if c.cls in INNER and c is not it
              and x0 - 0.1 <= c.x <= x1 + 0.1 and y0 - 0.1 <= c.y <= y1 + 0.1
              and (c.h - SHAPE[c.cls][2] / 2 < top + LOW if c.cls != "Shelf" else c.h < top)]
    if inside:
        top = max(top, max(inside) + SLAB / 2)
    cam = sightlines.CAMERA_HEIGHT
    if it.pose is not None and it.pose[3] >= 0 and top > cam - SLAB:
        top = it.h
    elif it.pose is not None and it.pose[3] < 0 and top < cam + SLAB:
        top = cam + 2 * SLAB              # looked up at: its underside above the camera
    return top


def _under_tops(recs: List[Receptacle]) -> None:
    """A drawer or cabinet inside a dresser, desk or side table ends under its top: our class-sized
    drawer box would otherwise poke through the slab and cover what lies on it (a CD on a dresser
    at 0.97 m under a drawer box reaching 0.98 m)."""
    tops = [r for r in recs if r.cls not in CONTAINERS and builder.recep_spec(r.cls).get("build", "box") == "box"]
    for c in recs:
        if c.cls not in ("Drawer", "Cabinet"):
            continue
        fc = builder.footprint(c)
        area = (fc[2] - fc[0]) * (fc[3] - fc[1])
        for s in tops:
            fs = builder.footprint(s)
            inter = max(0.0, min(fc[2], fs[2]) - max(fc[0], fs[0])) * max(0.0, min(fc[3], fs[3]) - max(fc[1], fs[1]))
            under = s.z                                        # the slab's underside
            if inter < 0.5 * area or not c.z < under - MIN_INSIDE < c.z + c.size[2]:
                continue
            h = round(under - c.z, 4)
            c.size = (c.size[0], c.size[1], h)
            if c.cavity is not None:
                c.cavity = (c.cavity[0], max(c.cavity[0] + 0.02, h - 0.03))


def _has_below(it: Item, items: Dict[str, Item], top: float) -> bool:
    """Whether drawers, cabinets or shelves stand under this surface: then it is a slab on top of
    them (a TV stand's shelves are open to the room, not inside a solid box)."""
    x0, y0, x1, y1 = it.rect
    return any(c.cls in INNER and c is not it and c.h < top and x0 - 0.1 <= c.x <= x1 + 0.1
               and y0 - 0.1 <= c.y <= y1 + 0.1 for c in items.values())


def _rest(objects, items, recs, free) -> None:
    """Settle each object on its receptacle's surface, inside its footprint, clear of free floor."""
    by_id = {r.id: r for r in recs}
    movable = {o.id: o for o in objects}
    for o in sorted(objects, key=lambda o: o.parent in movable):   # holders settle before their contents
        if o.parent in movable:
            m = movable[o.parent]
            o.x, o.y, o.z = m.x, m.y, m.z + builder.object_half_height(m.cls) + builder.object_half_height(o.cls)
            continue
        r = by_id.get(o.parent)
        if r is None:
            _push_clear(o, free)
            continue
        s = builder.surface(r)
        c, sn = math.cos(r.yaw), math.sin(r.yaw)
        u, v = c * (o.x - r.x) + sn * (o.y - r.y), -sn * (o.x - r.x) + c * (o.y - r.y)
        hu, hv = placement.half_extents(o.cls, o.yaw - r.yaw)
        if (hu > s.hx or hv > s.hy) and hv <= s.hx and hu <= s.hy:   # it fits turned a quarter
            o.yaw, (hu, hv) = o.yaw + math.pi / 2, (hv, hu)
        cu = float(np.clip(u, s.cx - s.hx + hu, s.cx + s.hx - hu)) if s.hx > hu else s.cx
        if r.cls == "Cabinet" and s.hx > hu:      # at the front, in view through the open door
            cu = s.cx + s.hx - hu
        cv = float(np.clip(v, -s.hy + hv, s.hy - hv)) if s.hy > hv else 0.0
        if r.cls not in CONTAINERS and math.hypot(cu - u, cv - v) > ONTO:
            _push_clear(o, free)                 # beyond what we could build: stays where ALFRED has it
            continue
        o.x, o.y = builder.local_to_map(r, cu, cv)
        if r.cls in ("Fridge", "Shelf", "SinkBasin"):   # shelves, things leaning in a sink: ALFRED's height
            o.z = max(o.z, s.z + builder.object_half_height(o.cls))
        else:
            o.z = s.z + builder.object_half_height(o.cls)


def _push_clear(o: SceneObject, free) -> None:
    """Move a free-standing object off the floor the robot must be able to stand on."""
    need = CLEAR + math.hypot(*placement.half_extents(o.cls, 0.0))
    for _ in range(4):
        d = np.hypot(free[:, 0] - o.x, free[:, 1] - o.y)
        k = int(np.argmin(d))
        if d[k] >= need:
            return
        ux, uy = (o.x - free[k, 0], o.y - free[k, 1]) / max(d[k], 1e-6) if d[k] > 1e-6 else (1.0, 0.0)
        o.x, o.y = float(free[k, 0] + ux * need), float(free[k, 1] + uy * need)


def _footprint(r: Receptacle):
    return builder.footprint(r)


def _initial_states(traj, recs, objects) -> None:
    toggles = {t["objectType"]: bool(t["isOn"]) for t in traj["scene"]["object_toggles"]}
    for e in list(recs) + list(objects):
        cls = "Faucet" if e.cls == "SinkBasin" else e.cls
        if cls in toggles:
            e.is_on = toggles[cls]
    opened = {a["api_action"].get("objectId") for a in traj["plan"]["low_actions"]
              if a["api_action"]["action"] == "OpenObject"}
    for o in objects:       # AI2-THOR's laptops and boxes start open, unless the expert opens them
        if o.cls in ("Laptop", "Box") and o.id not in opened:
            o.is_open = True
    if traj["scene"]["dirty_and_empty"]:
        for o in objects:
            if o.cls in V.CLEANABLE and o.cls in ("Bowl", "Cup", "Mug", "Pan", "Plate", "Pot"):
                o.dirty = True


def _interaction_poses(traj) -> List[Tuple[float, float]]:
    """Map (x, y) of the expert before each of its interactions."""
    poses, out = expert_poses(traj), []
    for k, a in enumerate(traj["plan"]["low_actions"]):
        if a["api_action"]["action"] not in NAVIGATION_ACTIONS:
            x, y, _ = frames.thor_to_map(poses[k][0], 0.0, poses[k][1])
            out.append((round(x, 4), round(y, 4)))
    return out
