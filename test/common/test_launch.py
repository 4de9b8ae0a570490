"""Run-level switches: the same --set names on every command, mapped onto node parameters."""
import pytest

from prompter_common.launch import SwitchError, node_parameters, parse_sets


def test_switches_land_on_the_nodes_that_read_them(tmp_path):
    base = tmp_path / "p.yaml"
    base.write_text("/controller:\n  ros__parameters:\n    service_timeout: 3.0\n")
    sets = parse_sets(["search=random", "inflation_radius=0.10", "profile=tiago", "vision=gt",
                       "instructions=goal+steps"])
    data = node_parameters(str(base), sets, {"sim_bridge": {"scenes": "procedural"}})
    ctl = data["/controller"]["ros__parameters"]
    assert ctl == {"service_timeout": 3.0, "search": "random", "inflation_radius": 0.10}
    assert data["/**"]["ros__parameters"]["profile"] == "tiago"
    assert data["/vision"]["ros__parameters"]["mode"] == "gt"
    assert data["/sim_bridge"]["ros__parameters"]["scenes"] == "procedural"
    assert "instructions" not in str(data)  # read by the runner, not a node


def test_learned_vision_brings_the_controller_and_map_settings_it_needs_unless_they_are_set():
    data = node_parameters(None, parse_sets(["vision=learned"]))
    ctl = data["/controller"]["ros__parameters"]
    assert ctl == {"instance_ids": "per_frame", "reach_margin": 0.5, "triangulate": "on", "pieces_by_place": "on",
                   "put_alias": "on", "see_through": "on"}
    assert data["/semantic_map"]["ros__parameters"] == {"floor_height": 0.25, "floor_clearing": 1.0,
                                                         "obstacle_max_depth": 2.0}
    own = parse_sets(["reach_margin=0.2", "vision=learned"])
    assert own["reach_margin"] == "0.2" and own["instance_ids"] == "per_frame"
    assert "reach_margin" not in parse_sets(["vision=gt"])


@pytest.mark.parametrize("item,why", [
    ("search", "expected key=value"), ("speed=3", "unknown switch"), ("search=greedy", "expected one of"),
    ("inflation_radius=-1", "metres from 0 to 10"), ("inflation_radius=wide", "metres from 0 to 10"),
    ("noise_strength=1.5", "from 0 to 1"), ("vision=stereo", "expected one of"),
    ("reach_margin=2", "metres from 0 to 1"), ("instance_ids=sometimes", "expected one of"),
    ("floor_height=2", "from 0 to 1"), ("floor_clearing=-1", "ratio from 0 to 100"), ("obstacle_max_depth=0", "0.1 to 20"),
    ("depth=learned", "needs vision=learned"), ("depth=lidar", "expected one of"),
])
def test_bad_switches_are_named(item, why):
    with pytest.raises(SwitchError, match=why):
        parse_sets([item])


def test_a_graph_with_learned_vision_waits_for_readers_of_the_rgb_frame_not_of_the_depth():
    # the simulator's depth has no reader when the network sees for the robot: waiting for one
    # kept such a graph from ever counting as up
    from prompter_common.launch import Graph
    gt = Graph(node_parameters(None, parse_sets(["vision=gt"]), {})).readers()
    learned = Graph(node_parameters(None, parse_sets(["vision=learned"]), {})).readers()
    assert gt["camera/depth/image_raw"] == 1 and "camera/color/image_raw" not in gt
    assert "camera/depth/image_raw" not in learned and learned["camera/color/image_raw"] == 1
    assert learned["camera/pose"] == gt["camera/pose"] + 1          # the vision node reads it too


def test_an_rgbd_graph_has_the_simulator_model_the_depth_camera_and_vision_read_it():
    from prompter_common.launch import Graph
    sets = parse_sets(["vision=learned", "depth=sensor"])
    assert sets["depth_sensor"] == "on" and sets["reach_margin"] == "0.5"
    data = node_parameters(None, sets)
    assert data["/sim_bridge"]["ros__parameters"] == {"depth_sensor": "on"}
    assert data["/vision"]["ros__parameters"] == {"mode": "learned", "depth": "sensor"}
    readers = Graph(data).readers()
    assert readers["camera/aligned_depth_to_color/image_raw"] == 1 and "camera/depth/image_raw" not in readers
    with pytest.raises(SwitchError, match="does not go with vision=noisy"):
        parse_sets(["vision=noisy", "depth=sensor"])
