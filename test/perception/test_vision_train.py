"""prompter-vision-train and prompter-vision-eval on frames the simulator renders in the test,
and the shipped weights on layouts they never saw."""
import json

import numpy as np
import pytest

from prompter_perception.vision import model as M
from prompter_perception.vision.data import DatasetError, load_frames, load_training
from prompter_perception.vision.evaluate import evaluate
from prompter_perception.vision.evaluate import main as eval_main
from prompter_perception.vision.train import main as train_main
from prompter_sim_bridge.vision_dataset import main as dataset_main


@pytest.fixture(scope="module")
def frames_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("vision")
    for split, count in (("train", 2), ("valid", 2)):
        assert dataset_main(["--scenes", "procedural", "--split", split, "--count", str(count),
                             "--frames-per-scene", "4", "--out", str(root / split)]) == 0
    return root


def test_training_learns_and_writes_weights_that_load(frames_dir, tmp_path, capsys):
    out = tmp_path / "v.safetensors"
    assert train_main(["--data", str(frames_dir / "train"), "--out", str(out), "--epochs", "2", "--batch", "4",
                       "--threads", "1"]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("epoch")]
    first, last = (float(line.split("class ")[1].split()[0]) for line in (lines[0], lines[-1]))
    assert last < first                                  # the class loss falls
    net, info = M.load(out)
    assert info["epochs_done"] == 2 and info["frames"] == 8 and net.in_channels == 4


def test_held_out_frames_are_refused_for_training(frames_dir, capsys):
    with pytest.raises(SystemExit):
        train_main(["--data", str(frames_dir / "valid")])
    assert "held-out" in capsys.readouterr().err


def test_frames_of_two_robots_are_not_mixed(frames_dir, tmp_path):
    other = tmp_path / "other"
    other.mkdir()
    for f in (frames_dir / "train").iterdir():
        (other / f.name).write_bytes(f.read_bytes())
    meta = json.loads((other / "meta.json").read_text())
    (other / "meta.json").write_text(json.dumps({**meta, "profile": "stretch"}))
    with pytest.raises(DatasetError, match="several robot profiles"):
        load_training([str(frames_dir / "train"), str(other)])


def test_the_shipped_weights_see_depth_and_objects_in_layouts_they_never_saw(frames_dir, capsys):
    frames = load_frames([str(frames_dir / "valid")])
    from prompter_common.profile import load_profile
    r = evaluate(M.Perceiver(load_profile(frames.profile)), frames, progress=False)
    # measured on 360 held-out procedural frames (the shipped weights): AbsRel 0.26, AP50 0.63
    assert r["abs_rel"] < 0.4 and r["ap50"] > 0.2
    assert eval_main(["--data", str(frames_dir / "valid"), "--limit", "2"]) == 0
    assert capsys.readouterr().out.strip().splitlines()[-1].startswith("depth AbsRel ")
