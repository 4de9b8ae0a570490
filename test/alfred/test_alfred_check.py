"""prompter-sim-check-floorplans: every receptacle a floor plan records an interaction pose for
is there, reachable, in view from that pose, and takes its interactions."""
from __future__ import annotations

import pytest
from alfred_fixtures import alfred_root

from prompter_common.profile import load_profile
from prompter_sim_bridge.alfred.check import check_floor_plan, floor_plans, main, put_class
from prompter_sim_bridge.alfred.data import AlfredRoot
from prompter_sim_bridge.world import World


@pytest.fixture(scope="module")
def world():
    w = World(load_profile("alfred_agent"))
    yield w
    w.close()


# Each floor plan had unusable receptacles before one of the rebuild's rules (rebuild.py, doors.py):
RULES = {
    "FloorPlan1": "an L-shaped counter: the leg ahead of ALFRED's pose is a receptacle of its own",
    "FloorPlan6": "a counter whose id point is on free floor stands ahead of its pose; a fridge's "
                  "door clears the pose it is opened from; a drawer made shallower keeps its front",
    "FloorPlan206": "a TV stand is a slab over the shelves inside it",
    "FloorPlan207": "shelves at one level share their span instead of lying across each other",
    "FloorPlan301": "a dresser's top stands above the drawers inside it",
    "FloorPlan303": "a shelf ALFRED looks up at is above the camera",
    "FloorPlan421": "a bathroom counter's id at the floor is its foot, not its top",
}


@pytest.mark.parametrize("name", sorted(RULES))
def test_every_receptacle_of_these_floor_plans_is_usable_from_alfred_s_pose(world, name):
    checks = check_floor_plan(AlfredRoot(alfred_root()), name, world)
    assert len(checks) >= 10
    assert [(c.receptacle, c.problem) for c in checks if not c.usable] == [], RULES[name]
    assert all(c.pixels >= 50 for c in checks)


def test_the_put_uses_the_smallest_pickupable_alfred_allows_there():
    from prompter_common import vocabulary as V
    from prompter_sim_bridge.world import builder
    for recep in ("Fridge", "Drawer", "CounterTop", "Toilet"):
        cls = put_class(recep)
        allowed = [o for o in V.RECEPTACLE_OBJECTS[recep] if o in V.PICKUPABLE]
        assert cls in allowed
        assert builder.object_radius(cls) == min(builder.object_radius(o) for o in allowed)
    assert put_class("NoSuchThing") is None


def test_the_command_checks_the_named_floor_plans_and_ends_with_its_summary(capsys, tmp_path):
    out = tmp_path / "checks.jsonl"
    assert main(["--alfred-root", str(alfred_root()), "--floor-plans", "FloorPlan417", "--out", str(out)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-1].startswith("floor plans: ") and "receptacles: " in lines[-1]
    assert len(out.read_text().splitlines()) == len(AlfredRoot(alfred_root()).floor_plan("FloorPlan417").openable)


def test_an_unknown_floor_plan_is_one_clear_line(capsys):
    assert main(["--alfred-root", str(alfred_root()), "--floor-plans", "FloorPlan9999"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "FloorPlan9999" in err[0]


def test_every_floor_plan_with_a_layout_is_listed():
    names = floor_plans(AlfredRoot(alfred_root()))
    assert len(names) == 120 and names[0] == "FloorPlan1" and names[-1] == "FloorPlan430"
