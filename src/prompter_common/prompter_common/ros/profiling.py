"""Where a node's time goes (issue 33; `prompter-graph-profile` reads what this writes).

With ``PROMPTER_PROFILE_DIR`` set, ``main_for`` instruments its node: every subscription,
service and timer callback is timed (wall, and CPU of the thread that ran it); for each message
taken, its transit (from the publisher's write to its arrival in this process: DDS) and how long
it then waited for its callback (the executor's queue plus the take that deserialises it); every
publish call is timed, and every
SIZE_EVERY-th message is serialised and deserialised once more, for its size in bytes and what
(de)serialisation costs.  Code may time its own parts with ``section(key)``.  The node writes
``<dir>/<node>.json`` as it stops.  Unset, nothing is wrapped and ``section`` costs a dict lookup.
"""
from __future__ import annotations

import json
import os
import threading
import time
from collections import defaultdict
from contextlib import contextmanager
from pathlib import Path
from typing import Optional

ENV = "PROMPTER_PROFILE_DIR"
SIZE_EVERY = 10


class Profile:
    """Counters keyed by what was timed (``sub TOPIC``, ``srv NAME``, ``pub TOPIC``, ...)."""

    def __init__(self):
        self.lock = threading.Lock()
        self.rows = defaultdict(lambda: {"n": 0, "wall_s": 0.0, "cpu_s": 0.0, "waits_ms": [], "transit_ms": [],
                                         "sized": 0, "bytes": 0, "ser_s": 0.0, "deser_s": 0.0})

    def add(self, key: str, wall: float, cpu: float, wait_ms: Optional[float] = None,
            transit_ms: Optional[float] = None):
        with self.lock:
            row = self.rows[key]
            row["n"] += 1
            row["wall_s"] += wall
            row["cpu_s"] += cpu
            if wait_ms is not None:
                row["waits_ms"].append(round(wait_ms, 3))
            if transit_ms is not None:
                row["transit_ms"].append(round(transit_ms, 3))

    @contextmanager
    def section(self, key: str):
        t0, c0 = time.perf_counter(), time.thread_time()
        try:
            yield
        finally:
            self.add(key, time.perf_counter() - t0, time.thread_time() - c0)

    def size(self, key: str, msg):
        """Serialise ``msg`` once more (and back) for its size and the cost of each way."""
        from rclpy.serialization import deserialize_message, serialize_message
        t0 = time.perf_counter()
        data = serialize_message(msg)
        t1 = time.perf_counter()
        deserialize_message(data, type(msg))
        t2 = time.perf_counter()
        with self.lock:
            row = self.rows[key]
            row["sized"] += 1
            row["bytes"] += len(data)
            row["ser_s"] += t1 - t0
            row["deser_s"] += t2 - t1

    # -- wrapping a node's entities ----------------------------------------------------------------
    def wrap_subscription(self, sub):
        from rclpy.subscription import Subscription
        original, with_info = sub.callback, sub._callback_type is Subscription.CallbackType.WithMessageInfo
        key = f"sub {sub.topic_name}"

        def callback(msg, info):
            sent, received = info.get("source_timestamp"), info.get("received_timestamp")
            wait_ms = (time.time_ns() - received) / 1e6 if received else None
            transit_ms = (received - sent) / 1e6 if sent and received else None    # one host: one clock
            t0, c0 = time.perf_counter(), time.thread_time()
            try:
                return original(msg, info) if with_info else original(msg)
            finally:
                self.add(key, time.perf_counter() - t0, time.thread_time() - c0, wait_ms, transit_ms)
        sub.callback = callback     # two arguments: rclpy now hands it the message info

    def wrap_callback(self, entity, key: str):
        original = entity.callback

        def callback(*args):
            t0, c0 = time.perf_counter(), time.thread_time()
            try:
                return original(*args)
            finally:
                self.add(key, time.perf_counter() - t0, time.thread_time() - c0)
        entity.callback = callback

    def wrap_publisher(self, pub):
        original, key, count = pub.publish, f"pub {pub.topic_name}", [0]

        def publish(msg):
            t0, c0 = time.perf_counter(), time.thread_time()
            original(msg)
            self.add(key, time.perf_counter() - t0, time.thread_time() - c0)
            count[0] += 1
            if count[0] % SIZE_EVERY == 1 and not isinstance(msg, bytes):
                self.size(key, msg)
        pub.publish = publish

    def instrument(self, node):
        """Wrap what ``node`` has now, and what it creates later (the map's per-class layers)."""
        for sub in node.subscriptions:
            self.wrap_subscription(sub)
        for srv in node.services:
            self.wrap_callback(srv, f"srv {srv.srv_name}")
        for tmr in node.timers:
            self.wrap_callback(tmr, f"timer {tmr.timer_period_ns / 1e9:g} s")
        for pub in node.publishers:
            self.wrap_publisher(pub)
        create_publisher, create_subscription = node.create_publisher, node.create_subscription

        def new_publisher(*args, **kwargs):
            pub = create_publisher(*args, **kwargs)
            self.wrap_publisher(pub)
            return pub

        def new_subscription(*args, **kwargs):
            sub = create_subscription(*args, **kwargs)
            self.wrap_subscription(sub)
            return sub
        node.create_publisher, node.create_subscription = new_publisher, new_subscription

    def dump(self, path: Path):
        with self.lock:
            rows = {k: dict(v) for k, v in self.rows.items()}
        path.write_text(json.dumps({"pid": os.getpid(), "rows": rows}))


_PROFILE: Optional[Profile] = Profile() if os.environ.get(ENV) else None


def enabled() -> bool:
    return _PROFILE is not None


@contextmanager
def section(key: str):
    """Time a part of a callback under ``key`` (a no-op unless profiling)."""
    if _PROFILE is None:
        yield
        return
    with _PROFILE.section(key):
        yield


def instrument(node):
    if _PROFILE is not None:
        _PROFILE.instrument(node)


def dump(node_name: str):
    if _PROFILE is not None:
        directory = Path(os.environ[ENV])
        directory.mkdir(parents=True, exist_ok=True)
        _PROFILE.dump(directory / f"{node_name}.json")
