"""search=statistics' table: what training scenes had on each receptacle, and the shipped one."""
import json

from prompter_common import vocabulary as V
from prompter_controller.semantic_search import STATISTICS
from prompter_eval.placement_statistics import HOUSE_SEED0, main, statistics
from prompter_sim_bridge.world import AgentStart, Receptacle, Room, Scene, SceneObject


def scene():
    counter, fridge = Receptacle("CounterTop_0", "CounterTop", 1.0, 1.0), Receptacle("Fridge_0", "Fridge", 2.0, 1.0)
    micro = Receptacle("Microwave_0", "Microwave", 1.0, 1.0, z=0.9, parent="CounterTop_0")
    objs = [SceneObject("Plate_0", "Plate", 1.0, 1.0, 0.95, parent="CounterTop_0"),
            SceneObject("Apple_0", "Apple", 1.0, 1.0, 1.0, parent="Plate_0"),       # on a plate on the counter
            SceneObject("Egg_0", "Egg", 2.0, 1.0, 0.5, parent="Fridge_0"),
            SceneObject("Mug_0", "Mug", 1.0, 1.0, 1.0, parent="Microwave_0"),       # in the microwave, not the counter
            SceneObject("Apple_1", "Apple", 0.0, 0.0, 1.0, parent=None)]            # held: rests nowhere
    return Scene([Room("r", "Kitchen", [(0, 0), (3, 0), (3, 3), (0, 3)])], [], [counter, fridge, micro], objs,
                 AgentStart(0.5, 0.5, 0.0, 0.0))


def test_each_object_counts_for_the_fixed_receptacle_it_rests_on():
    counts = statistics([scene(), scene()])
    assert counts == {"Apple": {"CounterTop": 2}, "Egg": {"Fridge": 2}, "Mug": {"Microwave": 2},
                      "Plate": {"CounterTop": 2}}


def test_houses_alone_and_a_bad_argument(tmp_path, capsys):
    out = tmp_path / "stats.json"
    assert main(["--alfred-root", "", "--houses", "2", "--out", str(out)]) == 0
    table = json.loads(out.read_text())
    assert table["provenance"]["house_seeds"] == [HOUSE_SEED0, HOUSE_SEED0 + 1]
    assert table["counts"] == table["parts"]["procedural_houses"] and table["counts"]
    assert main(["--alfred-root", str(tmp_path / "none"), "--out", str(out)]) == 2
    assert "no ALFRED data" in capsys.readouterr().err


def test_the_shipped_table_sums_its_parts_and_reads_no_report_set():
    table = json.loads(STATISTICS.read_text())
    assert set(table["parts"]) == {"alfred_train", "procedural_houses"}
    for obj, row in table["counts"].items():
        V.check_class(obj)
        for place, n in row.items():
            assert n == sum(part.get(obj, {}).get(place, 0) for part in table["parts"].values())
    assert table["provenance"]["house_seeds"][0] >= HOUSE_SEED0      # no evaluation set's seeds
