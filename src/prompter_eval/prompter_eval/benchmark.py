"""``prompter-benchmark``: episodes through the real node graph, the paper's metrics at the end.

Each worker owns one graph (the six nodes as processes) in its own ROS domain, checked free
first, and a client node in the same domain; episodes are handed out in the set's listed order.  Every finished
episode is appended to ``OUT/episodes.jsonl`` at once (``run_log``; ``--resume`` skips those), a
node that died marks its episode as an error with the reason and its graph is restarted, and the run
ends with ``OUT/summary.json``, ``OUT/report.md`` and the line
``SR a.aa GC b.bb PLWSR c.cc PLWGC d.dd (N episodes)``.  Each episode's final map picture is
kept in ``OUT/maps``; with ``--record`` its topics go to ``OUT/recordings/<episode>.mcap``.
"""
from __future__ import annotations

import argparse
import copy
import json
import os
import queue
import re
import shutil
import signal
import sys
import threading
import time
from collections import Counter
from pathlib import Path
from typing import List, Optional

import rclpy
from prompter_interfaces.srv import EvaluateEpisode, ResetEpisode

from prompter_common.launch import Graph, SwitchError, node_parameters, parse_sets
from prompter_common.ros.domains import MAX_DOMAIN, DomainBusy, allocate, init_client, require_free
from prompter_common.ros.node_support import QueueOnceExecutor
from prompter_sim_bridge import episodes, failure_modes, metrics

from . import episode_args as EA
from .recorder import DEFAULT_TOPICS, Recorder
from .run_log import RunError, RunLog, describe
from .run_episode import Cancelled, call, run_episode

DOMAIN_BASE = 100          # the workers' first ROS domain (the test suite uses 20..99)


class Worker(threading.Thread):
    def __init__(self, k: int, parameters: dict, todo: "queue.Queue[str]", results: RunLog, args, bar, stop):
        super().__init__(name=f"worker-{k}", daemon=True)
        self.k, self.parameters, self.todo, self.results, self.args, self.bar, self.stop = \
            k, parameters, todo, results, args, bar, stop
        self.graph: Optional[Graph] = None
        self.current: Optional[str] = None        # the episode in flight
        self.failure: Optional[str] = None

    def run(self):
        domain = self.args.domains[self.k]
        ctx = init_client(domain)      # Ctrl-C belongs to the main thread: it stops the run
        node = rclpy.create_node(f"prompter_benchmark_{self.k}", context=ctx)
        executor = QueueOnceExecutor(num_threads=2, context=ctx)
        executor.add_node(node)
        threading.Thread(target=executor.spin, daemon=True).start()
        logs = Path(self.args.out) / "logs" / f"worker-{self.k}"
        logs.mkdir(parents=True, exist_ok=True)
        maps = Path(self.args.out) / "maps"
        maps.mkdir(exist_ok=True)
        recorder = Recorder(node, self.args.record_topics) if self.args.record else None
        picture = str((logs / "map.png").resolve())      # this worker's map node draws here ...
        params = copy.deepcopy(self.parameters)
        params.setdefault("/semantic_map", {}).setdefault("ros__parameters", {})["png_path"] = picture
        self.parameters = params
        try:
            while not self.stop.is_set():
                try:
                    eid = self.todo.get_nowait()
                except queue.Empty:
                    return
                lost = self.graph.dead() if self.graph is not None else None
                if lost:                              # a node lost between episodes costs no episode
                    print(f"prompter-benchmark: worker {self.k}: {lost}; graph restarted before {eid}",
                          file=sys.stderr)
                if self.graph is None or lost:
                    self._fresh_graph(node, domain, logs)
                if recorder is not None and not recorder.types:
                    absent = recorder.subscribe()
                    if absent:
                        print(f"prompter-benchmark: --record: no such topic in the graph: {', '.join(absent)}",
                              file=sys.stderr)
                self.current = eid
                if recorder is not None:
                    recorder.start(Path(self.args.out) / "recordings" / (_file_name(eid) + ".mcap"))
                record = None
                try:
                    record = run_episode(node, eid, self.args.instructions, self.args.timeout, picture=picture,
                                         cancel=self.stop, watch=self.graph.dead)
                    record["map"] = _keep_map(picture, maps, eid)    # ... and each episode's is kept
                except Cancelled:
                    return                             # interrupted, not failed: it reruns on --resume
                except (TimeoutError, RuntimeError) as e:
                    if recorder is not None:
                        recorder.stop()               # not the restarted graph's first frames
                    dead = self.graph.dead()
                    record = {"episode": eid, "success": False, "conditions_met": 0, "conditions_total": 0,
                              "steps": 0, "expert_steps": 0, "failed_actions": 0,
                              "error": f"{e}" + (f" ({dead})" if dead and dead not in str(e) else "")}
                    self._fresh_graph(node, domain, logs)     # for the next episode
                    record.update(_totals(node, eid, self.stop, self.graph.dead))
                finally:
                    if recorder is not None:
                        recorder.stop()               # the file is complete whatever happened
                    if record is not None:            # written even when the graph will not restart
                        record.setdefault("failure_mode", failure_modes.failure_mode(record))
                        record.update(worker=self.k, domain=domain, task_type=metrics.task_type(record))
                        self.results.add(record)
                        self.bar.update(1)
                        self.bar.set_postfix_str(f"SR {metrics.summarize(self.results.records)['SR']:.1f}%")
        except Exception as e:                         # a graph that cannot start: say why, stop the run
            self.failure = f"worker {self.k}: {type(e).__name__}: {e}"
            self.stop.set()
        finally:
            if self.graph is not None:
                self.graph.stop()
            executor.shutdown()
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)


    def _fresh_graph(self, node, domain: int, logs: Path, tries: int = 3):
        """Stop the graph (if any) and start it again, once the old one has left the domain; a
        node that dies while the graph starts (killed, out of memory) costs another try."""
        for attempt in range(1, tries + 1):
            try:
                if self.graph is not None:
                    self.graph.stop()
                    self.graph.wait_gone(node)
                self.graph = Graph(self.parameters, domain_id=domain, log_dir=str(logs)).start()
                self.graph.wait_up(node, timeout=120.0)
                return
            except RuntimeError as e:
                if attempt == tries or self.stop.is_set():
                    raise
                print(f"prompter-benchmark: worker {self.k}: {e}; starting its graph again", file=sys.stderr)


def _file_name(eid: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", eid)


def _keep_map(picture: str, maps: Path, eid: str) -> str:
    """Copy the episode's final map picture into ``OUT/maps``; its path relative to OUT."""
    name = _file_name(eid) + ".png"
    try:
        shutil.copyfile(picture, maps / name)
    except OSError:
        return ""
    return f"maps/{name}"


def _totals(node, eid: str, cancel, watch=None) -> dict:
    """An errored episode's goal conditions and L*, from the fresh graph's sim (so that it counts
    in GC and the PLW weights as an episode with nothing done)."""
    try:
        reset = call(node, ResetEpisode, "sim/reset_episode", ResetEpisode.Request(episode_id=eid), 120.0, cancel,
                     watch)
        if not reset.success:
            return {}
        ev = call(node, EvaluateEpisode, "sim/evaluate_episode", EvaluateEpisode.Request(), cancel=cancel, watch=watch)
        return {"conditions_total": ev.conditions_total, "expert_steps": ev.expert_steps}
    except (TimeoutError, RuntimeError):
        return {}


def table(records: List[dict]) -> List[str]:
    """The paper's table as markdown rows: all episodes, then one row per task type."""
    rows = ["| | SR | GC | PLWSR | PLWGC | episodes |", "|---|---|---|---|---|---|"]
    for name, s in [("all", metrics.summarize(records))] + list(metrics.by_task_type(records).items()):
        rows.append(f"| {name} | " + " | ".join(f"{s[m]:.2f}" for m in metrics.METRICS) + f" | {s['n']} |")
    return rows


def report(records: List[dict], config: dict, rows: List[str]) -> str:
    """``report.md``: the table, and the failed episodes by the paper's failure modes, each with
    what ended its episodes."""
    failed = [r for r in records if not r.get("success")]
    modes = failure_modes.count(records)
    lines = ["# Benchmark", "", "Configuration: `" + json.dumps(config, sort_keys=True) + "`", "", *rows, "",
             f"## Failure modes ({len(failed)} failed episodes)", ""]
    if failed:
        lines += ["| failure mode | episodes | % of failures | how they ended |", "|---|---|---|---|"]
    for mode, n in modes.most_common():
        ends = Counter((r.get("error") or r.get("reason") or "unknown")[:120] for r in failed
                       if failure_modes.failure_mode(r) == mode)
        how = "; ".join(f"{k} ({v})" for k, v in ends.most_common(4)) + ("; ..." if len(ends) > 4 else "")
        lines.append(f"| {mode} | {n} | {100.0 * n / len(failed):.1f} | {how} |")
    shown = showcase(records)
    if shown:
        lines += ["", "## Maps", "", "The final semantic map of a few episodes (obstacles, classes, explored area, "
                  "the robot, its last goal and path); every episode's is in `maps/`.", ""]
    for label, r in shown:
        outcome = "success" if r.get("success") else f"failed: {r.get('failure_mode')}, {r.get('reason', '')}"
        lines += [f"### {label}: {r['episode']}", "",
                  f"\"{r.get('instruction', '')}\" ({outcome}; {r.get('steps', 0)} steps, expert {r.get('expert_steps', 0)})",
                  "", f"![{label}]({r['map']})", ""]
    return "\n".join(lines) + "\n"


def showcase(records: List[dict]) -> List[tuple]:
    """(label, record) for the best, a typical and the worst episode that have a map picture:
    best and typical by path efficiency L*/L among successes, worst the failure with most steps."""
    pictured = [r for r in records if r.get("map")]
    wins = sorted((r for r in pictured if r.get("success")),
                  key=lambda r: r.get("expert_steps", 0) / max(1, r.get("steps", 1)))
    losses = sorted((r for r in pictured if not r.get("success")), key=lambda r: r.get("steps", 0))
    out = []
    if wins:
        out += [("best", wins[-1])] + ([("typical", wins[len(wins) // 2])] if len(wins) > 2 else [])
    if losses:
        out.append(("worst", losses[-1]))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="prompter-benchmark", description=__doc__.splitlines()[0])
    EA.add_episode_args(ap)
    ap.add_argument("--profile", default=None, help="robot profile (same as --set profile=...)")
    ap.add_argument("--params", default=None, help="ROS parameter file for the nodes")
    EA.add_set_arg(ap)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--out", default="benchmark_out")
    ap.add_argument("--resume", action="store_true", help="continue the run in --out, skipping finished episodes")
    ap.add_argument("--retry-errors", action="store_true",
                    help="with --resume: run again the episodes that ended in a run error (a node died, a timeout)")
    ap.add_argument("--record", action="store_true", help="write each episode's topics to OUT/recordings/*.mcap")
    ap.add_argument("--record-topics", default=",".join(DEFAULT_TOPICS), type=lambda t: [x for x in t.split(",") if x],
                    help="comma-separated topics for --record (default: camera, poses, map grids, controller)")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds one episode may take at most")
    ap.add_argument("--domain-base", type=int, default=None,
                    help="the workers run in ROS domains BASE..BASE+N-1, refused if one is in use (default "
                         "$PROMPTER_DOMAIN_BASE; without either, the first free domains from 100 up to "
                         f"{MAX_DOMAIN}, then down)")
    args = ap.parse_args(argv)
    chosen = args.domain_base is not None or bool(os.environ.get("PROMPTER_DOMAIN_BASE"))
    args.domain_base = _domain_base(ap, args.domain_base, max(1, args.workers))
    try:
        sets = parse_sets(args.set + ([f"profile={args.profile}"] if args.profile else []))
    except SwitchError as e:
        ap.error(str(e))
    args.instructions = sets.get("instructions", "goal")
    scenes, split = EA.scenes(args), EA.split(args)
    out = Path(args.out)
    if args.retry_errors and not args.resume:
        ap.error("--retry-errors goes with --resume")
    try:
        # domains asked for must be free; the default ones are the first free ones from 100
        n = max(1, args.workers)
        if chosen:
            args.domains = list(range(args.domain_base, args.domain_base + n))
            require_free(args.domains)
        else:
            args.domains = allocate(n, args.domain_base)
    except DomainBusy as e:
        print(f"prompter-benchmark: {e}; choose --domain-base", file=sys.stderr)
        return 2
    try:
        ids = EA.episode_ids(args)
        results = RunLog(out, describe("prompter-benchmark", scenes, split, ids, sets, args.params),
                         args.resume, args.retry_errors)
    except (episodes.EpisodeError, OSError, RunError) as e:
        print(f"prompter-benchmark: {e}", file=sys.stderr)
        return 2
    if results.torn:
        print(f"prompter-benchmark: {results.path}: a line cut by a crash was removed; that episode runs again",
              file=sys.stderr)
    config = {"scenes": scenes, "split": split, "sets": sets, "params": args.params, "episodes": len(ids)}
    root = os.path.abspath(args.alfred_root) if args.alfred_root else ""
    extra = {"sim_bridge": {"scenes": scenes, "alfred_root": root}}
    parameters = node_parameters(args.params, sets, extra)
    todo: "queue.Queue[str]" = queue.Queue()
    for eid in ids:
        if eid not in results.done:
            todo.put(eid)
    from tqdm import tqdm
    stop = threading.Event()
    bar = tqdm(total=len(ids), initial=len(ids) - todo.qsize(), desc="episodes", unit="ep", file=sys.stderr)
    workers = [Worker(k, parameters, todo, results, args, bar, stop) for k in range(max(1, args.workers))]
    t0 = time.monotonic()
    code = 0
    # Ctrl-C and a plain kill both stop the run cleanly (graphs stopped, results kept), also when
    # started in the background, where a shell leaves SIGINT ignored.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        for w in workers:
            w.start()
        while any(w.is_alive() for w in workers):
            time.sleep(0.2)
    except KeyboardInterrupt:
        stop.set()
        code = 130
        for w in workers:
            w.join(timeout=30.0)
    bar.close()
    failures = [w.failure for w in workers if w.failure]
    if failures:
        print("prompter-benchmark: " + "; ".join(failures), file=sys.stderr)
        code = code or 1
    records = [r for r in results.records if r["episode"] in set(ids)]
    summary = metrics.run_summary(records, config, _steps_per_s(records), time.monotonic() - t0)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    rows = table(records)
    (out / "report.md").write_text(report(records, config, rows))
    print("\n".join(rows))
    print(f"agent steps/s per worker: {summary['steps_per_s']:.1f}")
    if code == 130:
        print(f"interrupted: {len(records)}/{len(ids)} episodes done; rerun with --resume to finish", file=sys.stderr)
    print(metrics.line(summary["overall"]))
    return code


def _domain_base(ap, given: Optional[int], workers: int) -> int:
    """The first worker's ROS domain: all of them within 0..MAX_DOMAIN, or a one-line error."""
    env = os.environ.get("PROMPTER_DOMAIN_BASE", "")
    if given is None and env and not env.isdigit():
        ap.error(f"PROMPTER_DOMAIN_BASE={env!r} is not a domain id")
    base = given if given is not None else int(env) if env else min(DOMAIN_BASE, MAX_DOMAIN + 1 - workers)
    if base < 0 or base + workers - 1 > MAX_DOMAIN:
        ap.error(f"{workers} workers from domain {base} need ROS domains {base}..{base + workers - 1}; "
                 f"ROS 2 allows 0..{MAX_DOMAIN}: choose --domain-base or fewer --workers")
    return base


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def _steps_per_s(records: List[dict]) -> float:
    follow = sum(r.get("follow_s", 0.0) for r in records)
    return sum(r.get("steps", 0) for r in records) / follow if follow > 0 else 0.0


if __name__ == "__main__":
    sys.exit(main())
