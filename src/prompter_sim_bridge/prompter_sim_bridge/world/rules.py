"""ALFRED's interaction rules: target by mask IoU, visibility and reach, then what each action may do.

Every function returns ``(ActionResult, message)`` and changes nothing when it fails; the message
is for people (logs, the episode record), the code is all the robot is told.  State changes
follow ALFRED's env: heat = in a microwave when it is switched on (or put into one that is on),
cool = in a fridge when it is closed, clean = in a sink basin when its faucet is switched on (or
put into one whose faucet runs); each only for the classes the vocabulary marks heatable,
coolable, cleanable.  Reach is the horizontal distance from the robot centre to the
target's NEAREST VISIBLE point, measured from the rendered depth: a long counter is reachable
from anywhere along it (its centre could be 2 m away), and the sim measures exactly what a
controller can measure from depth and camera pose (docs/design.md §8.3, "corrected reach").
"""
from __future__ import annotations

import math
from typing import List, Tuple

import numpy as np
import pybullet as p

from prompter_common import vocabulary as V
from prompter_common.action_result import ActionResult as R

from . import builder, placement
from .scene import Receptacle, SceneObject

WATER_HOLDERS = ("Cup", "Mug", "Bowl", "Pot", "Kettle", "WateringCan")


def interact(world, action: str, mask: np.ndarray) -> Tuple[R, str]:
    obs = world.obs
    if not mask.any():
        return R.NOTHING_UNDER_MASK, f"{action}: the mask is empty"
    inter = np.bincount(obs.instances[mask], minlength=len(world._area))
    union = world._area[: len(inter)] + int(mask.sum()) - inter
    iou = inter / np.maximum(union, 1)
    iou[0] = 0.0
    held = world.built.id_of.get(world.holding) if world.holding else None
    if held is not None and held < len(iou):
        iou[held] = 0.0
    iid = int(np.argmax(iou))
    if iou[iid] <= 0.0:
        return R.NOTHING_UNDER_MASK, f"{action}: nothing under the mask"
    dist = _reach_distance(world, iid)
    cls = world.built.labels[iid]
    if dist > world.profile.arm.reach:
        return R.OUT_OF_REACH, f"{action}: {cls} is out of reach ({dist:.2f} m > {world.profile.arm.reach:g} m)"
    sid = world.built.name_of[iid]
    return HANDLERS[action](world, sid, cls)


def _reach_distance(world, iid: int) -> float:
    pts = world.points_of(iid)
    return float(np.min(np.hypot(pts[:, 0] - world.x, pts[:, 1] - world.y)))


# -- scene queries -----------------------------------------------------------------------------
def _entity(world, sid: str):
    return world.scene.receptacle(sid) or world.scene.object(sid)


def _contents(world, sid: str) -> List[SceneObject]:
    """Everything on or in ``sid``, recursively (an apple on a plate in the fridge)."""
    out, frontier = [], [sid]
    while frontier:
        kids = [o for o in world.scene.objects if o.parent in frontier]
        out += kids
        frontier = [o.id for o in kids]
    return out


def _placeable(obj_cls: str, recep_cls: str) -> bool:
    try:
        return V.can_place(obj_cls, recep_cls)
    except V.UnknownClassError:
        return False


# -- actions ----------------------------------------------------------------------------------
def pickup(world, sid, cls):
    o = world.scene.object(sid)
    if o is None or cls not in V.PICKUPABLE:
        return R.NOT_INTERACTABLE, f"PickupObject: {cls} cannot be picked up"
    if world.holding:
        return R.INVALID, f"PickupObject: already holding {world.scene.object(world.holding).cls}"
    world.holding, o.parent = sid, None
    for x in [o] + _contents(world, sid):      # what is on a plate goes with the plate
        world.built.pose_object(x, hidden=True)
    return R.OK, f"picked up {cls}"


def put(world, sid, cls):
    if not world.holding:
        return R.INVALID, "PutObject: not holding anything"
    held = world.scene.object(world.holding)
    target = _entity(world, sid)
    is_recep = isinstance(target, Receptacle)
    if not (is_recep or cls in V.MOVABLE_RECEPTACLES):
        return R.NOT_INTERACTABLE, f"PutObject: {cls} is not a receptacle"
    if not _placeable(held.cls, cls):
        return R.NOT_INTERACTABLE, f"PutObject: a {held.cls} cannot be put in/on a {cls}"
    if cls in V.OPENABLE and not target.is_open:
        return R.CLOSED, f"PutObject: {cls} is closed"
    spot = placement.free_spot(world, target, held) if is_recep else (target.x, target.y, _top(target), held.yaw)
    if spot is None:
        return R.RECEPTACLE_FULL, f"PutObject: no room for the {held.cls} on the {cls}"
    x, y, z_surface, held.yaw = spot
    dx, dy = x - held.x, y - held.y
    dz = z_surface + builder.object_half_height(held.cls) - held.z
    for o in [held] + _contents(world, held.id):
        o.x, o.y, o.z = o.x + dx, o.y + dy, o.z + dz
        world.built.pose_object(o)
    held.parent, world.holding = sid, None
    _apply_appliances(world, [held] + _contents(world, held.id))
    return R.OK, f"put {held.cls} on {cls}"


def open_(world, sid, cls, is_open=True):
    verb = "OpenObject" if is_open else "CloseObject"
    target = _entity(world, sid)
    if cls not in V.OPENABLE:
        return R.NOT_INTERACTABLE, f"{verb}: {cls} cannot be opened or closed"
    if target.is_open == is_open:
        return R.ALREADY, f"{verb}: {cls} is already {'open' if is_open else 'closed'}"
    if isinstance(target, SceneObject):        # a Box: a state only, it has no lid geometry
        target.is_open = is_open
        return R.OK, f"{'opened' if is_open else 'closed'} {cls}"
    b = world.built
    kind, value = b.joint_of[sid]
    body = b.body_of[sid]
    # The door sweeps through intermediate angles and must not pass through the robot on the way
    # (World(door_check="final") tests the end pose only).
    for frac in ((0.25, 0.5, 0.75, 1.0) if world.door_check == "sweep" else (1.0,)):
        q = value * (frac if is_open else 1.0 - frac)
        p.resetJointState(body, 0, q, physicsClientId=b.client)
        if world.robot_hits(body, link=0):
            b.set_open(sid, target.is_open)
            return R.DOOR_HITS_ROBOT, f"{verb}: the {cls}'s {'drawer' if kind == 'slide' else 'door'} would hit the robot"
    target.is_open = is_open
    if kind == "slide":                        # a drawer carries what is in it
        shift = value * (1 if is_open else -1)
        ux, uy = math.cos(target.yaw) * shift, math.sin(target.yaw) * shift
        for o in _contents(world, sid):
            o.x, o.y = o.x + ux, o.y + uy
            b.pose_object(o)
    if not is_open and cls == "Fridge":
        for o in _contents(world, sid):
            if o.cls in V.COOLABLE:
                o.cold = True                  # ALFRED's cooled/heated sets only grow: a heated thing stays heated
    return R.OK, f"{'opened' if is_open else 'closed'} {cls}"


def close(world, sid, cls):
    return open_(world, sid, cls, is_open=False)


def toggle(world, sid, cls, on=True):
    verb = "ToggleObjectOn" if on else "ToggleObjectOff"
    if cls not in V.TOGGLEABLE:
        return R.NOT_INTERACTABLE, f"{verb}: {cls} cannot be switched on or off"
    if cls == "Faucet":                        # the faucet's state is its sink's
        sid = next(r for r, f in world.built.faucet_of.items() if f == sid)
    target = _entity(world, sid)
    if target.is_on == on:
        return R.ALREADY, f"{verb}: {cls} is already {'on' if on else 'off'}"
    target.is_on = on
    _paint(world, target)
    if on:
        _apply_appliances(world, _contents(world, sid))
    return R.OK, f"switched {cls} {'on' if on else 'off'}"


def toggle_off(world, sid, cls):
    return toggle(world, sid, cls, on=False)


def slice_(world, sid, cls):
    held = world.scene.object(world.holding) if world.holding else None
    if held is None or held.cls not in V.KNIVES:
        return R.INVALID, "SliceObject: needs a knife in hand"
    o = world.scene.object(sid)
    if o is None or cls not in V.SLICEABLE or o.sliced:
        return R.NOT_INTERACTABLE, f"SliceObject: {cls} cannot be sliced"
    world.scene.objects.remove(o)
    world.built.remove_object(sid)
    for piece in pieces_of(o):
        world.scene.objects.append(piece)
        world.built.add_object(piece)
    return R.OK, f"sliced {cls}"


def pieces_of(o: SceneObject) -> List[SceneObject]:
    """What slicing ``o`` leaves where it lay: its spec's pieces in a row along its x axis."""
    piece_cls, n = builder.object_spec(o.cls).get("slices", [o.cls + "Sliced", 1])
    thick = builder.object_spec(piece_cls)["size"][0]
    z = o.z - builder.object_half_height(o.cls) + builder.object_half_height(piece_cls)
    out = []
    for k in range(n):
        off = (k - (n - 1) / 2) * thick * 1.2
        out.append(SceneObject(id=f"{o.id}|{piece_cls}_{k}", cls=piece_cls, x=o.x + math.cos(o.yaw) * off,
                               y=o.y + math.sin(o.yaw) * off, z=z, yaw=o.yaw, parent=o.parent, sliced=True,
                               hot=o.hot, cold=o.cold, clean=o.clean, dirty=o.dirty))
    return out


HANDLERS = {
    "PickupObject": pickup, "PutObject": put, "OpenObject": open_, "CloseObject": close,
    "ToggleObjectOn": toggle, "ToggleObjectOff": toggle_off, "SliceObject": slice_,
}


# -- state and placement helpers --------------------------------------------------------------
def _apply_appliances(world, objs: List[SceneObject]) -> None:
    for o in objs:
        r = world.scene.resting_place(o)
        if r is None or not r.is_on:
            continue
        if r.cls == "Microwave" and o.cls in V.HEATABLE:
            o.hot = True
        elif r.cls == "SinkBasin":
            if o.cls in V.CLEANABLE:
                o.clean, o.dirty = True, False
            if o.cls in WATER_HOLDERS:
                o.filled = True


def _paint(world, target) -> None:
    b = world.built
    if isinstance(target, Receptacle) and target.cls == "SinkBasin":
        spec = builder.classes()["parts"]["Faucet"]
        b.set_colour(b.faucet_of[target.id], spec["rgb_on"] if target.is_on else spec["rgb"])
        return
    spec = builder.recep_spec(target.cls) if isinstance(target, Receptacle) else builder.object_spec(target.cls)
    if "rgb_on" in spec:
        b.set_colour(target.id, spec["rgb_on"] if target.is_on else spec["rgb"])


def _top(o: SceneObject) -> float:
    return o.z + builder.object_half_height(o.cls)
