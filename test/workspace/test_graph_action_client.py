"""The runner's action client keeps every answer, even one that comes back before the client
has filed its request (ros2/rclpy#1123: the benchmark lost 4 goals in 200 episodes so)."""
import threading
import time

import pytest
from helpers import wait_for
from prompter_interfaces.action import FollowInstruction
from rclpy.action import ActionClient, ActionServer

from prompter_common.ros.node_support import LockedActionClient

pytestmark = pytest.mark.graph


class SlowFiling:
    """The rcl handle, but a goal request is filed only after the answer has had time to come:
    the window rclpy leaves open, widened from microseconds to a second."""

    def __init__(self, handle):
        self._handle = handle
        self.sent = threading.Event()

    def __getattr__(self, name):
        return getattr(self._handle, name)

    def __enter__(self):
        return self._handle.__enter__()

    def __exit__(self, *exc):
        return self._handle.__exit__(*exc)

    def send_goal_request(self, request):
        sequence = self._handle.send_goal_request(request)
        self.sent.set()
        time.sleep(1.0)
        return sequence


def _serve(graph):
    def execute(goal_handle):
        goal_handle.succeed()
        return FollowInstruction.Result(success=True, reason="done")
    server_node = graph.client_node("fake_controller")
    return ActionServer(server_node, FollowInstruction, "follow_instruction", execute)


def _send(graph, kind, name):
    client = kind(graph.client_node(name), FollowInstruction, "follow_instruction")
    assert client.wait_for_server(timeout_sec=10)
    client._client_handle = slow = SlowFiling(client._client_handle)
    future = client.send_goal_async(FollowInstruction.Goal(instruction="put an apple in the fridge"))
    assert slow.sent.is_set()
    return client, future


def test_a_goal_answered_before_it_is_filed_still_gets_its_answer(graph):
    _serve(graph)
    _, future = _send(graph, LockedActionClient, "runner")
    wait_for(future.done, 10)
    handle = future.result()
    assert handle.accepted
    result = handle.get_result_async()
    wait_for(result.done, 10)
    assert result.result().result.reason == "done"


def test_rclpys_own_client_loses_that_answer(graph):
    """What the test above guards against; if this starts failing, rclpy has the fix."""
    _serve(graph)
    _, future = _send(graph, ActionClient, "plain_runner")
    time.sleep(3.0)
    assert not future.done()
