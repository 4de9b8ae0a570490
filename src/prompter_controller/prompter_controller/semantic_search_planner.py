"""Semantic search, the policy's planner with the target nowhere known: walk to a goal sampled
from sum_l p(target | l) * layer_l and look around there; with the goals spent, look into the
receptacles that may hold the target, most likely first by p(target | receptacle) (closed
containers opened first); with nothing left, look for what English calls by the same word.
The computation of goals and orders is in :mod:`prompter_controller.semantic_search`.
"""
from __future__ import annotations

from typing import Optional, Tuple

import cv2
import numpy as np

from prompter_common import vocabulary as V

from . import navigation as NAV
from . import semantic_search as SS
from .map_lookup import Place
from .policy_types import Decision, can_hold

GOALS_PER_STEP = 8         # search goals one step may rule out (unapproachable ones) before it turns


class SemanticSearch:
    """Searching for a target the map does not hold (a part of ``policy.Policy``)."""

    def _reset_semantic_search(self):
        self.goal: Optional[Tuple[float, float]] = None
        self.search_goals = 0
        self.looked_from: set = set()          # (x, y) where the robot looked around
        self.senses_tried: set = set()         # classes searched for in place of one of the same word

    def _semantic_search(self, frame, world, obstacles, traversable, cls) -> Decision:
        x, y, yaw = frame.pose
        grid = world.grid
        if self.search_goals >= self.p.max_search_goals:
            d = self._inspect_next(frame, world, cls)
            if d is not None:
                return d
        start = grid.cell(x, y)
        for _ in range(GOALS_PER_STEP):
            if self.goal is None:
                layers = {l: world.layers[l] for l in V.LANDMARKS if l in world.layers}
                cell, kind = SS.next_search_goal(cls, layers, self.provider, self.searched.window(world),
                                                 world.explored, obstacles, traversable, start, grid, self.rng,
                                                 landmarks=V.LANDMARKS if self.p.explore_unseen else ())
                if cell is None:
                    d = self._inspect_next(frame, world, cls)
                    if d is not None:
                        return d
                    d = self._other_sense(frame, world, cls)
                    if d is not None:
                        return d
                    self.reason = f"searched everywhere for {cls}"
                    del self.subtasks[self.k:]
                    return Decision("Stop", planner="semantic_search", message=self.reason)
                self.goal, self.goal_kind = grid.xy(*cell), kind
                self.search_goals += 1
            plan = NAV.plan_path(traversable, start, grid.cell(*self.goal), grid, goal_radius_m=self.p.search_arrive_m)
            if plan is not None:
                step = NAV.next_action(frame.pose, plan, self.profile)
                if step is not None:
                    return self._move(step, "semantic_search", plan, f"{self.goal_kind} goal for {cls}")
            # Arrived, or the robot's own moves get no nearer: never search here again.  A goal
            # that cannot be approached is ruled out as widely as a look-around would have.
            arrived = plan is not None and plan.distance_at(x, y) <= self.profile.base.step
            searched = np.zeros(world.obstacles.shape, bool)
            SS.mark_searched(searched, grid, frame.pose, 360.0, self.p.searched_range_m)
            SS.mark_searched(searched, grid, (*self.goal, 0.0), 360.0,
                             self.p.search_arrive_m if arrived else self.p.searched_range_m)
            self.searched.add(world, searched)
            self.goal = None
            here = (round(x, 2), round(y, 2))
            if here not in self.looked_from:   # look around once from each place, then move on
                self.looked_from.add(here)
                self.pending = ["RotateLeft"] * (self.p.look_around - 1)
                return Decision("RotateLeft", planner="semantic_search", message=f"looking around for {cls}")
        return Decision("RotateLeft", planner="semantic_search", message=f"no search goal reachable from here for {cls}")

    def _other_sense(self, frame, world, cls) -> Optional[Decision]:
        """Nowhere a ``cls``: what the instruction asked for may be a class English calls by the
        same word (a butter knife for "the knife", a side table for "the table"), so the rest of
        the plan asks for that one instead, each class once, one the map holds first."""
        left = [c for c in V.same_word(cls) if c not in self.senses_tried] if self.p.same_word else []
        if not left:
            return None
        other = min(left, key=lambda c: self._known(world, c) is None)
        self.senses_tried |= {cls, other}
        self.subtasks[self.k:] = [(other if c == cls else c, a) for c, a in self.subtasks[self.k:]]
        self._new_subtask()
        return self.decide(frame, world)

    def _inspect_next(self, frame, world, cls) -> Optional[Decision]:
        """When the open is exhausted: look into the next receptacle that may hold ``cls`` (open it
        first if it is a closed container), most likely first by p(target | receptacle), nearest
        first among equals."""
        places = []
        for c in V.RECEPTACLES:
            if c == cls or not can_hold(c, cls):
                continue
            known = self._known(world, c)
            if known is None:
                continue
            done = self._overlay(self.inspected, c).window(world)
            places += [(b, c) for b in self._components(world, known) if done[b[:, 0], b[:, 1]].mean() < 0.5]
        if not places:
            return None
        places.sort(key=lambda bc: self._blob_distance(frame, world, bc[0]))
        order = SS.container_order(cls, [((b, c), c) for b, c in places], self.provider, classes=V.RECEPTACLES)
        blob, c = order[0]
        mask = np.zeros(world.obstacles.shape, bool)
        mask[blob[:, 0], blob[:, 1]] = True
        self._overlay(self.inspected, c).add(world, cv2.dilate(mask.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0)
        self.search_goals = 0
        if c in SS.CONTAINERS:
            self.subtasks.insert(self.k, (c, "OpenObject"))
            self.probe = self.k
            self._new_subtask()
            self.place = Place(c, self._cells_to_points(world, blob), self.profile.arm.reach, "map")
            return Decision("RotateLeft", planner="semantic_search", message=f"opening a {c} to look for the {cls}")
        self.place = Place(cls, self._cells_to_points(world, blob), self.p.inspect_reach_m, "inspect")
        return self._visit(frame, world, ~NAV.inflate(self._obstacles(world), self.radius, world.resolution),
                           self.place)
