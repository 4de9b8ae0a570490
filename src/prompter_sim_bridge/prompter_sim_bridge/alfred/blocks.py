"""Solid blocks where ALFRED's agent could not stand and nothing known explains why.

ALFRED's grid says only which points its agent (radius AGENT_R) could stand on.  Between a free
point and its blocked neighbour the unknown furniture's edge lies somewhere from CLEAR beyond the
free point to AGENT_R beyond the blocked one; a face beside free floor is put in the middle of
that interval (FACE).  Neighbouring blocked points become as few axis-aligned boxes as a greedy
largest-rectangle cover finds, so a patch reads as one piece of furniture, not as rows of bars.
(Morphological closing is not used: it would block free points, which ALFRED proves free.)
"""
from __future__ import annotations

from typing import Iterable, List, Set, Tuple

import numpy as np

from . import frames, sightlines

Cell = Tuple[int, int]
Rect = Tuple[int, int, int, int]          # cells i0..i1, j0..j1, inclusive
Box = Tuple[float, float, float, float, float]   # x0, y0, x1, y1, height

GRID = frames.GRID
CLEAR = 0.205              # free cell centre -> furniture, m: the alfred_agent radius plus a hair
AGENT_R = 0.20             # ALFRED's agent radius, m: a blocked point has furniture this close
FACE = GRID - (CLEAR + GRID + AGENT_R) / 2   # -0.0775: a face beside free floor, from its outer points, m
JOIN = GRID / 2            # a face towards more of its patch meets the next box halfway, m
CORNER = GRID - CLEAR / 2 ** 0.5 - 0.001   # 0.104: both sides of a corner by a diagonal free cell, m
NEAR = 0.04                # a face with only a receptacle's points beyond stops this far out, m
                           # (clear of its doors; with more of the patch beyond, it meets that)
MIN_T = 0.08               # the thinnest a block is drawn (a one-point strip between free floor), m
LOW = 0.5                  # unexplained furniture beside the floor ALFRED walked: a bench's height, m
TALL = 2.5                 # points this far from anything known are beyond the room: a wall's height, m
DEEP = 3                   # ... "this far": at least this many grid steps (Chebyshev) from every
                           # free point and every receptacle's or object's


def patches(cells: Iterable[Cell]) -> List[Set[Cell]]:
    """4-connected patches of cells, in a fixed order."""
    left, out = set(cells), []
    for start in sorted(left):
        if start not in left:
            continue
        patch, todo = set(), [start]
        left.discard(start)
        while todo:
            i, j = todo.pop()
            patch.add((i, j))
            for n in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
                if n in left:
                    left.discard(n)
                    todo.append(n)
        out.append(patch)
    return out


def cover(cells: Set[Cell]) -> List[Rect]:
    """Split cells into rectangles, each time the largest that is left (a greedy cover: few
    rectangles, not always the fewest)."""
    left, out = set(cells), []
    while left:
        i0, j0 = min(i for i, _ in left), min(j for _, j in left)
        grid = np.zeros((max(i for i, _ in left) - i0 + 1, max(j for _, j in left) - j0 + 1), bool)
        for i, j in left:
            grid[i - i0, j - j0] = True
        a, b, c, d = _largest(grid)
        out.append((a + i0, c + j0, b + i0, d + j0))
        left -= {(i, j) for i in range(a + i0, b + i0 + 1) for j in range(c + j0, d + j0 + 1)}
    return out


def _largest(grid: np.ndarray) -> Tuple[int, int, int, int]:
    """(i0, i1, j0, j1) of the largest all-true rectangle (histograms over rows, with a stack)."""
    best, best_rect = 0, (0, 0, 0, 0)
    height = np.zeros(grid.shape[1], int)
    for i in range(grid.shape[0]):
        height = np.where(grid[i], height + 1, 0)
        stack: List[int] = []
        for j in range(len(height) + 1):
            h = height[j] if j < len(height) else 0
            while stack and height[stack[-1]] >= h:
                top = stack.pop()
                left = stack[-1] + 1 if stack else 0
                area = height[top] * (j - left)
                if area > best:
                    best, best_rect = area, (i - height[top] + 1, i, left, j - 1)
            stack.append(j)
    return best_rect


def extent(rect: Rect, free: Set[Cell], near: Set[Cell]) -> Tuple[float, float, float, float]:
    """Where the box of a rectangle of blocked cells ends on each side (x0, y0, x1, y1)."""
    i0, j0, i1, j1 = rect

    def out(beside: List[Cell]) -> float:
        if any(c in free for c in beside):
            return FACE
        return NEAR if all(c in near for c in beside) else JOIN

    # how far each side reaches past its outer cells' centres: -x, -y, +x, +y
    s = [out([(i0 - 1, j) for j in range(j0, j1 + 1)]), out([(i, j0 - 1) for i in range(i0, i1 + 1)]),
         out([(i1 + 1, j) for j in range(j0, j1 + 1)]), out([(i, j1 + 1) for i in range(i0, i1 + 1)])]
    # A free cell diagonal to a corner that both its sides reach far towards: pull both back
    # until the corner keeps CLEAR from it.
    for (kx, ky), cell in (((0, 1), (i0 - 1, j0 - 1)), ((2, 1), (i1 + 1, j0 - 1)),
                           ((0, 3), (i0 - 1, j1 + 1)), ((2, 3), (i1 + 1, j1 + 1))):
        if cell in free and (GRID - s[kx]) ** 2 + (GRID - s[ky]) ** 2 < CLEAR ** 2:
            s[kx] = s[ky] = min(s[kx], s[ky], CORNER)
    x0, y0, x1, y1 = i0 * GRID - s[0], j0 * GRID - s[1], i1 * GRID + s[2], j1 * GRID + s[3]
    half = MIN_T / 2 + 1e-4                 # (and a hair, so rounding keeps MIN_T)
    if x1 - x0 < MIN_T:                     # free floor on both sides: a thin screen between them
        x0, x1 = (x0 + x1) / 2 - half, (x0 + x1) / 2 + half
    if y1 - y0 < MIN_T:
        y0, y1 = (y0 + y1) / 2 - half, (y0 + y1) / 2 + half
    return round(x0, 4), round(y0, 4), round(x1, 4), round(y1, 4)


def solid(blocked: Set[Cell], free: Set[Cell], near: Set[Cell], lines=()) -> List[Box]:
    """Boxes for the blocked cells: walls far from anything known, low furniture beside it; a box
    on one of the expert's lines of sight is lowered, and failing that gives up the cells that cut
    the line (the expert saw across them, so nothing tall stood there)."""
    known = free | near
    deep = {c for c in blocked if not any((c[0] + di, c[1] + dj) in known
                                          for di in range(-DEEP + 1, DEEP) for dj in range(-DEEP + 1, DEEP))}
    boxes: List[Box] = []
    for part, height in ((deep, TALL), (blocked - deep, LOW)):
        for patch in patches(part):
            boxes += _boxes(patch, free, near, lines, height)
    return boxes


def _boxes(patch: Set[Cell], free, near, lines, height: float) -> List[Box]:
    out: List[Box] = []
    for rect in cover(patch):
        box = extent(rect, free, near)
        h = next((h for h in sorted({height, LOW}, reverse=True) if not _cuts(lines, box, h)), None)
        if h is not None:
            out.append(box + (h,))
            continue
        cells = {(i, j) for i in range(rect[0], rect[2] + 1) for j in range(rect[1], rect[3] + 1)}
        cutting = {c for c in cells if _cuts(lines, extent(c + c, free, near), LOW)}
        if not cutting:                     # only the seams between its cells cut: keep it whole
            out.append(box + (LOW,))
            continue
        for rest in patches(cells - cutting):
            out += _boxes(rest, free, near, lines, LOW)
    return out


def _cuts(lines, box, height: float) -> bool:
    x0, y0, x1, y1 = box
    return any(sightlines.crossing(line, (x0, y0, 0.0, x1, y1, height)) is not None for line in lines)
