"""``prompter-benchmark``: episodes through the real node graph, the paper's metrics at the end.

Each worker owns one graph (the six nodes as processes) in its own ROS domain, checked free
first, and a client node in the same domain (``graph_runner``: a thread here, or a Ray actor
with ``--engine ray``, ``ray_engine``); episodes are handed out in the set's listed order.  Every
finished episode is appended to ``OUT/episodes.jsonl`` at once (``run_log``; ``--resume`` skips those), a
node that died marks its episode as an error with the reason and its graph is restarted, and the run
ends with ``OUT/summary.json``, ``OUT/report.md`` and the line
``SR a.aa GC b.bb PLWSR c.cc PLWGC d.dd (N episodes)``.  Each episode's final map picture is
kept in ``OUT/maps``; with ``--record`` its topics go to ``OUT/recordings/<episode>.mcap``.
"""
from __future__ import annotations

import argparse
import json
import os
import queue
import signal
import sys
import threading
import time
from collections import Counter
from pathlib import Path
from typing import List, Optional

from prompter_common.launch import Graph, SwitchError, node_parameters, parse_sets
from prompter_common.ros.domains import MAX_DOMAIN, DomainBusy, allocate, require_free
from prompter_sim_bridge import episodes, failure_modes, metrics

from . import episode_args as EA
from .graph_runner import GraphRunner
from .recorder import DEFAULT_TOPICS
from .run_log import RunError, RunLog, describe
from .run_episode import Cancelled

DOMAIN_BASE = 100          # the workers' first ROS domain (the test suite uses 20..99)


class Worker(threading.Thread):
    """``--engine local``: a thread owning one :class:`GraphRunner`, taking episodes from
    ``todo`` until it is empty; each record goes to ``results`` as it comes."""

    def __init__(self, k: int, parameters: dict, todo: "queue.Queue[str]", results: RunLog, args, bar, stop):
        super().__init__(name=f"worker-{k}", daemon=True)
        self.k, self.todo, self.results, self.bar, self.stop = k, todo, results, bar, stop
        self.runner = GraphRunner(k, args.domains[k], parameters, Path(args.out), args.instructions, args.timeout,
                                  args.record_topics if args.record else None, stop)
        self.current: Optional[str] = None        # the episode in flight
        self.failure: Optional[str] = None

    @property
    def graph(self) -> Optional[Graph]:
        return self.runner.graph

    def run(self):
        try:
            self.runner.open()
            while not self.stop.is_set():
                try:
                    eid = self.todo.get_nowait()
                except queue.Empty:
                    return
                self.runner.ready(eid)
                self.current = eid
                try:
                    record = self.runner.episode(self.current)
                except Cancelled:
                    return                             # interrupted, not failed: it reruns on --resume
                self.results.add(record)
                self.bar.update(1)
                self.bar.set_postfix_str(f"SR {metrics.summarize(self.results.records)['SR']:.1f}%")
                if self.runner.graph is None:
                    raise RuntimeError(record["error"])
        except Exception as e:                         # a graph that cannot start: say why, stop the run
            self.failure = f"worker {self.k}: {type(e).__name__}: {e}"
            self.stop.set()
        finally:
            self.runner.close()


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
    ap.add_argument("--engine", choices=("local", "ray"), default="local",
                    help="local: the workers are threads here; ray: Ray actors, one graph each (--address)")
    ap.add_argument("--address", default=None,
                    help="with --engine ray: a running Ray cluster ('auto' for `ray start` here); "
                         "default: a Ray instance of this run's own on this machine")
    ap.add_argument("--actor-cpus", type=float, default=1.0,
                    help="with --engine ray: CPUs Ray reserves per actor (a graph keeps about 2 busy)")
    args = ap.parse_args(argv)
    if args.engine == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            ap.error("--engine ray needs Ray (pip install ray==2.61.0, pinned in requirements.lock)")
    elif args.address:
        ap.error("--address goes with --engine ray")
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
        # (Ray's actors each claim one on their own host)
        n = max(1, args.workers)
        if args.engine == "ray":
            args.domains = []
        elif chosen:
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
    workers = [] if args.engine == "ray" else \
        [Worker(k, parameters, todo, results, args, bar, stop) for k in range(max(1, args.workers))]
    t0 = time.monotonic()
    code = 0
    failures = []
    # Ctrl-C and a plain kill both stop the run cleanly (graphs stopped, results kept), also when
    # started in the background, where a shell leaves SIGINT ignored.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        if args.engine == "ray":
            from . import ray_engine
            failures.append(ray_engine.run(list(todo.queue), parameters, args, results, bar, stop))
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
    failures = [f for f in failures + [w.failure for w in workers] if f]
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
