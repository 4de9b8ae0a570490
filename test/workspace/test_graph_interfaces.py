"""Real nodes in-process, talking over DDS through the project's own interfaces."""
import numpy as np
import pytest
from helpers import call, wait_for
from prompter_interfaces.action import FollowInstruction
from prompter_interfaces.msg import ControllerStatus, InstanceLabel, InstanceLabels
from prompter_interfaces.srv import GetCollocation
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image

from prompter_common import vocabulary as V
from prompter_common.ros.conversions import from_image, to_image
from prompter_common.ros.node_support import FRAMES, LATCHED, LockedActionClient
from prompter_controller.controller_node import ControllerNode
from prompter_llm.collocation_node import CollocationNode
from prompter_perception.vision_node import VisionNode

pytestmark = pytest.mark.graph


def test_vision_gt_passes_depth_instances_and_labels_through(graph):
    graph.add(VisionNode)
    client = graph.client_node()
    got = {}
    for topic, kind in [("perception/depth/image_raw", Image), ("perception/instances/image_raw", Image),
                        ("perception/instances/labels", InstanceLabels)]:
        client.create_subscription(kind, topic, lambda m, t=topic: got.__setitem__(t, m), FRAMES)
    pubs = {t: client.create_publisher(k, t, FRAMES) for t, k in [
        ("camera/depth/image_raw", Image), ("camera/instances/image_raw", Image),
        ("camera/instances/labels", InstanceLabels)]}
    # the camera's size (the profile's 300x300): an image of another is dropped as malformed
    depth = np.linspace(0.5, 4.0, 300 * 300, dtype=np.float32).reshape(300, 300)
    inst = np.arange(300 * 300, dtype=np.int32).reshape(300, 300)
    labels = InstanceLabels(labels=[InstanceLabel(id=3, class_name="Apple", score=1.0)])
    wait_for(lambda: all(p.get_subscription_count() for p in pubs.values()))
    pubs["camera/depth/image_raw"].publish(to_image(depth, "32FC1"))
    pubs["camera/instances/image_raw"].publish(to_image(inst, "32SC1"))
    pubs["camera/instances/labels"].publish(labels)
    wait_for(lambda: len(got) == 3)
    np.testing.assert_array_equal(from_image(got["perception/depth/image_raw"], "32FC1"), depth)
    np.testing.assert_array_equal(from_image(got["perception/instances/image_raw"], "32SC1"), inst)
    assert got["perception/instances/labels"].labels[0].class_name == "Apple"


@pytest.mark.parametrize("targets,landmarks,why", [
    ([], ["Fridge"], "non-empty"),
    (["x" * 500], ["Fridge"], "characters"),
    (["Apple\x07"], ["Fridge"], "non-printable"),
    # each new name costs the model a minute: these would hold it for hours, not be refused
    (["Apple"], ["Fridge", "Fridge"], "listed twice"),
    ([f"Thing{i}" for i in range(300)], ["Fridge"], "at most 200 targets"),
])
def test_collocation_rejects_bad_requests_and_keeps_serving(graph, targets, landmarks, why):
    graph.add(CollocationNode)
    client = graph.client_node().create_client(GetCollocation, "llm/collocation")
    response = call(client, GetCollocation.Request(targets=targets, landmarks=landmarks))
    assert not response.success and why in response.message
    # still serving: a query the shipped cache answers without loading the model
    again = call(client, GetCollocation.Request(targets=["Apple"], landmarks=list(V.LANDMARKS)))
    assert again.success and again.from_cache and len(again.probabilities) == len(V.LANDMARKS)


def test_controller_reports_why_it_gives_up_when_language_is_down(graph):
    graph.add(ControllerNode, parameter_overrides=[Parameter("service_timeout", value=0.5)])
    client = graph.client_node()
    statuses = []
    client.create_subscription(ControllerStatus, "controller/status", statuses.append, LATCHED)
    action = LockedActionClient(client, FollowInstruction, "follow_instruction")
    assert action.wait_for_server(timeout_sec=10)
    handle = result_of(action.send_goal_async(FollowInstruction.Goal(instruction="put an apple in the fridge")))
    result = result_of(handle.get_result_async(), timeout=15).result
    assert not result.success and "language/parse" in result.reason
    wait_for(lambda: statuses and statuses[-1].state == "gave_up")


def result_of(future, timeout=10.0):
    wait_for(future.done, timeout)
    return future.result()
