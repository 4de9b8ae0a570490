"""Rebuilt furniture gives way to the expert's lines of sight (and only where they cross it)."""
import math

import numpy as np

from prompter_sim_bridge.alfred import sightlines
from prompter_sim_bridge.world import Receptacle, SceneObject, builder


def _traj(x, z, rotation, oid):
    return {"scene": {"init_action": {"x": x, "z": z, "rotation": rotation, "horizon": 60}},
            "plan": {"low_actions": [{"api_action": {"action": "PickupObject", "objectId": oid}}]}}


def test_crossing_of_a_segment_and_a_box():
    line = (np.array([0.0, 0.0, 1.5]), np.array([2.0, 0.0, 0.5]))
    t0, t1 = sightlines.crossing(line, (0.5, -0.2, 0.0, 1.0, 0.2, 2.0))
    assert math.isclose(t0, 0.25) and math.isclose(t1, 0.5)
    assert sightlines.crossing(line, (0.5, 0.3, 0.0, 1.0, 0.6, 2.0)) is None     # beside it
    assert sightlines.crossing(line, (0.5, -0.2, 0.0, 1.0, 0.2, 0.6)) is None    # below it


def test_a_box_in_the_way_gives_up_the_side_facing_the_camera():
    # The expert at map (0, 0) facing +x picks up a watch on a side table at x = 1.2; a TV
    # stand guessed too big reaches over the watch's line of sight.
    watch = SceneObject("Watch|+01.20|+00.41|+00.00", "Watch", 1.2, 0.0, 0.42, parent="SideTable_0")
    side = Receptacle("SideTable_0", "SideTable", 1.25, 0.0, size=(0.3, 0.4, 0.41))
    stand = Receptacle("TVStand_0", "TVStand", 1.2, 0.0, size=(1.2, 0.6, 0.55))
    lines = sightlines.clear([side, stand], [watch], _traj(0.0, 0.0, 90, watch.id))
    assert len(lines) == 1
    assert sightlines.crossing(lines[0], sightlines._box(stand)) is None
    x0, _, x1, _ = builder.footprint(stand)
    assert x0 > 0.6 and math.isclose(x1, 1.8, abs_tol=1e-3)   # it lost its near part, kept its far edge
    assert builder.footprint(side) == (1.1, -0.2, 1.4, 0.2)   # the watch's own table is left alone


def test_a_box_off_the_line_is_left_alone():
    watch = SceneObject("Watch|+01.20|+00.41|+00.00", "Watch", 1.2, 0.0, 0.42)
    bed = Receptacle("Bed_0", "Bed", 1.2, 1.5, size=(2.0, 1.4, 0.5))
    before = builder.footprint(bed)
    sightlines.clear([bed], [watch], _traj(0.0, 0.0, 90, watch.id))
    assert builder.footprint(bed) == before
