"""Map lookup: Prompter's planner for a target that is on the semantic map but not in view.

The robot walks to where the map holds the target, faces it and sweeps the horizon once; if
the target does not show, it is not there.  Before the map, it looks at the places it has its
own reasons for (``focus``): where it put the object down, a container it opened, where it cut.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional

import cv2
import numpy as np

from . import local_adjustment as LA
from .policy_types import Decision

LOOKUP_HEIGHT = 0.8        # assumed height of a target known only from the map, m


@dataclass
class Place:
    """Somewhere to go and look for ``target``: map points (N, 3), how near to stand, and why
    (``map``: where the target was seen; ``stash``: where the robot put it; ``inspect``: a
    receptacle that may hide it; ``cut``: where it sliced the object the pieces come from).
    ``stage``: walk -> arrived -> swept (then: not there)."""
    target: str
    points: np.ndarray
    reach: float
    why: str
    stage: str = "walk"


class MapLookup:
    """Walking to where the target is known to be (a part of ``policy.Policy``)."""

    def _reset_map_lookup(self):
        self.place: Optional[Place] = None     # the map lookup under way
        self.focus: List[Place] = []           # places to look at first (a stash, an opened container)

    def _known(self, world, cls) -> Optional[np.ndarray]:
        """Cells where the map holds evidence of ``cls`` not yet ruled out, or None."""
        layer = world.layers.get(cls)
        if layer is None:
            return None
        known = (layer >= self.p.layer_threshold) & ~self._overlay(self.forgotten, cls).window(world)
        return known if known.any() else None

    def _components(self, world, known: np.ndarray) -> List[np.ndarray]:
        """Cells of each separate blob of ``known`` (an instance, roughly)."""
        n, lab = cv2.connectedComponents(cv2.dilate(known.astype(np.uint8), np.ones((5, 5), np.uint8)))
        lab = np.where(known, lab, 0)
        blobs = [np.argwhere(lab == k) for k in range(1, n)]
        return [b for b in blobs if len(b)]

    def _cells_to_points(self, world, cells: np.ndarray) -> np.ndarray:
        cells = cells[:: max(1, len(cells) // 400)]
        xy = np.array([world.grid.xy(r, c) for r, c in cells]).reshape(-1, 2)
        return np.column_stack([xy, np.full(len(xy), LOOKUP_HEIGHT)])

    def _blob_distance(self, frame, world, blob) -> float:
        r0, c0 = world.grid.cell(frame.pose[0], frame.pose[1])
        return float(np.min(np.hypot(blob[:, 0] - r0, blob[:, 1] - c0)))

    def _next_place(self, frame, world, cls) -> Optional[Place]:
        for i, place in enumerate(self.focus):
            if place.target == cls:
                return self.focus.pop(i)
        known = self._known(world, cls)
        if known is None:
            return None
        blob = min(self._components(world, known), key=lambda b: self._blob_distance(frame, world, b))
        return Place(cls, self._cells_to_points(world, blob), self.profile.arm.reach, "map")

    def _map_lookup(self, frame, world, traversable, cls) -> Optional[Decision]:
        for _ in range(4):    # a place ruled out at once lets the next one be tried in this step
            if self.place is None or self.place.target != cls:
                self.place = self._next_place(frame, world, cls)
                if self.place is None:
                    return None
            d = self._visit(frame, world, traversable, self.place)
            if d is not None:
                return d
            # looked from there and it is not in view: it is not there
            self._overlay(self.forgotten, cls).add_points(world, self.place.points)
            if self.place.why == "stash" and self.stash is not None:
                self.stash.lost = True
            self.place = None
        return None

    def _visit(self, frame, world, traversable, place: Place) -> Optional[Decision]:
        """Walk to a pose near the place, face it, sweep the horizon once; None when done."""
        if place.stage == "walk":
            place.stage = "arrived"
            self.stand = self._stand_near(frame, world, traversable, place)
            self.stand_planner = "map_lookup"
            if self.stand is not None:
                d = self._go_to_stand(frame, world, traversable)
                if d is not None:
                    return d
        if place.stage == "arrived":
            place.stage = "swept"
            c = self.profile.camera
            self.pending = (LA.horizon_actions(frame.horizon_deg, c.horizon_max_deg, c.horizon_step_deg)
                            + LA.horizon_actions(c.horizon_max_deg, c.horizon_min_deg, c.horizon_step_deg)
                            + LA.horizon_actions(c.horizon_min_deg, frame.horizon_deg, c.horizon_step_deg))
            if self.pending:
                return Decision(self.pending.pop(0), planner="map_lookup", message=f"looking for the {place.target}")
        return None

    def _stand_near(self, frame, world, traversable, place: Place):
        """The nearest pose within the place's reach (a close one to look into a receptacle),
        else within the arm's reach."""
        for reach in dict.fromkeys((place.reach, self.profile.arm.reach)):
            st = LA.standing_pose(place.points, traversable, world.grid, frame.pose, frame.horizon_deg,
                                  self.profile, self.subtask[1], offset=self.p.interaction_offset,
                                  mode="corrected", reach=reach)
            if st is not None:
                return st
        return None
