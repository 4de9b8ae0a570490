"""The learned vision network's pieces: instance extraction, the AP measure, weights on disk,
and the shipped weights on frames of layouts they never saw."""
import numpy as np
import pytest
import torch

from prompter_perception.vision import model as M
from prompter_perception.vision.evaluate import average_precision, evaluate, match


def _probs(cls_map: np.ndarray, n=len(M.CLASSES), p=0.9):
    """Class probabilities: ``p`` on each pixel's class, the rest spread evenly."""
    probs = np.full((n,) + cls_map.shape, (1 - p) / (n - 1), np.float32)
    np.put_along_axis(probs, cls_map[None], p, axis=0)
    return probs


def test_a_boundary_splits_two_touching_cabinets_into_two_instances():
    cab = M.CLASSES.index("Cabinet")
    cls = np.zeros((20, 20), np.int64)
    cls[2:10, 2:18] = cab
    boundary = np.zeros_like(cls, bool)
    boundary[2:10, 10] = True
    inst, labels = M.instances_from(_probs(cls), boundary)
    assert [c for _, c, _ in labels] == ["Cabinet", "Cabinet"]
    assert len(np.unique(inst[2:10, 2:18])) == 2
    assert (inst[2:10, 10] > 0).all()              # the boundary joins a neighbour, not the floor
    inst, labels = M.instances_from(_probs(cls), np.zeros_like(boundary))
    assert len(labels) == 1 and abs(labels[0][2] - 0.9) < 1e-5


def test_a_knife_one_cell_wide_is_an_instance_though_boundary_throughout():
    # the boundary head marks both edges of a thin object, which at half resolution are the
    # object itself; a wide cabinet's boundary fragments stay part of the cabinet
    knife, cab = M.CLASSES.index("Knife"), M.CLASSES.index("Cabinet")
    cls = np.zeros((12, 20), np.int64)
    cls[5, 2:12] = knife
    cls[0:4, 14:20] = cab
    boundary = np.zeros_like(cls, bool)
    boundary[5, 2:12] = True
    boundary[0:4, 16] = True
    inst, labels = M.instances_from(_probs(cls), boundary, min_score=M.MIN_SCORE)
    assert sorted(c for _, c, _ in labels) == ["Cabinet", "Cabinet", "Knife"]
    knife_id = [i for i, c, _ in labels if c == "Knife"][0]
    assert (inst[5, 2:12] == knife_id).all() and (inst[cls == 0] == 0).all()


def test_specks_under_the_minimum_area_are_not_instances():
    cls = np.zeros((10, 10), np.int64)
    cls[0, 0] = M.CLASSES.index("Apple")
    assert M.instances_from(_probs(cls), np.zeros((10, 10), bool))[1] == []


def test_a_small_object_that_loses_the_argmax_narrowly_is_found_with_the_boost():
    # a spoon on a counter: the counter wins each pixel by 0.45 to 0.35 without the boost
    counter, spoon = M.CLASSES.index("CounterTop"), M.CLASSES.index("Spoon")
    probs = np.full((len(M.CLASSES), 8, 8), 0.2 / (len(M.CLASSES) - 2), np.float32)
    probs[counter], probs[spoon] = 0.45, 0.0
    probs[spoon, 2:5, 2:5], probs[counter, 2:5, 2:5] = 0.35, 0.45
    none = np.zeros((8, 8), bool)
    assert [c for _, c, _ in M.instances_from(probs, none)[1]] == ["CounterTop"]
    inst, labels = M.instances_from(probs, none, class_weight=np.where(M.SMALL, M.SMALL_BOOST, 1.0))
    spoon_label = [(i, s) for i, c, s in labels if c == "Spoon"]
    assert len(spoon_label) == 1 and (inst[2:5, 2:5] == spoon_label[0][0]).all()
    assert abs(spoon_label[0][1] - 0.35) < 1e-5               # scored by its own probability


def test_the_fast_path_from_channels_last_logits_finds_the_same_instances():
    # what the Perceiver runs (weighted argmax on logits, softmax at object pixels only, laid
    # out channels-last as the network gives it) against the reference on the softmax
    g = torch.Generator().manual_seed(3)
    blobs = torch.zeros(len(M.CLASSES), 40, 40)
    for c in torch.randint(1, len(M.CLASSES), (12,), generator=g).tolist():
        y, x = torch.randint(0, 32, (2,), generator=g).tolist()
        blobs[c, y:y + 8, x:x + 8] += 6.0
    logits = (blobs + torch.randn(blobs.shape, generator=g))[None].contiguous(memory_format=torch.channels_last)[0]
    boundary = np.zeros((40, 40), bool)
    boundary[:, 20] = True
    weight = np.where(M.SMALL, M.SMALL_BOOST, 1.0).astype(np.float32)
    ref_inst, ref_labels = M.instances_from(torch.softmax(logits, 0).numpy(), boundary, min_score=0.3,
                                            class_weight=weight)
    cls, own = M.weighted_argmax(logits, torch.from_numpy(np.log(weight)))
    inst, labels = M.regions(cls, own, boundary, min_score=0.3)
    assert len(ref_labels) > 3 and np.array_equal(inst, ref_inst)
    assert [(i, c) for i, c, _ in labels] == [(i, c) for i, c, _ in ref_labels]
    assert np.allclose([s for *_, s in labels], [s for *_, s in ref_labels], atol=1e-5)


def test_average_precision_ranks_by_score():
    assert average_precision([(0.9, True), (0.8, True)], 2) == 1.0
    assert average_precision([(0.9, False), (0.8, True)], 1) == 0.5
    assert average_precision([(0.9, True)], 2) == 0.5
    assert average_precision([], 3) == 0.0


def test_match_needs_the_same_class_and_half_overlap():
    gt = np.zeros((10, 10), np.int32)
    gt[:5, :5] = 7
    gt_classes = np.where(gt == 7, M.CLASSES.index("Apple"), 0).astype(np.uint8)
    pred = np.zeros_like(gt)
    pred[:5, :4] = 1
    preds, gts = match(pred, [(1, "Apple", 0.8)], gt, gt_classes)
    assert preds == [("Apple", 0.8, True)] and gts == [("Apple", True)]
    preds, _ = match(pred, [(1, "Tomato", 0.8)], gt, gt_classes)
    assert preds == [("Tomato", 0.8, False)]


def test_saved_weights_load_to_the_same_outputs_and_foreign_files_are_refused(tmp_path):
    torch.manual_seed(0)
    net = M.VisionNet().eval()
    path = tmp_path / "v.safetensors"
    M.save(net, path, {"note": "test"})
    again, info = M.load(path)
    x, prior = torch.rand(1, 3, 64, 64) * 255, torch.rand(1, 64, 64)
    with torch.no_grad():
        a, b = net(x, prior), again(x, prior)
    assert info == {"note": "test"}
    assert torch.allclose(a["logits"], b["logits"], atol=2e-2)
    (tmp_path / "junk.safetensors").write_bytes(b"not weights")
    with pytest.raises(M.ModelError, match="not a weights file"):
        M.load(tmp_path / "junk.safetensors")
    with pytest.raises(M.ModelError, match="prompter-vision-train"):
        M.load(tmp_path / "missing.safetensors")


def test_the_floor_prior_is_where_each_ray_meets_the_floor():
    from prompter_common.camera import Intrinsics, optical_rotation
    intr = Intrinsics.from_hfov(301, 301, 60)
    prior = M.floor_prior(optical_rotation(0.7, 30.0), 1.5, intr)
    # the centre ray, tilted 30 degrees down, meets the floor at depth 1.5 / sin 30 = 3 m
    assert prior[150, 150] == pytest.approx(1 / 3.0, rel=1e-4)
    level = M.floor_prior(optical_rotation(0.0, 0.0), 1.5, intr)
    assert (level[:151] == 0).all() and (level[151:] > 0).all()     # above the horizon: never
    assert np.allclose(level, level[:, :1])                          # no roll: rows are constant


def test_the_perceiver_refuses_what_is_not_an_rgb_frame_of_its_camera():
    from prompter_common.camera import optical_rotation
    from prompter_common.profile import load_profile
    perceiver = M.Perceiver(load_profile("alfred_agent"))
    level = optical_rotation(0.0, 30.0)
    for bad in (np.zeros((300, 300), np.uint8), np.zeros((300, 300, 4), np.uint8), np.zeros((300, 300, 3))):
        with pytest.raises(ValueError, match="uint8"):
            perceiver(bad, level)
    with pytest.raises(ValueError, match="160x120 image from a 300x300 camera"):
        perceiver(np.zeros((120, 160, 3), np.uint8), level)
    depth, inst, labels = perceiver(np.zeros((300, 300, 3), np.uint8), level)
    assert depth.shape == inst.shape == (300, 300) and depth.dtype == np.float32


def test_folding_the_batch_norms_keeps_the_networks_output():
    """The Perceiver runs the network with each BatchNorm folded into its convolution: the
    shipped weights' outputs must stay what they were, to float rounding."""
    net, _info = M.load(M.default_weights())
    folded = M.fold_batch_norms(net)
    assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in folded.modules())
    assert any(isinstance(m, torch.nn.BatchNorm2d) for m in net.modules())       # a copy: the original kept
    rng = np.random.default_rng(0)
    rgb = torch.from_numpy(rng.integers(0, 256, (2, 3, 64, 96)).astype(np.float32))
    prior = torch.from_numpy(rng.random((2, 64, 96)).astype(np.float32))
    with torch.no_grad():
        a, b = net(rgb, prior), folded(rgb, prior)
    for key in a:
        assert torch.allclose(a[key], b[key], atol=1e-3, rtol=1e-4), key
