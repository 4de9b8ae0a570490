"""The object memory: what the robot did to objects, remembered to act right later.

Prompter's subtasks presume it: a re-pickup (heat, cool, clean) takes the object the robot put
down (``Stash``), not another of its class; the second of two objects is not the first one
again; a container it opened is open.  The robot also remembers the instances it set aside or
ruled out, the receptacles that refused an object, and where a mask was another object's;
what a pickup took it learns from the next view (``_check_pickup``), and a wrong one goes back
at once (``PUT_BACK``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np

from prompter_common import vocabulary as V
from prompter_common.action_result import ActionResult as R

from .instance_memory import InstanceMemory, Sight
from .local_adjustment_planner import REACH_SLACK
from .map_lookup import Place
from .policy_types import Decision, MapView, can_hold, iou, mask_depth, pose_key
from .triangulation import Ray, mask_ray, pixel_ray, segment_miss

STASH_MARGIN = 0.15        # how far outside a receptacle's seen box a stashed object may show, m
STASH_MISS = 0.25          # a later view's ray passes this near the line of the put: the object put, m
STASH_Z_WEIGHT = 0.4       # ... heights counting this much
MISCAST_STRIKES = 2        # answers that the mask was another object's before a place is ruled out
STILL_IOU = 0.5            # after a pickup, a mask of the target's class this like the one acted on: still there
PUT_BACK = "put back"      # the planner of the put that undoes a wrong pickup


@dataclass
class Stash:
    """An object the robot put into a receptacle: for a re-pickup (heat, cool, clean) that object,
    not another of its class, so one lying in the receptacle's box; for the first of two objects
    put in place, not that one again.

    Where perception keeps no ids, learned depth can place the object and the receptacle half a
    metre apart, from views taken from different sides; the put's own line of sight does not
    depend on depth: the object lies on it, within the arm's reach (``sight``, ``length``).  A
    later view whose ray passes near that segment sees the object put."""
    cls: str
    instance: Optional[int]    # the object's id, where perception keeps ids
    lo: np.ndarray             # receptacle's x, y box, grown by STASH_MARGIN
    hi: np.ndarray
    lost: bool = False         # looked there and did not see it: any instance will do
    sight: Optional[Ray] = None   # the put's aim (``Policy._aim``)
    shut: bool = False            # closed in by the robot: in no view until opened
    length: float = 0.0           # how far along it the put can have landed, m
    alias: Optional[str] = None   # the class the network gave what appeared there (``put_alias``)

    @classmethod
    def around(cls, obj: str, instance: Optional[int], receptacle_points: np.ndarray,
               sight: Optional[Ray] = None, reach: float = 0.0) -> "Stash":
        xy = receptacle_points[:, :2]
        # the arm's reach is horizontal; along a ray tilted down it is longer
        length = reach / max(float(np.hypot(*sight.direction[:2])), 0.3) if sight is not None else 0.0
        return cls(obj, instance, xy.min(axis=0) - STASH_MARGIN, xy.max(axis=0) + STASH_MARGIN,
                   sight=sight, length=length)

    def holds(self, points: np.ndarray, instance: Optional[int] = None, ray: Optional[Ray] = None) -> bool:
        if instance is not None and instance == self.instance:
            return True
        c = np.median(points[:, :2], axis=0) if len(points) else None
        if c is not None and bool(np.all(c >= self.lo) and np.all(c <= self.hi)):
            return True
        return ray is not None and self.seen_along(ray)

    def seen_along(self, ray: Ray) -> bool:
        """Whether ``ray`` passes within STASH_MISS of the put's line of sight, in front of it.
        Heights count STASH_Z_WEIGHT as much: the object stands on a surface above or below the
        point aimed at (a toilet's tank above its bowl)."""
        return self.sight is not None and self.miss(ray) <= STASH_MISS

    def miss(self, ray: Ray) -> float:
        """How far ``ray`` passes from the put's line of sight, m."""
        return segment_miss(ray, self.sight, 0.2, max(self.length, 0.2), STASH_Z_WEIGHT)


class ObjectMemory:
    """What moved where, and which instances to leave alone (a part of ``policy.Policy``)."""

    def _reset_object_memory(self):
        self.full = InstanceMemory()           # receptacles that refused an object (full)
        self.miscast = InstanceMemory()        # class -> where its mask was another object's (strikes)
        self.ignored = InstanceMemory()        # instance -> step until which it is set aside
        self.opened = InstanceMemory()         # containers this robot opened and has not closed
        self.stash: Optional[Stash] = None
        self.placed: List[Stash] = []          # objects already put in the final receptacle
        self.held: Optional[Tuple[Optional[int], str]] = None   # (id if kept, class) of the object in hand
        self.last_act: Optional[Tuple[str, tuple, np.ndarray]] = None   # (class, pose, mask) of the last success
        self.put_back: Optional[Tuple[tuple, np.ndarray, str]] = None   # (pose, mask, class) of a wrong pickup
        self.pickup: Optional[tuple] = None    # a pickup the next view is to confirm (``_check_pickup``)

    def _done(self, decision: Decision, pts: np.ndarray, world: MapView, instance: Optional[int],
              sight: Optional[Ray] = None, changed: bool = True):
        """A subtask succeeded: remember what moved where (``sight``: where the robot aimed;
        ``changed``: False where the simulator found the state already so), then on to the next
        subtask."""
        cls, action = self.subtask
        if action == "PickupObject":
            self.held = (instance, cls)
            self._overlay(self.forgotten, cls).add_points(world, pts)   # it is no longer there
            if self.stash is not None and self.stash.cls == cls:
                self.stash = None
        elif action == "PutObject" and self.held is not None:
            final = [c for c, a in self.subtasks if a == "PutObject"][-1]
            later = [c for c, a in self.subtasks[self.k + 1:] if a == "PickupObject"]
            held, obj = self.held
            if cls == final and len(pts):   # the first of two objects must not be picked again from where it belongs
                self.placed.append(Stash.around(obj, held, pts, sight, self.profile.arm.reach + REACH_SLACK))
                # nor looked for there by map lookup: what the map holds of it there is this one
                self._overlay(self.forgotten, obj).add_points(world, pts)
            elif obj in later and len(pts):
                self._stash(obj, held, pts, sight)
            self.held = None
        if action == "SliceObject" and len(pts) and self.p.pieces_by_place:
            self._remember_cut(cls, pts)
        if action == "PickupObject" and self.pieces is not None and self.pieces[0] == cls:
            self._piece_taken()
        if action == "OpenObject":
            self.opened.add(cls, pts, instance=instance)
        elif action == "CloseObject":
            self.opened.discard(cls, pts, instance)
            if changed and self.placed and self.k and self.subtasks[self.k - 1] == (cls, "PutObject"):
                # what was just put in is shut in now, out of every later view; "already closed"
                # means the mask was another door's, and the first object still shows
                self.placed[-1].shut = True
        if action == "OpenObject" and self.k == self.probe and len(pts):
            self.probe = None
            target = next((c for c, a in self.subtasks[self.k + 1:]), None)
            if target is not None:   # look inside from close by
                self.focus.append(Place(target, pts, self.p.inspect_reach_m, "inspect"))
        self.k += 1
        self._new_subtask()

    def _stash(self, obj, instance, pts, sight):
        """Remember where ``obj`` was put down, to pick it up from there again."""
        self.stash = Stash.around(obj, instance, pts, sight, self.profile.arm.reach + REACH_SLACK)
        self.focus.append(Place(obj, pts, self.p.inspect_reach_m, "stash"))

    def _rule_out(self, world, cls, pts) -> None:
        """Never act on ``cls`` where ``pts`` lie again, nor look for it there."""
        self._overlay(self.excluded, cls).add_points(world, pts)
        self._overlay(self.forgotten, cls).add_points(world, pts)

    def _set_aside(self, frame, cls, instance, pts, mask) -> None:
        """Leave this instance alone for a while (``ignore_steps``) and explore instead."""
        self.ignored.add(cls, pts, self.t + self.p.ignore_steps, self._id(frame, instance), self._sight(frame, mask))
        self.stand, self.pending = None, []

    def _miscast(self, frame, world, cls, instance, pts, mask) -> None:
        """The mask was another object's: look elsewhere, and after a second such answer from
        that place never there again."""
        key, sight = self._id(frame, instance), self._sight(frame, mask)
        strikes = self.miscast.get(cls, pts, 0, key, sight) + 1
        if strikes >= MISCAST_STRIKES:
            self._rule_out(world, cls, pts)
        self.miscast.add(cls, pts, strikes, key, sight)
        self._set_aside(frame, cls, instance, pts, mask)

    def _check_pickup(self, frame, world) -> None:
        """The view after a pickup, from where it was made: with the target still under the
        mask (the mask spilled onto a neighbour, and that was taken), the subtask is not done,
        that place is the neighbour's and what was taken goes back at once; otherwise the
        pickup is done."""
        pose, decision, pts = self.pickup
        self.pickup = None
        cls = self.subtask[0]
        if pose == pose_key(frame) and self._still_there(frame, cls, decision):
            # what was taken the robot cannot name: held as "" (it goes back onto any receptacle)
            self._miscast(frame, world, cls, decision.instance, pts, decision.mask)
            self.failed_at.add((pose, "PickupObject"))
            self.held = (None, "")
            self.put_back = (pose, decision.mask, "")
            self.retries += 1
            self._give_up_after_retries(decision, "took another object instead")
            return
        self._done(decision, pts, world, self._id(frame, decision.instance))

    def _still_there(self, frame, cls, decision) -> bool:
        """Whether the frame shows the instance acted on: its id where perception keeps ids,
        else a mask of its class much like the one acted on."""
        if frame.stable_ids:
            return decision.instance in frame.labels
        return any(c == cls and iou(frame.instances == i, decision.mask) >= STILL_IOU
                   for i, c in frame.labels.items())

    def _put_back_answer(self, code: R, frame):
        """Where the wrong object could not go back, it goes onto the largest surface in view
        that takes it (any receptacle, for an object the robot could not name), as a subtask of
        its own; with none in view the robot gives up."""
        other = self.held[1] if self.held else None
        if code.ok or other is None:
            self.held = None
            return
        sizes = {}
        for i, c in frame.labels.items():
            if can_hold(c, other) if other else c in V.RECEPTACLES:
                sizes[c] = sizes.get(c, 0) + int((frame.instances == i).sum())
        if not sizes:
            self.reason = f"holding a{' ' + other if other else 'n object'} picked up by mistake: {code.name}"
            del self.subtasks[self.k:]
            return
        self.subtasks.insert(self.k, (max(sizes, key=sizes.get), "PutObject"))
        self._new_subtask()

    # -- keys of the memory ------------------------------------------------------------------------
    @staticmethod
    def _aim(frame, mask) -> Optional[Ray]:
        """The ray through the mask's pixel nearest the image centre: an object is put down
        where the robot looks (ALFRED's PutObject keeps it in view, near the middle)."""
        v, u = np.nonzero(mask)
        if not len(u):
            return None
        k = int(np.argmin((u - frame.intrinsics.cx) ** 2 + (v - frame.intrinsics.cy) ** 2))
        return pixel_ray(float(u[k]), float(v[k]), frame.intrinsics, frame.camera_position, frame.camera_rotation)

    @staticmethod
    def _sight(frame, mask) -> Optional[Sight]:
        """The ray to the mask and its range by the frame's depth, where perception keeps no ids
        (with ids an instance is known by its id)."""
        ray = None if frame.stable_ids else mask_ray(mask, frame.intrinsics, frame.camera_position,
                                                     frame.camera_rotation)
        z = mask_depth(frame, mask)
        return None if ray is None or not math.isfinite(z) else Sight(ray, ray.per_depth * z)

    @staticmethod
    def _id(frame, instance) -> Optional[int]:
        """An instance's id as a key of the policy's memory, where perception keeps ids."""
        return instance if frame.stable_ids else None
