"""The real sim_bridge and vision nodes over DDS: noisy vision degrades each frame, stamps kept."""
import numpy as np
import pytest
from helpers import call, wait_for
from prompter_interfaces.msg import InstanceLabels
from prompter_interfaces.srv import ExecuteAction, ResetEpisode
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image

from prompter_common.ros.conversions import from_image
from prompter_common.ros.node_support import FRAMES
from prompter_perception.vision_node import VisionNode
from prompter_sim_bridge.sim_bridge_node import SimBridgeNode

pytestmark = pytest.mark.graph


def _frames_by_stamp(graph, mode_parameters, episode_id, n_frames, timeout, sim_parameters=()):
    """Sim and vision nodes up; reset, turn three times; the frames of which the simulator's depth
    and all three perception outputs arrived, keyed by stamp."""
    graph.add(SimBridgeNode, parameter_overrides=list(sim_parameters))
    graph.add(VisionNode, parameter_overrides=mode_parameters)
    client = graph.client_node()
    got = {"camera": {}, "perception": {}, "labels": {}, "perception_inst": {}}
    stamp = lambda m: (m.header.stamp.sec, m.header.stamp.nanosec)   # noqa: E731
    for topic, kind, key in [("camera/depth/image_raw", Image, "camera"),
                             ("perception/depth/image_raw", Image, "perception"),
                             ("perception/instances/image_raw", Image, "perception_inst"),
                             ("perception/instances/labels", InstanceLabels, "labels")]:
        client.create_subscription(kind, topic, lambda m, key=key: got[key].__setitem__(stamp(m), m), FRAMES)
    reset = client.create_client(ResetEpisode, "sim/reset_episode")
    act = client.create_client(ExecuteAction, "sim/execute_action")
    assert call(reset, ResetEpisode.Request(episode_id=episode_id), timeout=30).success
    for _ in range(3):
        assert call(act, ExecuteAction.Request(action="RotateLeft")).success
    both = lambda: [s for s in got["perception"] if all(s in got[k] for k in got)]  # noqa: E731
    wait_for(lambda: len(both()) >= n_frames, timeout=timeout)
    return got, both()


def test_noisy_vision_degrades_each_frame_and_keeps_its_stamp(graph):
    got, stamps = _frames_by_stamp(graph, [Parameter("mode", value="noisy"), Parameter("noise_strength", value=1.0)],
                                   "procedural/Kitchen/0", 2, 15)
    for s in stamps:
        truth = from_image(got["camera"][s], "32FC1")
        noisy = from_image(got["perception"][s], "32FC1")
        valid = truth > 0
        assert noisy.shape == truth.shape and np.abs(noisy - truth)[valid].mean() > 1e-3
        ids = set(np.unique(from_image(got["perception_inst"][s], "32SC1")).tolist()) - {0}
        assert ids == {lab.id for lab in got["labels"][s].labels}      # labels and image agree


def test_learned_vision_sees_the_rgb_frame_alone_and_keeps_its_stamp(graph):
    """vision:=learned: depth, instances and labels from camera/color/image_raw, as a robot without
    a depth camera or an oracle has; the simulator's depth is there only to compare with."""
    got, stamps = _frames_by_stamp(graph, [Parameter("mode", value="learned")], "procedural/Kitchen/100001", 3, 30)
    for s in stamps:
        truth = from_image(got["camera"][s], "32FC1")
        seen = from_image(got["perception"][s], "32FC1")
        assert seen.shape == truth.shape
        assert np.median(np.abs(seen - truth) / truth) < 0.25       # metric depth from RGB alone
        ids = set(np.unique(from_image(got["perception_inst"][s], "32SC1")).tolist()) - {0}
        assert ids == {lab.id for lab in got["labels"][s].labels}
    assert any(len(got["labels"][s].labels) for s in stamps)


@pytest.mark.parametrize("mode", ["learned", "gt"])
def test_rgbd_vision_reads_depth_from_the_depth_camera(graph, mode):
    """depth:=sensor: perception's depth is the depth camera's reading wherever it has a return
    (noisy, unlike the simulator's), and with learned segmentation the network fills its holes;
    with gt segmentation the holes stay NaN (REP-118's no return)."""
    got, stamps = _frames_by_stamp(graph, [Parameter("mode", value=mode), Parameter("depth", value="sensor")],
                                   "procedural/Kitchen/100001", 2, 30, [Parameter("depth_sensor", value="on")])
    for s in stamps:
        truth = from_image(got["camera"][s], "32FC1")
        seen = from_image(got["perception"][s], "32FC1")
        returns = np.isfinite(seen) if mode == "gt" else np.ones(seen.shape, bool)
        assert returns.mean() > 0.5
        err = np.abs(seen - truth)[returns] / truth[returns]
        assert np.median(err) < 0.02 and err.max() > 1e-4      # the sensor's few mm, not the truth
        assert np.isfinite(seen).all() == (mode == "learned")
