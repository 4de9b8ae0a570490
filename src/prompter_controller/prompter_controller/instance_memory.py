"""Instances the policy has dealt with (opened, set aside, found full), recognised again by their
id where perception keeps one id per object (gt vision), else by where they lie.

The learned network numbers the instances of every frame afresh (id 3 is a cabinet now and a
mug next frame), so there an instance seen again is the remembered one when most of its 3D
points lie near the points it had then (a partial view is a subset of the same surface), or
its centre does, or, where the entry keeps its sight (the ray to it and the range the frame's
depth gave), its ray passes near that one's around both ranges: learned depth that moves an
object half a metre between two views still sees it along rays that cross at it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, List, Optional

import numpy as np
from scipy.spatial import cKDTree

from .triangulation import RANGE_RATIO, Ray, segment_miss

NEAR_M = 0.15          # a point this close to a remembered one is on the same surface
SHARE = 0.5            # ... and this share of an instance's points must be
CENTRE_M = 0.2         # or its centre this close to the remembered centre
MAX_POINTS = 300       # points kept per entry
SIGHT_MISS = 0.25      # two rays passing this near, around both ranges: one object, m
SIGHT_Z_WEIGHT = 0.4   # ... heights counting this much (the median pixel of a big object moves)


@dataclass
class Sight:
    """The ray to an instance's median pixel and its range along it by the frame's depth, m."""
    ray: Ray
    range: float

    def meets(self, other: "Sight") -> bool:
        lo, hi = RANGE_RATIO
        return segment_miss(other.ray, self.ray, lo * self.range, hi * self.range, SIGHT_Z_WEIGHT,
                            ahead=lo * other.range, within=hi * other.range) <= SIGHT_MISS


@dataclass(eq=False)       # entries are found by place, removed by identity
class _Entry:
    cls: str
    instance: Optional[int]
    centre: np.ndarray
    tree: cKDTree
    value: Any
    sight: Optional[Sight] = None


class InstanceMemory:
    def __init__(self):
        self.entries: List[_Entry] = []

    def add(self, cls: str, points: np.ndarray, value: Any = True, instance: Optional[int] = None,
            sight: Optional[Sight] = None):
        """Remember the instance of ``cls`` whose map points (N, 3) are ``points`` (and whose id
        is ``instance``, if ids are kept, or else its ``sight``); one seen again replaces its
        old entry (and value)."""
        self.discard(cls, points, instance, sight)
        if instance is None and not len(points):
            return
        pts = np.asarray(points, float).reshape(-1, 3)[:: max(1, len(points) // MAX_POINTS)]
        centre = np.median(pts, axis=0) if len(pts) else np.zeros(3)
        self.entries.append(_Entry(cls, instance, centre, cKDTree(pts), value, sight))

    def get(self, cls: str, points: np.ndarray, default: Any = None, instance: Optional[int] = None,
            sight: Optional[Sight] = None) -> Any:
        """The value remembered for this instance, or ``default`` if it was never seen."""
        e = self._find(cls, points, instance, sight)
        return default if e is None else e.value

    def __contains__(self, item) -> bool:
        """``(cls, points)``, ``(cls, points, instance)`` or ``(cls, points, instance, sight)`` in memory."""
        return self._find(*item) is not None

    def discard(self, cls: str, points: np.ndarray, instance: Optional[int] = None, sight: Optional[Sight] = None):
        e = self._find(cls, points, instance, sight)
        if e is not None:
            self.entries.remove(e)

    def _find(self, cls: str, points: np.ndarray, instance: Optional[int] = None,
              sight: Optional[Sight] = None) -> Optional[_Entry]:
        if instance is not None:
            return next((e for e in self.entries if e.instance == instance), None)
        if not len(points):
            return None
        pts = np.asarray(points, float)
        pts = pts[:: max(1, len(pts) // MAX_POINTS)]
        centre = np.median(pts, axis=0)
        best, best_share = None, 0.0
        for e in self.entries:
            if e.cls != cls or e.instance is not None:
                continue
            share = float(np.mean(e.tree.query(pts, distance_upper_bound=NEAR_M)[0] <= NEAR_M))
            if np.linalg.norm(centre - e.centre) <= CENTRE_M or (
                    sight is not None and e.sight is not None and e.sight.meets(sight)):
                share = max(share, 1.0)
            if share >= SHARE and share > best_share:
                best, best_share = e, share
        return best
