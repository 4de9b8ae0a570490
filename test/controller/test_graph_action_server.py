"""follow_instruction as a robot's action server: one goal at a time, a cancel honoured within a
step (the result says "cancelled"), feedback every step; the six nodes each in its own process."""
import os
import threading

import pytest
import rclpy
from action_msgs.msg import GoalStatus
from helpers import wait_for
from prompter_interfaces.action import FollowInstruction
from prompter_interfaces.srv import ResetEpisode
from std_srvs.srv import Trigger

from prompter_common.launch import Graph, node_parameters, parse_sets
from prompter_common.ros.node_support import LockedActionClient, QueueOnceExecutor
from prompter_eval.run_episode import call

pytestmark = [pytest.mark.graph, pytest.mark.slow]

EPISODE = "procedural/room/pick_and_place_simple/0"


def _done(future, timeout=30.0):
    wait_for(future.done, timeout)
    return future.result()


@pytest.mark.timeout(240)
def test_one_goal_at_a_time_and_a_cancel_stops_it_within_a_step(ros_context, tmp_path):
    params = node_parameters(None, parse_sets(["language=oracle", "search=uniform"]),
                             {"sim_bridge": {"scenes": "procedural"},
                              "collocation": {"cache_dir": str(tmp_path / "collocation_cache")}})
    graph = Graph(params, domain_id=int(os.environ["ROS_DOMAIN_ID"]), log_dir=str(tmp_path)).start()
    client = rclpy.create_node("action_client", context=ros_context)
    executor = QueueOnceExecutor(num_threads=2, context=ros_context)
    executor.add_node(client)
    threading.Thread(target=executor.spin, daemon=True).start()
    action = LockedActionClient(client, FollowInstruction, "follow_instruction")
    try:
        graph.wait_up(client, timeout=90)
        _follow(client, action)
        assert graph.dead() is None
        assert "goal refused: still following" in (tmp_path / "controller.log").read_text()   # and why
    finally:
        executor.shutdown()
        action.destroy()        # destroy_node leaves it, and with it this participant, in the domain
        client.destroy_node()
        graph.stop()


def _follow(client, action):
    assert call(client, Trigger, "semantic_map/reset", Trigger.Request()).success
    reset = call(client, ResetEpisode, "sim/reset_episode", ResetEpisode.Request(episode_id=EPISODE), 120.0)
    assert reset.success, reset.message
    assert action.wait_for_server(timeout_sec=10)
    steps = []
    goal = FollowInstruction.Goal(instruction=reset.instruction, episode_id=EPISODE)
    first = _done(action.send_goal_async(goal, feedback_callback=lambda f: steps.append(f.feedback.step)))
    assert first.accepted
    wait_for(lambda: len(steps) >= 3, 60)
    assert steps[:3] == [0, 1, 2]                 # feedback before every action

    second = _done(action.send_goal_async(goal))
    assert not second.accepted                    # one robot, one instruction

    at_cancel = steps[-1]
    answer = _done(first.cancel_goal_async())
    assert [g.goal_id.uuid.tolist() for g in answer.goals_canceling] == [first.goal_id.uuid.tolist()]
    outcome = _done(first.get_result_async(), 30)
    assert outcome.status == GoalStatus.STATUS_CANCELED
    assert outcome.result.reason == "cancelled" and not outcome.result.success
    assert outcome.result.steps <= at_cancel + 2  # the action under way finishes, no other starts

    third = _done(action.send_goal_async(goal))   # free again once the first has ended
    assert third.accepted
    _done(third.cancel_goal_async())
    assert _done(third.get_result_async(), 30).status == GoalStatus.STATUS_CANCELED
