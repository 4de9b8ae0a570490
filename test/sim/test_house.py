"""Procedural multi-room houses: deterministic, big enough, connected for TIAGo, drivable, visible."""
import math
import time
from pathlib import Path

import numpy as np
import pytest

from prompter_common import vocabulary as V
from prompter_common.profile import load_profile
from prompter_sim_bridge.world import Scene, World, builder
from prompter_sim_bridge.world.house import MAX_ROBOT_R, free_grid, generate_house, room_at, wall_boxes
from prompter_sim_bridge.world.procedural import ROOM_TYPES

SEEDS = range(8)


@pytest.fixture(scope="module")
def tiago():
    return load_profile("tiago")


@pytest.fixture(scope="module")
def tiago_world(tiago):
    w = World(tiago)
    yield w
    w.close()


def test_same_seed_same_house_byte_for_byte():
    for seed in (0, 5):
        a = generate_house(seed).to_json()
        assert a == generate_house(seed).to_json()
        assert Scene.from_json(a).to_json() == a
    assert generate_house(1).to_json() != generate_house(2).to_json()


@pytest.mark.parametrize("n", [3, 4, 5, 6])
def test_room_count_and_mix(n):
    s = generate_house(n, n)
    assert len(s.rooms) == n
    types = [r.room_type for r in s.rooms]
    assert "Kitchen" in types and set(types) <= set(ROOM_TYPES) and types.count("Bathroom") <= 2
    assert len({r.id for r in s.rooms}) == n


def test_seeded_houses_have_3_to_6_rooms_and_fast_generation():
    t0 = time.perf_counter()
    counts = {len(generate_house(seed).rooms) for seed in SEEDS}
    assert (time.perf_counter() - t0) / len(SEEDS) < 0.5
    assert counts <= {3, 4, 5, 6} and len(counts) > 1
    with pytest.raises(ValueError, match="3 to 6 rooms"):
        generate_house(0, 7)


def test_footprint_at_least_10_by_10():
    for seed in SEEDS:
        pts = [q for r in generate_house(seed).rooms for q in r.polygon]
        xs, ys = [q[0] for q in pts], [q[1] for q in pts]
        assert max(xs) - min(xs) >= 10.0 and max(ys) - min(ys) >= 10.0, seed


def test_objects_only_where_alfred_allows_some_hidden():
    hidden = 0
    for seed in SEEDS:
        s = generate_house(seed)
        ids = [e.id for e in s.receptacles + s.objects]
        assert len(ids) == len(set(ids))
        for o in s.objects:
            if o.cls in V.PICKUPABLE:
                host = s.receptacle(o.parent)
                assert host is not None and V.can_place(o.cls, host.cls), (seed, o.id, o.parent)
                # an object stays in the room of its receptacle
                assert room_at(s, o.x, o.y) is room_at(s, host.x, host.y)
                hidden += host.cls in V.OPENABLE and not host.is_open
    assert hidden >= len(SEEDS)


def _boxes(s):
    """Floor footprints of everything a robot can hit, computed from the scene alone."""
    out = wall_boxes(s.walls)
    for r in s.receptacles:
        if r.parent is None:
            sx, sy, _ = builder.recep_size(r)
            c, n = abs(round(math.cos(r.yaw))), abs(round(math.sin(r.yaw)))
            hx, hy = (c * sx + n * sy) / 2, (n * sx + c * sy) / 2
            out.append((r.x - hx, r.x + hx, r.y - hy, r.y + hy))
    for o in s.objects:
        if o.parent is None:
            rad = builder.object_radius(o.cls)
            out.append((o.x - rad, o.x + rad, o.y - rad, o.y + rad))
    return out


def _component(free, start):
    seen, stack = np.zeros_like(free), [start]
    seen[start] = True
    while stack:
        i, j = stack.pop()
        for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            if 0 <= a < free.shape[0] and 0 <= b < free.shape[1] and free[a, b] and not seen[a, b]:
                seen[a, b] = True
                stack.append((a, b))
    return seen


def test_every_room_reachable_for_tiago(tiago):
    shipped = [load_profile(f.stem).base.radius for f in (Path(__file__).parents[2] / "robot_profiles").glob("*.yaml")]
    assert shipped and max(shipped) <= MAX_ROBOT_R == tiago.base.radius
    for seed in SEEDS:
        s = generate_house(seed)
        for w in s.walls:
            assert all(width >= 2 * tiago.base.radius + 0.3 for _, width in w.doorways)
        W = max(q[0] for r in s.rooms for q in r.polygon)
        D = max(q[1] for r in s.rooms for q in r.polygon)
        gx, gy, free = free_grid(W, D, _boxes(s), tiago.base.radius)
        start = (int(round(s.agent.x / 0.25)) - 1, int(round(s.agent.y / 0.25)) - 1)
        assert free[start], seed
        reach = _component(free, start)
        for room in s.rooms:
            (x0, y0), (x1, y1) = room.polygon[0], room.polygon[2]
            assert np.any(reach & (gx > x0) & (gx < x1) & (gy > y0) & (gy < y1)), (seed, room.id)


def _doors(s):
    """(centre x, centre y, unit normal) of every doorway."""
    for w in s.walls:
        length = math.hypot(w.x1 - w.x0, w.y1 - w.y0)
        ux, uy = (w.x1 - w.x0) / length, (w.y1 - w.y0) / length
        for at, width in w.doorways:
            yield w.x0 + ux * (at + width / 2), w.y0 + uy * (at + width / 2), (-uy, ux), width


def test_no_receptacle_overlaps_another_or_blocks_a_doorway():
    for seed in SEEDS:
        s = generate_house(seed)
        boxes = _boxes(s)[len(wall_boxes(s.walls)):]
        for i, a in enumerate(boxes):
            for b in boxes[i + 1:]:
                overlap = a[0] < b[1] - 1e-3 and b[0] < a[1] - 1e-3 and a[2] < b[3] - 1e-3 and b[2] < a[3] - 1e-3
                assert not overlap, (seed, a, b)
        for cx, cy, (nx, ny), width in _doors(s):
            # the passage: the doorway's width, 0.6 m either side of the wall's centre line
            hx, hy = (0.6, width / 2) if abs(nx) > 0.5 else (width / 2, 0.6)
            for b in boxes:
                assert not (b[0] < cx + hx and cx - hx < b[1] and b[2] < cy + hy and cy - hy < b[3]), (seed, cx, cy)


def test_tiago_drives_through_every_doorway(tiago_world):
    s = generate_house(3)
    obs = tiago_world.reset(s)
    assert obs.steps == 0 and tiago_world.collision_at(s.agent.x, s.agent.y) is None
    for cx, cy, (nx, ny), _ in _doors(s):
        for sign in (1, -1):
            x, y = cx + sign * nx * 0.75, cy + sign * ny * 0.75
            assert tiago_world.teleport(x, y, math.atan2(-sign * ny, -sign * nx), 30.0) is not None
            here = room_at(s, x, y)
            for k in range(6):
                res = tiago_world.step("MoveAhead")
                assert res.success, (cx, cy, sign, k, res.message)
            there = room_at(s, tiago_world.x, tiago_world.y)
            assert there is not None and there is not here


def test_a_doorway_shows_the_next_room(tiago_world):
    for seed in (0, 4):
        s = generate_house(seed)
        tiago_world.reset(s)
        for cx, cy, (nx, ny), _ in _doors(s):
            for sign in (1, -1):
                for back in (2.5, 2.0, 1.5, 1.0, 0.75):   # as far back as the floor allows
                    x, y = cx + sign * nx * back, cy + sign * ny * back
                    obs = tiago_world.teleport(x, y, math.atan2(-sign * ny, -sign * nx), 0.0)
                    if obs is not None:
                        break
                assert obs is not None
                behind = room_at(s, cx - sign * nx * 0.5, cy - sign * ny * 0.5)
                seen = {room_at(s, e.x, e.y).id for e in s.receptacles + s.objects
                        if tiago_world.built.id_of[e.id] in obs.labels}
                assert behind.id in seen, (seed, cx, cy, sign, seen)



def test_the_shortest_arm_reaches_everything_from_where_tiago_stands(tiago_world):
    """Every object, receptacle and faucet of a house lies within the shortest shipped arm of the
    floor the widest shipped body drives to (the world's own moves from the start): a house
    episode is never infeasible for a shipped profile."""
    import pybullet as p
    from prompter_sim_bridge.feasible import _reachable
    from prompter_sim_bridge.world.house import MIN_ARM_REACH
    shipped = [load_profile(f.stem).arm.reach for f in (Path(__file__).parents[2] / "robot_profiles").glob("*.yaml")]
    assert min(shipped) == MIN_ARM_REACH
    for seed in (0, 1, 6):
        s = generate_house(seed)
        w = tiago_world
        w.reset(s)
        step = w.profile.base.step
        floor = np.array([(w.x + i * step, w.y + j * step) for i, j in _reachable(w, w.x, w.y)])
        for sid, body in w.built.body_of.items():
            lo, hi = p.getAABB(body, -1, physicsClientId=w.client)
            dx = np.maximum(np.maximum(lo[0] - floor[:, 0], floor[:, 0] - hi[0]), 0.0)
            dy = np.maximum(np.maximum(lo[1] - floor[:, 1], floor[:, 1] - hi[1]), 0.0)
            assert np.min(np.hypot(dx, dy)) <= MIN_ARM_REACH, (seed, sid)
