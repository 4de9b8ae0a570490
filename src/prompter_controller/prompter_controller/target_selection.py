"""Target selection: which instance in view, if any, is the target of the subtask.

Prompter's planner selection turns on it: a target in view goes to local adjustment.  Not every
instance of the class will do: not one the robot set aside, ruled out or already put in place,
and for the re-pickup of an object it put down, one that lies where it put it.  The target's map
points come from one frame's depth, or with ``triangulate`` from its rays over frames.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from . import local_adjustment as LA
from .object_memory import MISCAST_STRIKES
from .policy_types import Decision, MapView, pose_key


class TargetSelection:
    """Choosing the instance to act on (a part of ``policy.Policy``)."""

    def _target_in_view(self, frame, world, cls, action):
        """(instance, mask) of the instance to act on, or None: not a placed, ignored or excluded
        one, and for the re-pickup of a stashed object, one that lies where it was put."""
        stash = self.stash if (self.stash is not None and self.stash.cls == cls and not self.stash.lost
                               and action == "PickupObject") else None
        placed = [s for s in self.placed if s.cls == cls and not s.shut] if action == "PickupObject" else []
        excluded = self.excluded.get(cls)
        out = excluded.window(world) if excluded is not None else None
        # an instance's map points are needed only where something is remembered by place
        by_place = bool(self.ignored.entries or self.full.entries or self.miscast.entries or stash or placed
                        or out is not None)
        ids = []
        for i, c in frame.labels.items():
            if c != cls and (stash is None or c != stash.alias):
                continue
            key, m = self._id(frame, i), frame.instances == i
            pts = self._points(frame, m) if by_place else np.zeros((0, 3))
            # without ids, also the ray to it: learned depth may misplace it by half a metre
            sight = self._sight(frame, m) if by_place else None
            if (self.ignored.get(cls, pts, -1, key, sight) >= self.t or (cls, pts, key, sight) in self.full
                    or self.miscast.get(cls, pts, 0, key, sight) >= MISCAST_STRIKES):
                continue
            ray = sight.ray if sight is not None else None
            if stash is not None and not stash.holds(pts, key, ray):
                continue
            if any(s.instance == key if key is not None else s.holds(pts, ray=ray) for s in placed):
                continue
            if out is not None and len(pts) and _at(out, world, np.median(pts[:, :2], axis=0)):
                continue
            ids.append(i)
        if not ids and action == "PickupObject" and self.pieces and self.pieces[0] == cls:   # set with pieces_by_place
            ids = self._pieces_in_view(frame)
        chosen = LA.choose_instance(frame.instances, {i: cls for i in ids}, cls)
        if chosen is None or chosen[1].sum() < self.p.min_mask_pixels:
            return None
        return chosen

    def _points(self, frame, mask) -> np.ndarray:
        return LA.target_points(mask, frame.depth, frame.intrinsics, frame.camera_position, frame.camera_rotation)

    def _target_points(self, frame, cls, mask) -> np.ndarray:
        """The target's map points: one frame's depth, or with ``triangulate`` moved along their
        rays to where the target's rays over the frames of this subtask cross."""
        pts = self._points(frame, mask)
        self.triangulated = False
        if not self.p.triangulate or not len(pts):
            return pts
        return self._triangulate(frame, cls, mask, pts)

    def _act_again(self, frame, cls, action) -> Optional[Decision]:
        """The receptacle just acted on, from the same pose, where its mask was: a running
        faucet or a shut door may look unlike anything the detector learned, but it has not
        moved. Once, and only if the robot has not moved since."""
        last, self.last_act = self.last_act, None
        if last is None or last[0] != cls or last[1] != pose_key(frame) or (last[1], action) in self.failed_at:
            return None
        return Decision(action, mask=last[2], planner="local_adjustment", message=f"{cls} where it was last acted on")


def _at(mask: np.ndarray, world: MapView, xy) -> bool:
    r, c = world.grid.cell(*xy)
    return 0 <= r < mask.shape[0] and 0 <= c < mask.shape[1] and bool(mask[r, c])
