"""Fixtures for tests that talk over DDS: one domain per test process, a fresh rclpy
Context per test, executors that are shut down and joined in teardown; a scratch LLM cache."""
from __future__ import annotations

import atexit
import os
import shutil
import tempfile
import threading

import pytest


# Before rclpy loads: a domain of our own (parallel test runs and a user's graph never
# cross), discovery on this machine only, logs somewhere writable.
os.environ["ROS_DOMAIN_ID"] = str(os.environ.get("PROMPTER_TEST_DOMAIN") or 20 + os.getpid() % 80)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
_SCRATCH = []
if "ROS_LOG_DIR" not in os.environ:
    os.environ["ROS_LOG_DIR"] = tempfile.mkdtemp(prefix="prompter-ros-log-")
    _SCRATCH.append(os.environ["ROS_LOG_DIR"])
# scores a test computes go to a scratch cache, not the user's ~/.cache/prompter_llm (the
# shipped warm cache is still read: it lives in the package)
os.environ["PROMPTER_LLM_CACHE"] = tempfile.mkdtemp(prefix="prompter-llm-cache-")
_SCRATCH.append(os.environ["PROMPTER_LLM_CACHE"])
# and none of it outlives the run (each run left two directories in /tmp)
atexit.register(lambda: [shutil.rmtree(d, ignore_errors=True) for d in _SCRATCH])

import rclpy  # noqa: E402
from prompter_common.ros.node_support import QueueOnceExecutor  # noqa: E402


@pytest.fixture
def ros_context():
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    context.try_shutdown()


class Graph:
    """Nodes spinning in a background executor, all in one test's context."""

    def __init__(self, context):
        self.context = context
        self.executor = QueueOnceExecutor(num_threads=4, context=context)
        self.nodes = []
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        try:
            self.executor.spin()
        except Exception:  # shutdown during spin
            pass

    def add(self, factory, **kwargs):
        node = factory(context=self.context, **kwargs)
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def client_node(self, name="test_client"):
        node = rclpy.create_node(name, context=self.context)
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def close(self):
        self.executor.shutdown(timeout_sec=5)
        self._thread.join(timeout=5)
        for node in self.nodes:
            node.destroy_node()


@pytest.fixture
def graph(ros_context):
    g = Graph(ros_context)
    yield g
    g.close()
