"""search=oracle's rows: where the scene has each target now, by landmark class."""
import dataclasses

import numpy as np
import pytest

from prompter_common import vocabulary as V
from prompter_sim_bridge.oracle import placement_rows

from sim_scenes import kitchen

LANDMARKS = ["Fridge", "CounterTop", "DiningTable", "Microwave", "Sofa"]


def test_each_target_weighs_the_landmarks_it_rests_on():
    scene = kitchen()
    # an apple moved onto a plate on the counter still counts for the counter
    scene.objects.append(dataclasses.replace(scene.objects[0], id="Plate_0", cls="Plate", parent="CounterTop_0"))
    scene.objects.append(dataclasses.replace(scene.objects[0], id="Apple_1", cls="Apple", parent="Plate_0"))
    rows = placement_rows(scene, ["Egg", "Apple", "AppleSliced", "Tomato"], LANDMARKS)
    assert rows.shape == (4, 5) and np.allclose(rows.sum(axis=1), 1.0)
    assert rows[0].argmax() == 0 and rows[0, 0] > 0.99                      # the egg in the fridge
    assert rows[1, 1] == pytest.approx(rows[1, 2]) and rows[1, 1] > 0.49     # the counter and the table
    assert np.allclose(rows[2], rows[1])                                     # a slice: where the apples are
    assert np.allclose(rows[3], 0.2)                                         # none in the scene: equal
    # a held object rests nowhere
    scene.objects[0].parent = None
    assert np.allclose(placement_rows(scene, ["Egg"], LANDMARKS), 0.2)


def test_unknown_names_are_refused_with_the_closest_known():
    with pytest.raises(V.UnknownClassError, match="Fridge"):
        placement_rows(kitchen(), ["Egg"], ["fridge"])


def test_empty_lists_are_refused():
    for targets, landmarks in (([], LANDMARKS), (["Egg"], [])):
        with pytest.raises(ValueError, match="non-empty"):
            placement_rows(kitchen(), targets, landmarks)
