"""What every thin node shares: parameters with descriptions, QoS, profile loading, timed
service calls and a main() that shuts down cleanly on SIGINT and SIGTERM.

This is node-side code (it imports rclpy); the cores never import it.
"""
from __future__ import annotations

import faulthandler
import os
import signal
import sys
import threading
import time
from typing import Callable, NoReturn

import rclpy
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.action import ActionClient
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import (ConditionReachedException, ExternalShutdownException, MultiThreadedExecutor,
                             ShutdownException, SingleThreadedExecutor, TimeoutException)
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.signals import SignalHandlerOptions
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..profile import ProfileError, RobotProfile, load_profile
from ..switches import SWITCHES
from . import profiling
from .parameter_guard import guard_parameter_services

# Latched: late joiners (RViz, a restarted controller) get the last map / plan at once.
LATCHED = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                     reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
# Frames: the agent acts on every frame and the map must see each one, so reliable, a short
# queue, not latched (a stale frame from before a reset must not reach a new subscriber).
FRAMES = QoSProfile(depth=5, history=HistoryPolicy.KEEP_LAST,
                    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)

# tf2_ros's own choices: /tf reliable with a deep queue (bursts of transforms), /tf_static latched.
TF = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
TF_STATIC = LATCHED


class GraphNode(Node):
    """rclpy's Node with one default changed: publishers and subscriptions come without rclpy's
    two default QoS-event handlers (incompatible QoS, incompatible type), unless the caller
    passes its own. The executor visits every handler of every entity on each spin, and each
    spin takes one message: the sim had 32 handlers for its 16 publishers
    (docs/results/graph.md, "Where the time goes"). A QoS or type mismatch still shows in
    ``ros2 topic info --verbose`` and ``ros2 doctor --report``."""

    def create_publisher(self, *args, event_callbacks=None, **kwargs):
        return super().create_publisher(
            *args, event_callbacks=event_callbacks or PublisherEventCallbacks(use_default_callbacks=False), **kwargs)

    def create_subscription(self, *args, event_callbacks=None, **kwargs):
        return super().create_subscription(
            *args, event_callbacks=event_callbacks or SubscriptionEventCallbacks(use_default_callbacks=False),
            **kwargs)


class ConfigError(RuntimeError):
    """A parameter or profile the node cannot run with; main() exits 2 with the message."""


def declare(node: Node, name: str, default, description: str, read_only: bool = False, **ranges):
    """Declare a parameter with its description (and ``floating_point_range`` or
    ``integer_range``) and return its value; a value of the wrong type or out of range is a
    ConfigError, one line, not a traceback."""
    try:
        node.declare_parameter(name, default, ParameterDescriptor(description=description, read_only=read_only,
                                                                  **ranges))
    except (InvalidParameterTypeException, InvalidParameterValueException) as e:
        raise ConfigError(f"parameter {name}: {str(e).splitlines()[0]}") from None
    return node.get_parameter(name).value


def switch(node: Node, key: str, default=None):
    """Declare the parameter of run-level switch ``key`` as switches.py defines it and return its
    value: its default (``default`` where the switch leaves that to the node), description and
    allowed values or range. A numeric switch's "not set" value comes back as None."""
    s = SWITCHES[key]
    initial = s.default if s.default is not None else s.unset if s.unset is not None else default
    ranges = {}
    if s.numeric:
        low = s.low if s.unset is None else min(s.low, s.unset)
        ranges["floating_point_range"] = [FloatingPointRange(from_value=low, to_value=s.high, step=0.0)]
    value = declare(node, s.param, initial, s.description(), read_only=True, **ranges)
    if s.numeric and s.unset is not None and value == s.unset:
        return None
    try:
        return s.check(str(value)) if s.choices or s.numeric else value
    except ValueError as e:
        raise ConfigError(f"parameter {s.param}: {value!r}: {e}") from None


def declare_profile(node: Node) -> RobotProfile:
    name = switch(node, "profile")
    try:
        return load_profile(name)
    except ProfileError as e:
        raise ConfigError(str(e)) from None


def choice(node: Node, name: str, default: str, allowed, description: str) -> str:
    value = declare(node, name, default, f"{description} One of: {', '.join(allowed)}.", read_only=True)
    if value not in allowed:
        raise ConfigError(f"parameter {name}: {value!r} is not one of {', '.join(allowed)}")
    return value


class ServiceTimeout(RuntimeError):
    pass


def call(client, request, timeout_s: float):
    """Call a service and wait at most ``timeout_s`` for it to be there and to answer.

    Safe from inside a callback when the node spins in a multi-threaded executor and the
    client is in a reentrant (or other) callback group.
    """
    if not client.wait_for_service(timeout_sec=timeout_s):
        raise ServiceTimeout(f"service {client.srv_name} not available after {timeout_s:.1f} s")
    done = threading.Event()
    with profiling.section(f"call {client.srv_name}"):
        future = client.call_async(request)
        future.add_done_callback(lambda _f: done.set())
        if not done.wait(timeout_s):
            client.remove_pending_request(future)
            raise ServiceTimeout(f"service {client.srv_name} did not answer within {timeout_s:.1f} s")
    return future.result()


def _next_ready(executor, timeout_sec, wait_condition):
    """The executor's next ready callback, or None after a timeout, a shutdown or the condition."""
    try:
        with profiling.section("executor: wait for a ready callback"):
            return executor.wait_for_ready_callbacks(timeout_sec, None, wait_condition)[0]
    except (ExternalShutdownException, ShutdownException, TimeoutException, ConditionReachedException):
        return None


class QueueOnceExecutor(MultiThreadedExecutor):
    """rclpy 7.1's MultiThreadedExecutor, submitting each task to its thread pool once.

    rclpy yields a task that is queued but not yet started again on the next spin, so while
    both workers are busy the spin loop resubmits it and appends it to its list of futures
    over and over. Measured in a house episode: 5631 copies in one list that every spin scans,
    and the controller, vision and map nodes spending most of their CPU on it (5.4 agent
    steps/s). Here a queued task is not resubmitted; the loop sleeps a millisecond instead,
    giving the workers the GIL. A coroutine that was started and now waits is resubmitted as
    before, since it is no longer queued.
    """

    def __init__(self, num_threads: int = 2, **kwargs):
        super().__init__(num_threads=num_threads, **kwargs)
        self._queued = set()
        self._queued_lock = threading.Lock()
        self._running = 0
        self._idle = threading.Condition()

    def _run(self, task):
        with self._queued_lock:
            self._queued.discard(task)
        with self._idle:
            self._running += 1
        try:
            task()
        finally:
            with self._idle:
                self._running -= 1
                self._idle.notify_all()

    def wait_idle(self, timeout_sec: float) -> bool:
        """Wait until no task runs in a worker; False when one still runs after ``timeout_sec``."""
        with self._idle:
            return self._idle.wait_for(lambda: self._running == 0, timeout_sec)

    def _spin_once_impl(self, timeout_sec=None, wait_condition=lambda: False):
        task = _next_ready(self, timeout_sec, wait_condition)
        if task is None:
            return
        with self._queued_lock:
            queued = task in self._queued
            self._queued.add(task)
        if queued:
            with profiling.section("executor: task still queued, slept 1 ms"):
                time.sleep(0.001)
            return
        self._executor.submit(self._run, task)
        self._futures.append(task)
        for future in self._futures[:]:
            if future.done():
                self._futures.remove(future)
                future.result()  # raise any exceptions


class InlineExecutor(SingleThreadedExecutor):
    """rclpy's single-threaded executor: each callback runs in the spin loop's thread. For a node
    whose callbacks share rclpy's default (mutually exclusive) group, never wait on another node
    and are short (sim_bridge, vision, semantic_map), a thread pool runs the same callbacks one at
    a time and adds a hand-off and a GIL round trip to each message. (A callback that may run for
    minutes, a collocation query, belongs in a worker: inline, it would hold a stop signal up.)"""

    def _spin_once_impl(self, timeout_sec=None, wait_condition=lambda: False):
        handler = _next_ready(self, timeout_sec, wait_condition)
        if handler is None:
            return
        handler()
        if handler.exception() is not None:
            raise handler.exception()

    def wait_idle(self, timeout_sec: float) -> bool:
        return True     # nothing runs once spin_once has returned


class LockedActionClient(ActionClient):
    """rclpy 7.1's ActionClient with its requests registered before their answers are read.

    rclpy sends a goal (cancel, result) request and only then files its future under the
    request's sequence number. An executor thread that takes the answer in between finds no
    future, logs "Ignoring unexpected goal response" and the caller waits for ever
    (ros2/rclpy#1123, fixed upstream after Jazzy's 7.1.6). Seen 4 times in 200 benchmark
    episodes, each after a short episode. Here sending and filing hold one lock, and reading
    an answer waits for it.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._filing = threading.Lock()

    def send_goal_async(self, *args, **kwargs):
        with self._filing:
            return super().send_goal_async(*args, **kwargs)

    def _cancel_goal_async(self, goal_handle):
        with self._filing:
            return super()._cancel_goal_async(goal_handle)

    def _get_result_async(self, goal_handle):
        with self._filing:
            return super()._get_result_async(goal_handle)

    async def execute(self, taken_data):
        with self._filing:  # a request whose answer was just taken has been filed once this opens
            pass
        await super().execute(taken_data)


POLL_S = 0.2   # how often the spin loop looks at the stop flag
GRACE_S = 5.0  # how long a callback still running at the stop may hold up the process's exit
DEADLINE_S = GRACE_S + 5.0  # past this after a stop signal the process ends, however stuck


def _arm_deadline_on_stop_signal():
    """Whatever the main thread is doing when SIGINT / SIGTERM comes (a model load that swallows
    the KeyboardInterrupt, a hang in DDS teardown), the process ends DEADLINE_S later: Python's
    C-level handler writes the signal to a pipe at once, a thread waiting on it arms faulthandler's
    timer, and that timer runs in C without the GIL, prints every thread's stack to the log (why
    the stop hung) and exits with code 1."""
    r, w = os.pipe()
    os.set_blocking(w, False)
    signal.set_wakeup_fd(w)

    def watch():
        os.read(r, 1)
        faulthandler.dump_traceback_later(DEADLINE_S, exit=True)

    threading.Thread(target=watch, name="stop-deadline", daemon=True).start()


def main_for(factory: Callable[[], Node], args=None, threads: int = 2, inline: bool = False) -> NoReturn:
    """Run one node until SIGINT / SIGTERM or shutdown, then exit the process: code 0, or 2 on
    a configuration error. ``inline``: spin in an :class:`InlineExecutor` (a node none of whose
    callbacks waits on another node), else in a :class:`QueueOnceExecutor` of ``threads``.

    The node handles the signals itself and spins with a short timeout instead of leaving them
    to rclpy: with rclpy's handlers, 2 of 72 node stops (two graphs at a time) left the executor
    asleep in its wait set after SIGTERM, and the node had to be killed; 0 of 120 this way.
    """
    # a node that will not stop can be asked where it is stuck: kill -USR1 prints every
    # thread's stack to its log (Graph.stop does so before it resorts to SIGKILL)
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    stop = threading.Event()
    node = executor = None

    def on_signal(*_):
        stop.set()
        if node is None:
            # a node still loading a model appears in the graph already; it stops now, not
            # seconds later when the model is loaded (the supervisor waits 10 s, then kills)
            raise KeyboardInterrupt

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    _arm_deadline_on_stop_signal()
    code = 0
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        node = factory()
        guard_parameter_services(node)   # bad set_parameters requests would end the node
        profiling.instrument(node)       # with PROMPTER_PROFILE_DIR set only
        executor = InlineExecutor() if inline else QueueOnceExecutor(num_threads=threads)
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=POLL_S)
    except ConfigError as e:
        name = node.get_name() if node is not None else os.path.basename(sys.argv[0])
        print(f"[{name}] configuration error: {e}", file=sys.stderr)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=0)
            # a callback still running (a long action, a model forward pass) may finish, up to
            # the grace; past it, it is cut off with the process
            executor.wait_idle(GRACE_S)
        if node is not None:
            profiling.dump(node.get_name())
            node.destroy_node()
        rclpy.try_shutdown()
    # The node is shut down. The interpreter's finalization that would follow only frees
    # memory, yet takes 1.5-4 s in the parser's process (torch's modules), all of it with the
    # GIL held, so no watchdog thread could cut a hang there short: leave without it.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
