"""The llm/collocation service over DDS, backed by the real model: bad requests get an error
response, a name outside the vocabulary is answered, a cached query says so; a node stopped
mid-query exits at once."""
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from helpers import call
from prompter_interfaces.srv import GetCollocation
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from prompter_common.ros.node_support import GRACE_S
from prompter_common.vocabulary import PICKUPABLE, RECEPTACLES
from prompter_llm.collocation_node import CollocationNode

pytestmark = [pytest.mark.graph, pytest.mark.slow]


def test_the_service_answers_new_names_refuses_bad_ones_and_caches(graph, tmp_path):
    graph.add(CollocationNode, parameter_overrides=[
        Parameter("prompt", value="paper"), Parameter("shuffles", value=2), Parameter("contexts", value=3),
        Parameter("cache_dir", value=str(tmp_path))])
    client = graph.client_node().create_client(GetCollocation, "llm/collocation")
    ask = lambda t, l: call(client, GetCollocation.Request(targets=t, landmarks=l), timeout=120)  # noqa: E731
    for targets, landmarks, why in ([], ["Fridge"], "non-empty"), (["x" * 500], ["Fridge"], "characters"), \
                                   (["Apple\x07"], ["Fridge"], "non-printable"):
        r = ask(targets, landmarks)
        assert not r.success and why in r.message
    lms = ["Fridge", "SinkBasin", "Bed"]
    r = ask(["ToyRobot", "Egg"], lms)          # a toy robot is no ALFRED class: still answered
    assert r.success and not r.from_cache and r.model.startswith("SmolLM2"), r.message
    p = np.array(r.probabilities).reshape(2, 3)
    assert np.allclose(p.sum(axis=1), 1.0, atol=1e-5) and np.all(p > 0)
    again = ask(["Egg"], lms)
    assert again.success and again.from_cache and np.allclose(again.probabilities, p[1], atol=1e-6)


def test_a_node_stopped_in_the_middle_of_a_query_exits_at_once_and_cleanly(ros_context, tmp_path):
    # A benchmark or a user's Ctrl-C stops the graph while the model may be busy for minutes:
    # the node must not hold its process (and its ROS domain) until the query is done.
    params = tmp_path / "params.yaml"
    params.write_text(yaml.safe_dump({"/collocation": {"ros__parameters": {"cache_dir": str(tmp_path / "cache")}}}))
    proc = subprocess.Popen([str(Path(sys.prefix) / "bin" / "collocation"), "--ros-args", "--params-file", str(params)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    node = rclpy.create_node("stop_client", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        client = node.create_client(GetCollocation, "llm/collocation")
        deadline = time.monotonic() + 60
        while not client.service_is_ready() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.2)
        assert client.service_is_ready(), "collocation service did not come up"
        # every pickupable class against every receptacle, eleven statements: minutes of model work
        future = client.call_async(GetCollocation.Request(targets=list(PICKUPABLE), landmarks=list(RECEPTACLES)))
        end = time.monotonic() + 4
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.2)
        assert not future.done(), "the query finished before the stop: nothing was in flight"
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=GRACE_S + 10)
    finally:
        if proc.poll() is None:
            proc.kill()
        executor.shutdown()
        node.destroy_node()
    assert proc.returncode == 0, out[-2000:]
