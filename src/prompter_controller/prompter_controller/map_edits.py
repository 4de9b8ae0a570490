"""Map edits: what the controller knows about the map that the semantic map does not.

Prompter writes failed moves into a collision layer that the planner treats as obstacles; the
controller also keeps where it searched, where a class is known not to be or must not be acted
on, which receptacles it looked into, and where a line of sight showed the map's obstacles to
be wrong (``learned_vision``).  Each is an ``Overlay``.
"""
from __future__ import annotations

from typing import Dict, Tuple

import numpy as np

from .policy_types import MapView

OFF = 1 << 30              # keeps global cell indices positive inside an overlay key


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


class MapEdits:
    """The policy's overlays (a part of ``policy.Policy``)."""

    def _reset_map_edits(self, resolution: float):
        self.res = resolution
        self.collisions, self.searched = Overlay(resolution), Overlay(resolution)
        self.seen_through = Overlay(resolution)   # cells a line of sight to a placed target crossed
        self.forgotten: Dict[str, Overlay] = {}   # class -> cells where it is known not to be
        self.excluded: Dict[str, Overlay] = {}    # class -> where receptacles refused an object (full)
        self.inspected: Dict[str, Overlay] = {}   # receptacle class -> cells already looked into

    def _overlay(self, table: Dict[str, Overlay], cls: str) -> Overlay:
        return table.setdefault(cls, Overlay(self.res))

    def _obstacles(self, world) -> np.ndarray:
        """The map's obstacles, less what a line of sight crossed, plus where the robot hit something."""
        return (world.obstacles & ~self.seen_through.window(world)) | self.collisions.window(world)
