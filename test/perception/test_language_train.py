"""Training the parser: ALFRED's files read strictly, a small run that learns and whose saved
weights parse exactly as the network did, and valid splits refused as training data."""
import json

import pytest
import torch

from prompter_perception.language import model as M
from prompter_perception.language.data import DataError, load_split
from prompter_perception.language.parser import LearnedParser
from prompter_perception.language.train import main as train_main, train


def write_traj(root, split, name, task_type, obj, parent, goals):
    d = root / "json_2.1.0" / split / f"{task_type}-{obj}-None-{parent}-1" / name
    d.mkdir(parents=True)
    traj = {"task_type": task_type,
            "pddl_params": {"object_target": obj, "parent_target": parent, "mrecep_target": "",
                            "toggle_target": "", "object_sliced": False},
            "turk_annotations": {"anns": [{"task_desc": g, "high_descs": ["Walk ahead.", f"Pick up the {obj.lower()}."]}
                                          for g in goals]}}
    (d / "traj_data.json").write_text(json.dumps(traj))


@pytest.fixture
def tiny_alfred(tmp_path):
    for k in range(8):
        write_traj(tmp_path, "train", f"trial_a{k}", "pick_cool_then_place_in_recep", "Apple", "CounterTop",
                   ["Put a cold apple on the counter.", "Chill an apple, then set it on the counter."])
        write_traj(tmp_path, "train", f"trial_p{k}", "pick_and_place_simple", "Pencil", "Drawer",
                   ["Put a pencil in the drawer.", "Place the pencil inside a drawer."])
    return tmp_path


def test_annotations_are_read_with_their_parse(tiny_alfred):
    ex = load_split(tiny_alfred, "train")
    assert len(ex) == 32
    e = next(x for x in ex if x.object_target == "Apple")
    assert e.parse() == ("pick_cool_then_place_in_recep", "Apple", "CounterTop", "", "False")
    assert e.steps == ("Walk ahead.", "Pick up the apple.")


def test_a_file_that_is_not_alfreds_names_itself(tmp_path):
    d = tmp_path / "json_2.1.0" / "train" / "task" / "trial"
    d.mkdir(parents=True)
    (d / "traj_data.json").write_text('{"task_type": "pick_and_place_simple"}')
    with pytest.raises(DataError, match="task/trial.*pddl_params"):
        load_split(tmp_path, "train")
    with pytest.raises(DataError, match="no ALFRED split"):
        load_split(tmp_path, "valid_seen")


def test_a_small_run_learns_and_its_saved_weights_parse_the_same(tiny_alfred, tmp_path):
    out = tmp_path / "parser.safetensors"
    info = train(load_split(tiny_alfred, "train"), out, epochs=4, batch_size=8, head_lr=1e-2, log=lambda s: None)
    assert info["epochs_done"] == 4 and out.is_file()
    parser = LearnedParser(out)
    a = parser.parse("Put a cold apple on the counter.").task
    p = parser.parse("Place the pencil inside a drawer.").task
    assert (a.task_type, a.object_target) == ("pick_cool_then_place_in_recep", "Apple")
    assert (p.task_type, p.object_target, p.parent_target) == ("pick_and_place_simple", "Pencil", "Drawer")
    # the file holds only what training changed: no frozen embeddings
    from safetensors import safe_open
    with safe_open(str(out), framework="pt") as f:
        assert not any(k.startswith(M.FROZEN) for k in f.keys())
        assert all(f.get_tensor(k).dtype == torch.float16 for k in f.keys())


def test_training_on_a_valid_split_is_refused(tiny_alfred, capsys):
    assert train_main(["--alfred-root", str(tiny_alfred), "--split", "valid_seen"]) == 2
    assert "refusing" in capsys.readouterr().err


def test_weights_that_are_not_a_parsers_are_a_clear_error(tmp_path):
    from safetensors.torch import save_file
    bad = tmp_path / "other.safetensors"
    save_file({"x": torch.zeros(2)}, str(bad))
    with pytest.raises(M.ModelError, match="not a parser weights file"):
        LearnedParser(bad)
    with pytest.raises(M.ModelError, match="prompter-language-train"):
        LearnedParser(tmp_path / "missing.safetensors")
