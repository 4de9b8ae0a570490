"""One short procedural episode through all six nodes, each its own process, over DDS."""
import os
import threading

import pytest
import rclpy

from prompter_common.launch import Graph, node_parameters, parse_sets
from prompter_common.ros.node_support import QueueOnceExecutor
from prompter_eval.run_episode import episode_line, run_episode

pytestmark = [pytest.mark.graph, pytest.mark.slow]


@pytest.mark.timeout(300)
# #3 searches for its soap bar (not in view at the start), so search=llm must ask the service
@pytest.mark.parametrize("search, episode", [("uniform", "procedural/room/pick_and_place_simple/1"),
                                             ("llm", "procedural/room/pick_and_place_simple/3")])
def test_short_episode_succeeds_through_the_whole_graph(ros_context, tmp_path, search, episode):
    picture = tmp_path / "map.png"
    # llm: the service answers from its shipped warm cache (test_graph_collocation runs the model
    # itself over DDS; here it would only add a minute of model time)
    params = node_parameters(None, parse_sets([f"search={search}"]),
                             {"sim_bridge": {"scenes": "procedural"}, "semantic_map": {"png_path": str(picture)},
                              "collocation": {"cache_dir": str(tmp_path / "collocation_cache")}})
    graph = Graph(params, domain_id=int(os.environ["ROS_DOMAIN_ID"]), log_dir=str(tmp_path)).start()
    node = rclpy.create_node("episode_client", context=ros_context)
    executor = QueueOnceExecutor(num_threads=2, context=ros_context)
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        graph.wait_up(node, timeout=90)
        record = run_episode(node, episode, picture=str(picture))
        assert record["success"], (record, (tmp_path / "controller.log").read_text()[-2000:])
        assert record["conditions_met"] == record["conditions_total"] == 1
        # a search may take a detour the expert, who knows where things are, never takes
        assert 0 < record["steps"] <= (3 if search == "uniform" else 5) * record["expert_steps"]
        assert episode_line(record).startswith(f"episode {episode}: success 1 gc 1/1")
        assert picture.read_bytes()[:4] == b"\x89PNG"
        assert graph.dead() is None
        # the controller's search asked llm/collocation exactly when it was told to
        asked = "llm/collocation: " in (tmp_path / "controller.log").read_text()
        assert asked == (search == "llm")
    finally:
        executor.shutdown()
        node.destroy_node()
        graph.stop()
    for name, proc in graph.procs.items():
        assert proc.returncode == 0, f"{name} exited with {proc.returncode}"
