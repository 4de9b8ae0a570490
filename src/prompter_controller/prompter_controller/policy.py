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
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import cv2
import numpy as np

from prompter_common import vocabulary as V
from prompter_common.action_result import ActionResult as R
from prompter_common.camera import Intrinsics
from prompter_common.profile import RobotProfile

from . import local_adjustment as LA
from . import navigation as NAV
from . import semantic_search as SS
from .grid import GridFrame
from .instance_memory import InstanceMemory, Sight
from .triangulation import (RANGE_RATIO, Ray, Triangulator, cut_by_edge, mask_ray, miss, pixel_ray,
                            range_scale, rescale, segment_miss)

OFF = 1 << 30              # keeps global cell indices positive inside an overlay key
LOOKUP_HEIGHT = 0.8        # assumed height of a target known only from the map, m
STASH_MARGIN = 0.15        # how far outside a receptacle's seen box a stashed object may show, m
STASH_MISS = 0.25          # a later view's ray passes this near the line of the put: the object put, m
STASH_Z_WEIGHT = 0.4       # ... heights counting this much
REACH_SLACK = 0.1          # beyond reach by more than this: never worth an interaction, m
REACH_SHORTFALL = 0.3      # after "out of reach", ask this much more nearness of the depth, m
MIN_REACH = 0.3            # ... but never closer than this, m
MISCAST_STRIKES = 2        # answers that the mask was another object's before a place is ruled out
PIECE_MISS = 0.15          # a piece's ray passes this near where the robot cut, m
SEE_THROUGH_SHORT = 0.6    # a line of sight to a triangulated target is clear to this short of it (a counter), m
NEW_IOU = 0.3              # a mask after the put overlapping one before by less: something new there
STILL_IOU = 0.5            # after a pickup, a mask of the target's class this like the one acted on: still there
PUT_BACK = "put back"      # the planner of the put that undoes a wrong pickup
GOALS_PER_STEP = 8         # search goals one step may rule out (unapproachable ones) before it turns


@dataclass
class PolicyParams:
    search: str = "llm"                       # llm (the paper's agent) | uniform | random
    inflation_radius: Optional[float] = None  # None: the profile's radius
    reach: str = "corrected"                  # corrected | raw
    interaction_offset: bool = True
    reach_margin: float = 0.0                 # act this much nearer than the arm's reach (learned depth errs), m
    triangulate: bool = False                 # place the target by its rays over frames, not one frame's depth
    triangulated_margin: float = 0.1          # reach_margin once the target is triangulated, m
    pieces_by_place: bool = False             # a sliced piece: any pickupable where the robot cut
    put_alias: bool = False                   # what was put down is what the network saw appear there
    see_through: bool = False                 # no obstacle on the line of sight to a triangulated target
    explore_unseen: bool = True               # unmapped landmarks' mass sends search to the frontier
    same_word: bool = True                    # nowhere a Knife: look for what English also calls one
    try_where_blocked: bool = True            # blocked nearing a target in view: act if in the arm's reach
    seed: int = 0
    max_search_goals: int = 12                # then open containers
    min_mask_pixels: int = 10                 # an object deep in a basin shows 20-40 pixels
    layer_threshold: float = 0.3              # evidence for 'the target is on the map'
    search_arrive_m: float = 1.0
    searched_range_m: float = 2.0
    look_around: int = 4                      # rotations at a search goal
    interaction_retries: int = 3
    inspect_reach_m: float = 0.6              # stand this near to look into a receptacle
    ignore_steps: int = 20                    # an unreachable instance is set aside this long
    loop_visits: int = 8                      # the same pose this often in one subtask: a loop


@dataclass
class Frame:
    """What the robot perceives now (perception outputs + poses)."""
    depth: np.ndarray
    instances: np.ndarray
    labels: Dict[int, str]
    camera_position: np.ndarray
    camera_rotation: np.ndarray
    intrinsics: Intrinsics
    pose: Tuple[float, float, float]          # x, y, yaw in map
    horizon_deg: float
    stable_ids: bool = True                   # one id per object across frames (gt); False: per frame


@dataclass
class MapView:
    """The semantic map as the controller receives it: arrays [row = y, col = x] (OccupancyGrid)."""
    obstacles: np.ndarray
    explored: np.ndarray
    layers: Dict[str, np.ndarray]
    resolution: float
    origin: Tuple[float, float]               # map x, y of the corner of cell (0, 0)

    @classmethod
    def from_occupancy(cls, origin, resolution: float, grids: Dict[str, np.ndarray]) -> "MapView":
        """From OccupancyGrid-coded layers: obstacles 100 / free 0 / unknown -1; explored 100 / 0;
        class layers 10..100 evidence, 0 none, -1 unexplored."""
        layers = {n: np.clip(g, 0, 100).astype(np.float32) / 100.0
                  for n, g in grids.items() if n not in ("obstacles", "explored")}
        return cls(grids["obstacles"] > 50, grids["explored"] > 50, layers, float(resolution), tuple(origin))

    @property
    def grid(self) -> GridFrame:
        return GridFrame(self.resolution, tuple(self.origin))


class Overlay:
    """Cells the controller knows about that the map does not (collisions, searched areas),
    kept in global cell indices because the map arrives as a window whose origin moves."""

    def __init__(self, resolution: float):
        self.res = resolution
        self.keys = np.zeros(0, dtype=np.int64)

    def _shift(self, world: "MapView") -> Tuple[int, int]:
        return int(round(world.origin[0] / self.res)) + OFF, int(round(world.origin[1] / self.res)) + OFF

    def add(self, world: "MapView", mask: np.ndarray):
        rows, cols = np.nonzero(mask)
        sx, sy = self._shift(world)
        self.keys = np.union1d(self.keys, ((cols.astype(np.int64) + sx) << 32) + rows.astype(np.int64) + sy)

    def add_points(self, world: "MapView", points: np.ndarray):
        """The cells under map points (N, 2 or 3) that lie in the window."""
        self.add(world, world.grid.mask(points, world.obstacles.shape))

    def window(self, world: "MapView") -> np.ndarray:
        out = np.zeros(world.obstacles.shape, bool)
        if self.keys.size:
            sx, sy = self._shift(world)
            cols, rows = (self.keys >> 32) - sx, (self.keys & 0xFFFFFFFF) - sy
            ok = (rows >= 0) & (rows < out.shape[0]) & (cols >= 0) & (cols < out.shape[1])
            out[rows[ok], cols[ok]] = True
        return out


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


@dataclass
class Decision:
    action: str
    mask: Optional[np.ndarray] = None
    instance: Optional[int] = None            # the instance id the mask was cut from
    planner: str = ""
    goal: Optional[Tuple[float, float]] = None
    path: List[Tuple[float, float]] = field(default_factory=list)
    message: str = ""


class Policy:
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
        self.res = resolution
        self.collisions, self.searched = Overlay(resolution), Overlay(resolution)
        self.seen_through = Overlay(resolution)   # cells a line of sight to a placed target crossed
        self.forgotten: Dict[str, Overlay] = {}   # class -> cells where it is known not to be
        self.excluded: Dict[str, Overlay] = {}    # class -> where receptacles refused an object (full)
        self.full = InstanceMemory()              # ... and those receptacles
        self.miscast = InstanceMemory()           # class -> where its mask was another object's (strikes)
        self.inspected: Dict[str, Overlay] = {}   # receptacle class -> cells already looked into
        self.goal: Optional[Tuple[float, float]] = None
        self.search_goals = 0
        self.place: Optional[Place] = None     # the map lookup under way
        self.focus: List[Place] = []           # places to look at first (a stash, an opened container)
        self.stash: Optional[Stash] = None
        self.pieces: Optional[Tuple[str, np.ndarray]] = None   # (sliced class, where the robot cut)
        self.probe: Optional[int] = None       # index of an inserted 'open a container' subtask
        self.stand = None                      # the standing pose being walked to (committed)
        self.stand_planner = ""
        self.retries, self.offset_extra, self.reach_short = 0, 0.0, 0.0
        self.rays, self.rays_of, self.triangulated = Triangulator(), None, False
        self.placed: List[Stash] = []          # objects already put in the final receptacle
        self.opened = InstanceMemory()         # containers this robot opened and has not closed
        self.held: Optional[Tuple[Optional[int], str]] = None   # (id if kept, class) of the object in hand
        self.last_act: Optional[Tuple[str, tuple, np.ndarray]] = None   # (class, pose, mask) of the last success
        self.put_back: Optional[Tuple[tuple, np.ndarray, str]] = None   # (pose, mask, class) of a wrong pickup
        self.pickup: Optional[tuple] = None    # a pickup the next view is to confirm (``_check_pickup``)
        self.before_put: Optional[Tuple[tuple, np.ndarray, Dict[int, str]]] = None   # (pose, instances, labels)
        self.ignored = InstanceMemory()        # instance -> step until which it is set aside
        self.visits: Dict[tuple, int] = {}     # poses of this subtask, for loop detection
        self.bumped: Optional[tuple] = None    # pose where a move towards an interaction was blocked
        self.failed_at: set = set()            # (pose, action) of this subtask's failed interactions
        self.looked_from: set = set()          # (x, y) where the robot looked around
        self.senses_tried: set = set()         # classes searched for in place of one of the same word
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
            if pose == _pose_key(frame):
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
                self.bumped = _pose_key(frame)
        elif decision.planner == PUT_BACK:
            self._put_back_answer(code, frame)
        elif decision.mask is not None:
            pts = self._points(frame, decision.mask)
            if code.ok and decision.action == "PickupObject":
                # done only once the next view shows the target gone from under the mask
                self.pickup = (_pose_key(frame), decision, pts)
                self.last_act = None
                return
            if code in (R.OK, R.ALREADY):  # already open/closed/on/off: the state we want
                # what was acted on stays put, unless it was picked up
                self.last_act = (self.subtask[0], _pose_key(frame), decision.mask)
                stash = self.stash
                self._done(decision, pts, world, self._id(frame, decision.instance), self._aim(frame, decision.mask),
                           changed=code.ok)
                if self.stash is not stash and self.p.put_alias and not frame.stable_ids:
                    self.before_put = (_pose_key(frame), frame.instances, dict(frame.labels))
                return
            cls = self.subtask[0]
            self.failed_at.add((_pose_key(frame), decision.action))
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
        if pose == _pose_key(frame) and self._still_there(frame, cls, decision):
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
        return any(c == cls and _iou(frame.instances == i, decision.mask) >= STILL_IOU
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
            if _can_hold(c, other) if other else c in V.RECEPTACLES:
                sizes[c] = sizes.get(c, 0) + int((frame.instances == i).sum())
        if not sizes:
            self.reason = f"holding a{' ' + other if other else 'n object'} picked up by mistake: {code.name}"
            del self.subtasks[self.k:]
            return
        self.subtasks.insert(self.k, (max(sizes, key=sizes.get), "PutObject"))
        self._new_subtask()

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
            cut = self.rays.estimate() if self.rays_of == (self.k, cls) else None
            cut = np.median(pts, axis=0) if cut is None else cut
            self.pieces = (cls + "Sliced", cut)
            self.focus.append(Place(cls + "Sliced", pts, self.p.inspect_reach_m, "cut"))
        if action == "PickupObject" and self.pieces is not None and self.pieces[0] == cls:
            self.pieces = None     # a piece in hand: a later re-pickup goes by where it was put
            self.focus = [f for f in self.focus if f.why != "cut"]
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

    def _new_subtask(self):
        self.retries, self.offset_extra, self.reach_short, self.goal = 0, 0.0, 0.0, None
        self.search_goals, self.place, self.stand, self.pending = 0, None, None, []
        self.visits, self.failed_at, self.bumped = {}, set(), None

    def _drop_probe(self):
        del self.subtasks[self.probe]
        self.probe = None
        self._new_subtask()

    # -- the target in view ---------------------------------------------------------------------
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

    def _alias_put(self, frame):
        """The first view after a stash put, from where it was made: the network may call what
        the robot put down something else (a heated apple slice a candle, in a microwave); the
        largest pickupable that appeared on the put's line of sight is its look, for the
        re-pickup."""
        pose, before, labels = self.before_put
        self.before_put = None
        if self.stash is None or pose != _pose_key(frame) or self.stash.sight is None:
            return
        new = {}
        for i, c in frame.labels.items():
            if c not in V.PICKUPABLE:
                continue
            m = frame.instances == i
            if any(labels[j] == c and _iou(m, before == j) >= NEW_IOU for j in labels):
                continue   # there before the put
            ray = mask_ray(m, frame.intrinsics, frame.camera_position, frame.camera_rotation)
            if ray is not None and self.stash.seen_along(ray):
                new[c] = max(new.get(c, 0), int(m.sum()))
        if new:   # the largest: a mask flickering on the receptacle is small
            self.stash.alias = max(new, key=new.get)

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

    def _act_again(self, frame, cls, action) -> Optional[Decision]:
        """The receptacle just acted on, from the same pose, where its mask was: a running
        faucet or a shut door may look unlike anything the detector learned, but it has not
        moved. Once, and only if the robot has not moved since."""
        last, self.last_act = self.last_act, None
        if last is None or last[0] != cls or last[1] != _pose_key(frame) or (last[1], action) in self.failed_at:
            return None
        return Decision(action, mask=last[2], planner="local_adjustment", message=f"{cls} where it was last acted on")

    # -- local adjustment: the target is in view -------------------------------------------------
    def _local_adjustment(self, frame, world, traversable, cls, action, instance, mask, pts) -> Optional[Decision]:
        x, y, yaw = frame.pose
        gap = LA.reach_distance(pts, (x, y))
        dist = gap if self.p.reach == "corrected" else LA.raw_reach_distance(mask, frame.depth)
        near = self._offset(action)
        margin = self.p.triangulated_margin if self.triangulated else self.p.reach_margin
        reach = max(MIN_REACH, self.profile.arm.reach - margin - self.reach_short)
        again = (_pose_key(frame), action) in self.failed_at   # the same call from here would fail the same way
        if self.p.try_where_blocked and self.bumped == _pose_key(frame):
            # blocked on the way to the standing pose, with the target in view: what stopped the
            # robot is most often the furniture the target stands on, so this is as near as it
            # gets; the arm's whole reach, not the margin kept for learned depth, decides
            reach = max(reach, self.profile.arm.reach - self.reach_short)
        if dist <= reach and gap >= near and not again:
            return Decision(action, mask=mask, instance=instance, planner="local_adjustment",
                            message=f"{cls} at {dist:.2f} m")
        profile = self.profile
        if self.offset_extra:
            interaction = profile.interaction.model_copy(
                update={"deform_offset": profile.interaction.deform_offset + self.offset_extra})
            profile = profile.model_copy(update={"interaction": interaction})
        if self.stand is None or self.stand_planner != "local_adjustment":
            self.stand = LA.standing_pose(pts, traversable, world.grid, frame.pose, frame.horizon_deg, profile,
                                          action, offset=self.p.interaction_offset, mode=self.p.reach, reach=reach)
            self.stand_planner = "local_adjustment"
            self.pending = []
        if self.pending:
            return Decision(self.pending.pop(0), planner="local_adjustment", message=f"facing {cls}")
        if self.stand is not None:
            d = self._go_to_stand(frame, world, traversable)
            if d is not None:
                return d
        if dist > reach:  # no pose known: walk towards the target's nearest point
            nearest = pts[np.argmin(np.hypot(pts[:, 0] - x, pts[:, 1] - y))]
            plan = NAV.plan_path(traversable, world.grid.cell(x, y), world.grid.cell(*nearest[:2]), world.grid,
                                 goal_radius_m=max(0.3, reach - 0.3))
            step = NAV.next_action(frame.pose, plan, self.profile) if plan is not None else None
            if step is not None:
                # committed to as a standing pose: its first turn may take the target out of
                # view, and map lookup, planning from the map, would turn straight back
                self.stand = LA.facing_pose(plan, nearest, frame.pose, frame.horizon_deg, self.profile)
                return self._move(step, "local_adjustment", plan, f"closer to the {cls}")
        if dist > reach + REACH_SLACK or again:
            # clearly beyond reach, or failed from here, and no way nearer from this map: set it
            # aside and explore
            return self._set_aside(frame, cls, instance, pts, mask)
        # nothing better to do: let the simulator judge (a failure counts towards giving up)
        return Decision(action, mask=mask, instance=instance, planner="local_adjustment",
                        message=f"{cls} at {dist:.2f} m (trying)")

    # -- map lookup: the target was seen before (or put somewhere, or may hide somewhere) --------
    def _overlay(self, table: Dict[str, Overlay], cls: str) -> Overlay:
        return table.setdefault(cls, Overlay(self.res))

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

    # -- semantic search: the target is nowhere known -------------------------------------------------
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
            if c == cls or not _can_hold(c, cls):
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

    def _obstacles(self, world) -> np.ndarray:
        """The map's obstacles, less what a line of sight crossed, plus where the robot hit something."""
        return (world.obstacles & ~self.seen_through.window(world)) | self.collisions.window(world)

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

    def _blob_distance(self, frame, world, blob) -> float:
        r0, c0 = world.grid.cell(frame.pose[0], frame.pose[1])
        return float(np.min(np.hypot(blob[:, 0] - r0, blob[:, 1] - c0)))

    def _go_to_stand(self, frame, world, traversable) -> Optional[Decision]:
        """One step towards the committed standing pose; on arrival queue the turn and tilt to
        face the target, forget the pose and return the first of those (or None)."""
        st = self.stand
        plan = NAV.plan_path(traversable, world.grid.cell(frame.pose[0], frame.pose[1]),
                             world.grid.cell(st.x, st.y), world.grid, goal_radius_m=0.0)
        step = NAV.next_action(frame.pose, plan, self.profile) if plan is not None else None
        if step is not None:
            return self._move(step, self.stand_planner, plan, f"to a pose {st.distance:.2f} m from the target")
        self.stand = None
        self.pending = (LA.turn_actions(frame.pose[2], st.yaw, self.profile.base.rotation_deg)
                        + LA.horizon_actions(frame.horizon_deg, st.horizon_deg, self.profile.camera.horizon_step_deg))
        if self.pending:
            return Decision(self.pending.pop(0), planner=self.stand_planner, message="facing the target")
        return None

    # -- loops -----------------------------------------------------------------------------------
    def _watch_for_loops(self, frame, world, cls):
        """The same pose again and again within one subtask is a loop (plans that alternate, a
        target that cannot be reached): drop what is being pursued and rule out this area."""
        key = _pose_key(frame)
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

    def _rule_out(self, world, cls, pts) -> None:
        """Never act on ``cls`` where ``pts`` lie again, nor look for it there."""
        self._overlay(self.excluded, cls).add_points(world, pts)
        self._overlay(self.forgotten, cls).add_points(world, pts)

    def _set_aside(self, frame, cls, instance, pts, mask) -> None:
        """Leave this instance alone for a while (``ignore_steps``) and explore instead."""
        self.ignored.add(cls, pts, self.t + self.p.ignore_steps, self._id(frame, instance), self._sight(frame, mask))
        self.stand, self.pending = None, []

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
        z = _mask_depth(frame, mask)
        return None if ray is None or not math.isfinite(z) else Sight(ray, ray.per_depth * z)

    @staticmethod
    def _id(frame, instance) -> Optional[int]:
        """An instance's id as a key of the policy's memory, where perception keeps ids."""
        return instance if frame.stable_ids else None

    def _points(self, frame, mask) -> np.ndarray:
        return LA.target_points(mask, frame.depth, frame.intrinsics, frame.camera_position, frame.camera_rotation)

    def _target_points(self, frame, cls, mask) -> np.ndarray:
        """The target's map points: one frame's depth, or with ``triangulate`` moved along their
        rays to where the target's rays over the frames of this subtask cross."""
        pts = self._points(frame, mask)
        self.triangulated = False
        if not self.p.triangulate or not len(pts):
            return pts
        if self.rays_of != (self.k, cls):          # a new target: its own rays
            self.rays.reset()
            self.rays_of = (self.k, cls)
        ray = mask_ray(mask, frame.intrinsics, frame.camera_position, frame.camera_rotation)
        if not cut_by_edge(mask):
            self.rays.add(ray)
        p = self.rays.estimate()
        if p is None or miss(ray, p) > 2 * self.rays.max_miss:   # none yet, or not this instance's
            return pts
        scale = range_scale(ray, _mask_depth(frame, mask), p)
        if not RANGE_RATIO[0] <= scale <= RANGE_RATIO[1]:
            return pts          # farther from the frame's own depth than the network errs: a false crossing
        self.triangulated = True
        return rescale(pts, scale, ray.origin)

    def _offset(self, action) -> float:
        if not self.p.interaction_offset or action not in self.profile.interaction.deforming_actions:
            return 0.0
        return self.profile.interaction.deform_offset + self.offset_extra


def _mask_depth(frame, mask) -> float:
    """The median depth under a mask, of the pixels with a return (a depth sensor has holes)."""
    d = frame.depth[mask]
    d = d[np.isfinite(d) & (d > 0)]
    return float(np.median(d)) if len(d) else math.nan


def _pose_key(frame) -> tuple:
    x, y, yaw = frame.pose
    return round(x, 2), round(y, 2), round(math.remainder(yaw, 2 * math.pi), 2), round(frame.horizon_deg)


def _at(mask: np.ndarray, world: MapView, xy) -> bool:
    r, c = world.grid.cell(*xy)
    return 0 <= r < mask.shape[0] and 0 <= c < mask.shape[1] and bool(mask[r, c])


def _can_hold(receptacle: str, cls: str) -> bool:
    try:
        return V.can_place(cls, receptacle)
    except V.UnknownClassError:
        return False


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    inter = int(np.count_nonzero(a & b))
    return inter / max(int(np.count_nonzero(a | b)), 1)
