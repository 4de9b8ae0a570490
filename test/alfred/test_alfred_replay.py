"""The fidelity check on a small sample: expert plans through the agent's action path reach
every goal condition; and the command's output format."""
import pytest
from alfred_fixtures import alfred_root

from prompter_common.profile import load_profile
from prompter_sim_bridge.alfred import AlfredRoot, replay

# Different task types and rooms (all pass with every rule on).
SAMPLE = [
    "pick_and_place_simple-Egg-None-Microwave-4/trial_T20190906_234406_356490",
    "pick_and_place_with_movable_recep-Spatula-Pan-CounterTop-17/trial_T20190906_194903_710920",
    "pick_cool_then_place_in_recep-Egg-None-Microwave-24/trial_T20190908_234112_645480",
    "pick_heat_then_place_in_recep-Apple-None-SinkBasin-25/trial_T20190909_103008_353204",
    "look_at_obj_in_light-Vase-None-DeskLamp-303/trial_T20190907_150418_457594",
    "pick_clean_then_place_in_recep-Cloth-None-Toilet-413/trial_T20190908_175253_104175",
]


def test_sample_reaches_all_goal_conditions():
    outcomes = replay.run(AlfredRoot(alfred_root()), SAMPLE, load_profile("alfred_agent"))
    assert [o.detail for o in outcomes if not o.success] == []


# Train trajectories (the tuning set), each of which replays only since one rule of the rebuild:
RULE_SAMPLE = {
    "look_at_obj_in_light-CD-None-DeskLamp-317/trial_T20190908_032827_984500":
        "a drawer inside a dresser ends under its top (rebuild._under_tops)",
    "pick_and_place_simple-HandTowel-None-CounterTop-416/trial_T20190909_045221_760575":
        "a towel on the wall is not in the bin under it (rebuild.ABOVE)",
    "pick_cool_then_place_in_recep-Tomato-None-CounterTop-11/trial_T20190908_073503_844263":
        "a fridge steps back before it narrows below 0.5 m (doors.FRIDGE_MIN_WIDTH)",
    "pick_two_obj_and_place-ToiletPaper-None-Cabinet-417/trial_T20190909_115011_963684":
        "a cabinet two levels tall takes a second level (placement.free_spot)",
}


@pytest.mark.parametrize("task", sorted(RULE_SAMPLE))
def test_a_train_trajectory_replays_with_the_rule_chosen_on_it(task):
    [o] = replay.run(AlfredRoot(alfred_root()), [task], load_profile("alfred_agent"))
    assert o.success, f"{o.detail}: {RULE_SAMPLE[task]}"


def test_two_processes_replay_the_same_outcomes_in_the_same_order():
    root = alfred_root()
    tasks = SAMPLE[:3] + [SAMPLE[4]]          # four floor plans
    profile = load_profile("alfred_agent")
    alone = replay.run(AlfredRoot(root), tasks, profile)
    parallel = replay.run_parallel(str(root), tasks, profile, 2)
    assert [(o.task, o.success, o.reason) for o in parallel] == [(o.task, o.success, o.reason) for o in alone]


def test_command_output(capsys):
    root = alfred_root()
    assert replay.main(["--alfred-root", str(root), "--split", "valid_seen", "--limit", "1"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out[-1].startswith("replay success: ") and out[-1].endswith("%)")


def test_command_needs_a_root():
    with pytest.raises(SystemExit):
        replay.main(["--split", "valid_seen"])


def test_per_floor_plan_takes_the_first_k_of_each_in_the_split_s_order():
    tasks = ["a-X-None-Y-4/t1", "b-X-None-Y-17/t2", "c-X-None-Y-4/t3", "d-X-None-Y-4/t4", "e-X-None-Y-17/t5"]
    assert replay.floor_plan_of(tasks[1]) == "FloorPlan17"
    assert replay.per_floor_plan(tasks, 2) == ["a-X-None-Y-4/t1", "b-X-None-Y-17/t2", "c-X-None-Y-4/t3",
                                              "e-X-None-Y-17/t5"]


def test_the_floor_plan_table_puts_the_worst_first():
    outs = [replay.Outcome("a-X-None-Y-4/t1", True), replay.Outcome("b-X-None-Y-17/t2", False, "no room to put (PutObject)"),
            replay.Outcome("c-X-None-Y-17/t3", True)]
    rows = replay.floor_plan_table(outs).splitlines()
    assert rows[1].startswith("FloorPlan17") and "50.0%" in rows[1] and rows[1].endswith("no room to put (PutObject)")
    assert rows[2].startswith("FloorPlan4") and "100.0%" in rows[2]


def test_per_floor_plan_needs_a_k_of_one_or_more_and_no_limit():
    for argv in (["--per-floorplan", "0"], ["--per-floorplan", "2", "--limit", "5"]):
        with pytest.raises(SystemExit):
            replay.main(["--alfred-root", str(alfred_root()), *argv])
