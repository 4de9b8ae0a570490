"""The executor every node spins in: rclpy 7.1's MultiThreadedExecutor resubmits a task that
waits for a free worker on every spin, which cost house episodes half their speed."""
from __future__ import annotations

import threading
import time

import pytest
import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from std_msgs.msg import String

from prompter_common.ros.node_support import QueueOnceExecutor


def _spin_while_the_worker_is_busy(context, executor_class, spins: int = 300):
    """One worker, held by a timer callback that publishes a message and waits: the message's
    task is queued behind it while the test keeps spinning. Returns (messages delivered, the
    longest the executor's list of futures grew)."""
    node = rclpy.create_node("queue_once", context=context)
    group = ReentrantCallbackGroup()
    pub = node.create_publisher(String, "queue_once", 10)
    got, busy, release = [], threading.Event(), threading.Event()

    def hold_the_worker():
        timer.cancel()
        pub.publish(String(data="hello"))
        busy.set()
        release.wait(10)

    timer = node.create_timer(0.01, hold_the_worker, callback_group=group)
    node.create_subscription(String, "queue_once", lambda m: got.append(m.data), 10, callback_group=group)
    executor = executor_class(num_threads=1, context=context)
    executor.add_node(node)
    most = 0
    try:
        deadline = time.monotonic() + 10
        while not busy.is_set() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        for _ in range(spins):
            executor.spin_once(timeout_sec=0.01)
            most = max(most, len(executor._futures))  # the list each spin scans
        release.set()
        deadline = time.monotonic() + 10
        while not got and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        for _ in range(20):  # a resubmitted task would deliver nothing twice, but check
            executor.spin_once(timeout_sec=0.01)
    finally:
        release.set()
        executor.shutdown(timeout_sec=5)
        node.destroy_node()
    return got, most


def test_a_task_waiting_for_a_worker_is_submitted_once_and_runs_once(ros_context):
    got, most = _spin_while_the_worker_is_busy(ros_context, QueueOnceExecutor)
    assert got == ["hello"]
    assert most <= 2, f"the executor's list of futures grew to {most} while one task waited"


def test_rclpy_s_own_executor_still_resubmits_a_waiting_task(ros_context):
    """When this fails, rclpy has fixed the resubmission and QueueOnceExecutor can go."""
    got, most = _spin_while_the_worker_is_busy(ros_context, MultiThreadedExecutor)
    assert got == ["hello"]
    if most <= 2:
        pytest.fail("rclpy no longer resubmits waiting tasks: QueueOnceExecutor is no longer needed")
    assert most > 50


def test_a_node_still_loading_stops_at_once_on_sigterm():
    """A node whose constructor loads a model for long (the parser: seconds on a busy machine)
    is in the graph already; SIGTERM must stop it then, not once the load is done."""
    import signal
    import subprocess
    import sys
    code = ("import time\n"
            "from prompter_common.ros.node_support import main_for\n"
            "print('loading', flush=True)\n"
            "raise SystemExit(main_for(lambda: time.sleep(60)))\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "loading"
        time.sleep(1.0)            # inside the load
        start = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=20) == 0
        assert time.monotonic() - start < 8.0      # the 5 s exit grace at most, not the 60 s load
    finally:
        proc.kill()


def test_a_node_stuck_past_its_stop_ends_by_the_deadline_and_says_where():
    """A constructor that swallows the KeyboardInterrupt (as library code with a broad except may)
    must not keep the process alive: it ends DEADLINE_S after SIGTERM, with its stack in the log."""
    import signal
    import subprocess
    import sys
    from prompter_common.ros.node_support import DEADLINE_S
    code = ("import time\n"
            "from prompter_common.ros.node_support import main_for\n"
            "def stubborn_load():\n"
            "    print('loading', flush=True)\n"
            "    while True:\n"
            "        try:\n"
            "            time.sleep(60)\n"
            "        except KeyboardInterrupt:\n"
            "            pass\n"
            "raise SystemExit(main_for(stubborn_load))\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    try:
        assert proc.stdout.readline().strip() == "loading"
        time.sleep(0.5)
        start = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=DEADLINE_S + 15)
        took = time.monotonic() - start
        assert proc.returncode == 1
        assert DEADLINE_S - 1 <= took < DEADLINE_S + 10
        assert "stubborn_load" in out          # the stack says where it was stuck
    finally:
        proc.kill()


def test_a_graph_node_s_topics_add_no_qos_event_handlers_unless_asked(ros_context):
    """Every QoS-event handler is one more entity the executor visits on each spin; GraphNode's
    publishers and subscriptions come without rclpy's two default ones."""
    from rclpy.event_handler import PublisherEventCallbacks
    from rclpy.node import Node
    from prompter_common.ros.node_support import GraphNode
    plain, ours = Node("plain", context=ros_context), GraphNode("ours", context=ros_context)
    before = {node: len(list(node.waitables)) for node in (plain, ours)}
    for node in (plain, ours):
        node.create_publisher(String, "events", 10)
        node.create_subscription(String, "events", lambda m: None, 10)
    assert len(list(plain.waitables)) == before[plain] + 4 and len(list(ours.waitables)) == before[ours] == 0
    mismatches = []
    ours.create_publisher(String, "events2", 10,
                          event_callbacks=PublisherEventCallbacks(incompatible_qos=mismatches.append))
    assert len(list(ours.waitables)) == 2       # a caller's own callbacks get rclpy's defaults beside them
    plain.destroy_node()
    ours.destroy_node()


def test_the_inline_executor_runs_callbacks_in_the_spinning_thread_and_the_profile_counts_them(ros_context):
    from rclpy.node import Node
    from prompter_common.ros.node_support import GraphNode, InlineExecutor
    from prompter_common.ros.profiling import Profile
    node, source = GraphNode("inline", context=ros_context), Node("source", context=ros_context)
    threads, profile = [], Profile()
    node.create_subscription(String, "inline", lambda m: threads.append(threading.get_ident()), 20)
    profile.instrument(node)
    pub = source.create_publisher(String, "inline", 20)
    executor = InlineExecutor(context=ros_context)
    executor.add_node(node)
    deadline = time.monotonic() + 10
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    for k in range(12):
        pub.publish(String(data="x" * 1000))
    while len(threads) < 12 and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    assert threads == [threading.get_ident()] * 12
    row = profile.rows["sub /inline"]
    assert row["n"] == 12 and len(row["waits_ms"]) == len(row["transit_ms"]) == 12
    assert all(w >= 0 for w in row["waits_ms"] + row["transit_ms"])
    assert 0 < row["cpu_s"] <= row["wall_s"] + 1e-3
    node.destroy_node()
    source.destroy_node()
