"""prompter-vision-dataset: frames with ground truth that agrees with itself, written as it goes."""
import json

import numpy as np
import pytest

from prompter_common import vocabulary as V
from prompter_common.profile import load_profile
from prompter_sim_bridge.episodes import ProceduralSource
from prompter_sim_bridge.vision_dataset import CLASS_INDEX, build, main, scene_ids


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    out = tmp_path_factory.mktemp("vd") / "frames"
    assert main(["--scenes", "procedural", "--split", "train", "--count", "2", "--frames-per-scene", "4",
                 "--out", str(out)]) == 0
    return out


def test_each_frame_has_rgb_metric_depth_instances_and_their_classes(made):
    meta = json.loads((made / "meta.json").read_text())
    assert meta["classes"] == ["nothing"] + list(V.OBJECTS)
    with np.load(made / "frames-00000.npz") as z:
        rgb, depth, classes, inst = z["rgb"], z["depth"], z["classes"], z["instances"]
    assert rgb.shape == (8, 300, 300, 3) and rgb.dtype == np.uint8
    assert depth.dtype == np.float16 and 0.02 < depth.min() and depth.max() < 20
    assert (classes[inst == 0] == 0).all() and (classes[inst > 0] > 0).all()
    for k in range(len(inst)):  # one class per instance
        for i in np.unique(inst[k])[1:]:
            assert len(np.unique(classes[k][inst[k] == i])) == 1
    index = [json.loads(line) for line in (made / "index.jsonl").read_text().splitlines()]
    assert len(index) == 8 and [m["kind"] for m in index[:4]] == ["roam", "near"] * 2


def test_near_frames_see_more_objects_up_close_than_roaming_ones(made):
    with np.load(made / "frames-00000.npz") as z:
        classes = z["classes"]
    index = [json.loads(line) for line in (made / "index.jsonl").read_text().splitlines()]
    near = [k for k, m in enumerate(index) if m["kind"] == "near"]
    assert all((classes[k] > 0).mean() > 0.05 for k in near)


def test_a_second_run_into_the_same_folder_is_refused_unless_resumed(made, tmp_path, capsys):
    meta = (made / "meta.json").read_text()
    assert main(["--scenes", "procedural", "--count", "2", "--seed", "7", "--out", str(made)]) == 2
    assert "--resume" in capsys.readouterr().err
    assert (made / "meta.json").read_text() == meta           # the refused run changed nothing
    src, profile = ProceduralSource(), load_profile("alfred_agent")
    scenes = scene_ids("procedural", "train", 3, "")
    out = tmp_path / "r"
    assert build(out, scenes[:2], src, profile, 2, 0, progress=False) == 4
    # resumed with one more scene: the finished ones are not rendered again
    assert build(out, scenes, src, profile, 2, 0, resume=True, progress=False) == 2
    index = [json.loads(line) for line in (out / "index.jsonl").read_text().splitlines()]
    assert [m["scene_index"] for m in index] == [0, 0, 1, 1, 2, 2]
    # a shard whose index lines never got written (a kill in between) is dropped and redone
    (out / "frames-00009.npz").write_bytes((out / "frames-00000.npz").read_bytes())
    assert build(out, scenes, src, profile, 2, 0, resume=True, progress=False) == 0
    assert not (out / "frames-00009.npz").exists()


def test_train_and_valid_procedural_scenes_never_share_a_layout():
    train, valid = set(scene_ids("procedural", "train", 500, "")), set(scene_ids("procedural", "valid", 50, ""))
    assert not train & valid
    assert CLASS_INDEX[V.OBJECTS[0]] == 1


def test_sliced_scenes_hold_pieces_in_place_of_whole_sliceables():
    # The robot must pick up pieces after slicing; a network never shown one names it after
    # what it resembles.  --sliced P cuts each sliceable with chance P; P = 0 renders as before.
    from prompter_sim_bridge.vision_dataset import _vary
    from prompter_sim_bridge.world.world import World
    src = ProceduralSource()
    scene = next(s for s in (src.load(f"procedural/Kitchen/{k}") for k in range(10))
                 if any(o.cls in V.SLICEABLE for o in s.objects))
    whole = [o for o in scene.objects if o.cls in V.SLICEABLE and o.cls != "Egg"]   # an egg only cracks
    cut = _vary(scene, np.random.default_rng(0), sliced=1.0)
    assert not [o for o in cut.objects if o.cls in V.SLICEABLE and o.cls != "Egg" and not o.sliced]
    pieces = [o for o in cut.objects if o.sliced]
    assert {p.id.split("|")[0] for p in pieces} == {w.id for w in whole}       # each left its pieces
    assert {p.cls for p in pieces} == {w.cls + "Sliced" for w in whole}
    assert all(min(abs(p.x - w.x) + abs(p.y - w.y) for w in whole) < 0.3 for p in pieces)
    same = _vary(scene, np.random.default_rng(0), sliced=0.0)
    assert [(o.id, o.cls) for o in same.objects] == [(o.id, o.cls) for o in scene.objects]
    world = World(load_profile("alfred_agent"))
    try:
        world.reset(cut)                        # the pieces build like any object
        assert {world.scene.object(p.id).cls for p in pieces} == {p.cls for p in pieces}
    finally:
        world.close()
