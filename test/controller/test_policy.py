"""The policy's memory of where things are: the overlay of global cells, the stash of an object
put away to be picked again, and in-process episodes that exercise them end to end."""
import dataclasses

import numpy as np
import pytest

from prompter_common.action_result import ActionResult as R
from prompter_controller.policy import MapView, Overlay, Policy, PolicyParams, Stash
from prompter_controller.semantic_search import UniformProvider, container_order


def view(origin, shape=(40, 40)):
    return MapView(np.zeros(shape, bool), np.ones(shape, bool), {}, 0.05, origin)


def cabinet_in_view(subtasks, distance, rows=(100, 200), cols=(100, 200), horizon=0.0, stable_ids=True):
    """A policy reset to ``subtasks`` and a frame from (0, 0) facing +x: a cabinet (id 5)
    filling ``rows`` x ``cols`` of the image, everything at ``distance``."""
    from prompter_common.camera import Intrinsics, optical_rotation
    from prompter_common.profile import load_profile
    from prompter_controller.policy import Frame
    prof = load_profile("alfred_agent")
    cam = prof.camera
    policy = Policy(prof, PolicyParams(search="uniform"))
    policy.reset(subtasks)
    policy.pending = []
    depth = np.full((cam.height_px, cam.width), distance, np.float32)
    inst = np.zeros((cam.height_px, cam.width), np.int32)
    inst[rows[0]:rows[1], cols[0]:cols[1]] = 5
    frame = Frame(depth, inst, {5: "Cabinet"}, np.array([0.0, 0.0, cam.height]), optical_rotation(0.0, horizon),
                  Intrinsics.from_profile(prof), (0.0, 0.0, 0.0), horizon, stable_ids=stable_ids)
    return policy, frame


def test_overlay_keeps_cells_when_the_window_moves():
    o = Overlay(0.05)
    o.add_points(view((0.0, 0.0)), np.array([[0.52, 0.27, 0.8]]))       # cell row 5, col 10
    moved = o.window(view((-0.5, 0.25)))                                   # 10 cols more, 5 rows less
    assert np.argwhere(moved).tolist() == [[0, 20]]


def test_a_stashed_object_is_the_one_in_the_receptacle():
    s = Stash.around("Egg", 7, np.array([[1.15, 1.15, 0.9], [1.45, 1.35, 0.9]]))   # the microwave's points
    inside, outside = np.array([[1.2, 1.3, 0.9]]), np.array([[3.0, 1.3, 0.9]])
    assert s.holds(outside, 7)                  # the same instance (ids kept), wherever it shows
    assert s.holds(inside, 9) and not s.holds(outside, 9)
    assert s.holds(inside) and not s.holds(outside)          # ids per frame: where it lies alone
    assert s.holds(np.array([[1.05, 1.45, 0.9]]))            # within the margin of the box


def test_an_object_put_is_known_again_by_the_line_it_was_put_along():
    # Learned depth can place a bottle put on a toilet's tank half a metre off from a later view;
    # the put's aim (down at the seat) and the later ray to the bottle still nearly meet.
    from prompter_controller.triangulation import Ray

    def ray(origin, towards):
        o = np.array(origin, float)
        d = np.array(towards, float) - o
        return Ray(o, d / np.linalg.norm(d))

    bottle = [1.3, 0.05, 1.1]                                      # where it landed, on the tank
    s = Stash.around("SprayBottle", None, np.array([[1.1, -0.2, 0.8], [1.4, 0.2, 0.8]]),
                     ray([0.0, 0.0, 1.5], [1.2, 0.0, 0.8]), reach=1.6)
    misplaced = np.array([[2.1, 0.9, 1.0]])                        # the depth's reading of it
    assert s.holds(misplaced, ray=ray([0.2, 1.0, 1.5], bottle))    # from the side, 1 m away
    assert not s.holds(misplaced)                                  # by place alone: elsewhere
    assert not s.holds(misplaced, ray=ray([0.2, 1.0, 1.5], [1.2, 1.6, 0.9]))   # another bottle
    behind = ray([2.8, 0.05, 1.5], [3.5, 0.05, 1.1])               # looking away from the put
    assert not s.holds(misplaced, ray=behind)


def test_receptacles_to_look_into_follow_the_given_classes():
    order = container_order("Tomato", [("a", "CounterTop"), ("b", "Fridge"), ("c", "GarbageCan")],
                            UniformProvider(), classes=("GarbageCan", "Fridge"))
    assert order == ["b", "c"]                  # ties keep the caller's order; CounterTop left out
    assert container_order("Tomato", [("a", "CounterTop"), ("b", "Fridge")], UniformProvider()) == ["b"]


def test_policy_switches_still_build():
    from prompter_common.profile import load_profile
    prof = load_profile("alfred_agent")
    from prompter_eval.inprocess import default_collocation
    for params in (PolicyParams(search="random"), PolicyParams(reach="raw", interaction_offset=False),
                   PolicyParams(inflation_radius=0.1)):
        Policy(prof, params, default_collocation()).reset([("Apple", "PickupObject")])
    with pytest.raises(ValueError, match="search=llm needs a collocation"):
        Policy(prof, PolicyParams())            # the default, llm, without the model to ask


# Episodes that used to fail: the re-pickup after a sink (the tomato deep in the basin, only seen
# from close by) and after a microwave (another egg on the counter must not be taken instead).
@pytest.mark.parametrize("eid", ["procedural/room/pick_clean_then_place_in_recep/0",
                                 "procedural/room/pick_heat_then_place_in_recep/6"])
def test_re_pickup_episodes_succeed(eid):
    from prompter_common.profile import load_profile
    from prompter_eval.inprocess import run
    from prompter_sim_bridge.episodes import ProceduralSource
    rec = run(ProceduralSource().load(eid), load_profile("alfred_agent"), PolicyParams(), max_steps=400)
    assert rec["success"], rec


def test_a_container_this_robot_opened_is_not_opened_again():
    # Opening an open cabinet is a failed action in ALFRED's rules (ten end the episode): the
    # policy remembers what it opened and moves on instead.  It knows the cabinet by where it
    # lies: the learned network numbers instances afresh in every frame (5 then, 2 now).
    policy, frame = cabinet_in_view([("Cabinet", "OpenObject"), ("Apple", "PickupObject")], 0.8,
                                    rows=(100, 250), cols=(80, 220), horizon=30.0, stable_ids=False)
    policy.opened.add("Cabinet", policy._points(frame, frame.instances == 5))
    frame.instances[frame.instances == 5] = 2
    frame.labels = {2: "Cabinet"}
    decision = policy.decide(frame, view((-1.0, -1.0)))
    assert policy.k == 1                                        # the cabinet's subtask is done
    assert decision is None or decision.action != "OpenObject"
    assert "Cabinet" not in policy.reason                       # (an empty map: the apple is not found)


def test_a_search_goal_the_robot_cannot_approach_is_ruled_out_not_circled():
    # valid_seen #9: after the pickup the first search goals lie where the robot's 0.25 m moves
    # get no nearer.  It once turned on the spot for 900 steps; each such goal is now ruled out
    # at once and the sink is found within a few dozen steps.
    from helpers import SHARED
    from prompter_common.profile import load_profile
    from prompter_eval.inprocess import run
    from prompter_sim_bridge.alfred.source import AlfredSource
    if not (SHARED / "alfred" / "json_2.1.0").is_dir():
        pytest.skip("no ALFRED data")
    src = AlfredSource(SHARED / "alfred")
    eid = "pick_clean_then_place_in_recep-ButterKnife-None-Drawer-30/trial_T20190908_052007_212776:0"
    rec = run(src.load(eid), load_profile("alfred_agent"), PolicyParams(), max_steps=200)
    assert rec["success"] and rec["failed_actions"] == 0, rec


def test_after_out_of_reach_the_robot_comes_closer_instead_of_trying_again():
    # Learned depth can put a cabinet within reach that is not: the simulator's OUT_OF_REACH
    # must not be answered by the same call from the same place (ten failures end an episode).
    policy, frame = cabinet_in_view([("Cabinet", "OpenObject")], 1.3)   # the cabinet believed 1.3 m away
    world = view((-2.0, -2.0), shape=(80, 80))
    first = policy.decide(frame, world)
    assert first.action == "OpenObject"
    policy.feedback(first, R.OUT_OF_REACH, frame, world)
    second = policy.decide(frame, world)
    assert second.action != "OpenObject" and second.planner == "local_adjustment"


@pytest.mark.parametrize("try_where_blocked", [True, False])
def test_blocked_on_the_way_to_a_target_in_reach_the_robot_acts_from_there(try_where_blocked):
    # The cabinet looks 1.2 m away: inside the arm's 1.5 m, outside the 1.0 m the learned-depth
    # margin asks for, so the robot walks nearer, and is stopped (by the counter the target
    # stands on, most often). Where it stands is as near as it gets: it acts from there.
    from prompter_controller.policy import Decision
    policy, frame = cabinet_in_view([("Cabinet", "OpenObject")], 1.2)
    policy.p = PolicyParams(search="uniform", reach_margin=0.5, try_where_blocked=try_where_blocked)
    world = view((-4.0, -4.0), shape=(160, 160))
    assert policy.decide(frame, world).action != "OpenObject"
    policy.feedback(Decision("MoveAhead", planner="local_adjustment"), R.BLOCKED, frame, world)
    after = policy.decide(frame, world)
    assert (after.action == "OpenObject") == try_where_blocked
    # a move blocked while searching says nothing about the target's reach
    policy, frame = cabinet_in_view([("Cabinet", "OpenObject")], 1.2)
    policy.p = PolicyParams(search="uniform", reach_margin=0.5, try_where_blocked=try_where_blocked)
    policy.feedback(Decision("MoveAhead", planner="semantic_search"), R.BLOCKED, frame, world)
    assert policy.decide(frame, world).action != "OpenObject"


def test_a_walk_towards_a_target_goes_on_when_the_target_leaves_view():
    # No pose within reach is known (a margin for depth errors leaves too narrow a band), so the
    # robot walks towards the target; the walk's first turn may lose the target from view.  It
    # used to hand over to map lookup there, which turned straight back: a microwave and a
    # butter knife of valid_seen were circled like that until the loop watcher gave up on them.
    policy, frame = cabinet_in_view([("Cabinet", "OpenObject")], 2.5, cols=(200, 300))
    policy.p = PolicyParams(search="uniform", reach_margin=1.2)
    world = view((-4.0, -4.0), shape=(160, 160))
    first = policy.decide(frame, world)
    assert first.planner == "local_adjustment" and first.message.startswith("closer to the Cabinet")
    frame.instances, frame.labels = np.zeros_like(frame.instances), {}     # out of view
    second = policy.decide(frame, world)
    assert second.planner == "local_adjustment" and second.goal == first.goal


def test_a_closed_door_under_a_mask_meant_for_what_cannot_close_sets_that_instance_aside():
    # A learned mask for a counter top that spills onto the cabinet below: CLOSED says the
    # mask lies on another object, not that the counter top must be opened first.
    policy, frame = cabinet_in_view([("CounterTop", "PutObject")], 1.0)
    frame.labels = {5: "CounterTop"}
    world = view((-2.0, -2.0), shape=(80, 80))
    first = policy.decide(frame, world)
    assert first.action == "PutObject"
    policy.feedback(first, R.CLOSED, frame, world)
    assert policy.subtasks == [("CounterTop", "PutObject")]      # no "open the counter top" inserted
    frame.pose, frame.camera_position = (0.25, 0.0, 0.0), frame.camera_position + [0.25, 0.0, 0.0]
    for _ in range(3):                       # nor the same mask again from one step further on
        d = policy.decide(frame, world)
        assert d is None or d.action != "PutObject"


@pytest.mark.parametrize("depths", [(1.0, 0.9, 0.8), (1.0, 1.3, 0.8)])
def test_a_place_whose_mask_was_another_object_twice_is_ruled_out(depths):
    # A learned "knife" that is the sink's: each NOT_INTERACTABLE sets the place aside for a while,
    # the second rules it out for good. In the second case learned depth reads the second view
    # 0.4 m too far: by its points another place, by the ray to it the same.
    policy, frame = cabinet_in_view([("Knife", "PickupObject")], depths[0], stable_ids=False)
    frame.labels = {5: "Knife"}
    world = view((-2.0, -2.0), shape=(80, 80))
    for strike in range(2):
        frame.depth = np.full_like(frame.depth, depths[strike])
        d = policy.decide(frame, world)
        assert d.action == "PickupObject"
        policy.feedback(d, R.NOT_INTERACTABLE, frame, world)
        # then a step nearer (a fresh pose, the same place), long after the set-aside ran out
        frame.pose, frame.camera_position = (frame.pose[0] + 0.1, 0.0, 0.0), frame.camera_position + [0.1, 0.0, 0.0]
        policy.t += policy.p.ignore_steps + 1
    assert policy.subtasks == [("Knife", "PickupObject")]
    frame.depth = np.full_like(frame.depth, depths[2])
    d = policy.decide(frame, world)
    assert d.action != "PickupObject"               # ruled out: no third try at the same place


@pytest.mark.parametrize("stable_ids", [True, False])
def test_an_interaction_that_failed_from_here_is_not_repeated_from_here(stable_ids):
    # Boxed in (no other pose to stand at), a door that would hit the robot would hit it again:
    # the policy sets the cabinet aside instead of spending a second failed action on it.
    policy, frame = cabinet_in_view([("Cabinet", "OpenObject")], 1.0, stable_ids=stable_ids)
    world = view((-2.0, -2.0), shape=(80, 80))
    world.obstacles[:] = True
    world.obstacles[40, 40] = False                             # the robot's own cell
    first = policy.decide(frame, world)
    assert first.action == "OpenObject"
    policy.feedback(first, R.DOOR_HITS_ROBOT, frame, world)
    for _ in range(3):
        d = policy.decide(frame, world)
        assert d is None or d.action != "OpenObject"


def test_the_first_of_two_objects_put_away_is_no_place_to_look_for_the_second():
    # the map still holds the first spoon where the robot put it; a map lookup must not walk
    # back to it (it is excluded in view anyway), but a spoon seen elsewhere is still a place
    from prompter_common.profile import load_profile
    from prompter_controller.policy import Decision
    policy = Policy(load_profile("alfred_agent"), PolicyParams(search="uniform"))
    policy.reset([("Spoon", "PickupObject"), ("CounterTop", "PutObject")] * 2)
    world = view((0.0, 0.0))
    spoons = np.zeros((40, 40), np.float32)
    spoons[10:12, 10:12] = spoons[30, 30] = 1.0           # the one put on the counter; another one
    world.layers["Spoon"] = spoons
    policy.k, policy.held = 1, (None, "Spoon")
    counter = np.array([[x, y, 0.9] for x in (0.5, 0.55) for y in (0.5, 0.55)])   # cells 10-11
    policy._done(Decision("PutObject"), counter, world, None)
    assert policy.subtask == ("Spoon", "PickupObject")
    assert np.argwhere(policy._known(world, "Spoon")).tolist() == [[30, 30]]


@pytest.mark.parametrize("closed", [True, False])
def test_the_first_of_two_objects_is_avoided_until_the_robot_shuts_it_in(closed):
    # A newspaper put into a drawer is out of view once the drawer is shut, so a second one seen
    # just above it is fair game; "already closed" means the mask was another drawer's, and the
    # first newspaper still lies in the open one, to be avoided.
    from prompter_common.profile import load_profile
    from prompter_controller.policy import Decision
    policy = Policy(load_profile("alfred_agent"), PolicyParams(search="uniform"))
    policy.reset([("Newspaper", "PickupObject"), ("Drawer", "OpenObject"), ("Drawer", "PutObject"),
                  ("Drawer", "CloseObject")] * 2)
    world = view((0.0, 0.0))
    drawer = np.array([[x, y, 0.5] for x in (0.5, 0.55) for y in (0.5, 0.55)])
    policy.k, policy.held = 2, (None, "Newspaper")
    policy._done(Decision("PutObject"), drawer, world, None)
    policy._done(Decision("CloseObject"), drawer, world, None, changed=closed)
    assert policy.subtask == ("Newspaper", "PickupObject")
    assert [s.shut for s in policy.placed] == [closed]


@pytest.mark.parametrize("moved", [False, True])
def test_a_faucet_turned_on_is_turned_off_where_it_was_turned_on(moved):
    # A running faucet is another colour, which the detector never learned: once on, it is gone
    # from view. It has not moved, so from the same pose its mask is still the faucet's; from
    # another pose the old mask says nothing.
    policy, frame = cabinet_in_view([("Faucet", "ToggleObjectOn"), ("Faucet", "ToggleObjectOff")], 1.0,
                                    stable_ids=False)
    frame.labels = {5: "Faucet"}
    world = view((-2.0, -2.0), shape=(80, 80))
    on = policy.decide(frame, world)
    assert on.action == "ToggleObjectOn"
    policy.feedback(on, R.OK, frame, world)
    frame.instances, frame.labels = np.zeros_like(frame.instances), {}     # no faucet in view now
    if moved:
        frame.pose, frame.camera_position = (0.25, 0.0, 0.0), frame.camera_position + [0.25, 0.0, 0.0]
    off = policy.decide(frame, world)
    if moved:
        assert off.action != "ToggleObjectOff"
    else:
        assert off.action == "ToggleObjectOff" and np.array_equal(off.mask, on.mask)


@pytest.mark.parametrize("stable_ids", [True, False])
def test_a_pickup_that_left_the_target_in_view_is_undone_at_once(stable_ids):
    # A learned "apple" mask that spilled over a tomato beside it: the simulator took the tomato
    # and says only OK. The next view, from the same pose, still shows the apple where the mask
    # was, so the subtask is not done, what was taken goes back through the same mask, and the
    # apple is looked for elsewhere. With ids kept, the apple's own id still in view says so.
    policy, frame = cabinet_in_view([("Apple", "PickupObject"), ("Microwave", "PutObject")], 1.0,
                                    stable_ids=stable_ids)
    frame.labels = {5: "Apple"}
    world = view((-2.0, -2.0), shape=(80, 80))
    pick = policy.decide(frame, world)
    assert pick.action == "PickupObject"
    policy.feedback(pick, R.OK, frame, world)
    after = dataclasses.replace(frame, instances=np.zeros_like(frame.instances))
    after.instances[100:200, 100:160] = 5 if stable_ids else 2      # the apple, the tomato gone
    after.labels = {5 if stable_ids else 2: "Apple"}
    back = policy.decide(after, world)
    assert back.action == "PutObject" and back.planner == "put back" and np.array_equal(back.mask, pick.mask)
    assert policy.subtask == ("Apple", "PickupObject") and policy.held is not None
    policy.feedback(back, R.OK, after, world)
    assert policy.subtask == ("Apple", "PickupObject") and policy.held is None
    d = policy.decide(after, world)
    assert d is None or d.action != "PickupObject"        # not from that place again


def test_a_pickup_that_took_the_target_out_of_view_is_done():
    policy, frame = cabinet_in_view([("Apple", "PickupObject"), ("Microwave", "PutObject")], 1.0, stable_ids=False)
    frame.labels = {5: "Apple"}
    world = view((-2.0, -2.0), shape=(80, 80))
    pick = policy.decide(frame, world)
    policy.feedback(pick, R.OK, frame, world)
    assert policy.subtask == ("Apple", "PickupObject")      # not before the next view
    after = dataclasses.replace(frame, instances=np.zeros_like(frame.instances), labels={})
    policy.decide(after, world)                              # (an empty map: no microwave found)
    assert policy.k == 1 and policy.held == (None, "Apple") and "Microwave" in policy.reason


def test_the_policy_is_told_result_codes_only():
    # what the simulator says for people names the class it acted on; the policy's feedback
    # takes the code and nothing else, and a string is no code
    import inspect
    from prompter_controller import policy as P
    assert list(inspect.signature(Policy.feedback).parameters) == ["self", "decision", "code", "frame", "world"]
    assert not hasattr(P, "ACTED_ON") and not hasattr(P, "acted_on")
    pol, frame = cabinet_in_view([("Cabinet", "OpenObject")], 1.0)
    d = pol.decide(frame, view((-2.0, -2.0), shape=(80, 80)))
    with pytest.raises(ValueError):
        pol.feedback(d, "opened Cabinet", frame, view((-2.0, -2.0), shape=(80, 80)))


@pytest.mark.parametrize("same_word", [True, False])
def test_no_knife_anywhere_sends_the_robot_to_the_butter_knife_on_the_map(same_word):
    # "Rinse the knife and put it in a drawer": the parser says Knife, the kitchen has only a
    # butter knife. With the search exhausted, the rest of the plan asks for the butter knife,
    # which the map holds, and the robot walks to it.
    policy, frame = cabinet_in_view([("Knife", "PickupObject"), ("Drawer", "PutObject")], 1.0)
    policy.p.same_word = same_word
    frame.labels, frame.instances = {}, np.zeros_like(frame.instances)
    world = view((-2.0, -2.0), shape=(80, 80))
    world.layers["ButterKnife"] = np.zeros((80, 80), np.float32)
    world.layers["ButterKnife"][40, 60] = 1.0                # 1 m ahead of the robot
    d = policy.decide(frame, world)
    if same_word:
        assert policy.subtasks == [("ButterKnife", "PickupObject"), ("Drawer", "PutObject")]
        assert d.action != "Stop" and d.planner == "map_lookup"
    else:
        assert d.action == "Stop" and policy.reason == "searched everywhere for Knife"


def test_a_depth_camera_s_holes_leave_the_target_placed_by_the_pixels_with_a_return():
    # a depth sensor gives no return on part of the target (NaN, REP-118): its points, its range
    # and the ray memory's range come from the rest, never NaN
    policy, frame = cabinet_in_view([("Cabinet", "OpenObject")], 1.0, stable_ids=False)
    frame.depth[100:200, 100:150] = np.nan
    mask = frame.instances == 5
    pts = policy._points(frame, mask)
    assert len(pts) == 100 * 50 and np.isfinite(pts).all()
    sight = policy._sight(frame, mask)
    assert sight is not None and np.isfinite(sight.range)
    frame.depth[mask] = np.nan                      # no return at all: no range to remember
    assert policy._sight(frame, mask) is None
