"""A learned-vision episode over DDS with the controller in this process: its policy core is told
result codes, never the simulator's text (which names the class it acted on)."""
import dataclasses

import numpy as np
import pytest
from prompter_interfaces.msg import SimStatus
from rclpy.parameter import Parameter

from prompter_common.action_result import ActionResult
from prompter_common.launch import node_parameters, parse_sets
from prompter_common.ros.node_support import LATCHED
from prompter_common.profile import INTERACTION_ACTIONS
from prompter_controller.controller_node import ControllerNode
from prompter_controller.policy import Policy
from prompter_eval.run_episode import run_episode
from prompter_mapping.semantic_map_node import SemanticMapNode
from prompter_perception.language_node import LanguageNode
from prompter_perception.vision_node import VisionNode
from prompter_sim_bridge.sim_bridge_node import SimBridgeNode

pytestmark = [pytest.mark.graph, pytest.mark.slow]


def _overrides(params: dict, node: str):
    values = {**params.get("/**", {}).get("ros__parameters", {}),
              **params.get(f"/{node}", {}).get("ros__parameters", {})}
    return [Parameter(k, value=v) for k, v in values.items()]


@pytest.mark.timeout(300)
def test_a_learned_vision_episode_tells_the_policy_result_codes_only(graph, monkeypatch):
    told = []
    real = Policy.feedback

    def spy(self, decision, code, frame, world):
        told.append((decision.action, code, frame))
        return real(self, decision, code, frame, world)

    monkeypatch.setattr(Policy, "feedback", spy)
    params = node_parameters(None, parse_sets(["vision=learned", "language=oracle", "search=uniform"]),
                             {"sim_bridge": {"scenes": "procedural"}, "controller": {"max_steps": 60}})
    for factory, name in ((SimBridgeNode, "sim_bridge"), (LanguageNode, "language"), (VisionNode, "vision"),
                          (SemanticMapNode, "semantic_map"), (ControllerNode, "controller")):
        graph.add(factory, parameter_overrides=_overrides(params, name))
    client = graph.client_node()
    said = []       # what the simulator says for people, on its status topic
    client.create_subscription(SimStatus, "sim/status", lambda m: said.append(m.message), LATCHED)
    record = run_episode(client, "procedural/room/pick_and_place_simple/0", episode_timeout=240)

    assert told and record["steps"] == len(told)
    assert all(type(code) is ActionResult for _, code, _ in told)
    interactions = [(a, c) for a, c, _ in told if a in INTERACTION_ACTIONS]
    assert interactions, told                       # the episode got as far as acting on something
    named = [m for m in said if m.startswith(("picked up", "put ", "opened", "closed"))]
    assert named                                    # ... and the simulator named what it acted on
    for _, _, frame in told:                        # frames hold perception's arrays and labels only
        for f in dataclasses.fields(frame):
            value = getattr(frame, f.name)
            assert not isinstance(value, str), f.name
            if f.name == "labels":                  # per-frame ids of the network, with its classes
                assert all(isinstance(i, int) and isinstance(c, str) for i, c in value.items())
            elif f.name == "instances":
                assert value.dtype == np.int32
