"""An episode whose expert path a robot's body cannot follow is told apart from the agent's
failures: in its record, in its failure mode and in the run's summary line."""
import pytest

from prompter_common.profile import load_profile
from prompter_sim_bridge import metrics
from prompter_sim_bridge.failure_modes import INFEASIBLE, failure_mode
from prompter_sim_bridge.feasible import infeasible
from prompter_sim_bridge.world import AgentStart, Episode, Room, Scene, Wall, World
from prompter_sim_bridge.world.scene import Receptacle, SceneObject


def _two_rooms(gap: float, goal=(4.5, 1.0)) -> Scene:
    """Two 3 m x 2 m rooms joined by a doorway ``gap`` wide; the expert works in the east one."""
    door = Wall(3.0, 0.0, 3.0, 2.0, doorways=[(1.0 - gap / 2, gap)])
    return Scene(rooms=[Room("room", "Kitchen", [(0, 0), (6, 0), (6, 2), (0, 2)])],
                 walls=[Wall(0, 0, 6, 0), Wall(6, 0, 6, 2), Wall(6, 2, 0, 2), Wall(0, 2, 0, 0), door],
                 agent=AgentStart(1.0, 1.0, 0.0, 0.0),
                 episode=Episode(id="two-rooms", expert_poses=[(1.5, 1.0), goal]))


@pytest.mark.parametrize("profile, feasible", [("alfred_agent", True), ("stretch", True), ("tiago", False)])
def test_a_body_too_wide_for_the_doorway_cannot_follow_the_expert(profile, feasible):
    world = World(load_profile(profile))
    try:
        world.reset(_two_rooms(gap=0.55))        # 0.55 m: room for 0.44 m, not for TIAGo's 0.60 m
        why = infeasible(world)
        assert (why == "") == feasible, why
        if not feasible:
            assert "pose 2 (4.50, 1.00)" in why
        assert (world.x, world.y) == (1.0, 1.0)  # the check leaves the robot where it stood
    finally:
        world.close()


def test_a_start_inside_furniture_can_be_left_and_no_expert_path_is_feasible():
    world = World(load_profile("tiago"))
    try:
        scene = _two_rooms(gap=1.0)
        scene.agent = AgentStart(0.25, 1.0, 0.0, 0.0)         # TIAGo overlaps the west wall here,
        world.reset(scene)                                     # and MoveAhead still takes it away
        assert world.collision_at(0.25, 1.0) is not None and infeasible(world) == ""
        world.reset(_two_rooms(gap=0.55))
        assert infeasible(world) != ""
        world.scene.episode.expert_poses = []                  # a procedural episode: no expert
        assert infeasible(world) == ""
    finally:
        world.close()


@pytest.mark.parametrize("profile, feasible", [("alfred_agent", True), ("stretch", False), ("tiago", False)])
def test_an_object_beyond_the_arm_from_all_floor_the_body_reaches_is_infeasible(profile, feasible):
    # an apple in the middle of a 2.4 m x 1.2 m table: 0.6 m from the table's long sides, and
    # the body stands at least its radius (plus the 0.25 m grid) beyond them
    room = Room("room", "DiningRoom", [(0, 0), (6, 0), (6, 4), (0, 4)])
    table = Receptacle("DiningTable|1", "DiningTable", 3.0, 2.0, size=(1.2, 2.4, 0.75))
    apple = SceneObject("Apple|1", "Apple", 3.0, 2.0, 0.8, parent=table.id)
    scene = Scene(rooms=[room], walls=[Wall(0, 0, 6, 0), Wall(6, 0, 6, 4), Wall(6, 4, 0, 4), Wall(0, 4, 0, 0)],
                  receptacles=[table], objects=[apple], agent=AgentStart(1.0, 1.0, 0.0, 0.0),
                  episode=Episode(id="table", task_type="pick_and_place_simple", object="Apple", parent="DiningTable"))
    world = World(load_profile(profile))
    try:
        world.reset(scene)
        why = infeasible(world)
        assert (why == "") == feasible, why
        if not feasible:
            assert "any Apple" in why
    finally:
        world.close()


def test_infeasible_episodes_are_a_failure_mode_of_their_own_and_counted_apart():
    ok = {"success": True, "conditions_met": 1, "conditions_total": 1, "steps": 10, "expert_steps": 10}
    lost = {**ok, "success": False, "conditions_met": 0, "reason": "searched everywhere for Apple"}
    cannot = {**lost, "infeasible": "no floor the body reaches within one step of the expert's pose 2"}
    assert failure_mode(cannot) == INFEASIBLE and failure_mode(lost) == "goal object not found"
    s = metrics.summarize([ok, lost, cannot, cannot])
    assert s["SR"] == 25.0 and s["infeasible"] == 2 and s["SR_feasible"] == 50.0
    assert metrics.line(s).endswith("(4 episodes; 2 infeasible for this body, SR 50.00 on the rest)")
    assert metrics.line(metrics.summarize([ok, lost])).endswith("(2 episodes)")
