"""A plain, serialisable description of one household scene and its episode.

Every scene source (procedural, ALFRED rebuild) produces a :class:`Scene`; the builder turns
it into pybullet bodies.  Frames follow REP-103: ``map`` x/y on the floor, z up, yaw in radians
counter-clockwise from +x.  A receptacle's yaw is the direction its front faces (the side a
robot uses to open it or put things in).  Only the horizon is in degrees, as ALFRED and the
robot profile count it (positive looks down).
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields
from typing import List, Optional, Tuple, Union


@dataclass
class Room:
    id: str
    room_type: str                       # Kitchen | LivingRoom | Bedroom | Bathroom
    polygon: List[Tuple[float, float]]   # floor outline, counter-clockwise, metres


@dataclass
class Wall:
    x0: float
    y0: float
    x1: float
    y1: float
    height: float = 2.5
    thickness: float = 0.1
    # Openings as (distance from (x0, y0) along the wall, width): the seam for multi-room houses.
    doorways: List[Tuple[float, float]] = field(default_factory=list)


@dataclass
class Receptacle:
    id: str
    cls: str
    x: float
    y: float
    yaw: float = 0.0
    z: float = 0.0                       # height of its base (a microwave on a counter, a towel holder)
    size: Optional[Tuple[float, float, float]] = None   # (sx depth, sy width, sz height); None = class default
    parent: Optional[str] = None         # receptacle it stands on (Microwave on CounterTop)
    is_open: bool = False
    is_on: bool = False                  # toggle state; for a SinkBasin, its faucet's
    cavity: Optional[Tuple[float, float]] = None   # container's (floor, top) above z; None = class default
    hinge: int = -1                      # a door's hinge side along the local y axis: -1 or +1


@dataclass
class SceneObject:
    """A pickupable object, or a fixed one that is not a receptacle (lamps, plants)."""
    id: str
    cls: str
    x: float
    y: float
    z: float                             # centre of the object's primitive
    yaw: float = 0.0
    parent: Optional[str] = None         # receptacle or movable-receptacle object it is on/in
    is_on: bool = False                  # lamps
    is_open: bool = False                # Box
    sliced: bool = False
    hot: bool = False
    cold: bool = False
    clean: bool = False
    dirty: bool = False
    filled: bool = False                 # holds water (a cup under a running faucet)


@dataclass
class AgentStart:
    x: float
    y: float
    yaw: float = 0.0
    horizon_deg: float = 30.0            # ALFRED's usual starting tilt


@dataclass
class Episode:
    id: str = ""
    task_type: str = ""
    instruction: str = ""
    high_descs: List[str] = field(default_factory=list)
    room_type: str = ""
    # ALFRED's pddl_params: the ground-truth parse of the instruction.
    object: str = ""
    parent: str = ""
    mrecep: str = ""
    toggle: str = ""
    sliced: bool = False
    expert_len: int = 0                  # L* of the path-length-weighted metrics (0 = unknown)
    # Map (x, y) the expert interacted from (ALFRED's plans): what a body must reach (feasible.py).
    expert_poses: List[Tuple[float, float]] = field(default_factory=list)


@dataclass
class Scene:
    rooms: List[Room] = field(default_factory=list)
    walls: List[Wall] = field(default_factory=list)
    receptacles: List[Receptacle] = field(default_factory=list)
    objects: List[SceneObject] = field(default_factory=list)
    agent: AgentStart = field(default_factory=lambda: AgentStart(0.0, 0.0))
    episode: Episode = field(default_factory=Episode)

    # Plain dicts of plain values, so that JSON round-trips byte for byte.
    def to_dict(self) -> dict:
        return asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))

    @classmethod
    def from_dict(cls, d: dict) -> "Scene":
        unknown = sorted(set(d) - {f.name for f in fields(cls)})
        if unknown:
            raise ValueError(f"Scene: unknown key(s) {', '.join(unknown)}")
        return cls(
            rooms=[_make(Room, r) for r in d.get("rooms", [])],
            walls=[_make(Wall, w) for w in d.get("walls", [])],
            receptacles=[_make(Receptacle, r) for r in d.get("receptacles", [])],
            objects=[_make(SceneObject, o) for o in d.get("objects", [])],
            agent=_make(AgentStart, d.get("agent", {"x": 0.0, "y": 0.0})),
            episode=_make(Episode, d.get("episode", {})),
        )

    @classmethod
    def from_json(cls, text: str) -> "Scene":
        return cls.from_dict(json.loads(text))

    def receptacle(self, rid: str) -> Optional[Receptacle]:
        return next((r for r in self.receptacles if r.id == rid), None)

    def object(self, oid: str) -> Optional[SceneObject]:
        return next((o for o in self.objects if o.id == oid), None)

    def holders(self, thing) -> List[Union[Receptacle, SceneObject]]:
        """What ``thing`` rests on or in, nearest first: movable receptacles, then the fixed
        receptacle and whatever that stands on (an apple, its plate, the counter); empty for a
        held object.  A cycle in the parents ends the chain."""
        out, seen, parent = [], set(), thing.parent
        while parent and parent not in seen:
            seen.add(parent)
            holder = self.receptacle(parent) or self.object(parent)
            if holder is None:
                break
            out.append(holder)
            parent = holder.parent
        return out

    def resting_place(self, thing) -> Optional[Receptacle]:
        """The fixed receptacle ``thing`` ultimately rests in (through movable receptacles)."""
        return next((h for h in self.holders(thing) if isinstance(h, Receptacle)), None)


def _make(kind, d: dict):
    """Build a dataclass from a dict, rejecting unknown keys with a message that names them."""
    unknown = sorted(set(d) - {f.name for f in fields(kind)})
    if unknown:
        raise ValueError(f"{kind.__name__}: unknown key(s) {', '.join(unknown)}")
    d = dict(d)
    for key in ("polygon", "doorways", "expert_poses"):   # JSON turns tuples into lists; keep them tuples
        if d.get(key) is not None:
            d[key] = [tuple(pt) for pt in d[key]]
    for key in ("size", "cavity"):
        if d.get(key) is not None:
            d[key] = tuple(d[key])
    return kind(**d)
