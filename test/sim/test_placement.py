"""PutObject's placement: real footprints, a fridge's shelves, a bin's pile, the middle of the view
(or of the surface, when nothing free is in sight)."""
import math

from prompter_sim_bridge.world import AgentStart, Receptacle, Room, Scene, SceneObject, Wall, builder
from prompter_sim_bridge.world.placement import footprint

SIDE = 4.0


def _scene(recep: Receptacle, objects) -> Scene:
    return Scene(rooms=[Room("room_0", "Kitchen", [(0, 0), (SIDE, 0), (SIDE, SIDE), (0, SIDE)])],
                 walls=[Wall(0, 0, SIDE, 0), Wall(SIDE, 0, SIDE, SIDE), Wall(SIDE, SIDE, 0, SIDE), Wall(0, SIDE, 0, 0)],
                 receptacles=[recep], objects=objects, agent=AgentStart(1.0, 2.0, 0.0, 45.0))


def _rest_on(r: Receptacle, oid: str, cls: str, u: float, v: float, yaw: float = 0.0, dz: float = 0.0):
    s = builder.surface(r)
    x, y = builder.local_to_map(r, s.cx + u, v)
    return SceneObject(oid, cls, x, y, s.z + dz + builder.object_half_height(cls), yaw=yaw, parent=r.id)


def _hold(world, oid):
    world.step("PickupObject", world.mask_of(oid))
    assert world.holding == oid, world.obs.labels


def _local(r, o):
    c, s = math.cos(r.yaw), math.sin(r.yaw)
    return c * (o.x - r.x) + s * (o.y - r.y), -s * (o.x - r.x) + c * (o.y - r.y)


def _overlap(a, b):
    """Whether two objects' footprints (as oriented rectangles) overlap, by separating axes."""
    def corners(o):
        length, width, _ = footprint(o.cls)
        c, s = math.cos(o.yaw), math.sin(o.yaw)
        return [(o.x + c * p - s * q, o.y + s * p + c * q) for p in (-length / 2, length / 2) for q in (-width / 2, width / 2)]
    ca, cb = corners(a), corners(b)
    for o in (a, b):
        for ang in (o.yaw, o.yaw + math.pi / 2):
            ux, uy = math.cos(ang), math.sin(ang)
            pa, pb = [x * ux + y * uy for x, y in ca], [x * ux + y * uy for x, y in cb]
            if max(pa) <= min(pb) + 1e-6 or max(pb) <= min(pa) + 1e-6:
                return False
    return True


def test_a_knife_fits_beside_a_spoon_on_a_narrow_table(world):
    # 0.20 m deep, 0.40 m wide: the circles of their longest sides (0.14 m and 0.09 m) leave no
    # room, their real footprints do, lying side by side along the table.
    table = Receptacle("SideTable_0", "SideTable", 2.0, 2.0, yaw=math.pi, size=(0.20, 0.40, 0.70))
    spoon = _rest_on(table, "Spoon_0", "Spoon", 0.0, -0.10, yaw=math.pi / 2)
    knife = SceneObject("Knife_0", "Knife", 1.55, 2.0, 0.72, yaw=math.pi / 2, parent="SideTable_1")
    stand = Receptacle("SideTable_1", "SideTable", 1.55, 2.0, size=(0.3, 0.3, 0.7))
    scene = _scene(table, [spoon, knife])
    scene.receptacles.append(stand)
    world.reset(scene)
    world.teleport(1.2, 2.0, 0.0, 45.0)
    _hold(world, "Knife_0")
    res = world.step("PutObject", world.mask_of("SideTable_0"))
    assert res.success, res.message
    placed = world.scene.object("Knife_0")
    assert placed.parent == "SideTable_0" and not _overlap(placed, world.scene.object("Spoon_0"))
    u, v = _local(table, placed)
    assert abs(u) <= 0.10 and abs(v) + 0.14 <= 0.20 + 1e-6          # on the table, not hanging off
    assert world.built.id_of["Knife_0"] in res.observation.labels   # and in view


def _put_from_table(world, recep, occupants, cls, view):
    """Pick ``cls`` up from a side table, then put it into ``recep`` seen from ``view``."""
    obj = SceneObject(f"{cls}_0", cls, 1.2, 2.6, 0.9, parent="Table_0")
    scene = _scene(recep, occupants + [obj])
    scene.receptacles.append(Receptacle("Table_0", "SideTable", 1.2, 2.6, size=(0.3, 0.3, 0.86)))
    world.reset(scene)
    assert world.teleport(1.2, 2.1, math.pi / 2, 45.0) is not None
    _hold(world, obj.id)
    world.teleport(*view)
    res = world.step("PutObject", world.mask_of(recep.id))
    assert res.success, res.message
    placed = world.scene.object(obj.id)
    assert placed.parent == recep.id
    return placed, res


def test_a_full_fridge_floor_sends_the_object_to_a_shelf_in_view(world):
    fridge = Receptacle("Fridge_0", "Fridge", 2.4, 2.0, yaw=math.pi, is_open=True)
    s = builder.surface(fridge)
    # Lettuce heads cover the fridge's floor.
    heads = [_rest_on(fridge, f"Lettuce_{k}", "Lettuce", du, dv)
             for k, (du, dv) in enumerate((du, dv) for du in (-0.21, -0.07, 0.07, 0.21)
                                          for dv in (-0.26, -0.13, 0.0, 0.13, 0.26))]
    placed, res = _put_from_table(world, fridge, heads, "Apple", (1.3, 2.0, 0.0, 30.0))
    assert abs(placed.z - builder.object_half_height("Apple") - s.z) > 0.2     # not on the full floor
    assert world.built.id_of["Apple_0"] in res.observation.labels


def test_a_full_bin_takes_the_object_on_top_of_its_contents(world):
    can = Receptacle("GarbageCan_0", "GarbageCan", 2.0, 2.0)
    s = builder.surface(can)
    trash = [_rest_on(can, f"Apple_{k}", "Apple", du, dv) for k, (du, dv) in
             enumerate((du, dv) for du in (-0.04, 0.04) for dv in (-0.04, 0.04))]
    placed, _ = _put_from_table(world, can, trash, "Tomato", (1.4, 2.0, 0.0, 60.0))
    assert placed.z - builder.object_half_height("Tomato") >= s.z + 0.08 - 1e-6   # on the apples


def test_a_table_without_room_refuses(world):
    table = Receptacle("SideTable_0", "SideTable", 2.0, 2.0, yaw=math.pi, size=(0.20, 0.20, 0.70))
    book = _rest_on(table, "Book_0", "Book", 0.0, 0.0)
    knife = SceneObject("Knife_0", "Knife", 1.55, 2.6, 0.72, parent="SideTable_1")
    stand = Receptacle("SideTable_1", "SideTable", 1.55, 2.6, size=(0.3, 0.3, 0.7))
    scene = _scene(table, [book, knife])
    scene.receptacles.append(stand)
    world.reset(scene)
    world.teleport(1.55, 2.2, math.pi / 2, 45.0)
    _hold(world, "Knife_0")
    world.teleport(1.4, 2.0, 0.0, 45.0)
    res = world.step("PutObject", world.mask_of("SideTable_0"))
    assert not res.success and "no room" in res.message
    assert world.holding == "Knife_0"


def test_a_basin_seen_over_an_obstacle_gets_the_object_in_its_middle(world):
    # A screen hides the basin's floor but not its far rim: no free spot is in sight, and the
    # ladle goes to the middle, not under the near rim where no later look would find it.
    sink = Receptacle("SinkBasin_0", "SinkBasin", 2.4, 2.0, yaw=math.pi)
    screen = Receptacle("Screen_0", "SideTable", 1.9, 2.0, size=(0.04, 1.6, 1.2))
    obj = SceneObject("Ladle_0", "Ladle", 1.2, 2.6, 0.9, parent="Table_0")
    scene = _scene(sink, [obj])
    scene.receptacles += [screen, Receptacle("Table_0", "SideTable", 1.2, 2.6, size=(0.3, 0.3, 0.86))]
    world.reset(scene)
    assert world.teleport(1.2, 2.1, math.pi / 2, 45.0) is not None
    _hold(world, obj.id)
    world.teleport(1.3, 2.0, 0.0, 30.0)
    res = world.step("PutObject", world.mask_of(sink.id))
    assert res.success, res.message
    placed = world.scene.object(obj.id)
    s = builder.surface(sink)
    u, v = _local(sink, placed)
    assert placed.parent == sink.id and math.hypot(u - s.cx, v) < 0.03, (u, v, s)
