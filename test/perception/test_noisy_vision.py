"""Noisy vision: each documented error appears, scales with strength, and repeats with the seed."""
import numpy as np
import pytest

from prompter_perception.noisy import MISS_AREA, NoiseModel, similar_groups


def _frame():
    depth = np.full((120, 160), 2.0, np.float32)
    depth[:, :20] = 0.0                                  # invalid pixels
    inst = np.zeros((120, 160), np.int32)
    inst[20:80, 30:90] = 1                               # a large knife-coloured box
    inst[100:105, 120:126] = 2                           # a small object (30 px)
    labels = {1: "Knife", 2: "Apple"}
    return depth, inst, labels


def test_strength_zero_is_ground_truth():
    depth, inst, labels = _frame()
    d, i, lab = NoiseModel(0.0).apply(depth, inst, labels)
    assert np.array_equal(d, depth) and np.array_equal(i, inst) and lab == labels


def test_depth_noise_grows_with_distance_and_keeps_invalid_pixels():
    depth, inst, labels = _frame()
    depth[:60, 20:] = 1.0
    d, _, _ = NoiseModel(1.0, seed=3).apply(depth, inst, labels)
    assert np.all(d[:, :20] == 0.0)
    near, far = (d - depth)[:60, 20:].std(), (d - depth)[60:, 20:].std()
    assert 0.005 < near < far < 0.1                       # sigma(1 m) = 0.012, sigma(2 m) = 0.042


def test_masks_erode_small_objects_go_missing_and_classes_get_confused():
    missed = eroded = confused = split = 0
    model = NoiseModel(1.0, seed=7)
    for _ in range(200):
        depth, inst, labels = _frame()
        _, i, lab = model.apply(depth, inst, labels)
        missed += 2 not in lab and not (i == 2).any()
        eroded += (i == 1).sum() < 60 * 60
        confused += lab.get(1) == "ButterKnife"
        split += len([k for k, c in lab.items() if k > 2])
        assert set(np.unique(i)) - {0} == set(lab)     # labels name exactly the ids in the image
    assert missed > 150 and eroded == 200                # strength 1: small ones mostly missed, all eroded
    assert 20 < confused < 70 and 10 < split < 60        # CONFUSE_P 0.2, SPLIT_P 0.15 of 200 frames
    assert "ButterKnife" in similar_groups()["Knife"] and 30 < MISS_AREA


def test_same_seed_same_noise():
    a = NoiseModel(0.7, seed=11)
    b = NoiseModel(0.7, seed=11)
    for _ in range(5):
        fa, fb = a.apply(*_frame()), b.apply(*_frame())
        assert np.array_equal(fa[0], fb[0]) and np.array_equal(fa[1], fb[1]) and fa[2] == fb[2]


def test_strength_out_of_range_is_refused():
    with pytest.raises(ValueError, match="noise strength"):
        NoiseModel(1.5)
