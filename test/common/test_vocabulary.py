"""ALFRED's vocabulary as the rest of the house relies on it."""
import json
from pathlib import Path

import pytest

from prompter_common import vocabulary as V

REPO = Path(__file__).resolve().parents[2]
ALFRED_FACTS = REPO.parent / "shared" / "alfred" / "receptacle_pairs.json"


def test_placement_rules_users_rely_on():
    assert V.can_place("Apple", "Fridge")
    assert not V.can_place("Apple", "Toaster")
    assert V.can_place("BreadSliced", "Toaster")
    assert not V.can_place("Bread", "Toaster")  # only slices go in the toaster
    assert V.can_place("Mug", "CoffeeMachine")
    assert V.allowed_receptacles("Towel") == {"TowelHolder"}
    assert V.RECEPTACLE_OBJECTS["StoveBurner"] == {"Kettle", "Pan", "Pot"}
    assert V.allowed_receptacles("Fridge") == frozenset()  # a fixed receptacle goes nowhere


def test_tables_share_alfreds_tabletop_entry():
    assert V.RECEPTACLE_OBJECTS["DiningTable"] == V.RECEPTACLE_OBJECTS["CoffeeTable"] \
        == V.RECEPTACLE_OBJECTS["SideTable"]


def test_landmarks_are_the_24_map_channels():
    assert len(V.LANDMARKS) == 24 == len(set(V.LANDMARKS))
    assert V.LANDMARKS[0] == "ArmChair" and V.LANDMARKS[-1] == "Toilet"
    assert set(V.LANDMARKS) <= set(V.RECEPTACLES)


def test_seven_task_types_in_alfreds_order_with_their_rooms():
    assert len(V.TASK_TYPES) == 7
    assert V.TASK_TYPES[0] == "pick_and_place_simple"
    assert V.TASK_TYPES[-1] == "pick_and_place_with_movable_recep"
    assert set(V.TASK_ROOM_TYPES) == set(V.TASK_TYPES)
    assert V.TASK_ROOM_TYPES["pick_heat_then_place_in_recep"] == ("Kitchen",)
    assert "Bathroom" not in V.TASK_ROOM_TYPES["look_at_obj_in_light"]


def test_every_named_class_is_known():
    known = set(V.OBJECTS)
    for r, objs in V.RECEPTACLE_OBJECTS.items():
        assert r in known and objs <= known, r
    for group in (V.RECEPTACLES, V.PICKUPABLE, V.LANDMARKS, V.OPENABLE, V.TOGGLEABLE, V.LIGHT_SOURCES,
                  V.SLICEABLE, V.HEATABLE, V.COOLABLE, V.CLEANABLE, V.MOVABLE_RECEPTACLES):
        assert set(group) <= known
    assert len(V.OBJECTS) == len(known)


def test_alfreds_class_ids_are_kept():
    assert V.OBJECTS[:3] == ("AlarmClock", "Apple", "ArmChair")
    assert V.OBJECTS[107] == "WineBottle"  # the last of ALFRED's 108
    assert {"AppleSliced", "Faucet"} <= set(V.OBJECTS[108:])


def test_affordances():
    assert {"Fridge", "Cabinet", "Microwave", "Drawer", "Safe", "Box", "Laptop"} == set(V.OPENABLE)
    assert set(V.LIGHT_SOURCES) == {"DeskLamp", "FloorLamp"}
    assert {"Microwave", "Faucet"} <= set(V.TOGGLEABLE)  # heat and clean need them switched on
    assert "Apple" in V.SLICEABLE and "Knife" not in V.SLICEABLE
    assert set(V.MOVABLE_RECEPTACLES) == {"Bowl", "Box", "Cup", "Mug", "Plate", "Pan", "Pot"}
    # the sim's state rules (docs/design.md §4) only work if each affordance has its appliance
    assert all(V.can_place(o, "Microwave") for o in V.HEATABLE)
    assert all(V.can_place(o, "Fridge") for o in V.COOLABLE)
    assert all(V.can_place(o, "SinkBasin") for o in V.CLEANABLE)


def test_pickupable_and_sliced():
    assert {"Apple", "AppleSliced", "Mug", "Box", "KeyChain"} <= set(V.PICKUPABLE)
    assert not {"Fridge", "CounterTop", "Faucet", "Television"} & set(V.PICKUPABLE)
    assert set(V.MOVABLE_RECEPTACLES) <= set(V.PICKUPABLE)
    assert V.SLICED_FROM["TomatoSliced"] == "Tomato"
    assert all(whole in V.SLICEABLE for whole in V.SLICED_FROM.values())


def test_tables_are_read_only():
    with pytest.raises(TypeError):
        V.RECEPTACLE_OBJECTS["Fridge"] = frozenset()
    with pytest.raises(AttributeError):
        V.RECEPTACLE_OBJECTS["Fridge"].add("Laptop")


def test_check_class_passes_known_and_suggests_for_typos():
    assert V.check_class("Fridge") == "Fridge"
    with pytest.raises(V.UnknownClassError) as err:
        V.check_class("Fridg")
    msg = str(err.value)
    assert "'Fridg'" in msg and "Fridge" in msg
    assert isinstance(err.value, ValueError)
    with pytest.raises(V.UnknownClassError, match="Fridge"):
        V.check_class("fridge")  # case matters, and the hint says how to write it
    with pytest.raises(V.UnknownClassError):
        V.can_place("Aple", "Fridge")


def test_source_is_stated():
    assert "ALFRED" in V.SOURCE and "MIT" in V.SOURCE and "constants.py" in V.SOURCE


@pytest.mark.skipif(not ALFRED_FACTS.exists(), reason="no ALFRED copy next to the repository")
def test_same_facts_as_alfreds_constants():
    alfred = json.loads(ALFRED_FACTS.read_text())
    assert {r: set(o) for r, o in alfred["receptacle_to_objects"].items()} == \
        {r: set(o) for r, o in V.GENERATOR_RECEPTACLE_OBJECTS.items()}
    assert tuple(alfred["OBJECTS"]) == V.OBJECTS[:len(alfred["OBJECTS"])]
    assert set(alfred["OPENABLE_CLASS_LIST"]) | {"Laptop"} == set(V.OPENABLE)
    assert set(alfred["MOVABLE_RECEPTACLES"]) == set(V.MOVABLE_RECEPTACLES)
    assert tuple(alfred["GOALS"]) == V.TASK_TYPES
    assert {g: set(r) for g, r in alfred["GOALS_VALID"].items()} == \
        {g: set(r) for g, r in V.TASK_ROOM_TYPES.items()}
    actions = alfred["VAL_ACTION_OBJECTS"]
    assert set(actions["Heatable"]) == set(V.HEATABLE)
    assert set(actions["Coolable"]) == set(V.COOLABLE)
    assert set(actions["Cleanable"]) == set(V.CLEANABLE)
    assert set(actions["Sliceable"]) == set(V.SLICEABLE)
    assert set(actions["Toggleable"]) == set(V.LIGHT_SOURCES)
    # ALFRED's RECEPTACLES set also names PaintingHanger, which has no placement entry and no class.
    assert set(alfred["RECEPTACLES_set"]) - set(V.RECEPTACLES) == {"PaintingHanger"}


def test_placements_alfreds_simulator_accepted_are_allowed_too():
    # ALFRED's experts put knives in fridges; its generator's table never would.
    assert V.can_place("Knife", "Fridge") and V.can_place("ButterKnife", "Microwave")
    assert not V.can_place("Knife", "Fridge", generator=True)
    assert V.can_place("Apple", "Fridge", generator=True)
    # Neither observed nor in the table: still refused.
    assert not V.can_place("Knife", "Toaster") and not V.can_place("Laptop", "Fridge")
    assert "PutObject" in V._DATA["observed_placements_source"]
    for r, objs in V.GENERATOR_RECEPTACLE_OBJECTS.items():
        assert objs <= V.RECEPTACLE_OBJECTS[r]


def test_laptop_opens_but_holds_nothing():
    assert "Laptop" in V.OPENABLE and "Laptop" not in V.RECEPTACLES


def test_classes_english_calls_by_the_same_word():
    assert V.same_word("Knife") == ("ButterKnife",) and V.same_word("ButterKnife") == ("Knife",)
    assert set(V.same_word("SideTable")) == {"DiningTable", "CoffeeTable"}
    assert V.same_word("FloorLamp") == ("DeskLamp",)
    # a piece of an apple is not another sense of "slice", nor a sink's basin another sink;
    # a watering can is no garbage can (an object, not a receptacle)
    assert V.same_word("AppleSliced") == () and V.same_word("SinkBasin") == ()
    assert V.same_word("GarbageCan") == () and V.same_word("Apple") == ()
