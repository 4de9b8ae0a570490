"""ALFRED's metrics pooled as ALFRED pools them (numbers worked by hand)."""
import math

from prompter_sim_bridge import metrics


def test_pooled_metrics_on_three_episodes():
    records = [
        # success at twice the expert's length: efficiency 0.5
        {"episode": "a", "success": True, "conditions_met": 2, "conditions_total": 2, "steps": 20, "expert_steps": 10},
        # failure with 1 of 3 conditions, shorter than the expert: efficiency capped at 1
        {"episode": "b", "success": False, "conditions_met": 1, "conditions_total": 3, "steps": 15, "expert_steps": 30},
        # an error: nothing met
        {"episode": "c", "success": False, "conditions_met": 0, "conditions_total": 1, "steps": 0, "expert_steps": 60,
         "error": "controller died"},
    ]
    s = metrics.summarize(records)
    assert s["n"] == 3
    assert math.isclose(s["SR"], 100 / 3)
    assert math.isclose(s["GC"], 100 * 3 / 6)                       # pooled, not the mean of 1, 1/3, 0
    assert math.isclose(s["PLWSR"], 100 * (1 * 0.5 * 10) / 100)
    assert math.isclose(s["PLWGC"], 100 * (1 * 0.5 * 10 + (1 / 3) * 1 * 30) / 100)
    assert metrics.line(s) == "SR 33.33 GC 50.00 PLWSR 5.00 PLWGC 15.00 (3 episodes)"


def test_task_types_from_ids():
    assert metrics.task_type({"episode": "pick_two_obj_and_place-Book-None-Desk-302/trial_T1:0"}) == "pick_two_obj_and_place"
    assert metrics.task_type({"episode": "procedural/house/look_at_obj_in_light/3"}) == "look_at_obj_in_light"
    groups = metrics.by_task_type([{"episode": "procedural/room/pick_and_place_simple/0", "success": True,
                                    "conditions_met": 1, "conditions_total": 1, "steps": 5, "expert_steps": 5}])
    assert list(groups) == ["pick_and_place_simple"] and groups["pick_and_place_simple"]["SR"] == 100.0


def test_no_episodes():
    assert metrics.summarize([])["n"] == 0
