"""The real sim_bridge and language nodes in-process: reset, act, evaluate and parse over DDS."""
import math

import numpy as np
import pytest
from helpers import call, wait_for
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid
from rclpy.parameter import Parameter
from prompter_interfaces.msg import InstanceLabels, SemanticMap, SimStatus
from prompter_interfaces.srv import EvaluateEpisode, ExecuteAction, GetCollocation, ParseInstruction, ResetEpisode
from sensor_msgs.msg import CameraInfo, Image
from std_srvs.srv import Trigger

from prompter_common.camera import quaternion_to_yaw
from prompter_common.ros.conversions import from_image, to_image
from prompter_common.ros.node_support import FRAMES, LATCHED
from prompter_common.vocabulary import COLLOCATION_LISTS
from prompter_perception.language_node import LanguageNode
from prompter_sim_bridge.sim_bridge_node import SimBridgeNode

pytestmark = pytest.mark.graph
EPISODE = "procedural/Kitchen/0"


@pytest.fixture
def sim(graph):
    graph.add(SimBridgeNode)
    graph.add(LanguageNode, parameter_overrides=[Parameter("mode", value="oracle")])
    client = graph.client_node()
    seen = {}
    topics = [("camera/color/image_raw", Image, FRAMES), ("camera/depth/image_raw", Image, FRAMES),
              ("camera/instances/image_raw", Image, FRAMES), ("camera/instances/labels", InstanceLabels, FRAMES),
              ("agent/pose", PoseStamped, FRAMES), ("camera/pose", PoseStamped, FRAMES),
              ("camera/camera_info", CameraInfo, LATCHED), ("sim/status", SimStatus, LATCHED),
              ("camera/color/camera_info", CameraInfo, FRAMES), ("camera/depth/camera_info", CameraInfo, FRAMES)]
    for topic, kind, qos in topics:
        client.create_subscription(kind, topic, lambda m, t=topic: seen.__setitem__(t, m), qos)
    services = {name: client.create_client(kind, name) for name, kind in [
        ("sim/reset_episode", ResetEpisode), ("sim/execute_action", ExecuteAction),
        ("sim/evaluate_episode", EvaluateEpisode), ("language/parse", ParseInstruction),
        ("sim/oracle_collocation", GetCollocation)]}
    return client, seen, services


def test_reset_publishes_one_consistent_observation(sim):
    client, seen, srv = sim
    r = call(srv["sim/reset_episode"], ResetEpisode.Request(episode_id=EPISODE), timeout=30)
    assert r.success, r.message
    wait_for(lambda: len(seen) == 10, timeout=10)
    rgb = from_image(seen["camera/color/image_raw"], "rgb8", (300, 300))
    depth = from_image(seen["camera/depth/image_raw"], "32FC1", (300, 300))
    inst = from_image(seen["camera/instances/image_raw"], "32SC1", (300, 300))
    assert rgb.std() > 0 and np.isfinite(depth).all() and (depth > 0).all()
    labelled = {lab.id for lab in seen["camera/instances/labels"].labels}
    assert set(np.unique(inst)) - {0} == labelled
    stamps = {seen[t].header.stamp.nanosec for t in ("camera/color/image_raw", "camera/depth/image_raw",
                                                      "camera/instances/image_raw", "camera/pose")}
    assert len(stamps) == 1  # one observation, one stamp
    info = seen["camera/camera_info"]
    assert info.k[0] == pytest.approx(150 / math.tan(math.radians(30)))
    assert seen["camera/camera_info"].header.frame_id == seen["camera/color/image_raw"].header.frame_id
    for stream in ("camera/color", "camera/depth"):       # beside each image, under its stamp
        beside, image = seen[f"{stream}/camera_info"], seen[f"{stream}/image_raw"]
        assert beside.header == image.header and list(beside.k) == list(info.k)
        assert (beside.width, beside.height) == (image.width, image.height)


def test_actions_move_the_robot_and_bad_requests_get_reasons(sim):
    client, seen, srv = sim
    assert call(srv["sim/reset_episode"], ResetEpisode.Request(episode_id=EPISODE), timeout=30).success
    wait_for(lambda: "agent/pose" in seen)
    yaw0 = quaternion_to_yaw(_q(seen["agent/pose"]))
    seen.pop("agent/pose")
    r = call(srv["sim/execute_action"], ExecuteAction.Request(action="RotateLeft"))
    assert r.success and r.steps == 1
    yaw1 = quaternion_to_yaw(_q(wait_for(lambda: seen.get("agent/pose"))))
    assert math.remainder(yaw1 - yaw0, 2 * math.pi) == pytest.approx(math.pi / 2, abs=1e-6)

    bad = call(srv["sim/execute_action"], ExecuteAction.Request(action="Fly"))
    assert not bad.success and "unknown action" in bad.message
    small = to_image(np.ones((10, 10), np.uint8), "mono8")
    bad = call(srv["sim/execute_action"], ExecuteAction.Request(action="PickupObject", mask=small))
    assert not bad.success and "expected 300x300" in bad.message
    bad = call(srv["sim/reset_episode"], ResetEpisode.Request(episode_id="procedural/Garage/1"))
    assert not bad.success and "unknown episode id" in bad.message
    e = call(srv["sim/evaluate_episode"], EvaluateEpisode.Request())
    assert e.success and e.episode_id == EPISODE and e.steps >= 1
    assert wait_for(lambda: seen.get("sim/status")).episode_id == EPISODE


def test_actions_before_any_episode_and_masks_of_the_wrong_encoding_are_refused(sim):
    client, seen, srv = sim
    early = call(srv["sim/execute_action"], ExecuteAction.Request(action="MoveAhead"), timeout=20)
    assert not early.success and "no episode loaded" in early.message
    early = call(srv["sim/evaluate_episode"], EvaluateEpisode.Request())
    assert not early.success and "no episode loaded" in early.message
    r = call(srv["sim/reset_episode"], ResetEpisode.Request(episode_id=EPISODE), timeout=30)
    assert r.success and (r.stamp.sec, r.stamp.nanosec) != (0, 0)
    colour = to_image(np.zeros((300, 300, 3), np.uint8), "rgb8")
    bad = call(srv["sim/execute_action"], ExecuteAction.Request(action="OpenObject", mask=colour))
    assert not bad.success and "expected mono8" in bad.message
    ok = call(srv["sim/execute_action"], ExecuteAction.Request(action="RotateRight"))
    assert ok.success  # still serving
    wait_for(lambda: seen.get("camera/depth/image_raw"))
    wait_for(lambda: seen["camera/depth/image_raw"].header.stamp == ok.stamp)
    # the current observation again, without acting: a late or lossy subscriber's way in
    again = call(client.create_client(Trigger, "sim/publish_observation"), Trigger.Request())
    sec, nsec = (int(v) for v in again.message.split("."))
    wait_for(lambda: (seen["camera/depth/image_raw"].header.stamp.sec,
                      seen["camera/depth/image_raw"].header.stamp.nanosec) == (sec, nsec))
    assert call(srv["sim/evaluate_episode"], EvaluateEpisode.Request()).steps == 1  # not an action


def test_oracle_parse_reads_ground_truth_through_evaluate(sim):
    client, seen, srv = sim
    before = call(srv["language/parse"], ParseInstruction.Request(instruction="put the apple away"), timeout=20)
    assert not before.success and "no episode loaded" in before.message
    assert call(srv["sim/reset_episode"], ResetEpisode.Request(episode_id=EPISODE), timeout=30).success
    other = call(srv["language/parse"], ParseInstruction.Request(instruction="x", episode_id="procedural/Kitchen/9"))
    assert not other.success and "has 'procedural/Kitchen/0' loaded" in other.message


def test_learned_parse_reads_the_instruction_text(graph):
    graph.add(LanguageNode)                       # mode learned is the default
    client = graph.client_node()
    parse = client.create_client(ParseInstruction, "language/parse")
    r = call(parse, ParseInstruction.Request(instruction="Put a chilled apple on the counter."), timeout=30)
    assert r.success, r.message
    p = r.plan
    assert (p.task_type, p.object_target, p.parent_target) == ("pick_cool_then_place_in_recep", "Apple", "CounterTop")
    assert [(s.object_class, s.action) for s in p.subtasks][:2] == [("Apple", "PickupObject"), ("Fridge", "OpenObject")]
    assert 0.5 < p.confidence <= 1.0 and not p.error
    empty = call(parse, ParseInstruction.Request(instruction="  "), timeout=30)
    assert not empty.success and "empty" in empty.plan.error


def test_semantic_map_message_carries_named_layers(graph):
    node = graph.client_node()
    got = []
    node.create_subscription(SemanticMap, "semantic_map", got.append, LATCHED)
    pub = node.create_publisher(SemanticMap, "semantic_map", LATCHED)
    grid = OccupancyGrid()
    grid.info.width, grid.info.height, grid.info.resolution = 3, 2, 0.05
    grid.data = [0, 100, -1, 50, 0, 0]
    pub.publish(SemanticMap(layer_names=["obstacles", "Fridge"], layers=[grid, grid]))
    msg = wait_for(lambda: got and got[0])
    assert msg.layer_names == ["obstacles", "Fridge"] and list(msg.layers[1].data) == [0, 100, -1, 50, 0, 0]


def _q(pose):
    o = pose.pose.orientation
    return (o.x, o.y, o.z, o.w)


def test_tf_places_the_camera_where_the_images_were_taken(graph):
    """/tf (map -> odom -> base_link -> camera_link) and /tf_static (-> optical frame), under the
    observation's stamp, compose to camera/pose; odom starts at the start pose and moves with it."""
    from nav_msgs.msg import Odometry
    from tf2_msgs.msg import TFMessage

    from prompter_common.camera import quaternion_to_rotation
    from prompter_common.ros.node_support import TF, TF_STATIC
    graph.add(SimBridgeNode)
    client = graph.client_node()
    seen = {"/tf": []}
    client.create_subscription(TFMessage, "/tf", seen["/tf"].append, TF)
    client.create_subscription(TFMessage, "/tf_static", lambda m: seen.__setitem__("/tf_static", m), TF_STATIC)
    client.create_subscription(Odometry, "odom", lambda m: seen.__setitem__("odom", m), FRAMES)
    client.create_subscription(PoseStamped, "camera/pose", lambda m: seen.__setitem__("camera/pose", m), FRAMES)
    reset = client.create_client(ResetEpisode, "sim/reset_episode")
    act = client.create_client(ExecuteAction, "sim/execute_action")
    assert call(reset, ResetEpisode.Request(episode_id=EPISODE), timeout=30).success
    for action in ("RotateLeft", "MoveAhead", "LookDown"):
        r = call(act, ExecuteAction.Request(action=action))
        assert r.success, r.message
    wait_for(lambda: "/tf_static" in seen and "odom" in seen and len(seen["/tf"]) >= 4)
    wait_for(lambda: seen["camera/pose"].header.stamp == r.stamp and seen["odom"].header.stamp == r.stamp)
    last = seen["/tf"][-1].transforms
    assert all(t.header.stamp == r.stamp for t in last)
    chain = list(last) + list(seen["/tf_static"].transforms)
    assert [(t.header.frame_id, t.child_frame_id) for t in chain] == [
        ("map", "odom"), ("odom", "base_link"), ("base_link", "camera_link"),
        ("camera_link", "camera_color_optical_frame")]
    rot, pos = np.eye(3), np.zeros(3)
    for t in chain:
        tr, q = t.transform.translation, t.transform.rotation
        pos = pos + rot @ np.array([tr.x, tr.y, tr.z])
        rot = rot @ quaternion_to_rotation((q.x, q.y, q.z, q.w))
    cam = seen["camera/pose"].pose
    np.testing.assert_allclose(pos, [cam.position.x, cam.position.y, cam.position.z], atol=1e-6)
    o = cam.orientation
    np.testing.assert_allclose(rot, quaternion_to_rotation((o.x, o.y, o.z, o.w)), atol=1e-6)
    # odometry: the start is odom's origin; the base moved one step, after a quarter turn left
    first = seen["/tf"][0].transforms[1].transform.translation
    assert (first.x, first.y) == pytest.approx((0.0, 0.0))
    odom = seen["odom"].pose.pose
    assert seen["odom"].child_frame_id == "base_link"
    assert math.hypot(odom.position.x, odom.position.y) == pytest.approx(0.25, abs=1e-6)
    assert quaternion_to_yaw(_q(seen["odom"].pose)) == pytest.approx(math.pi / 2, abs=1e-6)


def test_the_oracle_collocation_answers_from_the_scene_and_refuses_unknown_names(sim):
    client, seen, srv = sim
    ask = lambda t, l: call(srv["sim/oracle_collocation"], GetCollocation.Request(targets=t, landmarks=l))  # noqa: E731
    before = ask(["Apple"], ["Fridge"])
    assert not before.success and "no episode" in before.message
    assert call(srv["sim/reset_episode"], ResetEpisode.Request(episode_id="procedural/room/pick_and_place_simple/0"),
                timeout=30).success
    goal = call(srv["sim/evaluate_episode"], EvaluateEpisode.Request()).ground_truth
    landmarks = list(COLLOCATION_LISTS["receptacles"])
    r = ask([goal.object_target], landmarks)
    assert r.success and r.model == "oracle", r.message
    row = np.array(r.probabilities)
    assert row.shape == (len(landmarks),) and row.sum() == pytest.approx(1.0, abs=1e-5)
    assert row.max() > 100 * row.min()                         # on what holds it, next to nothing elsewhere
    bad = ask(["Appel"], landmarks)
    assert not bad.success and "Apple" in bad.message          # the closest known name
