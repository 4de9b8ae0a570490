"""Semantic search: where to look next for a target that is not on the map yet.

Prompter's landmark-based search: p(target at x) = sum_l p(target | l) * p(l at x), with
p(l at x) the landmark's semantic-map layer divided by its sum, and p(target | l) the
collocation probability from a provider: ``llm`` (the ``llm/collocation`` service, behind a
callable the node supplies), or one of the baselines: ``uniform`` and ``random`` (the paper's),
``allowed`` (the rule book), ``statistics`` (placement counts of training scenes, FILM's kind of
prior) and ``oracle`` (where this episode's scene put the target: the upper bound, read from
the simulator).  Cells already
searched are masked out; the goal is sampled from what remains with a seeded Generator, and
with nothing mapped the robot explores the nearest frontier instead.  Closed containers are
opened in order of p(target | container).  Grids as :mod:`prompter_controller.grid`.

An addition for multi-room houses (the paper's ALFRED rooms are mapped by one look around):
the collocation mass of the landmarks not on the map yet, sum over unmapped l of p(target | l),
is how likely the target is somewhere not seen, and is the chance that the next goal is the
nearest unsearched frontier instead of a mapped landmark.  A spatula is then looked for past
the bedroom's drawers while no counter has been seen, not only among them.
"""
from __future__ import annotations

import json
import math
import zlib
from functools import lru_cache
from pathlib import Path
from typing import Callable, Dict, List, Mapping, Optional, Sequence, Tuple

import cv2
import numpy as np

from prompter_common.vocabulary import OPENABLE, RECEPTACLES, SLICED_FROM, can_place, collocation_list

from .grid import Cell, GridFrame
from .navigation import plan_path

# Fridge, Cabinet, Microwave, Drawer, Safe, Box (a Laptop opens but holds nothing)
CONTAINERS: Tuple[str, ...] = tuple(c for c in OPENABLE if c in RECEPTACLES)
SEARCHES: Tuple[str, ...] = ("llm", "uniform", "random", "allowed", "statistics", "oracle")
STATISTICS = Path(__file__).parent / "data" / "placement_statistics.json"


# -- providers of p(target | landmark) -------------------------------------------------------
# A provider is a callable (target, landmarks) -> array of p(target | landmark), summing to 1.
class UniformProvider:
    """Equal collocation over the landmarks: search guided by the map alone."""

    def __call__(self, target: str, landmarks: Sequence[str]) -> np.ndarray:
        return np.full(len(landmarks), 1.0 / max(1, len(landmarks)))


class RandomProvider:
    """The paper's random baseline: a fixed random weight per (seed, target, landmark), so a
    pair keeps its weight whatever other landmarks are asked with it; normalised per call."""

    def __init__(self, seed: int = 0):
        self.seed = int(seed)

    def __call__(self, target: str, landmarks: Sequence[str]) -> np.ndarray:
        w = np.array([np.random.default_rng([self.seed, zlib.crc32(f"{target}|{l}".encode())]).random()
                      for l in landmarks])
        return w / w.sum() if w.sum() > 0 else w


def _normalised(w: np.ndarray) -> np.ndarray:
    """``w`` summing to 1; equal weights where it carries nothing (a target no rule places)."""
    w = np.clip(np.asarray(w, float), 0, None)
    return w / w.sum() if w.sum() > 0 else np.full(len(w), 1.0 / max(1, len(w)))


class AllowedProvider:
    """The rule book, no language model: equal weight on the landmarks ALFRED's task generator
    may place the target on (its gen/constants.py table), none elsewhere."""

    def __call__(self, target: str, landmarks: Sequence[str]) -> np.ndarray:
        return _normalised([1.0 if can_place(target, l, generator=True) else 0.0 for l in landmarks])


@lru_cache(maxsize=1)
def shipped_statistics() -> Mapping[str, Mapping[str, float]]:
    """The shipped placement counts (read once per process: a policy is made per episode)."""
    return json.loads(STATISTICS.read_text())["counts"]


class StatisticsProvider:
    """How often training scenes had the target on each landmark (ALFRED train's initial
    placements and procedural houses outside the evaluation seeds; FILM's learned semantic
    policy has this kind of knowledge), with one count added to every pair so that a placement
    the training scenes never showed is unlikely, not ruled out.  ``counts``: target ->
    {landmark: n}; by default the shipped table (``prompter-placement-statistics`` writes it)."""

    def __init__(self, counts: Optional[Mapping[str, Mapping[str, float]]] = None):
        self.counts = counts if counts is not None else shipped_statistics()

    def __call__(self, target: str, landmarks: Sequence[str]) -> np.ndarray:
        row = self.counts.get(SLICED_FROM.get(target, target), {})     # a slice is where its whole was
        return _normalised([row.get(l, 0.0) + 1.0 for l in landmarks])


class LLMProvider:
    """Collocation from a service: ``query(targets, landmarks)`` returns the (T, L) matrix the
    ``llm/collocation`` service answers (``search=llm``), or the simulator's
    ``sim/oracle_collocation`` (``search=oracle``).  The service is asked with the whole
    landmark list the prompt was built for (``collocation_list``: the paper lists all landmarks
    in the prompt), and the landmarks asked for are taken from that row and renormalised."""

    def __init__(self, query: Callable[[List[str], List[str]], np.ndarray]):
        self.query = query
        self._rows: Dict[Tuple[str, Tuple[str, ...]], Dict[str, float]] = {}

    def __call__(self, target: str, landmarks: Sequence[str]) -> np.ndarray:
        listed = collocation_list(landmarks)
        key = (target, listed)
        if key not in self._rows:
            row = np.asarray(self.query([target], list(listed)), float).reshape(-1)
            self._rows[key] = dict(zip(listed, np.clip(row, 0, None)))
        return _normalised([self._rows[key][l] for l in landmarks])


def make_provider(name: str, seed: int = 0, llm: Optional[Callable] = None):
    """The provider for the ``search`` run switch: ``llm`` and ``oracle`` need the service
    callable (the language model's, or the simulator's ground truth)."""
    if name == "uniform":
        return UniformProvider()
    if name == "random":
        return RandomProvider(seed)
    if name == "allowed":
        return AllowedProvider()
    if name == "statistics":
        return StatisticsProvider()
    if name in ("llm", "oracle"):
        if llm is None:
            raise ValueError(f"search={name} needs a collocation callable (the "
                             f"{'llm/collocation' if name == 'llm' else 'sim/oracle_collocation'} service)")
        return LLMProvider(llm)
    raise ValueError(f"search must be one of {', '.join(SEARCHES)}, got {name!r}")


# -- the search distribution -----------------------------------------------------------------
def target_probability(target: str, layers: Mapping[str, np.ndarray], provider,
                       searched: Optional[np.ndarray] = None) -> np.ndarray:
    """sum_l p(target | l) * layer_l / sum(layer_l), zero on searched cells (unnormalised).

    ``layers`` maps landmark class -> its map layer (any non-negative evidence; OccupancyGrid's
    -1 unknown counts as 0).  Landmarks not mapped yet contribute nothing."""
    names = list(layers)
    if not names:
        return np.zeros((0, 0))
    p_given = provider(target, names)
    out = np.zeros(np.shape(layers[names[0]]), float)
    for name, w in zip(names, p_given):
        layer = np.clip(np.asarray(layers[name], float), 0, None)
        total = layer.sum()
        if total > 0 and w > 0:
            out += w * layer / total
    if searched is not None:
        out[searched] = 0.0
    return out


def sample_goal(prob: np.ndarray, rng: np.random.Generator) -> Optional[Cell]:
    """A cell drawn from ``prob`` (normalised here), or None if it is all zero."""
    total = prob.sum()
    if not total > 0:
        return None
    k = int(rng.choice(prob.size, p=(prob / total).ravel()))
    return divmod(k, prob.shape[1])


def frontier(explored: np.ndarray, obstacles: np.ndarray) -> np.ndarray:
    """Explored free cells with an unexplored 4-neighbour: where the known map ends."""
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    unknown_near = cv2.dilate((~explored).astype(np.uint8), cross).astype(bool)
    return explored & ~obstacles & unknown_near


def nearest_frontier(explored, obstacles, traversable, robot_cell: Cell, frame: GridFrame,
                     min_distance_m: float = 1.0, searched: Optional[np.ndarray] = None) -> Optional[Cell]:
    """The frontier cell nearest by path (on the inflated map), preferably at least
    ``min_distance_m`` away so that reaching it reveals something new; not a ``searched`` one
    (a pocket behind furniture stays a frontier however often it is visited)."""
    goal = frontier(explored, obstacles) & traversable
    if searched is not None:
        goal &= ~searched
    rows, cols = np.ogrid[:goal.shape[0], :goal.shape[1]]
    far = goal & (np.hypot(rows - robot_cell[0], cols - robot_cell[1]) * frame.resolution >= min_distance_m)
    for g in (far, goal):
        plan = plan_path(traversable, robot_cell, g, frame) if g.any() else None
        if plan is not None:
            return plan.path[-1]
    return None


def unseen_mass(target: str, layers: Mapping[str, np.ndarray], provider, landmarks: Sequence[str]) -> float:
    """sum of p(target | l) over the ``landmarks`` with no evidence on the map yet."""
    if not landmarks:
        return 0.0
    mapped = {l for l, layer in layers.items() if np.any(np.asarray(layer) > 0)}
    return float(sum(w for l, w in zip(landmarks, provider(target, list(landmarks))) if l not in mapped))


def next_search_goal(target: str, layers: Mapping[str, np.ndarray], provider, searched, explored, obstacles,
                     traversable, robot_cell: Cell, frame: GridFrame, rng: np.random.Generator,
                     landmarks: Sequence[str] = ()) -> Tuple[Optional[Cell], str]:
    """The next goal and how it was chosen: ``semantic`` (sampled) or ``frontier``; (None, 'none')
    when the map holds nothing left to search and no frontier.

    With ``landmarks`` (the whole landmark vocabulary) the frontier is chosen with the chance
    unseen / (unseen + the mapped landmarks' unsearched mass), ``unseen`` as :func:`unseen_mass`;
    without, only once nothing mapped is left (the paper's rule)."""
    prob = target_probability(target, layers, provider, searched) if layers else np.zeros((0, 0))
    unseen = unseen_mass(target, layers, provider, landmarks)
    # prob is normalised over the mapped landmarks, whose own share of the mass is 1 - unseen
    if unseen > 0 and rng.random() * (unseen + (1.0 - unseen) * prob.sum()) < unseen:
        goal = nearest_frontier(explored, obstacles, traversable, robot_cell, frame, searched=searched)
        if goal is not None:
            return goal, "frontier"
    goal = sample_goal(prob, rng) if prob.size else None
    if goal is not None:
        return goal, "semantic"
    goal = nearest_frontier(explored, obstacles, traversable, robot_cell, frame, searched=searched)
    return (goal, "frontier") if goal is not None else (None, "none")


def mark_searched(searched: np.ndarray, frame: GridFrame, pose, hfov_deg: float, range_m: float,
                  visible: Optional[np.ndarray] = None) -> np.ndarray:
    """Add the cells in view (within the horizontal field of view and ``range_m`` of the
    robot; and in ``visible``, e.g. the cells this frame observed, if given) to ``searched``."""
    x, y, yaw = pose
    r = int(math.ceil(range_m / frame.resolution)) + 1
    r0, c0 = frame.cell(x, y)
    rs, cs = slice(max(r0 - r, 0), max(r0 + r + 1, 0)), slice(max(c0 - r, 0), max(c0 + r + 1, 0))
    xs, ys = frame.centres(searched.shape)
    dx, dy = xs[rs, cs] - x, ys[rs, cs] - y
    ang = (np.arctan2(dy, dx) - yaw + math.pi) % (2 * math.pi) - math.pi
    view = (np.hypot(dx, dy) <= range_m) & (np.abs(ang) <= math.radians(hfov_deg) / 2)
    if visible is not None:
        view &= visible[rs, cs]
    searched[rs, cs] |= view
    return searched


# -- closed containers -----------------------------------------------------------------------
def container_order(target: str, containers: Sequence[Tuple[object, str]], provider,
                    classes: Sequence[str] = CONTAINERS) -> List[object]:
    """Keys of the closed containers to open (or of any receptacles in ``classes`` to look
    into), most likely to hold ``target`` first.

    ``containers`` is (key, class) pairs (a map instance, a pose...) in the caller's tie order
    (nearest first, say); classes outside ``classes`` are left out."""
    kept = [(key, cls) for key, cls in containers if cls in classes]
    names = sorted({cls for _, cls in kept})
    if not names:
        return []
    p = dict(zip(names, provider(target, names)))
    order = sorted(range(len(kept)), key=lambda i: -p[kept[i][1]])   # stable: ties keep caller order
    return [kept[i][0] for i in order]
