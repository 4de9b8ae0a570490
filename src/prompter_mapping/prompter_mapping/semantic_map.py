"""The paper's semantic map: C object-class layers plus obstacles, plus the explored area.

Each frame's depth is back-projected through the camera pose into ``map``-frame points and
binned by height: floor hits only mark the explored area, points in the obstacle band mark
obstacles, and every labelled instance's points add evidence to its class layer.  For depth
that is estimated, not measured, two options keep phantom obstacles out: floor hits that
clear a cell (``floor_clearing``) and obstacles from near points only (``obstacle_max_depth``).

Grid: ``layer[row, col]`` with row = y, col = x and cell (0, 0) at ``origin`` (the lower-left
corner), the OccupancyGrid layout, so a layer is published without transposing.  The map is
a square of ``size_m`` centred on the first camera position (or on ``origin`` given) and, with
``grow=True``, widens itself when the camera sees past its edge; a growth copies the map once,
a rare event, while a frame only touches the window of cells its points fall in, so the cost
of a frame depends on what the camera sees (bounded by ``max_depth``), not on the map's size.
"""
from __future__ import annotations

import math
from typing import Dict, Optional, Tuple

import numpy as np

from prompter_common.camera import Intrinsics

COUNT_MAX = np.iinfo(np.uint16).max   # evidence counts saturate instead of wrapping


class SemanticMap:
    def __init__(self, resolution: float = 0.05, size_m: float = 24.0, origin: Optional[Tuple[float, float]] = None,
                 grow: bool = True, max_size_m: float = 60.0, camera_height: float = 1.576,
                 floor_height: float = 0.05, obstacle_max_height: Optional[float] = None, max_depth: float = 5.0,
                 obstacle_min_points: int = 2, class_saturation: int = 10, pixel_stride: int = 1,
                 floor_clearing: float = 0.0, obstacle_max_depth: Optional[float] = None):
        if resolution <= 0 or size_m <= 0 or max_depth <= 0:
            raise ValueError("resolution, size_m and max_depth must be positive")
        if floor_clearing < 0 or (obstacle_max_depth is not None and obstacle_max_depth <= 0):
            raise ValueError("floor_clearing must be >= 0 and obstacle_max_depth > 0")
        self.resolution, self.size_m, self.grow, self.max_size_m = resolution, size_m, grow, max_size_m
        self.floor_height = floor_height
        # The robot's body reaches up to its camera: anything lower than that can block it.
        self.obstacle_max_height = camera_height if obstacle_max_height is None else obstacle_max_height
        self.max_depth, self.pixel_stride = max_depth, pixel_stride
        self.obstacle_min_points, self.class_saturation = obstacle_min_points, class_saturation
        # For estimated depth (both off by default; exact depth needs neither):
        # - floor_clearing: a cell is an obstacle only while its obstacle points outnumber this
        #   many times the floor points seen in it (the floor seen there again clears a phantom);
        # - obstacle_max_depth: obstacles only from points read nearer than this (the error
        #   grows with distance, and the robot comes near anything it could hit).
        self.floor_clearing = floor_clearing
        self.obstacle_max_depth = max_depth if obstacle_max_depth is None else obstacle_max_depth
        self._origin_arg = origin
        self._rays = None  # cached optical-frame rays per (intrinsics, stride)
        self.reset()

    # ---- state -------------------------------------------------------------------------
    def reset(self):
        """Forget everything; the next frame (or the given origin) places the map again."""
        self.size = int(math.ceil(self.size_m / self.resolution))
        self.origin = None
        self.counts: Dict[str, np.ndarray] = {}     # class -> uint16 point counts
        self._obstacle_counts = self._floor_counts = self._explored = self._collisions = None
        self._known = None                         # [row0, row1, col0, col1) of touched cells
        if self._origin_arg is not None:
            self._place(self._origin_arg)

    def _place(self, centre):
        """Lay the grid out around ``centre`` with a cell centred on it: a robot that moves in
        multiples of the resolution (ALFRED's 0.25 m on 5 cm cells) then stands on cell centres,
        not on corners, where each of its poses would be off by half a cell in both axes."""
        self.origin = np.asarray(centre, float)[:2] - (self.size // 2 + 0.5) * self.resolution
        m = self.size
        self._obstacle_counts = np.zeros((m, m), np.uint16)
        self._floor_counts = np.zeros((m, m), np.uint16)
        self._explored = np.zeros((m, m), bool)
        self._collisions = np.zeros((m, m), bool)

    # ---- geometry ----------------------------------------------------------------------
    def world_to_cell(self, x, y):
        """(row, col) of the cell holding map point (x, y); may lie outside the grid."""
        col = np.floor((np.asarray(x) - self.origin[0]) / self.resolution).astype(int)
        row = np.floor((np.asarray(y) - self.origin[1]) / self.resolution).astype(int)
        return row, col

    def cell_to_world(self, row, col):
        """(x, y) of a cell's centre."""
        return (self.origin[0] + (np.asarray(col) + 0.5) * self.resolution,
                self.origin[1] + (np.asarray(row) + 0.5) * self.resolution)

    def inside(self, row, col):
        return (row >= 0) & (row < self.size) & (col >= 0) & (col < self.size)

    # ---- update ------------------------------------------------------------------------
    def update(self, depth: np.ndarray, instances: Optional[np.ndarray], labels: Dict[int, str],
               camera_position, camera_rotation: np.ndarray, intrinsics: Intrinsics):
        """Add one frame: z-depth (m), instance ids (0 = none), id -> class, optical pose in map."""
        if instances is not None and np.shape(instances) != np.shape(depth):
            raise ValueError(f"instances of shape {np.shape(instances)} do not match depth {np.shape(depth)}")
        s = self.pixel_stride
        d = np.asarray(depth, np.float32)[::s, ::s]
        u, v = self._rays_for(intrinsics, s, d.shape)
        t = np.asarray(camera_position, np.float64)
        if self.origin is None:
            self._place(t[:2])
        self._explored_robot(t[:2])
        valid = np.isfinite(d) & (d > 0) & (d <= self.max_depth)
        idx = np.flatnonzero(valid)
        if idx.size == 0:
            return
        dv = d.ravel()[idx]
        # A map coordinate is depth * (R @ ray) + t and R @ ray is rank-1 in (u, v), so each
        # coordinate (already in cell units) costs a gather and a multiply-add per valid pixel.
        r = np.asarray(camera_rotation, np.float64)
        scale = np.array([1 / self.resolution, 1 / self.resolution, 1.0])
        offset = (t - np.array([self.origin[0], self.origin[1], 0.0])) * scale
        w = d.shape[1]
        iu, iv = idx % w, idx // w
        coords = []
        for k in range(3):
            a_u = (r[k, 0] * scale[k] * u).astype(np.float32)
            a_v = (r[k, 1] * v + r[k, 2]).astype(np.float32) * np.float32(scale[k])
            coords.append(dv * (a_u[iu] + a_v[iv]) + np.float32(offset[k]))
        col = np.floor(coords[0]).astype(np.int64)
        row = np.floor(coords[1]).astype(np.int64)
        z = coords[2]
        if self.grow:
            row, col = self._grow_to(row, col)
        keep = self.inside(row, col)
        if not keep.all():
            idx, row, col, z, dv = idx[keep], row[keep], col[keep], z[keep], dv[keep]
        if row.size == 0:
            return
        self._explored_add(row, col)
        obstacle = (z >= self.floor_height) & (z <= self.obstacle_max_height)
        if self.obstacle_max_depth < self.max_depth:
            obstacle &= dv <= self.obstacle_max_depth
        self._accumulate(self._obstacle_counts, row[obstacle], col[obstacle])
        if self.floor_clearing > 0:
            floor = z < self.floor_height
            self._accumulate(self._floor_counts, row[floor], col[floor])
        if instances is not None and labels:
            self._add_instances(np.asarray(instances)[::s, ::s].ravel()[idx], labels, row, col)

    def _explored_robot(self, xy, radius: float = 0.25):
        """The floor the robot stands on is free and known, though the camera never sees it
        (it looks over it); without this the robot's own cell could lie outside the map."""
        n = int(np.ceil(radius / self.resolution))
        r0, c0 = self.world_to_cell(*xy)
        dr, dc = np.mgrid[-n:n + 1, -n:n + 1]
        disk = dr ** 2 + dc ** 2 <= n * n
        row, col = (r0 + dr[disk]).astype(np.int64), (c0 + dc[disk]).astype(np.int64)
        if self.grow:
            row, col = self._grow_to(row, col)
        keep = self.inside(row, col)
        self._explored_add(row[keep], col[keep])

    def _add_instances(self, ids, labels, row, col):
        """Each labelled instance's points add evidence to its class layer (created lazily)."""
        sel = np.flatnonzero(ids != 0)
        if sel.size == 0:
            return
        order = sel[np.argsort(ids[sel], kind="stable")]
        ids_sorted = ids[order]
        cuts = np.flatnonzero(np.diff(ids_sorted)) + 1
        by_class: Dict[str, list] = {}
        for chunk in np.split(order, cuts):
            cls = labels.get(int(ids[chunk[0]]))
            if cls is not None:
                by_class.setdefault(cls, []).append(chunk)
        for cls, chunks in by_class.items():
            layer = self.counts.get(cls)
            if layer is None:  # lazily, so any vocabulary works
                layer = self.counts[cls] = np.zeros((self.size, self.size), np.uint16)
            pick = np.concatenate(chunks)
            self._accumulate(layer, row[pick], col[pick])

    def _rays_for(self, intr: Intrinsics, stride: int, shape):
        """Optical-frame ray slopes per column (u) and row (v): the ray is (u, v, 1)."""
        key = (intr, stride)
        if self._rays is None or self._rays[0] != key:
            u = (np.arange(intr.width, dtype=np.float64)[::stride] - intr.cx) / intr.fx
            v = (np.arange(intr.height, dtype=np.float64)[::stride] - intr.cy) / intr.fy
            self._rays = (key, (u, v))
        u, v = self._rays[1]
        if (v.size, u.size) != tuple(shape):
            raise ValueError(f"depth of {shape[1]}x{shape[0]} (after stride) does not match intrinsics "
                             f"{intr.width}x{intr.height}")
        return u, v

    def _window(self, row, col):
        return row.min(), row.max() + 1, col.min(), col.max() + 1

    def _accumulate(self, layer, row, col):
        """Add one count per point to ``layer`` inside the points' bounding window only."""
        if row.size == 0:
            return
        r0, r1, c0, c1 = self._window(row, col)
        w = c1 - c0
        hits = np.bincount((row - r0) * w + (col - c0), minlength=(r1 - r0) * w).reshape(r1 - r0, w)
        win = layer[r0:r1, c0:c1]
        np.minimum(win.astype(np.int64) + hits, COUNT_MAX, out=hits)
        win[...] = hits

    def _explored_add(self, row, col):
        if row.size == 0:
            return
        r0, r1, c0, c1 = self._window(row, col)
        w = c1 - c0
        hit = np.bincount((row - r0) * w + (col - c0), minlength=(r1 - r0) * w).reshape(r1 - r0, w)
        self._explored[r0:r1, c0:c1] |= hit > 0
        k = self._known
        self._known = (r0, r1, c0, c1) if k is None else (min(k[0], r0), max(k[1], r1), min(k[2], c0), max(k[3], c1))

    def _grow_to(self, row, col):
        """Widen the grid (whole chunks of size_m / 2) so every point fits, up to max_size_m."""
        lo = min(row.min(), col.min())
        hi = max(row.max(), col.max())
        if lo >= 0 and hi < self.size:
            return row, col
        chunk = max(1, int(round(self.size_m / 2 / self.resolution)))
        pad_lo = -(-max(0, -lo) // chunk) * chunk
        pad_hi = -(-max(0, hi - self.size + 1) // chunk) * chunk
        limit = int(self.max_size_m / self.resolution)
        if self.size + pad_lo + pad_hi > limit:  # a stray far point must not blow the map up
            return row, col
        new = self.size + pad_lo + pad_hi
        def widen(a):
            out = np.zeros((new, new), a.dtype)
            out[pad_lo:pad_lo + self.size, pad_lo:pad_lo + self.size] = a
            return out
        self._obstacle_counts, self._floor_counts, self._explored, self._collisions = (
            widen(self._obstacle_counts), widen(self._floor_counts), widen(self._explored), widen(self._collisions))
        self.counts = {k: widen(v) for k, v in self.counts.items()}
        if self._known is not None:
            self._known = tuple(v + pad_lo for v in self._known)
        self.origin = self.origin - pad_lo * self.resolution
        self.size = new
        return row + pad_lo, col + pad_lo

    def mark_obstacle(self, x: float, y: float, radius: float = 0.0):
        """A collision the controller felt at (x, y): a disc of cells becomes obstacle for good."""
        if self.origin is None:
            self._place((x, y))
        n = int(math.ceil(radius / self.resolution))
        r, c = self.world_to_cell(x, y)
        dr, dc = np.mgrid[-n:n + 1, -n:n + 1]
        cx, cy = self.cell_to_world(r + dr, c + dc)
        disc = (cx - x) ** 2 + (cy - y) ** 2 <= max(radius, self.resolution / 2) ** 2
        rows, cols = (r + dr)[disc], (c + dc)[disc]
        ok = self.inside(rows, cols)
        self._collisions[rows[ok], cols[ok]] = True
        self._explored_add(rows[ok], cols[ok])

    # ---- queries -----------------------------------------------------------------------
    def _require(self):
        if self.origin is None:
            raise RuntimeError("the map is empty: no frame yet")

    @property
    def obstacles(self) -> np.ndarray:
        self._require()
        return self._obstacles_in(0, self.size, 0, self.size)

    def _obstacles_in(self, r0, r1, c0, c1) -> np.ndarray:
        occ = self._obstacle_counts[r0:r1, c0:c1]
        out = occ >= self.obstacle_min_points
        if self.floor_clearing > 0:
            out &= occ > self.floor_clearing * self._floor_counts[r0:r1, c0:c1].astype(np.float32)
        return out | self._collisions[r0:r1, c0:c1]

    @property
    def explored(self) -> np.ndarray:
        self._require()
        return self._explored

    def classes(self):
        return sorted(self.counts)

    def layer(self, cls: str) -> np.ndarray:
        """Evidence of ``cls`` per cell in [0, 1] (zeros for a class never seen)."""
        self._require()
        c = self.counts.get(cls)
        if c is None:
            return np.zeros((self.size, self.size), np.float32)
        return np.minimum(c, self.class_saturation).astype(np.float32) / self.class_saturation

    def known_window(self, margin: int = 0):
        """(row0, row1, col0, col1): the cells any frame touched, with a margin, clipped to the grid."""
        if self._known is None:
            return None
        r0, r1, c0, c1 = self._known
        m = self.size
        return max(0, r0 - margin), min(m, r1 + margin), max(0, c0 - margin), min(m, c1 + margin)

    def snapshot(self):
        """What the node publishes: (origin x, y of the window's corner, {layer: int8 grid}) of the
        known window, or None before the first frame. One consistent view for every layer."""
        window = self.known_window()
        if window is None:
            return None
        r0, _r1, c0, _c1 = window
        x0, y0 = self.cell_to_world(r0, c0)
        return (float(x0 - self.resolution / 2), float(y0 - self.resolution / 2)), self.to_occupancy_layers(window)

    def to_occupancy_layers(self, window=None) -> Dict[str, np.ndarray]:
        """name -> int8 grid, OccupancyGrid values: 0..100 evidence, -1 unexplored.

        ``obstacles``: 100 obstacle, 0 explored free; ``explored``: 100 explored, 0 not (that
        a cell is unexplored is itself known); one layer per class, scaled evidence.  Pass
        ``window`` (see :meth:`known_window`) to convert only that part: publishing then costs
        what was explored, not the map's size.
        """
        self._require()
        r0, r1, c0, c1 = window if window is not None else (0, self.size, 0, self.size)
        seen = self._explored[r0:r1, c0:c1]
        unknown = np.where(seen, 0, -1).astype(np.int8)
        obst = self._obstacles_in(r0, r1, c0, c1)
        out = {"obstacles": np.where(obst, np.int8(100), unknown), "explored": (seen * 100).astype(np.int8)}
        sat = self.class_saturation
        for cls in self.classes():
            c = self.counts[cls][r0:r1, c0:c1]
            ev = (np.minimum(c, sat).astype(np.int16) * 100 // sat).astype(np.int8)
            out[cls] = np.where(c > 0, ev, unknown)
        return out

    def render_png(self, path, robot_pose=None, goal=None, path_xy=None, margin_m: float = 1.0):
        from .render import render_png
        return render_png(self, path, robot_pose, goal, path_xy, margin_m)
