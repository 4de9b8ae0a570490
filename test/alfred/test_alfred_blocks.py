"""The shell's solid blocks: where ALFRED's agent could not stand, a few boxes per patch of
blocked floor (not rows of bars), each face where ALFRED's grid says the furniture's edge lies."""
from __future__ import annotations

import math

import pytest
from alfred_fixtures import alfred_root

from prompter_common.profile import load_profile
from prompter_sim_bridge.alfred import blocks, frames
from prompter_sim_bridge.alfred.data import AlfredRoot
from prompter_sim_bridge.alfred.rebuild import rebuild_floor_plan
from prompter_sim_bridge.world import World, builder

G = frames.GRID
# A kitchen (the one whose frames were rows of bars), a living room, a bedroom, a bathroom.
FLOOR_PLANS = ("FloorPlan13", "FloorPlan224", "FloorPlan311", "FloorPlan418")


def _gap(box, x, y):
    x0, y0, x1, y1 = box[:4]
    return math.hypot(max(x0 - x, x - x1, 0.0), max(y0 - y, y - y1, 0.0))


def test_a_face_beside_free_floor_lies_midway_between_what_the_grid_allows():
    """Free floor at x <= 0.5, one blocked cell at x = 0.75: the furniture's edge lies between
    CLEAR beyond the free cell and AGENT_R beyond the blocked one, and is put in the middle."""
    free = {(i, j) for i in range(3) for j in range(-2, 3)}
    box = blocks.extent((3, 0, 5, 0), free, set())
    assert box[0] - 0.5 == pytest.approx((blocks.CLEAR + G + blocks.AGENT_R) / 2)
    assert min(_gap(box, i * G, j * G) for i, j in free) >= blocks.CLEAR
    assert _gap(box, 0.75, 0.0) < blocks.AGENT_R          # ALFRED's agent cannot stand there
    # free floor diagonal to a corner: the corner keeps CLEAR from it
    corner = blocks.extent((0, 0, 0, 0), {(1, 1)}, set())
    assert _gap(corner, G, G) >= blocks.CLEAR


def test_a_cover_is_few_rectangles_and_covers_every_cell():
    l_shape = {(i, 0) for i in range(6)} | {(0, j) for j in range(6)}
    rects = blocks.cover(l_shape)
    assert len(rects) == 2
    assert set().union(*({(i, j) for i in range(a, c + 1) for j in range(b, d + 1)} for a, b, c, d in rects)) == l_shape
    square = {(i, j) for i in range(5) for j in range(4)}
    assert blocks.cover(square) == [(0, 0, 4, 3)]


@pytest.fixture(scope="module")
def world():
    w = World(load_profile("alfred_agent"))
    yield w
    w.close()


@pytest.mark.parametrize("name", FLOOR_PLANS)
def test_blocked_floor_is_solid_boxes_that_keep_alfred_s_agent_where_alfred_did(world, name):
    root = AlfredRoot(alfred_root())
    fp = root.floor_plan(name)
    scene = rebuild_floor_plan(root, name)
    frame, solid = scene.walls[:4], scene.walls[4:]
    assert solid and all(w.thickness >= blocks.MIN_T - 1e-6 for w in solid)
    boxes = []
    for w in solid:
        (cx, cy, _), (hx, hy, _) = builder._wall_panels(w)[0]
        boxes.append((cx - hx, cy - hy, cx + hx, cy + hy, w.height))
    # No rows of bars: no two boxes of one height could be one box (the same span on one axis,
    # less than a grid step apart on the other: no free point between them).
    for k, a in enumerate(boxes):
        for b in boxes[k + 1:]:
            if a[4] != b[4]:
                continue
            same_x = abs(a[0] - b[0]) < 1e-3 and abs(a[2] - b[2]) < 1e-3
            same_y = abs(a[1] - b[1]) < 1e-3 and abs(a[3] - b[3]) < 1e-3
            near_y = max(a[1], b[1]) - min(a[3], b[3]) < G - 1e-3
            near_x = max(a[0], b[0]) - min(a[2], b[2]) < G - 1e-3
            assert not (same_x and near_y or same_y and near_x), (a, b)
    # Every point ALFRED's agent stood on stays free of blocks, every other one inside the walls
    # keeps it off (a block or a receptacle within its radius).
    world.reset(scene)
    xs = [v for w in frame for v in (w.x0, w.x1)]
    ys = [v for w in frame for v in (w.y0, w.y1)]
    cells = [(i, j) for i in range(math.ceil(min(xs) / G) + 1, math.floor(max(xs) / G))
             for j in range(math.ceil(min(ys) / G) + 1, math.floor(max(ys) / G))]
    for i, j in cells:
        if (i, j) in fp.free:
            assert min(_gap(b, i * G, j * G) for b in boxes) >= blocks.CLEAR - 1e-6, (i, j)
        else:
            assert world.collision_at(i * G, j * G) is not None, (name, i, j)
    # and a patch reads as furniture: far fewer boxes than blocked points
    assert len(boxes) < 0.25 * sum((i, j) not in fp.free for i, j in cells)
