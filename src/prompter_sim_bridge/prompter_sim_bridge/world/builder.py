"""Turn a :class:`Scene` into pybullet bodies made of primitives, and keep the id bookkeeping.

The world is kinematic: nothing is ever simulated (no stepSimulation); bodies are posed
directly and collisions are queried with getClosestPoints, which keeps a step cheap and exactly
repeatable.  Every receptacle, part (a sink's faucet) and object gets a positive instance id;
floor, walls, ceiling and background are 0.  Geometry per class comes from ``data/classes.json``
(its ``_doc`` explains the local frame: +x is the front).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Dict, Tuple

import numpy as np
import pybullet as p

from .scene import Receptacle, Scene, SceneObject

WALL_T = 0.04              # shell thickness of containers, m
DOOR_T = 0.03              # door / drawer-front thickness, m
RIM_T = 0.06               # rim of a basin, m
DOOR_OPEN = -math.pi / 2   # hinge angle of an open door: swung out, perpendicular to the front
SLIDE_OPEN = 0.75          # an open drawer slides out by this fraction of its depth
HIDDEN_Z = -50.0           # where a held object waits: out of every view and every collision
MAX_BODIES = 4096
BINS = ("GarbageCan", "LaundryHamper")   # open-top bins: things are dropped in, on top of what is there
MAX_COMPOUND = 16          # most shapes pybullet keeps in one createCollision/VisualShapeArray


@lru_cache(maxsize=1)
def classes() -> dict:
    return json.loads((Path(__file__).parent / "data" / "classes.json").read_text())


def recep_spec(cls: str) -> dict:
    c = classes()
    return c["receptacles"].get(cls, c["default_receptacle"])


def object_spec(cls: str) -> dict:
    c = classes()
    return c["objects"].get(cls, c["default_object"])


def object_half_height(cls: str) -> float:
    spec = object_spec(cls)
    return spec["size"][0] / 2 if spec["shape"] == "sphere" else spec["size"][2] / 2


def object_radius(cls: str) -> float:
    """Half the longest side of the object's footprint (for keeping things apart roughly; a box's
    corners reach further, see ``placement.half_extents``)."""
    sx, sy, _ = object_spec(cls)["size"]
    return max(sx, sy) / 2


def recep_size(r: Receptacle) -> Tuple[float, float, float]:
    return tuple(r.size) if r.size is not None else tuple(recep_spec(r.cls)["size"])


def cavity(r: Receptacle) -> Tuple[float, float]:
    """A container's hollow (floor, top) above its base: the instance's own, else the class's."""
    return tuple(r.cavity) if r.cavity is not None else tuple(recep_spec(r.cls)["cavity"])


def recess(r: Receptacle) -> float:
    """A basin's depth: from the instance's cavity floor if it has one (a rebuilt sink), else the class's."""
    if r.cavity is not None:
        return recep_size(r)[2] - r.cavity[0]
    return recep_spec(r.cls)["recess"]


def footprint(r: Receptacle) -> Tuple[float, float, float, float]:
    """Axis-aligned (x0, y0, x1, y1) of a receptacle whose yaw is a multiple of 90 degrees."""
    sx, sy, _ = recep_size(r)
    if abs(math.cos(r.yaw)) < 0.5:
        sx, sy = sy, sx
    return r.x - sx / 2, r.y - sy / 2, r.x + sx / 2, r.y + sy / 2


def overlap(a, b) -> bool:
    """Whether two axis-aligned rectangles (x0, y0, x1, y1) overlap."""
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


@dataclass(frozen=True)
class Surface:
    """Where things rest on or in a receptacle: a rectangle in its local frame at world height z."""
    z: float
    cx: float          # centre of the rectangle along the local x (front) axis
    hx: float
    hy: float


def surface(r: Receptacle) -> Surface:
    spec = recep_spec(r.cls)
    sx, sy, sz = recep_size(r)
    build = spec.get("build", "box")
    if build == "container":
        # The cavity lies between the back wall and the door; an open drawer's tray has slid out.
        shift = SLIDE_OPEN * sx if (spec.get("open") == "slide" and r.is_open) else 0.0
        return Surface(r.z + cavity(r)[0] + WALL_T * (spec.get("open") == "slide"), -DOOR_T / 2 + shift,
                       sx / 2 - WALL_T - DOOR_T - 0.01, sy / 2 - WALL_T - 0.02)
    if build == "basin":
        return Surface(r.z + sz - recess(r), 0.0, sx / 2 - RIM_T - 0.01, sy / 2 - RIM_T - 0.01)
    return Surface(r.z + sz, 0.0, sx / 2, sy / 2)


def local_to_map(r, u: float, v: float) -> Tuple[float, float]:
    c, s = math.cos(r.yaw), math.sin(r.yaw)
    return r.x + c * u - s * v, r.y + s * u + c * v


def quat_yaw(yaw: float):
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def rgba(rgb) -> list:
    return [float(rgb[0]), float(rgb[1]), float(rgb[2]), 1.0]


class Built:
    """The pybullet side of a scene: which body is which instance, and how to move its parts."""

    def __init__(self, client: int):
        self.client = client
        # (body uid, link index + 1) -> instance id; the last row catches the background (-1).
        self.lut = np.zeros((MAX_BODIES + 1, 3), dtype=np.int32)
        self.labels: Dict[int, str] = {}        # instance id -> class
        self.name_of: Dict[int, str] = {}       # instance id -> scene id (ground truth only)
        self.id_of: Dict[str, int] = {}         # scene id -> instance id
        self.body_of: Dict[str, int] = {}       # scene id -> body uid
        self.joint_of: Dict[str, Tuple[str, float]] = {}   # openable receptacle -> (kind, open value)
        self.faucet_of: Dict[str, str] = {}     # sink receptacle id -> faucet part id
        self.static_bodies: list = []           # floor, walls, ceiling
        self._next_id = 1

    def _register(self, sid: str, cls: str, body: int, n_links: int = 0) -> int:
        iid = self.id_of.get(sid)
        if iid is None:                          # ids are never reused within an episode
            iid, self._next_id = self._next_id, self._next_id + 1
        if body >= MAX_BODIES:
            raise RuntimeError(f"more than {MAX_BODIES} bodies in one scene")
        self.lut[body, : n_links + 1] = iid
        self.labels[iid], self.name_of[iid], self.id_of[sid], self.body_of[sid] = cls, sid, iid, body
        return iid

    def segment_to_instances(self, seg: np.ndarray) -> np.ndarray:
        """pybullet's seg value (body + (link + 1) << 24, -1 = nothing) -> instance ids, vectorised.

        Background (-1) lands on the all-zero last row (body clipped) and column -1 (link)."""
        return self.lut[np.minimum(seg & 0xFFFFFF, MAX_BODIES), seg >> 24]

    def set_open(self, rid: str, is_open: bool) -> None:
        _, value = self.joint_of[rid]
        p.resetJointState(self.body_of[rid], 0, value if is_open else 0.0, physicsClientId=self.client)

    def set_colour(self, sid: str, rgb) -> None:
        p.changeVisualShape(self.body_of[sid], -1, rgbaColor=rgba(rgb), physicsClientId=self.client)

    def pose_object(self, o: SceneObject, hidden: bool = False) -> None:
        p.resetBasePositionAndOrientation(self.body_of[o.id], (o.x, o.y, HIDDEN_Z if hidden else o.z),
                                          quat_yaw(o.yaw), physicsClientId=self.client)

    def add_object(self, o: SceneObject) -> int:
        spec = object_spec(o.cls)
        rgb = spec["rgb_on"] if (o.is_on and "rgb_on" in spec) else spec["rgb"]
        cs, vs = _primitive(spec["shape"], spec["size"], rgb, self.client)
        body = p.createMultiBody(0, cs, vs, (o.x, o.y, o.z), quat_yaw(o.yaw), physicsClientId=self.client)
        return self._register(o.id, o.cls, body)

    def remove_object(self, oid: str) -> None:
        body, iid = self.body_of.pop(oid), self.id_of.pop(oid)
        self.lut[body, :] = 0
        self.labels.pop(iid, None)
        self.name_of.pop(iid, None)
        p.removeBody(body, physicsClientId=self.client)


def _primitive(shape: str, size, rgb, client: int):
    sx, sy, sz = size
    if shape == "sphere":
        cs = p.createCollisionShape(p.GEOM_SPHERE, radius=sx / 2, physicsClientId=client)
        vs = p.createVisualShape(p.GEOM_SPHERE, radius=sx / 2, rgbaColor=rgba(rgb), physicsClientId=client)
    elif shape == "cylinder":
        cs = p.createCollisionShape(p.GEOM_CYLINDER, radius=sx / 2, height=sz, physicsClientId=client)
        vs = p.createVisualShape(p.GEOM_CYLINDER, radius=sx / 2, length=sz, rgbaColor=rgba(rgb),
                                 physicsClientId=client)
    else:
        he = (sx / 2, sy / 2, sz / 2)
        cs = p.createCollisionShape(p.GEOM_BOX, halfExtents=he, physicsClientId=client)
        vs = p.createVisualShape(p.GEOM_BOX, halfExtents=he, rgbaColor=rgba(rgb), physicsClientId=client)
    return cs, vs


def _face(half, facing: int, rgb, client: int) -> int:
    """The visual of a slab's top (``facing`` +1) or bottom (-1) face: one quad, wound so that
    it faces out."""
    hx, hy, hz = half
    z = facing * hz
    corners = [(-hx, -hy, z), (hx, -hy, z), (hx, hy, z), (-hx, hy, z)]
    indices = [0, 1, 2, 0, 2, 3] if facing > 0 else [0, 2, 1, 0, 3, 2]
    return p.createVisualShape(p.GEOM_MESH, vertices=corners, indices=indices, rgbaColor=rgba(rgb),
                               physicsClientId=client)


def _boxes(panels, client: int):
    """A compound of boxes given as (centre, half extents) in one frame: collision + visual shape."""
    centres, halves = [c for c, _ in panels], [h for _, h in panels]
    n = len(panels)
    cs = p.createCollisionShapeArray([p.GEOM_BOX] * n, halfExtents=halves, collisionFramePositions=centres,
                                     physicsClientId=client)
    vs = p.createVisualShapeArray([p.GEOM_BOX] * n, halfExtents=halves, visualFramePositions=centres,
                                  physicsClientId=client)
    return cs, vs


def _shell(sx, sy, z0, z1, sz):
    """Panels of a box hollow between heights z0 and z1 and open at the front (+x)."""
    back, depth = -sx / 2, sx - DOOR_T           # the shell stops where the door / drawer front sits
    xc = back + depth / 2
    panels = [((xc, 0, z0 / 2), (depth / 2, sy / 2, z0 / 2))]                          # plinth / floor
    if sz - z1 > 1e-6:
        panels.append(((xc, 0, (z1 + sz) / 2), (depth / 2, sy / 2, (sz - z1) / 2)))    # roof
    hz, zc = (z1 - z0) / 2, (z0 + z1) / 2
    panels.append(((back + WALL_T / 2, 0, zc), (WALL_T / 2, sy / 2, hz)))               # back
    for side in (-1, 1):
        panels.append(((xc, side * (sy / 2 - WALL_T / 2), zc), (depth / 2, WALL_T / 2, hz)))
    return panels


def _tray(sx, sy, h):
    """A drawer's moving part, in its own frame (origin at the cavity floor): floor, sides, back, front."""
    ix, iy = sx / 2 - WALL_T - DOOR_T / 2, sy / 2 - WALL_T - 0.005
    panels = [((-DOOR_T / 2, 0, WALL_T / 2), (ix, iy, WALL_T / 2)),
              ((sx / 2 - DOOR_T / 2, 0, h / 2), (DOOR_T / 2, sy / 2, h / 2)),
              ((-sx / 2 + WALL_T + 0.01, 0, h / 4), (0.01, iy, h / 4))]
    for side in (-1, 1):
        panels.append(((-DOOR_T / 2, side * (iy - 0.01), h / 4), (ix, 0.01, h / 4)))
    return panels


def _basin(sx, sy, sz, recess):
    """A block with an open-top recess: the floor block plus four rims."""
    zf = sz - recess
    panels = [((0, 0, zf / 2), (sx / 2, sy / 2, zf / 2))]
    zc, hz = zf + recess / 2, recess / 2
    for side in (-1, 1):
        panels.append(((side * (sx / 2 - RIM_T / 2), 0, zc), (RIM_T / 2, sy / 2, hz)))
        panels.append(((0, side * (sy / 2 - RIM_T / 2), zc), (sx / 2 - RIM_T, RIM_T / 2, hz)))
    return panels


def _holes(r: Receptacle, scene: Scene):
    """Sink basins sunk into this solid block (a counter), as (u0, v0, u1, v1) in its local frame
    (those whose instance gives their cavity: a rebuilt ALFRED sink):
    the block is built around them, so the basin's rim is the counter's top and not a wall above it."""
    if recep_spec(r.cls).get("build", "box") != "box":
        return []
    out, (a0, b0, a1, b1) = [], footprint(r)
    c, s = math.cos(r.yaw), math.sin(r.yaw)
    for q in scene.receptacles:
        if q.cls != "SinkBasin" or q.cavity is None:   # only a sink sized to sit in a counter
            continue
        x0, y0, x1, y1 = footprint(q)
        if not (x0 < a1 and a0 < x1 and y0 < b1 and b0 < y1):
            continue
        us, vs = zip(*[(c * (x - r.x) + s * (y - r.y), -s * (x - r.x) + c * (y - r.y))
                       for x in (x0, x1) for y in (y0, y1)])
        out.append((min(us), min(vs), max(us), max(vs)))
    return out


def _cut(sx, sy, sz, holes):
    """Boxes filling [-sx/2, sx/2] x [-sy/2, sy/2] x [0, sz] less full-height rectangular holes."""
    pieces = [(-sx / 2, -sy / 2, sx / 2, sy / 2)]
    for h0, k0, h1, k1 in holes:
        nxt = []
        for u0, v0, u1, v1 in pieces:
            if not (h0 < u1 and u0 < h1 and k0 < v1 and v0 < k1):
                nxt.append((u0, v0, u1, v1))
                continue
            a, e = max(u0, h0), min(u1, h1)
            nxt += [(u0, v0, a, v1), (e, v0, u1, v1), (a, v0, e, max(v0, k0)), (a, min(v1, k1), e, v1)]
        pieces = [q for q in nxt if q[2] - q[0] > 1e-4 and q[3] - q[1] > 1e-4]
    return [(((u0 + u1) / 2, (v0 + v1) / 2, sz / 2), ((u1 - u0) / 2, (v1 - v0) / 2, sz / 2))
            for u0, v0, u1, v1 in pieces]


def _add_receptacle(b: Built, r: Receptacle, holes=()) -> None:
    client, spec = b.client, recep_spec(r.cls)
    sx, sy, sz = recep_size(r)
    build = spec.get("build", "box")
    pos, orn = (r.x, r.y, r.z), quat_yaw(r.yaw)
    if build == "container":
        z0, z1 = cavity(r)
        cs, vs = _boxes(_shell(sx, sy, z0, z1, sz), client)
        if spec.get("open") == "slide":
            lc, lv = _boxes(_tray(sx, sy, z1 - z0), client)
            link_pos, joint, axis, open_value = (0, 0, z0), p.JOINT_PRISMATIC, (1, 0, 0), SLIDE_OPEN * sx
        else:
            # The door hangs on a vertical hinge at the front edge on the instance's hinge side
            # (-y by default) and swings outwards.
            he, side = (DOOR_T / 2, sy / 2, (z1 - z0) / 2 + WALL_T / 2), r.hinge
            lc = p.createCollisionShape(p.GEOM_BOX, halfExtents=he, collisionFramePosition=(0, -side * sy / 2, 0),
                                        physicsClientId=client)
            lv = p.createVisualShape(p.GEOM_BOX, halfExtents=he, visualFramePosition=(0, -side * sy / 2, 0),
                                     physicsClientId=client)
            link_pos, joint, axis, open_value = (sx / 2 - DOOR_T / 2, side * sy / 2, (z0 + z1) / 2), p.JOINT_REVOLUTE, \
                (0, 0, 1), side * -DOOR_OPEN
        body = p.createMultiBody(
            0, cs, vs, pos, orn, linkMasses=[0], linkCollisionShapeIndices=[lc], linkVisualShapeIndices=[lv],
            linkPositions=[link_pos], linkOrientations=[(0, 0, 0, 1)], linkInertialFramePositions=[(0, 0, 0)],
            linkInertialFrameOrientations=[(0, 0, 0, 1)], linkParentIndices=[0], linkJointTypes=[joint],
            linkJointAxis=[axis], physicsClientId=client)
        # A lighter door so that an open/closed container reads differently in RGB too.
        p.changeVisualShape(body, 0, rgbaColor=rgba([min(1.0, c * 1.15 + 0.08) for c in spec["rgb"]]),
                            physicsClientId=client)
        b._register(r.id, r.cls, body, n_links=1)
        b.joint_of[r.id] = ("slide" if joint == p.JOINT_PRISMATIC else "hinge", open_value)
        if r.is_open:
            b.set_open(r.id, True)
    else:
        panels = _basin(sx, sy, sz, recess(r)) if build == "basin" else _cut(sx, sy, sz, holes)
        cs, vs = _boxes(panels, client)
        body = p.createMultiBody(0, cs, vs, pos, orn, physicsClientId=client)
        b._register(r.id, r.cls, body)
    b.set_colour(r.id, spec["rgb_on"] if (r.is_on and "rgb_on" in spec) else spec["rgb"])
    if r.cls == "SinkBasin":
        _add_faucet(b, r, sx, sz)


def _add_faucet(b: Built, r: Receptacle, sx: float, sz: float) -> None:
    """The faucet is its own instance (class Faucet) on the back rim; its on/off state is the sink's."""
    spec = classes()["parts"]["Faucet"]
    fx, fy, fz = spec["size"]
    x, y = local_to_map(r, -sx / 2 + RIM_T / 2, 0.0)
    cs, vs = _primitive("box", (fx, fy, fz), spec["rgb_on"] if r.is_on else spec["rgb"], b.client)
    body = p.createMultiBody(0, cs, vs, (x, y, r.z + sz + fz / 2), quat_yaw(r.yaw), physicsClientId=b.client)
    b.faucet_of[r.id] = f"{r.id}|Faucet"
    b._register(b.faucet_of[r.id], "Faucet", body)


def _add_static(b: Built, scene: Scene, ceiling: bool) -> None:
    client = b.client
    pts = [pt for room in scene.rooms for pt in room.polygon]
    pts += [(w.x0, w.y0) for w in scene.walls] + [(w.x1, w.y1) for w in scene.walls]
    xs, ys = [q[0] for q in pts] or [0.0], [q[1] for q in pts] or [0.0]
    cx, cy = (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2
    hx, hy = (max(xs) - min(xs)) / 2 + 0.5, (max(ys) - min(ys)) / 2 + 0.5
    height = max((w.height for w in scene.walls), default=2.5)
    # One floor slab under the whole plan (no z-fighting between rooms) and a ceiling, so that
    # looking up sees a surface at a real depth instead of the far plane.
    # Each slab collides as a box but is drawn as its one visible face: the TinyRenderer
    # rasterises every triangle over its screen box, and the hidden faces of a slab the size of
    # the house cost 12 ms of a 34 ms house frame (two triangles: 2 ms).
    slabs = [((cx, cy, -0.05), (hx, hy, 0.05), (0.62, 0.58, 0.52), +1)]
    if ceiling:
        slabs.append(((cx, cy, height + 0.05), (hx, hy, 0.05), (0.92, 0.92, 0.90), -1))
    for centre, half, rgb, facing in slabs:
        cs = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
        b.static_bodies.append(p.createMultiBody(0, cs, _face(half, facing, rgb, client), centre,
                                                 physicsClientId=client))
    panels = [pan for w in scene.walls for pan in _wall_panels(w)]
    # pybullet silently drops the shapes of a compound past its 16th: a house's walls need
    # several bodies, or walls vanish from both the camera and the collision checks.
    for k in range(0, len(panels), MAX_COMPOUND):
        cs, vs = _boxes(panels[k:k + MAX_COMPOUND], client)
        body = p.createMultiBody(0, cs, vs, (0, 0, 0), physicsClientId=client)
        p.changeVisualShape(body, -1, rgbaColor=rgba((0.88, 0.86, 0.80)), physicsClientId=client)
        b.static_bodies.append(body)


def _wall_panels(w, door_height: float = 2.1):
    """Boxes of one axis-aligned wall with its doorways cut out (a lintel spans each doorway)."""
    dx, dy = w.x1 - w.x0, w.y1 - w.y0
    length = math.hypot(dx, dy)
    if length < 1e-6:
        return []
    ux, uy = dx / length, dy / length
    if abs(ux) > 1e-6 and abs(uy) > 1e-6:
        raise ValueError(f"wall ({w.x0}, {w.y0})-({w.x1}, {w.y1}) is not axis-aligned")
    pieces, t = [], 0.0                         # (start, end, z0, z1) along the wall
    for start, width in sorted(w.doorways):
        if start > t:
            pieces.append((t, start, 0.0, w.height))
        pieces.append((start, start + width, min(door_height, w.height), w.height))
        t = start + width
    if t < length:
        pieces.append((t, length, 0.0, w.height))
    out = []
    for a, e, z0, z1 in pieces:
        if e - a < 1e-6 or z1 - z0 < 1e-6:
            continue
        # End pieces reach half a thickness past the corner so that two walls meet without a gap.
        grow = w.thickness / 2 * ((a == 0) + (e == length))
        m = (a + e) / 2 + w.thickness / 2 * ((e == length) - (a == 0)) / 2
        along, across = (e - a) / 2 + grow / 2, w.thickness / 2
        half = (along, across) if abs(ux) > 0.5 else (across, along)
        out.append(((w.x0 + ux * m, w.y0 + uy * m, (z0 + z1) / 2), (half[0], half[1], (z1 - z0) / 2)))
    return out


def build(client: int, scene: Scene, ceiling: bool = True) -> Built:
    """Create every body of ``scene`` in ``client`` (a fresh or reset DIRECT connection)."""
    b = Built(client)
    _add_static(b, scene, ceiling)
    for r in scene.receptacles:
        _add_receptacle(b, r, _holes(r, scene))
    for o in scene.objects:
        b.add_object(o)
    return b
