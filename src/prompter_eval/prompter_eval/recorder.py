"""``prompter-benchmark --record``: each episode's topics in an MCAP file that Foxglove opens.

Messages are taken as the serialized CDR bytes DDS delivers (raw subscriptions), so recording
costs a copy, not a decode and re-encode; each channel's schema is the message definition in
ROS 2's ``ros2msg`` form (the type's .msg text, then every nested type's, each after a
separator line), read from the installed interface packages.
"""
from __future__ import annotations

import importlib
import re
import threading
import time
from pathlib import Path
from typing import Dict, List, Optional, Sequence

from ament_index_python.packages import get_package_share_directory
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType, Writer
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# What a person replays to see an episode: the camera, the poses, the map's grids, the
# controller's goal, path and status.  The full semantic_map and the instance images are big.
DEFAULT_TOPICS = ("/tf", "/tf_static", "odom", "camera/color/image_raw", "camera/color/camera_info",
                  "camera/depth/image_raw", "camera/depth/camera_info", "camera/camera_info", "camera/pose",
                  "agent/pose", "perception/instances/labels", "semantic_map/obstacles", "semantic_map/explored",
                  "controller/goal", "controller/path", "controller/status", "sim/status")
# every reliable publisher matches it; latched ones hand over their last message at once
QOS = QoSProfile(depth=20, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE,
                 durability=DurabilityPolicy.VOLATILE)
# Published once, long before an episode's file opens: their last message heads every file
# (Foxglove places the camera by /tf_static), so they are read latched and kept.
HELD = {"/tf_static", "/camera/camera_info"}
HELD_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
              "uint32", "int64", "uint64", "string", "wstring"}
SEPARATOR = "=" * 80


def message_definition(type_name: str) -> str:
    """``pkg/msg/Name`` (or ``pkg/Name``) -> its ros2msg schema text with every nested type."""
    pkg, name = _split(type_name)
    seen, parts = set(), []

    def add(pkg: str, name: str, top: bool):
        if (pkg, name) in seen:
            return
        seen.add((pkg, name))
        text = (Path(get_package_share_directory(pkg)) / "msg" / f"{name}.msg").read_text()
        parts.append(text if top else f"{SEPARATOR}\nMSG: {pkg}/{name}\n{text}")
        for line in text.splitlines():
            field = line.split("#", 1)[0].strip()
            if not field or "=" in field:
                continue                                   # blank, comment, or a constant
            base = re.sub(r"\[.*\]$", "", field.split()[0])
            base = re.sub(r"<=\d+$", "", base)             # bounded strings
            if base in PRIMITIVES:
                continue
            sub_pkg, sub = base.split("/", 1) if "/" in base else (pkg, base)
            add(sub_pkg, sub.split("/")[-1], False)

    add(pkg, name, True)
    return "\n".join(parts)


def _split(type_name: str):
    bits = type_name.split("/")
    return bits[0], bits[-1]


def message_class(type_name: str):
    """``pkg/msg/Name`` -> the generated Python class."""
    pkg, name = _split(type_name)
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


class Recorder:
    """Subscribes to ``topics`` on ``node`` and writes them, between :meth:`start` and
    :meth:`stop`, to one MCAP file at a time."""

    def __init__(self, node, topics: Sequence[str] = DEFAULT_TOPICS):
        self.node, self.topics = node, list(topics)
        self.lock = threading.Lock()
        self.writer: Optional[Writer] = None
        self.file = None
        self.types: Dict[str, str] = {}
        self.schemas: Dict[str, bytes] = {}           # type -> its ros2msg text, read once
        self.channels: Dict[str, int] = {}
        self.subscriptions: List = []
        self.held: Dict[str, bytes] = {}              # HELD topic -> its last message

    def subscribe(self, timeout: float = 10.0) -> List[str]:
        """Subscribe to every wanted topic the graph publishes (their types are looked up in
        the graph); returns the wanted topics not found."""
        wanted = {self._absolute(t): t for t in self.topics}
        deadline = time.monotonic() + timeout
        while True:
            found = {n: ts[0] for n, ts in self.node.get_topic_names_and_types() if n in wanted and ts}
            if len(found) == len(wanted) or time.monotonic() > deadline:
                break
            time.sleep(0.2)
        for topic, type_name in found.items():
            if topic in self.types:
                continue
            self.types[topic] = type_name
            self.schemas.setdefault(type_name, message_definition(type_name).encode())
            self.subscriptions.append(self.node.create_subscription(
                message_class(type_name), topic, lambda data, t=topic: self._on(t, data),
                HELD_QOS if topic in HELD else QOS, raw=True))
        return [wanted[t] for t in wanted if t not in found]

    def start(self, path: Path) -> None:
        with self.lock:
            self._finish()
            path.parent.mkdir(parents=True, exist_ok=True)
            self.file = open(path, "wb")
            self.writer = Writer(self.file, compression=CompressionType.ZSTD)
            self.writer.start(profile="ros2", library="prompter-benchmark")
            self.channels = {}
            for topic, type_name in self.types.items():
                schema = self.writer.register_schema(type_name, SchemaEncoding.ROS2, self.schemas[type_name])
                self.channels[topic] = self.writer.register_channel(topic, MessageEncoding.CDR, schema)
            now = time.time_ns()
            for topic, data in self.held.items():
                self.writer.add_message(self.channels[topic], log_time=now, data=data, publish_time=now)

    def stop(self) -> None:
        with self.lock:
            self._finish()

    def _finish(self):
        if self.writer is not None:
            self.writer.finish()
            self.file.close()
            self.writer = self.file = None

    def _on(self, topic: str, data: bytes) -> None:
        now = time.time_ns()
        with self.lock:
            if topic in HELD:
                self.held[topic] = data
            if self.writer is not None:
                self.writer.add_message(self.channels[topic], log_time=now, data=data, publish_time=now)

    def _absolute(self, topic: str) -> str:
        return topic if topic.startswith("/") else "/" + topic
