"""The policy knows an instance again by where it lies, whatever id perception gave it."""
import numpy as np

from prompter_controller.instance_memory import InstanceMemory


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
