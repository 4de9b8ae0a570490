"""Doors of rebuilt containers (twin cabinets and same-level shelves side by side, every door
clear of the expert).

THOR's double-door cabinets are two openable objects; ALFRED's expert opened doors from where
it stood, so the rebuilt doors must swing clear of a robot standing there (our world fails an
OpenObject whose door would hit the robot, as THOR's does).
"""
from __future__ import annotations

import math
from typing import Dict, List

from ..world import builder
from ..world.scene import Receptacle
from . import frames
from .data import expert_poses, parse_id

TWIN = 0.5                 # two cabinets overlapping by this much of the smaller one are twins
MIN_DOOR = 0.2             # the narrowest door clear_doors makes, m
FRIDGE_MIN_WIDTH = 0.5     # a fridge narrowed to this steps back before it narrows further, m
FRIDGE_MIN_DEPTH = 0.45    # down to this depth, m


def split_twins(recs: List[Receptacle]) -> None:
    """THOR's double-door cabinets are two cabinets a few centimetres apart; our boxes for them
    would lie one inside the other (each hiding the other's contents).  Such twins share their
    joint footprint instead, side by side along their front, their doors hung on the outer sides."""
    cabinets = [r for r in recs if r.cls == "Cabinet"]
    for i, a in enumerate(cabinets):
        for b in cabinets[i + 1:]:
            fa, fb = builder.footprint(a), builder.footprint(b)
            inter = max(0.0, min(fa[2], fb[2]) - max(fa[0], fb[0])) * max(0.0, min(fa[3], fb[3]) - max(fa[1], fb[1]))
            small = min((fa[2] - fa[0]) * (fa[3] - fa[1]), (fb[2] - fb[0]) * (fb[3] - fb[1]))
            if abs(math.remainder(a.yaw - b.yaw, 2 * math.pi)) > 0.1 or inter < TWIN * small:
                continue
            k = 1 if abs(math.cos(a.yaw)) > 0.5 else 0       # the axis along the front (map y or x)
            lo, hi = min(fa[k], fb[k]), max(fa[k + 2], fb[k + 2])
            ids = sorted((a, b), key=lambda r: (parse_id(r.id)[1][k], r.id))
            mid = (lo + hi) / 2
            for r, (p0, p1) in zip(ids, ((lo, mid), (mid, hi))):
                sx, sy, sz = r.size
                if k == 1:
                    r.y = (p0 + p1) / 2
                else:
                    r.x = (p0 + p1) / 2
                r.size = (sx, round(p1 - p0, 4), sz)
                # local +y is the map axis k turned by the yaw: the hinge goes to the outer side
                along = math.sin(r.yaw) if k == 0 else math.cos(r.yaw)
                outer = -1 if r is ids[0] else 1
                r.hinge = int(math.copysign(1, outer * (-along if k == 0 else along)))


def split_level_shelves(recs: List[Receptacle]) -> None:
    """Shelves at one level whose boxes overlap are THOR's compartments side by side (a TV stand's,
    a bookcase's); one class-sized box each would lie across its neighbours (which one renders
    is a matter of depth-buffer ties).  They share their joint span instead, each up to halfway
    to the next one's id point."""
    shelves = sorted((r for r in recs if r.cls == "Shelf"), key=lambda r: (r.z, r.id))
    done = set()
    for a in shelves:
        if a.id in done:
            continue
        group, k = [a], 1 if abs(math.cos(a.yaw)) > 0.5 else 0    # the axis along the front
        for b in shelves:
            if b is not a and b.id not in done and abs(b.z - a.z) < 0.05 and \
                    abs(math.remainder(a.yaw - b.yaw, 2 * math.pi)) < 0.1 and \
                    any(builder.overlap(builder.footprint(b), builder.footprint(g)) for g in group):
                group.append(b)
        if len(group) < 2:
            continue
        feet = [builder.footprint(r) for r in group]
        lo, hi = min(f[k] for f in feet), max(f[k + 2] for f in feet)
        group.sort(key=lambda r: (parse_id(r.id)[1][k], r.id))
        at = [parse_id(r.id)[1][k] for r in group]
        cuts = [lo] + [(p + q) / 2 for p, q in zip(at, at[1:])] + [hi]
        for r, p0, p1 in zip(group, cuts, cuts[1:]):
            if p1 - p0 < 0.05:
                continue
            if k == 1:
                r.y = (p0 + p1) / 2
            else:
                r.x = (p0 + p1) / 2
            r.size = (r.size[0], round(p1 - p0, 4), r.size[2])
            done.add(r.id)


def clear_doors(recs: List[Receptacle], traj, clear: float, openable: Dict[str, list] = None) -> None:
    """Where the expert opened or closed a container, its door or drawer cleared the agent (ALFRED's
    doors fail against the agent too), so our primitive's front must also clear that spot: narrow a
    door (or make a drawer shallower, its front kept), trying the hinge on either side each time,
    until the swing misses a robot of radius ``clear`` there.  Where the expert does not open it,
    the pose the floor plan's ``openable`` file gives is that spot (the expert's own spots,
    where there are some, measure this trajectory's scene better: 1 valid_seen replay of 251
    was lost when both had to hold)."""
    by_id = {r.id: r for r in recs}
    poses = expert_poses(traj)
    spots: Dict[str, list] = {}
    for k, a in enumerate(traj["plan"]["low_actions"]):
        api = a["api_action"]
        if api["action"] in ("OpenObject", "CloseObject") and api.get("objectId") in by_id:
            x, y, _ = frames.thor_to_map(poses[k][0], 0.0, poses[k][1])
            spots.setdefault(api["objectId"], []).append((x, y))
    for rid, pose in (openable or {}).items():
        if rid in by_id and rid not in spots and builder.recep_spec(by_id[rid].cls).get("open"):
            x, y, _ = frames.thor_to_map(float(pose[0]), 0.0, float(pose[1]))
            spots[rid] = [(x, y)]
    for rid, pts in spots.items():
        _clear(by_id[rid], pts, clear)


def _clear(r: Receptacle, pts, clear: float) -> None:
    for _ in range(24):
        if not any(swing_hits(r, x, y, clear) for x, y in pts):
            return
        r.hinge = -r.hinge                       # the door hung on its other side?
        if not any(swing_hits(r, x, y, clear) for x, y in pts):
            return
        r.hinge = -r.hinge
        sx, sy, sz = r.size
        slide = builder.recep_spec(r.cls).get("open") == "slide"
        # A door's swing is as wide as the door: narrow it first; a drawer's as deep as its
        # body: make it shallower first.  A fridge's one door is its whole front, and a fridge
        # narrowed to clear the expert holds nothing (FloorPlan11's: 0.2 m), so below
        # FRIDGE_MIN_WIDTH it steps back first, down to FRIDGE_MIN_DEPTH deep.
        fridge = r.cls == "Fridge" and sy <= FRIDGE_MIN_WIDTH
        if fridge and sx > FRIDGE_MIN_DEPTH:
            r.size = (round(sx - 0.05, 4), sy, sz)
            r.x, r.y = r.x - 0.025 * math.cos(r.yaw), r.y - 0.025 * math.sin(r.yaw)
        elif sy > MIN_DOOR and (not slide or sx <= 0.3):
            r.size = (sx, round(sy - 0.05, 4), sz)
        elif sx > 0.3:
            # a door at its narrowest steps its front back; a shallower drawer slides out less,
            # so it keeps its front where it was, in view under the counter's edge
            back = 1 if slide else -1
            r.size = (round(sx - 0.05, 4), sy, sz)
            r.x, r.y = r.x + back * 0.025 * math.cos(r.yaw), r.y + back * 0.025 * math.sin(r.yaw)
        else:
            return


def swing_hits(r: Receptacle, x: float, y: float, radius: float) -> bool:
    """Whether the door (hinged at the front on its hinge side, swinging out) or drawer of ``r`` passes
    within ``radius`` of (x, y) while it opens; the same geometry as the world builder's."""
    sx, sy, _ = builder.recep_size(r)
    c, s = math.cos(r.yaw), math.sin(r.yaw)
    u, v = c * (x - r.x) + s * (y - r.y), r.hinge * (s * (x - r.x) - c * (y - r.y))   # v mirrored: hinge at -v
    pad = radius + builder.DOOR_T
    if builder.recep_spec(r.cls).get("open") == "slide":
        reach = sx / 2 + builder.SLIDE_OPEN * sx
        return u - reach < pad and abs(v) < sy / 2 + pad and u > -sx / 2
    hu, hv = sx / 2, -sy / 2
    for k in range(1, 19):                          # every 5 degrees of the quarter turn
        t = math.radians(5 * k)
        du, dv = math.sin(t), math.cos(t)
        along = min(max((u - hu) * du + (v - hv) * dv, 0.0), sy)
        if math.hypot(u - hu - along * du, v - hv - along * dv) < pad:
            return True
    return False
