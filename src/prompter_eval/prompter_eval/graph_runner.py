"""One graph (the six nodes as processes) and a client node in one ROS domain, running episodes
one at a time: what a benchmark worker thread (``--engine local``) and a Ray actor (``--engine
ray``) each own.  An episode a node's death ends comes back as a run-error record naming the
node, and the graph is started afresh for the next one."""
from __future__ import annotations

import copy
import re
import shutil
import sys
import threading
from pathlib import Path
from typing import List, Optional

import rclpy
from prompter_interfaces.srv import EvaluateEpisode, ResetEpisode

from prompter_common.launch import Graph
from prompter_common.ros.domains import init_client
from prompter_common.ros.node_support import QueueOnceExecutor
from prompter_sim_bridge import failure_modes, metrics

from .recorder import Recorder
from .run_episode import Cancelled, call, drop_clients, run_episode


def file_name(eid: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", eid)


class GraphRunner:
    """Episodes on one graph in ROS domain ``domain``; logs, the map picture and recordings go
    under ``out`` (``logs/worker-K``, ``maps``, ``recordings``)."""

    def __init__(self, k: int, domain: int, parameters: dict, out: Path, instructions: str = "goal",
                 timeout: float = 900.0, record_topics: Optional[List[str]] = None,
                 stop: Optional[threading.Event] = None):
        self.k, self.domain, self.out = k, domain, Path(out)
        self.instructions, self.timeout, self.record_topics = instructions, timeout, record_topics
        self.stop = stop or threading.Event()
        self.graph: Optional[Graph] = None
        self.logs = self.out / "logs" / f"worker-{k}"
        self.picture = str((self.logs / "map.png").resolve())      # this graph's map node draws here ...
        self.parameters = copy.deepcopy(parameters)
        self.parameters.setdefault("/semantic_map", {}).setdefault("ros__parameters", {})["png_path"] = self.picture
        self.ctx = self.node = self.executor = self.recorder = None

    def open(self) -> "GraphRunner":
        self.logs.mkdir(parents=True, exist_ok=True)
        (self.out / "maps").mkdir(parents=True, exist_ok=True)
        self.ctx = init_client(self.domain)     # Ctrl-C belongs to the runner's main thread
        self.node = rclpy.create_node(f"prompter_benchmark_{self.k}", context=self.ctx)
        self.executor = QueueOnceExecutor(num_threads=2, context=self.ctx)
        self.executor.add_node(self.node)
        threading.Thread(target=self.executor.spin, daemon=True).start()
        if self.record_topics is not None:
            self.recorder = Recorder(self.node, self.record_topics)
        return self

    def episode(self, eid: str) -> dict:
        """The episode's record (a run error included); raises Cancelled when ``stop`` is set
        mid-episode (it reruns on --resume) and RuntimeError when the graph will not start."""
        self.ready(eid)
        if self.recorder is not None and not self.recorder.types:
            absent = self.recorder.subscribe()
            if absent:
                print(f"prompter-benchmark: --record: no such topic in the graph: {', '.join(absent)}",
                      file=sys.stderr)
        if self.recorder is not None:
            self.recorder.start(self.out / "recordings" / (file_name(eid) + ".mcap"))
        try:
            record = run_episode(self.node, eid, self.instructions, self.timeout, picture=self.picture,
                                 cancel=self.stop, watch=self.graph.dead)
            record["map"] = self._keep_map(eid)    # ... and each episode's is kept
        except Cancelled:
            raise
        except (TimeoutError, RuntimeError) as e:
            if self.recorder is not None:
                self.recorder.stop()              # not the restarted graph's first frames
            dead = self.graph.dead()
            record = {"episode": eid, "success": False, "conditions_met": 0, "conditions_total": 0,
                      "steps": 0, "expert_steps": 0, "failed_actions": 0,
                      "error": f"{e}" + (f" ({dead})" if dead and dead not in str(e) else "")}
            try:
                self.fresh_graph()                # for the next episode
                record.update(self._totals(eid))
            except RuntimeError as again:         # the record still counts; the runner stops
                record["error"] += f"; the graph did not restart: {again}"
                self.graph.stop()
                self.graph = None
        finally:
            if self.recorder is not None:
                self.recorder.stop()              # the file is complete whatever happened
        record.setdefault("failure_mode", failure_modes.failure_mode(record))
        record.update(worker=self.k, domain=self.domain, task_type=metrics.task_type(record))
        return record

    def ready(self, eid: str = "the next episode"):
        """A graph up with all its nodes: started if there is none, restarted if a node has died."""
        lost = self.graph.dead() if self.graph is not None else None
        if lost:                                  # a node lost between episodes costs no episode
            print(f"prompter-benchmark: worker {self.k}: {lost}; graph restarted before {eid}", file=sys.stderr)
        if self.graph is None or lost:
            self.fresh_graph()

    def fresh_graph(self, tries: int = 3):
        """Stop the graph (if any) and start it again, once the old one has left the domain; a
        node that dies while the graph starts (killed, out of memory) costs another try."""
        for attempt in range(1, tries + 1):
            try:
                if self.graph is not None:
                    self.graph.stop()
                    self.graph.wait_gone(self.node)
                self.graph = Graph(self.parameters, domain_id=self.domain, log_dir=str(self.logs)).start()
                self.graph.wait_up(self.node, timeout=120.0)
                return
            except RuntimeError as e:
                if attempt == tries or self.stop.is_set():
                    raise
                print(f"prompter-benchmark: worker {self.k}: {e}; starting its graph again", file=sys.stderr)

    def close(self):
        if self.graph is not None:
            self.graph.stop()
            self.graph = None
        if self.executor is not None:
            self.executor.shutdown()
            drop_clients(self.node)
            self.node.destroy_node()
            rclpy.try_shutdown(context=self.ctx)
            self.executor = None

    def _keep_map(self, eid: str) -> str:
        """Copy the episode's final map picture into ``OUT/maps``; its path relative to OUT."""
        name = file_name(eid) + ".png"
        try:
            shutil.copyfile(self.picture, self.out / "maps" / name)
        except OSError:
            return ""
        return f"maps/{name}"

    def _totals(self, eid: str) -> dict:
        """An errored episode's goal conditions and L*, from the fresh graph's sim (so that it
        counts in GC and the PLW weights as an episode with nothing done)."""
        try:
            reset = call(self.node, ResetEpisode, "sim/reset_episode", ResetEpisode.Request(episode_id=eid), 120.0,
                         self.stop, self.graph.dead)
            if not reset.success:
                return {}
            ev = call(self.node, EvaluateEpisode, "sim/evaluate_episode", EvaluateEpisode.Request(), cancel=self.stop,
                      watch=self.graph.dead)
            return {"conditions_total": ev.conditions_total, "expert_steps": ev.expert_steps}
        except (TimeoutError, RuntimeError):
            return {}
