"""The policy knows an instance again by where it lies, whatever id perception gave it."""
import numpy as np

from prompter_controller.instance_memory import InstanceMemory, Sight
from prompter_controller.triangulation import Ray


def face(x0, x1, z0, z1, y=1.0, step=0.02):
    """Points of a vertical face (a drawer front) in the plane y."""
    xx, zz = np.meshgrid(np.arange(x0, x1, step), np.arange(z0, z1, step))
    return np.stack([xx.ravel(), np.full(xx.size, y), zz.ravel()], axis=1)


def test_a_partial_view_is_the_same_instance_and_the_drawer_below_is_not():
    m = InstanceMemory()
    top = face(0.0, 0.5, 0.6, 0.8)
    m.add("Drawer", top, 42)
    assert m.get("Drawer", face(0.3, 0.5, 0.6, 0.8)) == 42              # its right half, from elsewhere
    assert m.get("Drawer", top + [0.05, 0.05, 0.0]) == 42               # depth a little off
    assert m.get("Drawer", face(0.0, 0.5, 0.3, 0.5), -1) == -1          # the drawer below, same x, y
    assert ("Cabinet", top) not in m                                     # another class is another thing


def test_an_entry_is_replaced_and_discarded():
    m = InstanceMemory()
    m.add("Cabinet", face(0.0, 0.4, 0.0, 0.4), 10)
    m.add("Cabinet", face(0.1, 0.4, 0.0, 0.4), 30)                       # seen again: a new value
    assert len(m.entries) == 1 and m.get("Cabinet", face(0.0, 0.4, 0.0, 0.4)) == 30
    m.add("Cabinet", face(2.0, 2.4, 0.0, 0.4), 50)                       # another cabinet
    m.discard("Cabinet", face(0.0, 0.2, 0.0, 0.2))
    assert m.get("Cabinet", face(0.0, 0.4, 0.0, 0.4)) is None
    assert [e.value for e in m.entries] == [50]
    m.add("Cabinet", np.zeros((0, 3)))                                   # no depth: nothing to remember
    assert len(m.entries) == 1 and ("Cabinet", np.zeros((0, 3))) not in m


def sight_of(camera, target, range_read):
    """The ray from ``camera`` to ``target`` and the range a frame's depth gave along it."""
    d = np.subtract(target, camera, dtype=float)
    return Sight(Ray(np.asarray(camera, float), d / np.linalg.norm(d)), range_read)


def test_an_instance_misplaced_by_learned_depth_is_known_by_its_ray():
    # A sink the network called a fridge, 1.2 m in front of the robot: read at 0.7 m the first
    # time, and at 1.9 m from a step to the side and a tilt of the head, so its points lie
    # more than a metre apart and only the rays agree.
    sink, cam = np.array([0.0, 1.2, 0.9]), np.array([0.0, 0.0, 1.5])
    m = InstanceMemory()
    first = face(-0.15, 0.15, 0.8, 1.0, y=0.7)
    m.add("Fridge", first, "miscast", sight=sight_of(cam, sink, 0.7))
    later, cam2 = face(-0.15, 0.15, 0.8, 1.0, y=1.9), cam + [0.25, 0.0, 0.0]
    assert m.get("Fridge", later) is None                                          # by points: another
    assert m.get("Fridge", later, sight=sight_of(cam2, sink, 1.9)) == "miscast"    # by its ray: the same
    # the real fridge, 0.8 m to the side of the sink at the same range, is not it
    fridge = sink + [0.8, 0.0, 0.0]
    assert m.get("Fridge", later + [0.8, 0.0, 0.0], sight=sight_of(cam2, fridge, 1.2)) is None
