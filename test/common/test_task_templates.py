"""ALFRED's task templates expand a parse into the subtasks the controller executes."""
import pytest

from prompter_common import vocabulary as V
from prompter_common.profile import INTERACTION_ACTIONS
from prompter_common.task_templates import Task, TemplateError, expand


def plan(*args, **kw):
    return expand(Task(*args, **kw)).subtasks


def test_put_into_an_openable_receptacle_is_wrapped_in_open_and_close():
    assert plan("pick_and_place_simple", "Apple", "Fridge") == [
        ("Apple", "PickupObject"), ("Fridge", "OpenObject"), ("Fridge", "PutObject"), ("Fridge", "CloseObject")]
    assert plan("pick_and_place_simple", "Apple", "CounterTop") == [("Apple", "PickupObject"), ("CounterTop", "PutObject")]


def test_heat_goes_through_the_microwave_and_ends_in_the_parent():
    steps = plan("pick_heat_then_place_in_recep", "Potato", "SinkBasin", sliced=True)
    assert steps[:4] == [("Knife", "PickupObject"), ("Potato", "SliceObject"), ("CounterTop", "PutObject"),
                         ("PotatoSliced", "PickupObject")]
    assert ("Microwave", "ToggleObjectOn") in steps and steps[-1] == ("SinkBasin", "PutObject")
    assert steps.index(("Microwave", "ToggleObjectOn")) < steps.index(("PotatoSliced", "PickupObject"), 4)


def test_every_task_type_expands_with_known_classes_and_actions():
    args = {"look_at_obj_in_light": dict(toggle_target="DeskLamp"),
            "pick_and_place_with_movable_recep": dict(mrecep_target="Plate")}
    for t in V.TASK_TYPES:
        steps = plan(t, "Apple", "" if t == "look_at_obj_in_light" else "DiningTable", **args.get(t, {}))
        assert steps[0] == ("Apple", "PickupObject")
        for cls, action in steps:
            V.check_class(cls)
            assert action in INTERACTION_ACTIONS


@pytest.mark.parametrize("task,why", [
    (Task("fly_to_the_moon", "Apple", "Fridge"), "unknown task type"),
    (Task("pick_and_place_simple", "", "Fridge"), "no object"),
    (Task("pick_and_place_simple", "Apple"), "parent"),
    (Task("look_at_obj_in_light", "Book"), "lamp"),
    (Task("pick_and_place_with_movable_recep", "Apple", "Fridge"), "movable"),
])
def test_inconsistent_parses_are_refused_with_a_reason(task, why):
    with pytest.raises(TemplateError, match=why):
        expand(task)


def test_goal_rules_are_alfreds_generator_rules():
    from prompter_common.task_templates import goal_allows, slicing_allowed
    assert goal_allows("pick_and_place_simple", "SoapBar", "SinkBasin")
    assert not goal_allows("pick_and_place_simple", "SoapBar", "SinkBasin", "Plate")     # no carrier in a simple goal
    assert not goal_allows("pick_heat_then_place_in_recep", "Apple", "Microwave")         # the station is not the goal
    assert not goal_allows("pick_cool_then_place_in_recep", "CellPhone", "CounterTop")    # a phone is not cooled
    assert goal_allows("pick_and_place_with_movable_recep", "Apple", "DiningTable", "Plate")
    assert goal_allows("look_at_obj_in_light", "Bowl") and not goal_allows("look_at_obj_in_light", "Bowl", "Desk")
    assert slicing_allowed("pick_heat_then_place_in_recep", "Apple", "CounterTop")
    assert not slicing_allowed("pick_two_obj_and_place", "Apple", "CounterTop")
    assert not slicing_allowed("pick_and_place_simple", "Mug", "CounterTop")
