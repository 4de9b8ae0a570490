"""``prompter-load-test``: two graphs running house episodes for half an hour, and whether any
node's memory grows without bound.

Runs ``prompter-benchmark`` (procedural houses by default, ``--workers 2``) and samples the
resident memory (VmRSS) of every node process of every graph every ``--every`` seconds into
``OUT/memory.csv`` (the benchmark's own run folder is ``OUT/run``). After ``--minutes`` it interrupts the benchmark (SIGINT: the records so far
stay, ``--resume`` would go on) and prints, per node, the median RSS over the first, the second
and the last five minutes (``--window``). The first window is warm-up: a node loads its model on
first use (the collocation service loads its language model for the first target its cache
lacks) and then holds it, a step, not growth. A node whose last-window median exceeds its
second-window median by more than ``--limit-mb`` (default 50 MB) grows without bound and is
named, and the command exits 1. Nodes restarted with their graph count from their new start.

    prompter-load-test --minutes 30 --out runs/load30
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import signal
import statistics
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path
from typing import Dict, List, Tuple

from .fault_drill import graph_nodes


def rss_mb(pid: int) -> float:
    """Resident memory of ``pid`` in MB (0 once it is gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return 0.0


def growth(samples: List[Tuple[float, str, str, int, float]],
           window_s: float) -> Dict[str, Tuple[float, float, float]]:
    """``(t, node, domain, pid, rss)`` samples -> node -> median RSS of the first window, the second
    and the last, over the graphs' processes alike; each process's windows count from its own
    start, and its last window only once its second is over."""
    by_proc = defaultdict(list)
    for t, node, _domain, pid, rss in samples:
        by_proc[(node, pid)].append((t, rss))
    first, second, last = defaultdict(list), defaultdict(list), defaultdict(list)
    end = max(t for t, *_ in samples)
    for (node, _pid), points in by_proc.items():
        start = points[0][0]
        first[node] += [r for t, r in points if t - start <= window_s]
        second[node] += [r for t, r in points if window_s < t - start <= 2 * window_s]
        last[node] += [r for t, r in points if end - t <= window_s and t - start > 2 * window_s]
    median = lambda values: statistics.median(values) if values else float("nan")   # noqa: E731
    return {node: (median(first[node]), median(second[node]), median(last[node])) for node in first}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="prompter-load-test", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=30.0, help="how long the graphs run")
    ap.add_argument("--every", type=float, default=10.0, help="seconds between memory samples")
    ap.add_argument("--window", type=float, default=5.0, help="minutes compared at the start and the end")
    ap.add_argument("--limit-mb", type=float, default=50.0, help="growth of a node's median RSS that fails")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", required=True, help="a new folder: memory.csv, and the benchmark's run in run/")
    ap.add_argument("benchmark_args", nargs="*", help="more prompter-benchmark arguments (after --)")
    a = ap.parse_args(argv)
    if a.minutes < 3 * a.window:
        ap.error(f"--minutes {a.minutes:g} is less than three {a.window:g}-minute windows")
    out = Path(a.out)
    if out.exists() and any(out.iterdir()):
        ap.error(f"--out {out} is not empty: choose a new folder")
    args = ["prompter-benchmark", "--scenes", "procedural", "--split", "houses", "--episodes", "10000",
            "--workers", str(a.workers), "--out", str(out / "run")] + a.benchmark_args
    bench = subprocess.Popen(args, stdout=subprocess.DEVNULL)
    samples, t0 = [], time.monotonic()
    out.mkdir(parents=True, exist_ok=True)
    try:
        with open(out / "memory.csv", "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["t_s", "node", "domain", "pid", "rss_mb"])
            while time.monotonic() - t0 < 60 * a.minutes and bench.poll() is None:
                t = time.monotonic() - t0
                for pid, node, domain in graph_nodes(bench.pid):
                    rss = rss_mb(pid)
                    if rss > 0:
                        samples.append((t, node, domain, pid, rss))
                        writer.writerow([f"{t:.1f}", node, domain, pid, f"{rss:.1f}"])
                f.flush()
                time.sleep(a.every)
    finally:
        if bench.poll() is None:
            bench.send_signal(signal.SIGINT)
        try:
            bench.wait(120)
        except subprocess.TimeoutExpired:
            bench.kill()
    if bench.returncode not in (0, 130) and time.monotonic() - t0 < 60 * a.minutes:
        print(f"prompter-load-test: the benchmark ended early (exit {bench.returncode})", file=sys.stderr)
        return 1
    if not samples:
        print("prompter-load-test: no node process was seen", file=sys.stderr)
        return 1
    records = out / "run" / "episodes.jsonl"
    episodes = sum(1 for _ in open(records)) if records.is_file() else 0
    print(f"load: {a.minutes:g} min, {a.workers} graphs, {episodes} episodes; median RSS per node over the "
          f"first, the second and the last {a.window:g} min:")
    grown, unmeasured = [], []
    for node, (first, second, last) in sorted(growth(samples, 60 * a.window).items()):
        print(f"  {node:13s} {first:7.1f} MB, {second:7.1f} MB, {last:7.1f} MB ({last - second:+.1f} after warm-up)")
        if math.isnan(last - second):
            unmeasured.append(node)
        elif last - second > a.limit_mb:
            grown.append(node)
    if unmeasured:
        print(f"load: no process of {', '.join(unmeasured)} ran through to the end (restarted?): not measured")
    if grown:
        print(f"load: grew by more than {a.limit_mb:g} MB after warm-up: {', '.join(grown)}")
    if grown or unmeasured:
        return 1
    print(f"load: no node grew by more than {a.limit_mb:g} MB after warm-up")
    return 0


if __name__ == "__main__":
    sys.exit(main())
