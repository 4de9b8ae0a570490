"""The real sim_bridge, vision (gt) and semantic_map nodes in-process over DDS."""
import numpy as np
import pytest
from helpers import call, wait_for
from builtin_interfaces.msg import Time as TimeMsg
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid
from prompter_interfaces.msg import InstanceLabels, SemanticMap
from prompter_interfaces.srv import ExecuteAction, ResetEpisode
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image
from std_msgs.msg import Header
from std_srvs.srv import Trigger

from prompter_common.ros.conversions import to_image
from prompter_common.ros.node_support import FRAMES, LATCHED
from prompter_common.vocabulary import RECEPTACLES
from prompter_mapping.semantic_map_node import SemanticMapNode
from prompter_perception.vision_node import VisionNode
from prompter_sim_bridge.sim_bridge_node import SimBridgeNode

pytestmark = pytest.mark.graph
EPISODE = "procedural/Kitchen/0"


def test_map_of_a_frame_arrives_with_its_stamp(graph, tmp_path):
    graph.add(SimBridgeNode)
    graph.add(VisionNode)
    mapper = graph.add(SemanticMapNode, parameter_overrides=[Parameter("png_path", value=str(tmp_path / "m.png"))])
    # where save_png writes is the launcher's choice, not any participant's on the domain
    moved = mapper.set_parameters([Parameter("png_path", value=str(tmp_path / "elsewhere.png"))])[0]
    assert not moved.successful and mapper.get_parameter("png_path").value == str(tmp_path / "m.png")
    client = graph.client_node()
    maps, depth_stamps, obstacles = [], [], []
    client.create_subscription(SemanticMap, "semantic_map", maps.append, LATCHED)
    client.create_subscription(OccupancyGrid, "semantic_map/obstacles", obstacles.append, LATCHED)
    client.create_subscription(Image, "perception/depth/image_raw", lambda m: depth_stamps.append(m.header.stamp),
                               FRAMES)
    reset = client.create_client(ResetEpisode, "sim/reset_episode")
    act = client.create_client(ExecuteAction, "sim/execute_action")
    assert call(client.create_client(Trigger, "semantic_map/reset"), Trigger.Request()).success
    assert call(reset, ResetEpisode.Request(episode_id=EPISODE), timeout=30).success
    assert call(act, ExecuteAction.Request(action="RotateLeft")).success
    wait_for(lambda: len(depth_stamps) >= 2, timeout=10)
    stamp = depth_stamps[-1]
    msg = wait_for(lambda: next((m for m in maps if m.header.stamp == stamp), None), timeout=10)
    assert msg.header.frame_id == "map"
    layers = dict(zip(msg.layer_names, msg.layers))
    assert {"obstacles", "explored"} <= set(layers)
    assert set(layers) & set(RECEPTACLES), msg.layer_names
    obst = np.asarray(layers["obstacles"].data, np.int8)
    assert (obst == 100).any() and (obst == 0).any()
    shapes = {(g.info.width, g.info.height, g.info.origin.position.x) for g in msg.layers}
    assert len(shapes) == 1  # one consistent snapshot
    assert len(obst) == layers["obstacles"].info.width * layers["obstacles"].info.height
    wait_for(lambda: obstacles and obstacles[-1].header.stamp == stamp, timeout=10)
    assert mapper.frames == 2

    # a broken frame (depth of the wrong size) is dropped with a warning and the node carries on
    head = Header(stamp=TimeMsg(sec=stamp.sec + 1000, nanosec=stamp.nanosec), frame_id="map")
    pubs = [client.create_publisher(kind, topic, FRAMES) for topic, kind in [
        ("perception/depth/image_raw", Image), ("perception/instances/image_raw", Image),
        ("perception/instances/labels", InstanceLabels), ("camera/pose", PoseStamped)]]
    wait_for(lambda: all(p.get_subscription_count() >= 1 for p in pubs), timeout=10)
    for p, m in zip(pubs, [to_image(np.ones((10, 10), np.float32), "32FC1", head),
                           to_image(np.zeros((10, 10), np.int32), "32SC1", head),
                           InstanceLabels(header=head), PoseStamped(header=head)]):
        p.publish(m)
    wait_for(lambda: mapper.dropped == 1, timeout=10)
    assert call(act, ExecuteAction.Request(action="RotateLeft")).success
    wait_for(lambda: mapper.frames == 3, timeout=10)

    saved = call(client.create_client(Trigger, "semantic_map/save_png"), Trigger.Request(), timeout=30)
    assert saved.success, saved.message
    assert (tmp_path / "m.png").stat().st_size > 5000
