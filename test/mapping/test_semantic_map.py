"""The semantic map core on synthetic frames whose geometry is known exactly."""
import math

import numpy as np
import pytest

from prompter_common.camera import Intrinsics, optical_rotation
from prompter_mapping.semantic_map import SemanticMap

INTR = Intrinsics.from_hfov(100, 100, 60.0)
H = 1.5  # camera height


def floor_depth(rotation, height=H, intr=INTR):
    """z-depth of a flat floor at z = 0 seen from ``height``; inf where a ray misses it."""
    u = (np.arange(intr.width) - intr.cx) / intr.fx
    v = (np.arange(intr.height) - intr.cy) / intr.fy
    rays = np.stack(np.broadcast_arrays(u[None, :], v[:, None], 1.0), axis=-1)
    down = -(rays @ rotation.T)[..., 2]          # how fast each ray (z = 1) descends
    with np.errstate(divide="ignore"):
        d = np.where(down > 1e-6, height / down, np.inf)
    return d.astype(np.float32)


def wall_frame(distance):
    """Camera looking along +x, level: a wall plane x = distance fills the image at constant z-depth."""
    return np.full((INTR.height, INTR.width), distance, np.float32)


def fresh(**kw):
    kw.setdefault("size_m", 12.0)
    kw.setdefault("origin", (0.0, 0.0))
    kw.setdefault("camera_height", H)
    return SemanticMap(**kw)


def test_flat_floor_is_explored_but_not_an_obstacle():
    m = fresh()
    rot = optical_rotation(0.0, 45.0)
    m.update(floor_depth(rot), None, {}, (0, 0, H), rot, INTR)
    assert m.explored.sum() > 100
    assert not m.obstacles.any()
    # the floor is seen ahead (+x), from where the lowest ray (45 + 30 deg down) meets it
    rows, cols = np.nonzero(m.explored)
    x, y = m.cell_to_world(rows, cols)
    seen = np.hypot(x, y) > 0.3  # beyond the robot's own footprint, which counts as explored
    assert x[seen].min() == pytest.approx(H / math.tan(math.radians(75)), abs=0.06) and abs(np.median(y)) < 0.1
    assert x.min() < H < x.max()


def test_wall_lands_in_the_right_cells_as_obstacle():
    m = fresh()
    rot = optical_rotation(0.0, 0.0)
    m.update(wall_frame(2.0), None, {}, (1.0, 0.5, H), rot, INTR)
    rows, cols = np.nonzero(m.obstacles)
    x, y = m.cell_to_world(rows, cols)
    # the wall is the plane x = 3.0, as wide as the view: +-2 * tan(30deg) around y = 0.5
    assert np.all(np.abs(x - 3.0) <= m.resolution)
    half = 2.0 * math.tan(math.radians(30))
    assert y.min() == pytest.approx(0.5 - half, abs=0.1) and y.max() == pytest.approx(0.5 + half, abs=0.1)
    # nothing behind the camera
    assert not m.explored[m.world_to_cell(0.5, 0.5)]


def test_heights_outside_the_band_are_not_obstacles():
    m = fresh(floor_height=0.05, obstacle_max_height=1.0)
    rot = optical_rotation(0.0, 0.0)
    depth = wall_frame(2.0)
    m.update(depth, None, {}, (0.0, 0.0, 3.0), rot, INTR)  # the whole wall seen is 3 +- 1.15 m high
    assert m.explored.any() and not m.obstacles.any()


def test_far_and_invalid_depth_is_ignored():
    m = fresh(max_depth=5.0)
    depth = wall_frame(6.0)
    depth[:10] = np.nan
    depth[10:20] = 0.0
    m.update(depth, None, {}, (0, 0, H), optical_rotation(0.0, 0.0), INTR)
    rows, cols = np.nonzero(m.explored)  # only the robot's own footprint
    x, y = m.cell_to_world(rows, cols)
    assert np.hypot(x, y).max() <= 0.3 and not m.obstacles.any()


def test_a_phantom_obstacle_is_cleared_where_the_floor_is_seen_again():
    """The floor read 30% too near lifts it into the obstacle band (estimated depth does this);
    with floor_clearing the floor seen there in later frames wins, a real box does not go."""
    rot = optical_rotation(0.0, 45.0)
    floor = floor_depth(rot)
    box = floor_depth(rot, height=H - 0.5)          # a box top 0.5 m high fills the lower rows
    box[:70] = floor[:70]
    maps = {c: fresh(floor_clearing=c) for c in (0.0, 1.0)}
    for m in maps.values():
        m.update(floor * 0.7, None, {}, (0, 0, H), rot, INTR)
        phantom = m.obstacles.copy()
        assert phantom.sum() > 50
        for _ in range(4):   # as many floor points as the phantom's (read nearer, it is denser)
            m.update(floor, None, {}, (0, 0, H), rot, INTR)
    seen = fresh()
    seen.update(floor, None, {}, (0, 0, H), rot, INTR)
    cleared = phantom & seen.explored          # where the true floor is seen (not nearer than it)
    assert cleared.sum() > 0.8 * phantom.sum()
    assert (maps[0.0].obstacles & phantom).sum() == phantom.sum()     # counts only grow: it stays
    assert not (maps[1.0].obstacles & cleared).any()
    assert (maps[1.0].obstacles & phantom & ~seen.explored).sum() == (phantom & ~seen.explored).sum()
    published = maps[1.0].to_occupancy_layers()["obstacles"]
    assert np.array_equal(published == 100, maps[1.0].obstacles)
    m = fresh(floor_clearing=1.0)
    for _ in range(3):
        m.update(box, None, {}, (0, 0, H), rot, INTR)
        m.update(floor, None, {}, (0.25, 0, H), rot, INTR)   # the floor beside it, from elsewhere
    assert m.obstacles.sum() > 50


def test_obstacles_come_from_near_points_only_when_asked():
    rot = optical_rotation(0.0, 0.0)
    for distance, expect in ((3.0, False), (1.5, True)):
        m = fresh(obstacle_max_depth=2.0)
        m.update(wall_frame(distance), None, {}, (0, 0, H), rot, INTR)
        assert m.obstacles.any() == expect
        rows, cols = np.nonzero(m.explored)
        assert np.max(m.cell_to_world(rows, cols)[0]) > distance - 0.1   # seen, whether or not an obstacle
    assert fresh().obstacle_max_depth == 5.0          # by default the whole depth range counts


@pytest.mark.parametrize("kw", [{"floor_clearing": -1.0}, {"obstacle_max_depth": 0.0}])
def test_bad_map_options_are_refused(kw):
    with pytest.raises(ValueError, match="floor_clearing|obstacle_max_depth"):
        fresh(**kw)


def test_instance_pixels_land_in_their_class_layer():
    m = fresh()
    rot = optical_rotation(math.pi / 2, 0.0)       # looking along +y
    depth = wall_frame(3.0)
    inst = np.zeros(depth.shape, np.int32)
    inst[40:60, 60:80] = 7                          # right of centre: facing +y, the right is +x
    m.update(depth, inst, {7: "Fridge"}, (2.0, 2.0, H), rot, INTR)
    assert m.classes() == ["Fridge"]
    rows, cols = np.nonzero(m.layer("Fridge") > 0)
    x, y = m.cell_to_world(rows, cols)
    assert np.all(np.abs(y - 5.0) <= m.resolution)
    assert x.min() > 2.0 and x.max() < 2.0 + 3.0 * math.tan(math.radians(30)) + 0.05
    layers = m.to_occupancy_layers()
    assert set(layers) == {"obstacles", "explored", "Fridge"}
    assert layers["Fridge"].dtype == np.int8 and layers["Fridge"].max() == 100
    assert layers["Fridge"][0, 0] == -1 and layers["obstacles"][0, 0] == -1
    assert m.layer("Sofa").max() == 0  # never seen: empty, not an error


def test_tilted_camera_sees_a_box_at_its_true_place():
    """A box top at 0.8 m seen looking down 30 deg: depth correction through the pose, not raw depth."""
    m = fresh()
    rot = optical_rotation(0.0, 30.0)
    # synthesise: intersect each ray with the plane z = 0.8 (a table top) from camera height H
    depth = floor_depth(rot, height=H - 0.8)
    m.update(depth, None, {}, (0.0, 0.0, H), rot, INTR)
    rows, cols = np.nonzero(m.obstacles)
    x, _ = m.cell_to_world(rows, cols)
    # the optical axis meets the plane at (H - 0.8) / tan(30deg) ahead
    ahead = (H - 0.8) / math.tan(math.radians(30))
    assert x.min() < ahead < x.max()
    assert x.max() < 5.0


def test_a_frame_only_touches_cells_near_the_view():
    m = SemanticMap(size_m=20.0, origin=(0.0, 0.0), camera_height=H, grow=False)
    rot = optical_rotation(0.0, 45.0)
    m.update(floor_depth(rot), None, {}, (0, 0, H), rot, INTR)
    m.update(wall_frame(2.0), None, {}, (0, 0, H), optical_rotation(0.0, 0.0), INTR)
    window = m.known_window()
    r0, r1, c0, c1 = window
    assert (r1 - r0) * (c1 - c0) < 0.1 * m.size ** 2
    layers = m.to_occupancy_layers()
    assert layers["explored"][0, 0] == 0 and layers["obstacles"][-1, -1] == -1  # far corners unknown
    part = m.to_occupancy_layers(window)
    assert part["obstacles"].shape == (r1 - r0, c1 - c0)
    assert (part["obstacles"] == 100).sum() == m.obstacles.sum()


def test_the_map_grows_when_the_camera_sees_past_its_edge():
    m = SemanticMap(size_m=4.0, origin=(0.0, 0.0), camera_height=H, grow=True)
    before = m.size
    m.update(wall_frame(2.0), None, {}, (1.5, 0.0, H), optical_rotation(0.0, 0.0), INTR)  # wall at x = 3.5
    assert m.size > before
    rows, cols = np.nonzero(m.obstacles)
    x, _ = m.cell_to_world(rows, cols)
    assert np.all(np.abs(x - 3.5) <= m.resolution)
    fixed = SemanticMap(size_m=4.0, origin=(0.0, 0.0), camera_height=H, grow=False)
    fixed.update(wall_frame(2.0), None, {}, (1.5, 0.0, H), optical_rotation(0.0, 0.0), INTR)
    assert fixed.size == before and not fixed.obstacles.any()  # outside a fixed map: dropped


def test_mark_obstacle_and_reset():
    m = fresh()
    m.mark_obstacle(1.0, 1.0, radius=0.2)
    occ = m.obstacles
    x, y = m.cell_to_world(*np.nonzero(occ))
    assert occ.sum() == pytest.approx(math.pi * 0.2 ** 2 / m.resolution ** 2, rel=0.3)
    assert np.all(np.hypot(x - 1.0, y - 1.0) <= 0.2 + 1e-9)
    m.update(wall_frame(2.0), np.ones((100, 100), np.int32), {1: "Cabinet"}, (0, 0, H),
             optical_rotation(0.0, 0.0), INTR)
    assert m.classes() == ["Cabinet"]
    m.reset()
    assert m.classes() == [] and not m.obstacles.any() and not m.explored.any()


def test_map_centres_on_the_first_pose_without_an_origin():
    m = SemanticMap(size_m=10.0, camera_height=H)
    m.update(wall_frame(2.0), None, {}, (7.0, -3.0, H), optical_rotation(0.0, 0.0), INTR)
    assert m.cell_to_world(m.size // 2, m.size // 2) == pytest.approx((7.0, -3.0), abs=m.resolution)


def test_wrong_image_size_is_an_error():
    with pytest.raises(ValueError, match="does not match intrinsics"):
        fresh().update(np.ones((50, 50), np.float32), None, {}, (0, 0, H), np.eye(3), INTR)
    with pytest.raises(ValueError, match="do not match depth"):
        fresh().update(wall_frame(2.0), np.zeros((50, 50), np.int32), {1: "Bed"}, (0, 0, H), np.eye(3), INTR)


def test_png_is_written(tmp_path):
    m = fresh()
    inst = np.zeros((100, 100), np.int32)
    inst[:, :30] = 3
    m.update(wall_frame(2.0), inst, {3: "CounterTop"}, (0, 0, H), optical_rotation(0.0, 0.0), INTR)
    rot = optical_rotation(0.0, 45.0)
    m.update(floor_depth(rot), None, {}, (0, 0, H), rot, INTR)
    out = m.render_png(tmp_path / "map.png", robot_pose=(0.0, 0.0, 0.0), goal=(2.0, 0.0),
                       path_xy=[(0.0, 0.0), (1.0, 0.2), (1.8, 0.0)])
    data = open(out, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    SemanticMap().render_png(tmp_path / "empty.png")  # an empty map still draws
