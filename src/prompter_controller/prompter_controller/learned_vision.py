"""Compensations for learned vision: what Prompter's planners need that a learned detector and
learned depth get wrong, each behind a switch of ``PolicyParams`` that ground-truth vision
leaves off (the gt path enters this module only to reset its state).

- ``triangulate``: the target placed where its rays over the frames of a subtask cross, not at
  one frame's depth, which learned depth can get wrong by half;
- ``see_through``: the obstacles that depth drew on the line of sight to a triangulated target
  are not there, or the target would not show;
- ``pieces_by_place``: a sliced piece is any pickupable where the robot cut (a detector that
  never saw one names it after what it resembles);
- ``put_alias``: what was put down is what the network saw appear there (it may call it
  something else), where perception gives ids per frame.
"""
from __future__ import annotations

import math
from typing import Dict, List, Optional, Tuple

import cv2
import numpy as np

from prompter_common import vocabulary as V

from .map_lookup import Place
from .policy_types import iou, mask_depth, pose_key
from .triangulation import RANGE_RATIO, Triangulator, cut_by_edge, mask_ray, miss, range_scale, rescale

PIECE_MISS = 0.15          # a piece's ray passes this near where the robot cut, m
SEE_THROUGH_SHORT = 0.6    # a line of sight to a triangulated target is clear to this short of it (a counter), m
NEW_IOU = 0.3              # a mask after the put overlapping one before by less: something new there


class LearnedVision:
    """The compensations' state and steps (a part of ``policy.Policy``)."""

    def _reset_learned_vision(self):
        self.rays, self.rays_of, self.triangulated = Triangulator(), None, False
        self.pieces: Optional[Tuple[str, np.ndarray]] = None   # (sliced class, where the robot cut)
        self.before_put: Optional[Tuple[tuple, np.ndarray, Dict[int, str]]] = None   # (pose, instances, labels)

    # -- triangulate, see_through ----------------------------------------------------------------
    def _triangulate(self, frame, cls, mask, pts) -> np.ndarray:
        """``pts`` moved along their rays to where the target's rays over the frames of this
        subtask cross; unmoved where they do not cross at this instance."""
        if self.rays_of != (self.k, cls):          # a new target: its own rays
            self.rays.reset()
            self.rays_of = (self.k, cls)
        ray = mask_ray(mask, frame.intrinsics, frame.camera_position, frame.camera_rotation)
        if not cut_by_edge(mask):
            self.rays.add(ray)
        p = self.rays.estimate()
        if p is None or miss(ray, p) > 2 * self.rays.max_miss:   # none yet, or not this instance's
            return pts
        scale = range_scale(ray, mask_depth(frame, mask), p)
        if not RANGE_RATIO[0] <= scale <= RANGE_RATIO[1]:
            return pts          # farther from the frame's own depth than the network errs: a false crossing
        self.triangulated = True
        return rescale(pts, scale, ray.origin)

    def _see_through(self, frame, world):
        """The target's rays cross far beyond where one frame's depth put it (a microwave read at
        half its range): the obstacles the map drew from that depth between the robot and the
        target are not there, or the target would not show. A corridor along the line of sight,
        twice the robot's radius wide on each side, to SEE_THROUGH_SHORT short of the target, is
        cleared of them; where something was there after all, the robot's collisions mark it
        again."""
        p = self.rays.estimate()
        cam = np.asarray(frame.camera_position[:2], float)
        d = p[:2] - cam
        length = float(np.hypot(*d))
        if length <= SEE_THROUGH_SHORT:
            return
        ts = np.linspace(0.0, 1.0 - SEE_THROUGH_SHORT / length, max(2, int(length / world.resolution) * 2))
        line = world.grid.mask(cam + ts[:, None] * d, world.obstacles.shape)
        k = 2 * int(math.ceil(2 * self.radius / world.resolution)) + 1   # still traversable once inflated
        self.seen_through.add(world, cv2.dilate(line.astype(np.uint8), np.ones((k, k), np.uint8)).astype(bool))

    # -- pieces_by_place -------------------------------------------------------------------------
    def _remember_cut(self, cls, pts):
        """A slice succeeded: its pieces are wherever the robot cut."""
        cut = self.rays.estimate() if self.rays_of == (self.k, cls) else None
        cut = np.median(pts, axis=0) if cut is None else cut
        self.pieces = (cls + "Sliced", cut)
        self.focus.append(Place(cls + "Sliced", pts, self.p.inspect_reach_m, "cut"))

    def _piece_taken(self):
        self.pieces = None     # a piece in hand: a later re-pickup goes by where it was put
        self.focus = [f for f in self.focus if f.why != "cut"]

    def _pieces_in_view(self, frame) -> List[int]:
        """The instance of any pickupable class whose ray passes nearest where the robot cut, if
        within PIECE_MISS: a detector that never saw a sliced piece names it after what it
        resembles (a lettuce, a candle)."""
        near = {}
        for i, c in frame.labels.items():
            if c not in V.PICKUPABLE:
                continue
            ray = mask_ray(frame.instances == i, frame.intrinsics, frame.camera_position, frame.camera_rotation)
            if ray is not None:
                near[i] = miss(ray, self.pieces[1])
        best = min(near, key=near.get, default=None)        # the nearest, not the bowl beside it
        return [best] if best is not None and near[best] <= PIECE_MISS else []

    # -- put_alias -------------------------------------------------------------------------------
    def _note_put(self, frame):
        """A stash put succeeded: the view it was made from, to tell what appears there after it."""
        self.before_put = (pose_key(frame), frame.instances, dict(frame.labels))

    def _alias_put(self, frame):
        """The first view after a stash put, from where it was made: the network may call what
        the robot put down something else (a heated apple slice a candle, in a microwave); the
        largest pickupable that appeared on the put's line of sight is its look, for the
        re-pickup."""
        pose, before, labels = self.before_put
        self.before_put = None
        if self.stash is None or pose != pose_key(frame) or self.stash.sight is None:
            return
        new = {}
        for i, c in frame.labels.items():
            if c not in V.PICKUPABLE:
                continue
            m = frame.instances == i
            if any(labels[j] == c and iou(m, before == j) >= NEW_IOU for j in labels):
                continue   # there before the put
            ray = mask_ray(m, frame.intrinsics, frame.camera_position, frame.camera_rotation)
            if ray is not None and self.stash.seen_along(ray):
                new[c] = max(new.get(c, 0), int(m.sum()))
        if new:   # the largest: a mask flickering on the receptacle is small
            self.stash.alias = max(new, key=new.get)
