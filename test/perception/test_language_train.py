"""Training the parser: ALFRED's files read strictly, a small run that learns and whose saved
weights parse exactly as the network did, its memory of the training goals, and valid splits
refused as training data."""
import json
import math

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
    # the file holds only what training changed (no frozen embeddings), in float16, and the memory
    from safetensors import safe_open
    with safe_open(str(out), framework="pt") as f:
        assert not any(k.startswith(M.FROZEN) for k in f.keys())
        assert all(f.get_tensor(k).dtype == torch.float16 for k in f.keys() if not k.startswith("memory."))
        assert f.get_tensor("memory.codes").dtype == torch.int8


def test_the_memory_holds_every_training_goal_and_recalls_what_it_asked_for(tiny_alfred, tmp_path):
    out = tmp_path / "parser.safetensors"
    train(load_split(tiny_alfred, "train"), out, epochs=1, batch_size=8, log=lambda s: None)
    parser = LearnedParser(out)
    assert parser.memory is not None and parser.memory.keys.shape[0] == 32 == parser.info["memory_goals"]
    with torch.no_grad():
        enc = parser.tokenizer(["Place the pencil inside a drawer.", "Put a cold apple on the counter."],
                               return_tensors="pt", padding=True)
        share = parser.memory.log_share(parser.net.pool(enc["input_ids"], enc["attention_mask"]))
    names = parser.labels.classes
    assert [names["object_target"][int(i)] for i in share["object_target"].argmax(1)] == ["Pencil", "Apple"]
    assert [names["task_type"][int(i)] for i in share["task_type"].argmax(1)] == [
        "pick_and_place_simple", "pick_cool_then_place_in_recep"]
    # --memory-only builds it again over the same weights, which then parse the same
    before = parser.parse("Put a pencil in the drawer.").task
    assert train_main(["--alfred-root", str(tiny_alfred), "--out", str(out), "--memory-only", "--threads", "1"]) == 0
    assert LearnedParser(out).parse("Put a pencil in the drawer.").task == before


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


def test_the_memory_can_move_a_score_by_less_than_a_confident_heads_margin():
    from prompter_perception.language import memory
    from prompter_perception.language.data import FIELDS
    torch.manual_seed(0)
    # 40 goals whose neighbours vote unanimously (class k % 3 in every field)
    m = memory.Memory(memory.build(torch.randn(40, 8), [[k % 3] * len(FIELDS) for k in range(40)]),
                      {f: 3 for f in FIELDS})
    share = m.log_share(torch.randn(6, 8))
    for f in FIELDS:
        assert torch.allclose(share[f].exp().sum(1), torch.tensor(1.0 + 3 * memory.FLOOR))
        spread = memory.WEIGHT * (share[f].max(1).values - share[f].min(1).values)
        assert float(spread.max()) <= memory.WEIGHT * math.log((1 + memory.FLOOR) / memory.FLOOR) + 1e-5 < 0.8
