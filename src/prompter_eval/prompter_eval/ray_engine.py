"""``prompter-benchmark --engine ray``: the episodes on Ray actors, one graph each.

Each actor claims a ROS domain free on its own host (``domains.claim``: a lock file per domain
and a probe for nodes, so actors of one run or of several never share one), starts the six
nodes there and runs the episodes it is handed one at a time.  Episodes go to whichever actor
is free; each finished record comes back to the driver, which alone writes ``episodes.jsonl``
(the same RunLog, resume and report as ``--engine local``), with the episode's map picture and
recording as bytes, since an actor's host need not share the driver's disk.  An actor that
dies loses only its episode: the episode runs once more on a fresh actor, and is recorded as a
run error with the cause if that one dies too.
"""
from __future__ import annotations

import os
import shutil
import socket
import sys
import tempfile
from collections import deque
from pathlib import Path
from typing import Dict, Optional, Tuple

from prompter_common.ros.domains import claim
from prompter_sim_bridge import metrics

from .graph_runner import GraphRunner, file_name


class GraphActor:
    """A Ray actor: one graph in a domain claimed on its host, its files in a scratch folder."""

    def __init__(self, k: int, parameters: dict, first_domain: int, instructions: str, timeout: float,
                 record_topics):
        self.domain, self._lock = claim(first_domain)
        self.scratch = Path(tempfile.mkdtemp(prefix=f"prompter-actor-{k}-"))
        self.runner = GraphRunner(k, self.domain, parameters, self.scratch, instructions, timeout,
                                  record_topics).open()

    def where(self) -> dict:
        return {"host": socket.gethostname(), "pid": os.getpid(), "domain": self.domain}

    def run(self, eid: str) -> Tuple[dict, Dict[str, bytes]]:
        """The episode's record and its files (paths relative to the run's folder)."""
        record = self.runner.episode(eid)     # a graph that will not start raises: a task error
        files = {}
        for rel in (record.get("map"), f"recordings/{file_name(eid)}.mcap"):
            path = self.scratch / rel if rel else None
            if path is not None and path.is_file():
                files[rel] = path.read_bytes()
                path.unlink()
        return record, files

    def close(self):
        self.runner.close()
        shutil.rmtree(self.scratch, ignore_errors=True)


def run(todo, parameters: dict, args, results, bar, stop) -> Optional[str]:
    """Run the episodes ``todo`` on ``args.workers`` actors; records go to ``results`` as they
    come. Returns why the run could not go on, or None."""
    import ray
    from ray.exceptions import RayActorError, RayTaskError

    if args.address:
        ray.init(address=args.address, include_dashboard=False, log_to_driver=False)
    else:     # a Ray instance of this run's own ("local": not a cluster `ray start` left running here)
        ray.init(address="local", num_cpus=max(1, args.workers) * args.actor_cpus, include_dashboard=False,
                 log_to_driver=False)
    Actor = ray.remote(num_cpus=args.actor_cpus, max_restarts=0, max_task_retries=0)(GraphActor)
    record_topics = args.record_topics if args.record else None
    made = [0]

    def fresh(k):
        made[0] += 1
        return Actor.remote(made[0] - 1, parameters, args.domain_base, args.instructions, args.timeout,
                            record_topics)

    queue = deque((eid, 0) for eid in todo)
    actors = {k: fresh(k) for k in range(max(1, args.workers))}
    inflight = {}

    def submit(k):
        if queue and not stop.is_set():
            eid, tries = queue.popleft()
            inflight[actors[k].run.remote(eid)] = (k, eid, tries)

    for k in actors:
        submit(k)
    try:
        while inflight and not stop.is_set():
            ready, _ = ray.wait(list(inflight), num_returns=1, timeout=0.5)
            for ref in ready:
                k, eid, tries = inflight.pop(ref)
                try:
                    record, files = ray.get(ref)
                except (RayActorError, RayTaskError) as e:
                    cause = _one_line(e)
                    ray.kill(actors[k], no_restart=True)
                    actors[k] = fresh(k)
                    if tries == 0:
                        print(f"prompter-benchmark: actor {k} lost {eid} ({cause}); it runs again on a fresh actor",
                              file=sys.stderr)
                        queue.appendleft((eid, 1))
                        submit(k)
                        continue
                    record = {"episode": eid, "success": False, "conditions_met": 0, "conditions_total": 0,
                              "steps": 0, "expert_steps": 0, "failed_actions": 0,
                              "error": f"two actors died running it; the last: {cause}"}
                    record.update(failure_mode="run error", worker=k, task_type=metrics.task_type(record))
                    files = {}
                for rel, data in files.items():
                    path = Path(args.out) / rel
                    path.parent.mkdir(parents=True, exist_ok=True)
                    path.write_bytes(data)
                record["worker"] = k
                results.add(record)
                bar.update(1)
                bar.set_postfix_str(f"SR {metrics.summarize(results.records)['SR']:.1f}%")
                submit(k)
    finally:
        for a in actors.values():
            try:
                ray.get(a.close.remote(), timeout=60)
            except Exception:                    # a dead or stuck actor: shutdown takes it down
                pass
        ray.shutdown()
    return None


def _one_line(e: Exception) -> str:
    text = str(e).strip().splitlines()
    last = next((t for t in reversed(text) if t.strip()), type(e).__name__)
    return f"{type(e).__name__}: {last.strip()[:200]}"
