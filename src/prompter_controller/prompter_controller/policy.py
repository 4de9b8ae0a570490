"""The Prompter policy: for each (object, action) subtask, the deterministic planner selection of
the paper, one action per call.

- **local adjustment** when the target is in view: act if it is within reach (reach measured
  from the target's 3D points, or from raw depth in the "uncorrected" ablation) and, for
  deforming actions, the robot stands at the profile's offset; otherwise walk to a pose that
  satisfies both;
- **map lookup** when the target is on the semantic map: walk to where it was seen and look;
- **semantic search** otherwise: walk to a goal sampled from sum_l p(target | l) * layer_l,
  look around there, and when the open is exhausted open closed containers in order of
  p(target | container).

Failed moves are written into a collision layer that the planner treats as obstacles.

What the policy learns from an action is its result code (``ActionResult``) and nothing else: the
simulator's text names the class it acted on, which a robot is never told.  Whether a pickup took
the object meant, the robot finds out from its next view (``_check_pickup``).

The parts, one module each, are combined here into ``Policy``; this module is the subtask
machine that chooses between them:

- ``target_selection``: which instance in view is the target;
- ``local_adjustment_planner``: acting on it, or walking to where the arm reaches it (the
  geometry in ``local_adjustment``);
- ``map_lookup``: walking to where the map holds it, and the places to look at first;
- ``semantic_search_planner``: the search goal, the receptacles to look into, another sense of
  the word (the computation in ``semantic_search``);
- ``object_memory``: what moved where (``Stash``), what to leave alone, a wrong pickup put back;
- ``map_edits``: what the controller knows about the map that the map does not (``Overlay``);
- ``learned_vision``: the compensations for a learned detector and depth, off with gt vision.

Each part's state is set by its ``_reset_*`` method, the machine's own by ``reset``.
"""
from __future__ import annotations

from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from prompter_common import vocabulary as V
from prompter_common.action_result import ActionResult as R
from prompter_common.profile import RobotProfile

from . import navigation as NAV
from . import semantic_search as SS
from .learned_vision import LearnedVision
from .local_adjustment_planner import REACH_SHORTFALL, LocalAdjustment
from .map_edits import MapEdits, Overlay
from .map_lookup import MapLookup, Place
from .object_memory import PUT_BACK, ObjectMemory, Stash
from .policy_types import Decision, Frame, MapView, PolicyParams, pose_key
from .semantic_search_planner import SemanticSearch
from .target_selection import TargetSelection

__all__ = ["Decision", "Frame", "MapView", "Overlay", "Place", "Policy", "PolicyParams", "Stash"]


class Policy(TargetSelection, LocalAdjustment, MapLookup, SemanticSearch, ObjectMemory, MapEdits, LearnedVision):
    def __init__(self, profile: RobotProfile, params: PolicyParams,
                 collocation: Optional[Callable[[List[str], List[str]], np.ndarray]] = None):
        self.profile, self.p = profile, params
        self.radius = profile.base.radius if params.inflation_radius is None else params.inflation_radius
        self.provider = SS.make_provider(params.search, params.seed, collocation)
        self.subtasks: List[Tuple[str, str]] = []

    # -- episode -------------------------------------------------------------------------------
    def reset(self, subtasks: Sequence[Tuple[str, str]], resolution: float = 0.05):
        self.subtasks, self.k = list(subtasks), 0
        self.rng = np.random.default_rng(self.p.seed)
        self._reset_map_edits(resolution)
        self._reset_object_memory()
        self._reset_map_lookup()
        self._reset_semantic_search()
        self._reset_local_adjustment()
        self._reset_learned_vision()
        self.probe: Optional[int] = None       # index of an inserted 'open a container' subtask
        self.retries = 0
        self.visits: Dict[tuple, int] = {}     # poses of this subtask, for loop detection
        self.failed_at: set = set()            # (pose, action) of this subtask's failed interactions
        self.t = 0
        self.pending = ["RotateLeft"] * self.p.look_around  # look around once before anything else
        self.reason = ""

    @property
    def subtask(self) -> Optional[Tuple[str, str]]:
        return self.subtasks[self.k] if self.k < len(self.subtasks) else None

    def decide(self, frame: Frame, world: MapView) -> Optional[Decision]:
        """The next action, or None when the plan is over (``self.reason`` says why)."""
        if self.subtask is None:
            self.reason = self.reason or "all subtasks done"
            return None
        self.t += 1
        if self.pickup is not None:
            self._check_pickup(frame, world)
            if self.subtask is None:
                return self.decide(frame, world)
        if self.before_put is not None:
            self._alias_put(frame)
        cls, action = self.subtask
        if self.put_back is not None:   # picked up something else: back where it came from, at once
            pose, mask, other = self.put_back
            self.put_back = None
            if pose == pose_key(frame):
                return Decision("PutObject", mask=mask, planner=PUT_BACK, message=f"putting the {other or 'object'} back")
        self._watch_for_loops(frame, world, cls)
        chosen = self._target_in_view(frame, world, cls, action)
        if chosen is not None:
            chosen = (*chosen, self._target_points(frame, cls, chosen[1]))     # (instance, mask, map points)
            if self.triangulated and self.p.see_through:
                self._see_through(frame, world)
        obstacles = self._obstacles(world)
        traversable = ~NAV.inflate(obstacles, self.radius, world.resolution)
        if chosen is None:
            d = self._act_again(frame, cls, action)
            if d is not None:
                return d
        if chosen is not None and action == "OpenObject" and (cls, chosen[2], self._id(frame, chosen[0])) in self.opened:
            # Open already (this robot opened it): nothing to do, and no failed action to spend.
            if self.k == self.probe:
                self._drop_probe()
            else:
                self.k += 1
                self._new_subtask()
            return self.decide(frame, world)
        if chosen is not None:
            self.goal, self.place = None, None
            d = self._local_adjustment(frame, world, traversable, cls, action, *chosen)
            if d is not None:
                return d
        if self.pending:
            return Decision(self.pending.pop(0), planner="look", message="turning to look")
        if self.stand is not None:
            d = self._go_to_stand(frame, world, traversable)
            if d is not None:
                return d
        d = self._map_lookup(frame, world, traversable, cls)
        if d is not None:
            return d
        if self.k == self.probe:   # the container to open is nowhere: search for the target instead
            self._drop_probe()
            return self.decide(frame, world)
        return self._semantic_search(frame, world, obstacles, traversable, cls)

    def feedback(self, decision: Decision, code: R, frame: Frame, world: MapView):
        """Learn from the result code of ``decision`` (the simulator says nothing else)."""
        code = R(code)
        if decision.action == "MoveAhead" and not code.ok:
            cells = NAV.collision_cells(world.obstacles.shape, world.grid, frame.pose,
                                        self.profile.base.step, self.profile.base.radius)
            self.collisions.add(world, cells)
            self.pending = []
            if decision.planner == "local_adjustment":
                self.bumped = pose_key(frame)
        elif decision.planner == PUT_BACK:
            self._put_back_answer(code, frame)
        elif decision.mask is not None:
            pts = self._points(frame, decision.mask)
            if code.ok and decision.action == "PickupObject":
                # done only once the next view shows the target gone from under the mask
                self.pickup = (pose_key(frame), decision, pts)
                self.last_act = None
                return
            if code in (R.OK, R.ALREADY):  # already open/closed/on/off: the state we want
                # what was acted on stays put, unless it was picked up
                self.last_act = (self.subtask[0], pose_key(frame), decision.mask)
                stash = self.stash
                self._done(decision, pts, world, self._id(frame, decision.instance), self._aim(frame, decision.mask),
                           changed=code.ok)
                if self.stash is not stash and self.p.put_alias and not frame.stable_ids:
                    self._note_put(frame)
                return
            cls = self.subtask[0]
            self.failed_at.add((pose_key(frame), decision.action))
            if code is R.RECEPTACLE_FULL:   # this receptacle is full: another of its class may not be
                self._rule_out(world, cls, pts)
                self.full.add(cls, pts, instance=self._id(frame, decision.instance),
                              sight=self._sight(frame, decision.mask))
                self.stand = None
            if code is R.NOT_INTERACTABLE or (code is R.CLOSED and cls not in V.OPENABLE):
                # the mask lies mostly on another object (a learned mask spilling over, or the
                # wrong class; a sink's mask on a fridge, shut)
                self._miscast(frame, world, cls, decision.instance, pts, decision.mask)
            self.retries += 1
            if decision.action == "PutObject" and cls in V.OPENABLE and code in (R.RECEPTACLE_FULL, R.CLOSED):
                self.subtasks.insert(self.k, (cls, "OpenObject"))   # the other one must be opened first
                self.stand = None
                return
            if code is R.DOOR_HITS_ROBOT:
                self.offset_extra += 0.25       # stand further back from the door next time
            if code is R.OUT_OF_REACH:
                # the target is further than the depth said (learned depth errs), or than its
                # rays (they crossed at something else): come closer, and triangulate afresh
                self.reach_short += REACH_SHORTFALL
                self.stand = None
                self.rays.reset()
            self._give_up_after_retries(decision, code.name)

    def _give_up_after_retries(self, decision: Decision, why: str):
        if self.retries > self.p.interaction_retries:
            if self.k == self.probe:
                self._drop_probe()
                return
            self.reason = f"gave up on {decision.action} {self.subtask[0]}: {why}"
            del self.subtasks[self.k:]

    def _new_subtask(self):
        self.retries, self.offset_extra, self.reach_short, self.goal = 0, 0.0, 0.0, None
        self.search_goals, self.place, self.stand, self.pending = 0, None, None, []
        self.visits, self.failed_at, self.bumped = {}, set(), None

    def _drop_probe(self):
        del self.subtasks[self.probe]
        self.probe = None
        self._new_subtask()

    # -- loops -----------------------------------------------------------------------------------
    def _watch_for_loops(self, frame, world, cls):
        """The same pose again and again within one subtask is a loop (plans that alternate, a
        target that cannot be reached): drop what is being pursued and rule out this area."""
        key = pose_key(frame)
        self.visits[key] = self.visits.get(key, 0) + 1
        if self.visits[key] < self.p.loop_visits:
            return
        self.visits = {}
        if self.place is not None:
            self._overlay(self.forgotten, cls).add_points(world, self.place.points)
        for i, c in frame.labels.items():
            if c == cls:
                m = frame.instances == i
                self.ignored.add(cls, self._points(frame, m), self.t + self.p.ignore_steps, self._id(frame, i),
                                 self._sight(frame, m))
        here = np.zeros(world.obstacles.shape, bool)
        SS.mark_searched(here, world.grid, frame.pose, 360.0, self.p.searched_range_m)
        self.searched.add(world, here)
        self.place, self.stand, self.goal, self.pending = None, None, None, []

    # -- helpers ---------------------------------------------------------------------------------
    def _move(self, step, planner, plan, message) -> Decision:
        path = [tuple(p) for p in plan.path_xy()]
        return Decision(step, planner=planner, goal=path[-1] if path else None, path=path, message=message)
