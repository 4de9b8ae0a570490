"""What the Prompter policy is given and what it answers: its parameters (``PolicyParams``), what
the robot perceives now (``Frame``), the semantic map (``MapView``) and the action chosen
(``Decision``), with the small helpers on frames and masks that its parts share.

The parts (``target_selection``, ``local_adjustment_planner``, ``map_lookup``,
``semantic_search_planner``, ``object_memory``, ``map_edits``, ``learned_vision``) import this
module and never ``policy``, which combines them into ``Policy``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

from prompter_common import vocabulary as V
from prompter_common.camera import Intrinsics

from .grid import GridFrame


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
    min_confidence: float = 0.0               # a parse less sure than this is refused (episode_loop.refusal)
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


@dataclass
class Decision:
    action: str
    mask: Optional[np.ndarray] = None
    instance: Optional[int] = None            # the instance id the mask was cut from
    planner: str = ""
    goal: Optional[Tuple[float, float]] = None
    path: List[Tuple[float, float]] = field(default_factory=list)
    message: str = ""


def mask_depth(frame, mask) -> float:
    """The median depth under a mask, of the pixels with a return (a depth sensor has holes)."""
    d = frame.depth[mask]
    d = d[np.isfinite(d) & (d > 0)]
    return float(np.median(d)) if len(d) else math.nan


def pose_key(frame) -> tuple:
    x, y, yaw = frame.pose
    return round(x, 2), round(y, 2), round(math.remainder(yaw, 2 * math.pi), 2), round(frame.horizon_deg)


def can_hold(receptacle: str, cls: str) -> bool:
    try:
        return V.can_place(cls, receptacle)
    except V.UnknownClassError:
        return False


def iou(a: np.ndarray, b: np.ndarray) -> float:
    inter = int(np.count_nonzero(a & b))
    return inter / max(int(np.count_nonzero(a | b)), 1)
