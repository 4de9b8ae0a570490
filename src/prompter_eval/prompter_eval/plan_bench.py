"""prompter-plan-bench: median time of one re-plan (obstacle inflation + fast marching + path
extraction) on a 240x240 and a 400x400 obstacle grid at 5 cm, the sizes of a 12 m and a 20 m map.

The grids are real floor plans: walls and furniture footprints of procedural houses
(``prompter_sim_bridge.world.house``) rasterised into the map, the house centred and the rest
left unknown (free), as the agent's map looks once explored.  Each run plans between two random
free cells of the house, so the timing covers short and long paths alike.  Without the sim
package installed, a synthetic grid of rooms and doorways stands in.
"""
from __future__ import annotations

import argparse
import math
import statistics
import time

import cv2
import numpy as np

from prompter_controller.grid import GridFrame
from prompter_controller.navigation import inflate, lattice_route, replan

RES = 0.05
HOUSE_SEED = {240: 1, 400: 0}    # house 1 (10.75 m square) fits 12 m; house 0 (12.25 x 14 m) fits 20 m


def _fill_box(grid, frame, cx, cy, sx, sy, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    corners = [(cx + c * u - s * v, cy + s * u + c * v) for u, v in
               ((sx / 2, sy / 2), (-sx / 2, sy / 2), (-sx / 2, -sy / 2), (sx / 2, -sy / 2))]
    # fillPoly takes (col, row) pixel coordinates; 4 bits of sub-pixel precision
    pts = [((x - frame.origin[0]) / RES - 0.5, (y - frame.origin[1]) / RES - 0.5) for x, y in corners]
    cv2.fillPoly(grid, [np.round(np.array(pts) * 16).astype(np.int32)], 1, shift=4)


def house_grid(n: int, seed: int):
    """Obstacles of house ``seed`` centred in an n x n grid, and its frame."""
    from prompter_sim_bridge.world import builder
    from prompter_sim_bridge.world.house import generate_house, wall_boxes
    scene = generate_house(seed)
    xs = [v for r in scene.rooms for v, _ in r.polygon]
    ys = [v for r in scene.rooms for _, v in r.polygon]
    half = n * RES / 2
    frame = GridFrame(RES, ((min(xs) + max(xs)) / 2 - half, (min(ys) + max(ys)) / 2 - half))
    grid = np.zeros((n, n), np.uint8)
    for x0, x1, y0, y1 in wall_boxes(scene.walls):
        _fill_box(grid, frame, (x0 + x1) / 2, (y0 + y1) / 2, x1 - x0, y1 - y0, 0.0)
    for r in scene.receptacles:
        sx, sy, _ = builder.recep_size(r)
        _fill_box(grid, frame, r.x, r.y, sx, sy, r.yaw)
    inside = np.zeros((n, n), np.uint8)
    for room in scene.rooms:
        rx, ry = [q[0] for q in room.polygon], [q[1] for q in room.polygon]
        _fill_box(inside, frame, (min(rx) + max(rx)) / 2, (min(ry) + max(ry)) / 2,
                  max(rx) - min(rx), max(ry) - min(ry), 0.0)
    return grid.astype(bool), inside.astype(bool), frame


def maze_grid(n: int):
    """A synthetic floor plan: 3 m rooms in a grid, 1 m doorways, a table in each room."""
    grid, room = np.zeros((n, n), bool), int(3.0 / RES)
    for k in range(0, n, room):
        grid[k:k + 2, :] = True
        grid[:, k:k + 2] = True
    for k in range(0, n, room):
        for m in range(room // 2, n, room):
            grid[k:k + 2, m - 10:m + 10] = False
            grid[m - 10:m + 10, k:k + 2] = False
            grid[m - 8:m + 8, k + room // 2 - 8:k + room // 2 + 8] = True
    return grid, np.ones((n, n), bool), GridFrame(RES, (0.0, 0.0))


def bench(n: int, runs: int, radius: float, seed: int = 0):
    try:
        obstacles, house, frame = house_grid(n, HOUSE_SEED.get(n, 0))
        source = f"house {HOUSE_SEED.get(n, 0)}"
    except ImportError:
        obstacles, house, frame = maze_grid(n)
        source = "synthetic rooms"
    free = np.argwhere(house & ~inflate(obstacles, radius, RES))
    rng = np.random.default_rng(seed)
    times, lengths, routes = [], [], []
    replan(obstacles, tuple(free[0]), tuple(free[-1]), frame, radius)   # warm-up
    while len(times) < runs:
        a, b = free[rng.integers(len(free), size=2)]
        t = time.perf_counter()
        plan = replan(obstacles, tuple(a), tuple(b), frame, radius)
        dt = time.perf_counter() - t
        if plan is not None:          # a cell cut off by furniture is not a re-plan worth timing
            times.append(dt * 1e3)
            lengths.append(plan.distance[tuple(a)])
            t = time.perf_counter()      # next_action's first call after a re-plan: the lattice route
            lattice_route((*frame.xy(*a), float(rng.uniform(-math.pi, math.pi))), plan, 0.25)
            routes.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times), max(times), statistics.median(lengths), statistics.median(routes), source


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=30, help="re-plans per grid size")
    ap.add_argument("--radius", type=float, default=0.20, help="inflation radius, m")
    args = ap.parse_args(argv)
    medians = {}
    for n in (240, 400):
        med, worst, length, route, source = bench(n, args.runs, args.radius)
        medians[n] = med
        print(f"{n}x{n} ({source}): re-plan median {med:.1f} ms, max {worst:.1f} ms, median path {length:.1f} m; "
              f"first next_action (lattice route) median {route:.1f} ms")
    print(f"plan: 240x240 {medians[240]:.1f} ms  400x400 {medians[400]:.1f} ms (median of {args.runs})")


if __name__ == "__main__":
    main()
